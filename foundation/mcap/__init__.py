"""MCAP helpers: the recorder with Foxglove-viewable schemas (protobuf for Foxglove types, JSON Schema
otherwise), Foxglove message builders, the crash-safe sink under the runtime log, a linear log reader
that tolerates killed writers, and the run-context records (route, map configuration)."""

from foundation.mcap.recorder import McapRecorder

__all__ = ["McapRecorder"]
