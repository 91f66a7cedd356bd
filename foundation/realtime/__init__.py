"""Real-time helpers shared by the onboard runtime and the simulated vehicle: per-thread priority and a
fixed-rate keeper."""
