"""Points read from a file, before checking: coordinates plus where each came from (for the errors)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RoutePoints:
    name: str
    latitude_deg: list[float] = field(default_factory=list)
    longitude_deg: list[float] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)  # "line 7", "route point 3", … (1-based)
    lines: list[int | None] = field(default_factory=list)  # file line of the point; None for GPX

    def append(self, latitude_deg: float, longitude_deg: float, label: str, line: int | None = None) -> None:
        self.latitude_deg.append(latitude_deg)
        self.longitude_deg.append(longitude_deg)
        self.labels.append(label)
        self.lines.append(line)

    def __len__(self) -> int:
        return len(self.latitude_deg)
