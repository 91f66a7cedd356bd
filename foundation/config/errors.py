"""The one exception configuration loading raises."""


class ConfigError(ValueError):
    """A configuration file or value is invalid. The message names the file, the key and the allowed range."""
