"""The simulated human driver (docs/design.md §6): drives in MANNED mode with privileged terrain knowledge."""
