"""Seconds since this process started, for start-up timings that include the interpreter's own start and
the imports (``offroad run``'s summary: ready_s, first_cycle_s).

Linux: the start time in /proc/self/stat (clock ticks since boot, 10 ms at the usual 100 Hz) against
CLOCK_BOOTTIME, the clock it is counted on. Elsewhere, or where /proc cannot be read: None.
"""

from __future__ import annotations

import os
import time


def process_age_s() -> float | None:
    """Seconds since this process was started (to the clock tick), or None where the system does not say."""
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read()
        # the command name (field 2) may hold spaces and parentheses: count the fields after its last ')'
        start_ticks = int(stat[stat.rindex(b")") + 2:].split()[19])
        return time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
