"""Onboard runtime of offroad-pilot: CAN I/O, state estimation, trajectory tracking and track-speed control,
the safety gate, the runtime MCAP log, the LiDAR point-cloud decoder, the runtime loop with its configuration
and build, and the systemd service notifier. `offroad run` (offroad/commands/run.py) starts it."""
