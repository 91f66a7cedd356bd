"""The ``[service]`` section of a deployment file: how the systemd watchdog judges the control loop."""

from __future__ import annotations

from pydantic import Field

from foundation.config.strict_model import StrictModel


class ServiceConfig(StrictModel):
    stall_limit_s: float = Field(
        0.5, gt=0.0, le=10.0,
        description="control loop silent for longer than this: watchdog pings stop so systemd restarts us "
                    "(0.5 s = 50 missed 100 Hz cycles; systemd kills after this + WatchdogSec/2 + WatchdogSec)")

    @property
    def stall_limit_ns(self) -> int:
        return round(self.stall_limit_s * 1e9)
