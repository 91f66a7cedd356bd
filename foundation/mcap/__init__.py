"""MCAP recording with Foxglove-viewable schemas (protobuf for Foxglove types, JSON Schema otherwise)."""

from foundation.mcap.recorder import McapRecorder

__all__ = ["McapRecorder"]
