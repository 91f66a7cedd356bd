"""The `offroad` command: one dispatcher (main.py) and one module per command (commands/)."""
