"""Watching a running vehicle or HIL: a Foxglove WebSocket subscriber for tests and benches."""
