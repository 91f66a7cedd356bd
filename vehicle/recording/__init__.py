"""MCAP recording with Foxglove-viewable schemas (protobuf for Foxglove types, JSON Schema otherwise)."""

from vehicle.recording.mcap_recorder import McapRecorder

__all__ = ["McapRecorder"]
