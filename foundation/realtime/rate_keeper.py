"""Keep a loop at a fixed rate on absolute deadlines (openpilot's Ratekeeper, with the same `lagging` idea).

Deadlines are ``start + k · period`` in integer nanoseconds, so the schedule never drifts with the work
done in a cycle. ``keep_time()`` sleeps until the next deadline and returns whether the loop is
lagging: the cycle's work overran its period (counted in ``overruns``). After an overrun of more than
``resync_periods`` periods the schedule restarts from now instead of running cycles back to back to
catch up (a controller must not burst stale commands). The clock and the sleep are injected, so a
test can drive it with a simulated clock.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable


class RateKeeper:
    def __init__(self, period_ns: int, clock: Callable[[], int] = time.monotonic_ns,
                 sleep: Callable[[float], None] = time.sleep, resync_periods: int = 5, history: int = 10_000):
        if period_ns <= 0:
            raise ValueError(f"period must be > 0 ns, got {period_ns}")
        self.period_ns = period_ns
        self._clock, self._sleep = clock, sleep
        self._resync_ns = resync_periods * period_ns
        self._next_ns = clock() + period_ns
        self._last_wake_ns: int | None = None
        self.overruns = 0
        self.resyncs = 0
        self.lagging = False
        self.period_errors_ns: deque[int] = deque(maxlen=history)  # |actual − nominal| cycle period

    def keep_time(self) -> bool:
        """Sleep to the next deadline; True if this cycle overran (the loop is lagging)."""
        now = self._clock()
        remaining = self._next_ns - now
        self.lagging = remaining < 0
        if self.lagging:
            self.overruns += 1
        if remaining > 0:
            self._sleep(remaining / 1e9)
        if -remaining > self._resync_ns:
            self.resyncs += 1
            self._next_ns = self._clock() + self.period_ns
        else:
            self._next_ns += self.period_ns
        wake = self._clock()
        if self._last_wake_ns is not None:
            self.period_errors_ns.append(abs((wake - self._last_wake_ns) - self.period_ns))
        self._last_wake_ns = wake
        return self.lagging
