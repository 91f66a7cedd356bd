"""The 10 Hz planner slot of the control loop, behind one small interface.

A ``Planner`` (planning/planner.py) turns the latest ego estimate and maps into a ``TimedTrajectory``.
The slot runs it either inline every 10th control cycle (deterministic: lockstep tests, log replay) or
on its own thread (the onboard process: a slow plan never delays a 100 Hz cycle). Either way the loop
reads ``latest()`` — the newest plan and when it was made — and the safety gate judges its age: a
planner that stalls makes the plan stale, never the loop. ``prepare`` (the tracker's) runs on each new
plan where it is made, before the loop can read it: the per-plan checks and geometry (~0.5 ms, once per
plan) stay off the 100 Hz loop's thread when the slot has its own.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from planning.planner import Planner, PlannerInputs
from planning.timed_trajectory import TimedTrajectory


class PlannerSlot:
    def __init__(self, planner: Planner, period_ns: int, threaded: bool = False,
                 clock: Callable[[], int] = time.monotonic_ns,
                 prepare: Callable[[TimedTrajectory], None] | None = None):
        self.planner = planner
        self._prepare = prepare
        self.period_ns = period_ns
        self.threaded = threaded
        self._clock = clock
        self._lock = threading.Lock()
        self._inputs: PlannerInputs | None = None
        self._latest: tuple[TimedTrajectory, int] | None = None
        self._next_ns: int | None = None
        self.plans = 0
        self.failures = 0
        self.last_duration_ns = 0
        self.last_error: str | None = None  # the last exception a plan raised (counted in failures)
        self.progress_ns: int | None = None  # the thread's last turn, a plan included (the watchdog's)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self._run, name="planner", daemon=True)
            self._thread.start()

    def offer(self, inputs: PlannerInputs | None, now_ns: int) -> None:
        """The loop hands over the newest inputs each cycle; inline mode plans here when due."""
        with self._lock:
            self._inputs = inputs
        if not self.threaded and inputs is not None and (self._next_ns is None or now_ns >= self._next_ns):
            nxt = now_ns if self._next_ns is None else self._next_ns
            self._next_ns = nxt + self.period_ns if nxt + self.period_ns > now_ns else now_ns + self.period_ns
            self._plan(inputs, now_ns)

    def latest(self) -> tuple[TimedTrajectory, int] | None:
        """(plan, the time it was made) or None before the first plan."""
        with self._lock:
            return self._latest

    def _plan(self, inputs: PlannerInputs, now_ns: int) -> None:
        t0 = time.perf_counter_ns()
        try:
            plan = self.planner.plan(inputs, now_ns)
            if plan is not None and self._prepare is not None:
                self._prepare(plan)  # the tracker's once-per-plan work, here rather than on the loop
        except Exception as exc:  # a planner bug must not take the loop down: the plan goes stale, the gate stops
            self.last_error = f"{type(exc).__name__}: {exc}"
            plan = None
        self.last_duration_ns = time.perf_counter_ns() - t0
        if plan is None:
            self.failures += 1
            return
        with self._lock:
            self._latest = (plan, now_ns)
        self.plans += 1

    def _run(self) -> None:
        enter_thread(ThreadRole.PLANNER)  # its scheduling under [realtime]
        next_ns = self._clock()
        while not self._stop.is_set():
            self.progress_ns = time.monotonic_ns()  # the watchdog's clock, not the injected one
            with self._lock:
                inputs = self._inputs
            if inputs is not None:
                self._plan(inputs, self._clock())
            next_ns += self.period_ns
            delay = (next_ns - self._clock()) / 1e9
            if delay < 0:
                next_ns = self._clock()
                delay = 0.0
            self._stop.wait(delay)

    def close(self) -> None:
        """Stop the slot's thread, then the planner's own (the weight learner's), if it has one."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.planner.close()
