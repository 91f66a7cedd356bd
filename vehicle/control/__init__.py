"""Control: trajectory tracking (v, ω), track kinematics and ruckig retiming into track-speed setpoints (DESIGN §3)."""
