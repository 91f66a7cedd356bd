"""Safety: the gate between the controller's setpoints and the CAN track-speed command (docs/design.md §3)."""
