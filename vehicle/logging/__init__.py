"""Onboard runtime logging: kill-safe, size-rotated MCAP capture, its ``[logging]`` configuration and the CAN
channels; `offroad log` (offroad/commands/log.py) reads and exports the files."""

from vehicle.logging.runtime_log import LoggingConfig, RuntimeLog, RuntimeLogStats, log_file_name

__all__ = ["LoggingConfig", "RuntimeLog", "RuntimeLogStats", "log_file_name"]
