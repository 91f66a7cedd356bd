"""The closed-loop harness: the simulated vehicle and the onboard controller on one CAN bus in lockstep
(`offroad demo`, `offroad collect`, the experiments and the reliability tests)."""
