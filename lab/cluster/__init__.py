"""Where the offline sweeps run: a process pool on this machine, or Ray tasks (local or on a cluster)."""
