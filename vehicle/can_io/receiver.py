"""``CanReceiveThread``: moves frames from the bus into a bounded queue on a daemon thread.

The control loop never blocks on the bus: it calls ``drain()`` once per cycle and gets every frame
received since, oldest first. When the loop falls behind by more than ``max_queue`` frames the
*oldest* are dropped (counted in ``dropped``): the newest state matters most, and the validator's
counter check sees the gap. Receive errors (``can.CanError``) are counted in ``errors`` and the
thread keeps going after a short back-off, so a bus that went down and came back is read again.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

import can

from foundation.realtime.thread_scheduling import ThreadRole, enter_thread

RECV_TIMEOUT_S = 0.05
ERROR_BACKOFF_S = 0.01


class CanReceiveThread:
    """Reads ``bus`` (not owned: the caller shuts it down) until ``stop()``.

    ``clock_ns`` stamps each frame on arrival (default ``time.monotonic_ns``). ``last_rx_ns`` is
    the stamp of the newest frame, None before any; ``last_error`` the text of the last receive
    error, None before any.
    """

    def __init__(self, bus: can.BusABC, max_queue: int = 10000,
                 clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        if isinstance(max_queue, bool) or not isinstance(max_queue, int) or max_queue < 1:
            raise ValueError(f"CanReceiveThread: max_queue must be an integer >= 1, got {max_queue!r}")
        self._bus = bus
        self._clock_ns = clock_ns
        self.max_queue = max_queue
        self._queue: collections.deque[tuple[int, can.Message]] = collections.deque()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.received = 0
        self.progress_ns: int | None = None  # the last turn of the thread's loop (the watchdog's, notifier.watch)
        self.dropped = 0
        self.errors = 0
        self.last_rx_ns: int | None = None
        self.last_error: str | None = None

    def start(self) -> CanReceiveThread:
        """Start the daemon thread; ``RuntimeError`` if it was started before (threads are not restartable)."""
        if self._thread is not None:
            raise RuntimeError("CanReceiveThread already started")
        self._thread = threading.Thread(target=self._run, name="can-rx", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 1.0) -> bool:
        """Ask the thread to stop and wait up to ``timeout_s`` (it notices within one recv timeout,
        50 ms). True when it has stopped (or never started)."""
        self._stop.set()
        if self._thread is None:
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def drain(self) -> list[can.Message]:
        """Every frame received since the last drain, oldest first; empty when none. Never blocks on the bus."""
        return [m for _, m in self.drain_stamped()]

    def drain_stamped(self) -> list[tuple[int, can.Message]]:
        """Like ``drain`` but with each frame's arrival stamp (``clock_ns``), for freshness checks."""
        with self._lock:
            frames = list(self._queue)
            self._queue.clear()
        return frames

    def __enter__(self) -> CanReceiveThread:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        enter_thread(ThreadRole.CAN_RECEIVE)  # its scheduling under [realtime]
        # progress_ns is the watchdog's clock (monotonic), not the injected stamp clock; where they are one, a
        # frame's stamp is its turn's progress too: one clock read a frame, not two (in the user-mode Linux
        # guest a clock read is a system call, 59 µs, and the vehicle's 360 frames a second each wake this)
        stamps_are_progress = self._clock_ns is time.monotonic_ns
        self.progress_ns = time.monotonic_ns()
        while not self._stop.is_set():
            try:
                msg = self._bus.recv(timeout=RECV_TIMEOUT_S)
            except can.CanError as exc:
                self.errors += 1
                self.last_error = str(exc)
                self.progress_ns = time.monotonic_ns()
                self._stop.wait(ERROR_BACKOFF_S)
                continue
            if msg is None:
                self.progress_ns = time.monotonic_ns()  # a turn with nothing received (the 50 ms timeout)
                continue
            stamp = self._clock_ns()
            self.progress_ns = stamp if stamps_are_progress else time.monotonic_ns()
            with self._lock:
                if len(self._queue) >= self.max_queue:
                    self._queue.popleft()
                    self.dropped += 1
                self._queue.append((stamp, msg))
                self.received += 1
                self.last_rx_ns = stamp
