"""When to stop rejecting: the rule that turns a long run of gated-out measurements into a re-alignment.

A χ² gate protects the estimate from a single bad measurement, but if the estimate itself is wrong
(the vehicle was towed while off, a wheel-spin dead-reckoned it away, the INS re-aligned) every
later measurement is rejected forever. The rule: rejections that have persisted for ``after_s``
without a single acceptance, and whose innovations over the last ``after_s`` agree with each other
within ``consistency`` (all within that distance of their mean), mean the *estimate* is wrong, not
the sensor: re-initialise that part of the state from the measurement. Innovations that scatter
(multipath, a failing receiver) keep being rejected. Any acceptance ends the streak.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from foundation.rates import NS_PER_S


class RejectionStreak:
    def __init__(self, after_s: float, consistency: float):
        self._after_ns = int(after_s * NS_PER_S)
        self._consistency = consistency
        self._start_ns: int | None = None
        self._window: deque[tuple[int, np.ndarray]] = deque()

    @property
    def duration_ns(self) -> int:
        """Time since the first rejection of the current streak, as of the last one (0: no streak)."""
        return self._window[-1][0] - self._start_ns if self._start_ns is not None else 0

    def accepted(self) -> None:
        self._start_ns = None
        self._window.clear()

    def rejected(self, stamp_ns: int, innovation: np.ndarray) -> bool:
        """Record a rejection; True when the rule says re-initialise (the streak is then cleared)."""
        if self._start_ns is None:
            self._start_ns = stamp_ns
        self._window.append((stamp_ns, np.asarray(innovation, dtype=np.float64).ravel()))
        while self._window[0][0] < stamp_ns - self._after_ns:
            self._window.popleft()
        if stamp_ns - self._start_ns < self._after_ns:
            return False
        values = np.stack([v for _, v in self._window])
        spread = float(np.max(np.linalg.norm(values - values.mean(axis=0), axis=1)))
        if spread > self._consistency:
            return False
        self.accepted()
        return True
