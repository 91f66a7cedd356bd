"""Safety: the gate between the controller's setpoints and the CAN track-speed command (docs/design.md §3),
with its hard setpoint caps, its own soft-stop ramp, its check of the drive limits and the immobilisation
monitor."""
