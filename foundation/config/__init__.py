"""Typed, validated configuration (docs/design.md §4): pydantic models read from TOML."""

from foundation.config.errors import ConfigError
from foundation.config.load import load_config, parse_config
from foundation.vehicle_config import VehicleConfig

__all__ = ["ConfigError", "VehicleConfig", "load_config", "parse_config"]
