"""A background thread gives way to the rest: a higher nice value for the calling thread only.

On Linux every thread is a task with its own nice value, and ``setpriority(PRIO_PROCESS, tid, n)``
sets one thread's (man 2 setpriority: the nice value is a per-thread attribute). Raising one's own
niceness needs no privilege. Who is lowered follows what lateness costs:

- the control loop, the CAN and LiDAR receive threads: a late cycle is a late command — nice 0;
- the planner: a plan older than 300 ms stops the vehicle — nice 0 too, so it is never starved. Nice 10
  would give it CFS weight 110 against 1024, about 10 % of a contended core, where it needs 20–30 %;
- the weight learner: the planner goes on with the last weights while a solve waits — lowered by
  ``BACKGROUND_NICE_INCREMENT``, so its L-BFGS solves never take a core from the three above.

Threads a lowered thread starts inherit its value.
"""

from __future__ import annotations

import os
import sys
import threading

BACKGROUND_NICE_INCREMENT = 10
MAX_NICE = 19


def lower_current_thread_priority(increment: int = BACKGROUND_NICE_INCREMENT) -> int | None:
    """Raise the calling thread's nice value by ``increment`` (capped at 19); returns the new value,
    or None where the platform has no per-thread nice value or refused (nothing changed then)."""
    if increment < 0:
        raise ValueError(f"lower_current_thread_priority: increment must be >= 0, got {increment}")
    if not sys.platform.startswith("linux"):
        return None
    tid = threading.get_native_id()
    try:
        current = os.getpriority(os.PRIO_PROCESS, tid)
        os.setpriority(os.PRIO_PROCESS, tid, min(MAX_NICE, current + increment))
        return os.getpriority(os.PRIO_PROCESS, tid)
    except OSError:
        return None
