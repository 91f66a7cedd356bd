"""Typed, validated configuration (DESIGN §4): pydantic models read from TOML."""

from vehicle.config.errors import ConfigError
from vehicle.config.load import load_config, parse_config
from vehicle.config.vehicle_config import VehicleConfig

__all__ = ["ConfigError", "VehicleConfig", "load_config", "parse_config"]
