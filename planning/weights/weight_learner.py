"""The weight learner stage (paper §4.2, §5: "in its own thread; the planner always uses the latest
weights"): frames go in as the planner makes them, each new frame starts a solve over the last N
(eq. 21), and ``latest()`` is the newest good solution.

``threaded`` (onboard): the solve runs on the learner's thread and ``submit`` only appends the frame —
the planner never waits; frames that arrive while a solve runs join the window, and the next solve
takes the newest window (the intermediate ones are counted in ``skipped``). Inline (replay, tests):
``submit`` solves at once, so a recorded run replays the same weights every time.

The weights published with a good solution are the low-pass of the solutions (weight_low_pass.py,
WeightConfig.smoothing_time_s): ``weights`` what the planner uses, ``solved_weights`` the window's own.

A refused solve (weight_solver.py) keeps the last good weights and is kept in ``events``; a frame older
than the newest one in the window is refused and counted (``rejected_frames``), never raised.
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import replace

from foundation.realtime.thread_priority import lower_current_thread_priority
from foundation.realtime.thread_scheduling import ThreadRole, enter_thread
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_frame import WeightFrame
from planning.weights.weight_low_pass import WeightLowPass
from planning.weights.weight_solver import WeightSolution, WeightSolver


class WeightLearner:
    def __init__(self, config: WeightConfig = WeightConfig(), threaded: bool | None = None):
        self.config = config
        self.threaded = config.threaded if threaded is None else threaded
        self.solver = WeightSolver(config)
        self.low_pass = WeightLowPass(config.smoothing_time_s, config.initial_weights,
                                      config.smoothing_rise_time_s)
        self._window: deque[WeightFrame] = deque(maxlen=config.window_frames)
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._pending = False
        self._busy = False
        self._latest: WeightSolution | None = None  # the newest good solution
        self._last: WeightSolution | None = None  # the newest solution, good or refused
        self.solves = 0
        self.skipped = 0
        self.rejected_frames = 0
        self.events: deque[tuple[int, str]] = deque(maxlen=1000)  # (newest frame's stamp, why refused)
        self.solve_ms: deque[float] = deque(maxlen=100_000)
        self._stop = False
        self._thread: threading.Thread | None = None
        if self.threaded:
            self._thread = threading.Thread(target=self._run, name="weight-learner", daemon=True)
            self._thread.start()

    def submit(self, frame: WeightFrame, now_ns: int | None = None) -> WeightSolution | None:
        """Add the newest frame; inline, the solution of the window it completes (threaded: None)."""
        with self._lock:
            if self._window and frame.stamp_ns <= self._window[-1].stamp_ns:
                self.rejected_frames += 1
                return None
            self._window.append(frame)
            oldest_ns = frame.stamp_ns - int(self.config.max_frame_age_s * 1e9)
            while self._window[0].stamp_ns < oldest_ns:
                self._window.popleft()
            if self.threaded:
                if self._pending:
                    self.skipped += 1
                self._pending = True
                self._wake.notify_all()
                return None
            frames = list(self._window)
        return self._solve(frames)

    def window(self) -> list[WeightFrame]:
        """The frames the next solve weighs (eq. 21's window), oldest first: a copy."""
        with self._lock:
            return list(self._window)

    def latest(self) -> WeightSolution | None:
        """The newest good solution (the weights the planner should use), None before the first."""
        with self._lock:
            return self._latest

    def last(self) -> WeightSolution | None:
        """The newest solution, refused or not."""
        with self._lock:
            return self._last

    def _solve(self, frames: list[WeightFrame]) -> WeightSolution:
        sol = self.solver.solve(frames)
        with self._lock:
            if sol.ok:
                s = self.config.smoothing_confidence_scale
                confidence = sol.scale / (sol.scale + s) if s > 0.0 else 1.0
                sol = replace(sol, weights=self.low_pass.update(sol.solved_weights, sol.stamp_ns, frames[0].stamp_ns,
                                                                confidence))
            elif self._latest is not None:  # a refused solve: the planner goes on with what it used
                sol = replace(sol, weights=self._latest.weights)
            self.solves += 1
            self.solve_ms.append(sol.solve_ms)
            self._last = sol
            if sol.ok:
                self._latest = sol
            else:
                self.events.append((sol.stamp_ns, sol.reason))
        return sol

    def _run(self) -> None:
        enter_thread(ThreadRole.LEARNER)  # its scheduling under [realtime]
        lower_current_thread_priority()  # a background solve: the control loop comes first
        while True:
            with self._lock:
                while not self._pending and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                self._pending, self._busy = False, True
                frames = list(self._window)
            try:
                self._solve(frames)
            except Exception as exc:  # noqa: BLE001 - a solver bug keeps the last weights, never ends the thread
                with self._lock:
                    self.events.append((frames[-1].stamp_ns, f"solve raised {type(exc).__name__}: {exc}"))
            finally:
                with self._lock:
                    self._busy = False
                    self._wake.notify_all()

    def wait_idle(self, timeout_s: float = 5.0) -> bool:
        """Threaded: wait until no solve is pending or running (tests, the end of a replay); False on timeout."""
        with self._lock:
            return self._wake.wait_for(lambda: not (self._pending or self._busy), timeout=timeout_s)

    def close(self) -> None:
        with self._lock:
            self._stop = True
            self._wake.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
