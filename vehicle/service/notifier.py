"""sd_notify for the onboard controller: READY/STATUS/STOPPING and a watchdog that vouches for every
critical thread.

systemd (Type=notify, WatchdogSec=) kills and restarts a service whose WATCHDOG=1 pings stop. A ping
from a timer thread alone would only prove the *process* lives; here the thread pings only while the
100 Hz control loop is alive *and* every watched thread has made progress within its deadline: the
loop calls ``loop_alive(now_ns)`` every cycle; the CAN receive thread, the planner and the log writer
each stamp ``progress_ns`` at every turn of their own loops (they turn at least every 50 ms, 100 ms
and the flush period), read here through ``watch(name, progress, deadline_ns)``. Once the loop's last
cycle is older than ``stall_limit_ns``, or a watched thread's last progress older than its deadline
(a thread that died of an exception, or one stuck in a call), the pings stop and STATUS says which
(systemd then kills the controller after WatchdogSec — SIGABRT: Python dumps every thread's stack to
the journal — and restarts it), resuming if all recover first. A stalled loop is killed at most stall
limit + one ping interval + WatchdogSec after its last cycle (0.5 + 1 + 2 = 3.5 s as deployed); a
stalled thread, its deadline + 1 + 2 s.

Environment (set by systemd): ``NOTIFY_SOCKET`` — unset: every method is a safe no-op (a bench or a
test run). ``WATCHDOG_USEC`` — the watchdog timeout; pings go every half of it; unset: no watchdog.
``WATCHDOG_PID`` — if set and not our pid, the watchdog is not ours (sd_watchdog_enabled semantics).
Sending is done with ``sdnotify.SystemdNotifier``; a failed send is counted, never raised.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

import sdnotify
from pydantic import Field

from foundation.config import StrictModel
from foundation.realtime.thread_scheduling import ThreadRole, enter_thread

NS_PER_US = 1_000


def watchdog_timeout_ns(environ: dict[str, str] | os._Environ) -> int | None:
    """WATCHDOG_USEC as ns, or None when no watchdog applies to this process.

    Raises ValueError naming the variable when it is set but not a positive integer: a watchdog
    systemd expects and we cannot serve would kill us; better to refuse to start."""
    raw = environ.get("WATCHDOG_USEC")
    if raw is None:
        return None
    pid = environ.get("WATCHDOG_PID")
    if pid is not None and pid.strip() != str(os.getpid()):
        return None
    try:
        usec = int(raw)
    except ValueError:
        usec = 0
    if usec <= 0:
        raise ValueError(f"WATCHDOG_USEC={raw!r}: expected a positive integer number of microseconds")
    return usec * NS_PER_US


class ServiceNotifier:
    """See the module docstring. ``clock_ns`` must be the clock of the ``now_ns`` given to ``loop_alive``."""

    def __init__(self, stall_limit_ns: int = 500_000_000, clock_ns: Callable[[], int] = time.monotonic_ns):
        if not isinstance(stall_limit_ns, int) or stall_limit_ns <= 0:
            raise ValueError(f"stall_limit_ns must be a positive integer, got {stall_limit_ns!r}")
        self.stall_limit_ns = stall_limit_ns
        self._clock_ns = clock_ns
        self.watchdog_timeout_ns = watchdog_timeout_ns(os.environ)
        self.pings_sent = 0
        self.send_errors = 0
        self.stalls = 0                       # alive -> stalled transitions seen by the watchdog
        self.last_error: str | None = None
        self._notifier: sdnotify.SystemdNotifier | None = None
        if os.environ.get("NOTIFY_SOCKET"):
            try:
                self._notifier = sdnotify.SystemdNotifier(debug=True)
            except Exception as exc:  # noqa: BLE001 - a bad socket path must not stop the controller
                self.last_error = f"cannot connect to NOTIFY_SOCKET={os.environ['NOTIFY_SOCKET']!r}: {exc}"
                self.send_errors += 1
        self._last_alive_ns: int | None = None
        self._watched: dict[str, tuple[Callable[[], int | None], int, int]] = {}  # name: (progress, deadline, since)
        self.stalled_threads: tuple[str, ...] = ()  # the watched threads past their deadline at the last tick
        self._stalled = False
        self._status_text: str | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def enabled(self) -> bool:
        """True when connected to systemd's notify socket."""
        return self._notifier is not None

    @property
    def watched(self) -> list[str]:
        """The threads watched besides the control loop, in the order ``watch`` was called."""
        return list(self._watched)

    @property
    def watchdog_interval_ns(self) -> int | None:
        """Ping period: half of WATCHDOG_USEC; None without a watchdog."""
        return None if self.watchdog_timeout_ns is None else self.watchdog_timeout_ns // 2

    # ---------------------------------------------------------------- the messages
    def ready(self) -> None:
        """READY=1 (start-up done; systemd arms the watchdog now) and start the watchdog thread, if any."""
        self._send("READY=1")
        if self.watchdog_interval_ns is not None and self._thread is None:
            self._thread = threading.Thread(target=self._watchdog, name="sd-watchdog", daemon=True)
            self._thread.start()

    def status(self, text: str) -> None:
        """STATUS=<text>: the line `systemctl status` shows (single line; newlines become spaces)."""
        self._status_text = " ".join(str(text).split())
        self._send(f"STATUS={self._status_text}")

    def stopping(self) -> None:
        """STOPPING=1: shutdown begun. Pings still follow the loop's liveness until ``close()``."""
        self._send("STOPPING=1")

    def loop_alive(self, now_ns: int) -> None:
        """Called by the control loop every cycle with its clock; cheap (one attribute store)."""
        self._last_alive_ns = now_ns

    def watch(self, name: str, progress: Callable[[], int | None], deadline_ns: int) -> None:
        """Ping only while ``progress()`` — the watched thread's last progress on this notifier's clock, None
        before its first — is at most ``deadline_ns`` old; a thread that never progresses counts from now."""
        if not isinstance(deadline_ns, int) or deadline_ns <= 0:
            raise ValueError(f"watch({name!r}): deadline_ns must be a positive integer, got {deadline_ns!r}")
        self._watched[name] = (progress, deadline_ns, self._clock_ns())

    def tick(self, now_ns: int) -> bool:
        """One watchdog decision (the thread calls this every interval): ping if the loop's last
        ``loop_alive`` is at most ``stall_limit_ns`` old and every watched thread is within its deadline.
        Never before the first ``loop_alive``. Returns True if a ping was sent. A stall and a recovery are
        also reported as STATUS, naming the loop or the threads."""
        last = self._last_alive_ns
        reasons = []
        if last is not None and now_ns - last > self.stall_limit_ns:
            reasons.append(f"control loop stalled: no cycle for {(now_ns - last) / 1e9:.2f} s")
        stalled = []
        for name, (progress, deadline_ns, since) in self._watched.items():
            seen = progress()
            age = now_ns - (since if seen is None else seen)
            if age > deadline_ns:
                stalled.append(name)
                reasons.append(f"{name} thread silent for {age / 1e9:.2f} s (deadline {deadline_ns / 1e9:.2f} s)")
        self.stalled_threads = tuple(stalled)
        alive = last is not None and not reasons
        if reasons and not self._stalled:
            self._stalled = True
            self.stalls += 1
            self._send(f"STATUS={'; '.join(reasons)}; watchdog pings stopped")
        elif alive and self._stalled:
            self._stalled = False
            self._send(f"STATUS={self._status_text or 'control loop running again'}")
        if alive and self._send("WATCHDOG=1"):
            self.pings_sent += 1
            return True
        return False

    def close(self) -> None:
        """Stop the watchdog thread (no more pings). Idempotent."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def __enter__(self) -> "ServiceNotifier":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---------------------------------------------------------------- internals
    def _watchdog(self) -> None:
        enter_thread(ThreadRole.SERVICE)  # its scheduling under [realtime]
        interval_s = self.watchdog_interval_ns / 1e9
        while not self._stop.wait(interval_s):
            self.tick(self._clock_ns())

    def _send(self, state: str) -> bool:
        """False when not under systemd or the send failed (counted, last_error kept)."""
        if self._notifier is None:
            return False
        try:
            self._notifier.notify(state)
            return True
        except OSError as exc:
            self.send_errors += 1
            self.last_error = f"sd_notify {state.split('=')[0]}: {exc}"
            return False


class ServiceConfig(StrictModel):
    stall_limit_s: float = Field(
        0.5, gt=0.0, le=10.0,
        description="control loop silent for longer than this: watchdog pings stop so systemd restarts us "
                    "(0.5 s = 50 missed 100 Hz cycles; systemd kills after this + WatchdogSec/2 + WatchdogSec)")
    receive_stall_s: float = Field(
        0.5, gt=0.0, le=10.0, description="the CAN receive thread without a turn (it turns at least every 50 ms) "
                                          "for longer than this: watchdog pings stop")
    planner_stall_s: float = Field(
        2.0, gt=0.0, le=60.0, description="the planner thread without a turn (every 100 ms, a plan included) for "
                                          "longer than this: watchdog pings stop (a plan older than 300 ms "
                                          "has stopped the vehicle already)")
    log_writer_stall_s: float = Field(
        5.0, gt=0.0, le=60.0, description="the log writer without a turn (every flush period, a chunk's "
                                          "compression and fsync included) for longer than this: pings stop")

    @property
    def stall_limit_ns(self) -> int:
        return round(self.stall_limit_s * 1e9)

    def deadline_ns(self, thread: str) -> int:
        """The watchdog deadline of ``thread`` ("can-receive", "planner", "log-writer") in ns."""
        seconds = {"can-receive": self.receive_stall_s, "planner": self.planner_stall_s,
                   "log-writer": self.log_writer_stall_s}[thread]
        return round(seconds * 1e9)
