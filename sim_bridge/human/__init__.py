"""The simulated human driver (DESIGN §6): drives in MANNED mode with privileged terrain knowledge."""
