"""The one error a dataset build or load raises: it names the file, and the channel or key, that was wrong."""

from __future__ import annotations


class DatasetError(ValueError):
    """A log or dataset that cannot be used: missing, not MCAP, cut off, a channel missing or malformed."""
