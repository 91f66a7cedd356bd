"""The onboard runtime loop: the 100 Hz controller cycle (CAN feedback -> estimator -> planner slot -> tracker ->
retimer -> safety gate -> CAN commands) with its log records, the real-time loop around it, the bus it opens,
the deployment configuration (RuntimeConfig) and the assembly of every stage from it (build.py)."""
