"""Pictures of recorded runs, read from their MCAP logs."""
