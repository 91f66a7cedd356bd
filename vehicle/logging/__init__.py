"""Onboard runtime logging: kill-safe, size-rotated MCAP capture and the `offroad log` command."""

from vehicle.logging.log_config import LoggingConfig
from vehicle.logging.runtime_log import RuntimeLog, RuntimeLogStats, log_file_name

__all__ = ["LoggingConfig", "RuntimeLog", "RuntimeLogStats", "log_file_name"]
