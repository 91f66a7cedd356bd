"""The one exception route loading raises."""

from __future__ import annotations

from pathlib import Path


class RouteFileError(ValueError):
    """A route file cannot be used. The message names the file and, where it applies, the line (CSV) or
    the point (GPX: "route point 3", 1-based). ``path`` and ``line`` (None where no line applies) are kept."""

    def __init__(self, path: str | Path, message: str, line: int | None = None):
        self.path = str(path)
        self.line = line
        where = f"{self.path}, line {line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")
