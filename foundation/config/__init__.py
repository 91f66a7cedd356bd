"""Typed, validated configuration (docs/design.md §4): pydantic models read from TOML."""

from foundation.config.errors import ConfigError
from foundation.config.load import load_config, parse_config

__all__ = ["ConfigError", "load_config", "parse_config"]
