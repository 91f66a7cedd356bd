"""Configuration of the runtime MCAP log (the ``[logging]`` section of a deployment file)."""

from __future__ import annotations

from pydantic import Field

from foundation.config.strict_model import StrictModel

MIB = 1024 * 1024
KIB = 1024


class LoggingConfig(StrictModel):
    """Where and how the onboard controller records everything it sees and sends (docs/design.md §3, §4)."""

    directory: str = Field("/var/log/offroad-pilot", min_length=1)
    prefix: str = Field("offroad", min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    max_file_bytes: int = Field(256 * MIB, ge=64 * KIB, le=64 * 1024 * MIB,
                                description="a file is closed at the first chunk boundary at or past this size")
    chunk_size_bytes: int = Field(256 * KIB, ge=1 * KIB, le=64 * MIB,
                                  description="uncompressed chunk size: the most a kill -9 can lose (with flush_period_s)")
    flush_period_s: float = Field(1.0, gt=0.0, le=60.0,
                                  description="an open chunk older than this is written even if not full")
    queue_size: int = Field(20_000, ge=16, le=10_000_000,
                            description="messages waiting for the writer thread; beyond it writes are dropped and counted")
    fsync: bool = Field(True, description="fsync every chunk, so power loss (not only a kill) loses at most one chunk")
