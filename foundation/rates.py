"""The one rate table of the system (docs/design.md §3): every periodic signal, its rate and its staleness limit.

Staleness is derived, never written by hand: a signal older than ``STALE_AFTER_PERIODS`` periods is
stale. Periods are integer nanoseconds so schedules built from them never drift.
"""

from __future__ import annotations

from dataclasses import dataclass

NS_PER_S = 1_000_000_000
STALE_AFTER_PERIODS = 3


@dataclass(frozen=True)
class Rate:
    """A named periodic signal."""

    name: str
    hz: int

    @property
    def period_ns(self) -> int:
        """Period in integer nanoseconds (``hz`` must divide 1e9 evenly; checked in ``__post_init__``)."""
        return NS_PER_S // self.hz

    @property
    def stale_after_ns(self) -> int:
        """Age beyond which a sample of this signal is stale: ``STALE_AFTER_PERIODS`` periods."""
        return STALE_AFTER_PERIODS * self.period_ns

    def __post_init__(self) -> None:
        if self.hz <= 0 or NS_PER_S % self.hz:
            raise ValueError(f"rate {self.name!r}: {self.hz} Hz does not give an integer period in ns")


RATES: dict[str, Rate] = {
    r.name: r
    for r in (
        Rate("lidar", 10),
        Rate("gnss", 10),
        Rate("imu", 100),
        Rate("track_odometry", 50),
        Rate("ground_truth", 100),
        Rate("control", 100),
        Rate("planner", 10),
    )
}


def rate(name: str) -> Rate:
    """Look up a rate by name; an unknown name lists the known ones."""
    try:
        return RATES[name]
    except KeyError:
        raise KeyError(f"unknown rate {name!r}; known: {', '.join(sorted(RATES))}") from None
