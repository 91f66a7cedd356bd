"""sd_notify for the onboard controller: READY/STATUS/STOPPING and a watchdog that vouches for the loop.

systemd (Type=notify, WatchdogSec=) kills and restarts a service whose WATCHDOG=1 pings stop. A ping
from a timer thread alone would only prove the *process* lives; here the thread pings only while the
100 Hz control loop is alive: the loop calls ``loop_alive(now_ns)`` every cycle, and once the last call
is older than ``stall_limit_ns`` the pings stop (systemd then restarts the stalled controller after
WatchdogSec), resuming if the loop recovers first. A stalled loop is therefore killed at most
stall limit + one ping interval + WatchdogSec after its last cycle (0.5 + 1 + 2 = 3.5 s as deployed).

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
        self._stalled = False
        self._status_text: str | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def enabled(self) -> bool:
        """True when connected to systemd's notify socket."""
        return self._notifier is not None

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

    def tick(self, now_ns: int) -> bool:
        """One watchdog decision (the thread calls this every interval): ping if the loop's last
        ``loop_alive`` is at most ``stall_limit_ns`` old. Never before the first ``loop_alive``.
        Returns True if a ping was sent. A stall and a recovery are also reported as STATUS."""
        last = self._last_alive_ns
        alive = last is not None and now_ns - last <= self.stall_limit_ns
        if not alive and last is not None and not self._stalled:
            self._stalled = True
            self.stalls += 1
            self._send(f"STATUS=control loop stalled: no cycle for {(now_ns - last) / 1e9:.2f} s; "
                       "watchdog pings stopped")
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

    @property
    def stall_limit_ns(self) -> int:
        return round(self.stall_limit_s * 1e9)
