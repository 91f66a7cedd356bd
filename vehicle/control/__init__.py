"""Control: trajectory tracking (v, ω), track kinematics and ruckig retiming into track-speed setpoints
(docs/design.md §3)."""
