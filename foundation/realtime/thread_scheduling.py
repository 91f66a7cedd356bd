"""Real-time scheduling set per thread by the code: the control loop and the CAN receive thread real time,
every other thread below them.

Why not the unit's ``CPUSchedulingPolicy=``: it applies to the whole process, every thread inheriting it.
Under SCHED_FIFO a thread runs until it blocks or a higher priority wakes, so at one priority a log chunk
being compressed, a planner solve or a weight-learner step holds the CPU while the control loop's deadline
passes — measured on one CPU (the SocketCAN guest) with the whole controller under ``chrt -f``: a 50 ms
stall of the loop every second, each tripping the 30 ms input freshness limit, so the gate never stayed
ready the 1 s an engage needs (2026-12-24).

Each thread says what it is at its start (``enter_thread(role)``); the process's ``SchedulingPlan``
(``[realtime]`` in the configuration, set once by ``configure``) says what each role gets:

- ``CONTROL`` (the 100 Hz loop) and ``CAN_RECEIVE`` (stamps and queues each frame): the plan's policy
  (SCHED_FIFO or SCHED_RR) at their priorities — the receive thread above the loop, so a frame is stamped
  when it arrives, not when the loop yields;
- every other role (planner, weight learner, log writer, sensor receivers, control socket, watchdog):
  SCHED_RR at ``background_priority`` (default 5), below both — or SCHED_OTHER with 0 — set explicitly,
  so a thread started from a real-time one never keeps a priority it was not given.

Why the rest sits above ordinary processes rather than among them: the threads share one interpreter
lock. The loop waking takes the GIL from its holder only when the holder next runs (CPython asks it to
drop the lock after ``sys.getswitchinterval()``); a SCHED_OTHER holder preempted by any busy process of
the machine holds it, and the loop with it, until the kernel runs it again. Measured on one CPU with the
vehicle simulator busy beside the controller (tests/socketcan/test_two_process_vcan.py, 2026-12-24): with
the rest SCHED_OTHER the loop stalled up to 260 ms (period error p99 9.0 ms) and the gate stopped; with
the rest SCHED_RR 5, period error p99 0.70 ms and no stop; with the whole process under ``chrt -f 40``,
a 50 ms stall every second. Below the loop and receive thread, the rest never delays them beyond the
switch interval (0.2 ms, vehicle/runtime/realtime_loop.py) or the longest call that keeps the lock.

With policy ``none`` nothing is changed (a bench, a test, a desktop); each thread's scheduling is still
recorded. Linux only (``os.sched_setscheduler(0, …)`` acts on the calling thread, man 2 sched_setscheduler);
an unprivileged thread may take a real-time priority up to RLIMIT_RTPRIO (the unit's ``LimitRTPRIO=``).
"""

from __future__ import annotations

import os
import threading
from dataclasses import asdict, dataclass
from enum import Enum
from typing import Literal


class ThreadRole(str, Enum):
    CONTROL = "control"
    CAN_RECEIVE = "can-receive"
    PLANNER = "planner"
    LEARNER = "weight-learner"
    LOG_WRITER = "log-writer"
    SENSOR_RECEIVE = "sensor-receive"  # LiDAR and NMEA: their decode is work the loop must not wait behind
    SERVICE = "service"  # the control socket, the systemd watchdog


REALTIME_ROLES = (ThreadRole.CONTROL, ThreadRole.CAN_RECEIVE)
POLICIES = {"fifo": getattr(os, "SCHED_FIFO", 1), "rr": getattr(os, "SCHED_RR", 2)}
POLICY_NAMES = {getattr(os, "SCHED_OTHER", 0): "other", getattr(os, "SCHED_FIFO", 1): "fifo",
                getattr(os, "SCHED_RR", 2): "rr", getattr(os, "SCHED_BATCH", 3): "batch",
                getattr(os, "SCHED_IDLE", 5): "idle"}


class RealtimeRefused(OSError):
    """The plan asks for a real-time priority the process may not take; the message names the limit."""


@dataclass(frozen=True)
class SchedulingPlan:
    policy: Literal["none", "fifo", "rr"] = "none"
    control_priority: int = 40
    receive_priority: int = 45
    background_priority: int = 5  # 0: SCHED_OTHER; 1..: SCHED_RR at this priority, below the loop's

    def priority(self, role: ThreadRole) -> int | None:
        """The real-time priority ``role`` gets under this plan; None: SCHED_OTHER (or untouched)."""
        if self.policy == "none":
            return None
        if role not in REALTIME_ROLES:
            return self.background_priority or None
        return self.control_priority if role is ThreadRole.CONTROL else self.receive_priority

    def os_policy(self, role: ThreadRole) -> int:
        if role not in REALTIME_ROLES:
            return POLICIES["rr"] if self.background_priority else os.SCHED_OTHER
        return POLICIES[self.policy]


@dataclass(frozen=True)
class ThreadGrant:
    """What one thread runs under, read back from the kernel after ``enter_thread``."""

    role: str
    thread: str
    tid: int
    policy: str
    priority: int
    refused: str | None = None  # why the plan's real-time priority could not be set (the thread runs on as before)


class ThreadScheduling:
    """The process's plan and the grants of the threads that entered under it."""

    def __init__(self, plan: SchedulingPlan = SchedulingPlan()):
        self.plan = plan
        self._grants: dict[int, ThreadGrant] = {}
        self._lock = threading.Lock()

    def enter(self, role: ThreadRole) -> ThreadGrant:
        """Give the calling thread its role's scheduling (see the module docstring) and record it. A refused
        real-time priority is recorded in the grant (``refused``), not raised: ``check`` refuses at start."""
        refused = None
        if _linux() and self.plan.policy != "none":
            priority = self.plan.priority(role)
            try:
                if priority is not None:
                    os.sched_setscheduler(0, self.plan.os_policy(role), os.sched_param(priority))
                elif os.sched_getscheduler(0) in POLICIES.values():
                    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            except OSError as exc:
                refused = _refusal(self.plan, priority, exc)
        grant = _read_back(role, refused)
        with self._lock:
            self._grants[grant.tid] = grant
        return grant

    def check(self) -> None:
        """Raise RealtimeRefused naming the limit when the plan's priorities cannot be taken; run at start, on a
        short-lived thread of its own so that no thread of the process changes."""
        if not _linux() or self.plan.policy == "none":
            return
        errors: list[RealtimeRefused] = []

        def probe() -> None:
            for priority in sorted({self.plan.control_priority, self.plan.receive_priority,
                                    self.plan.background_priority} - {0}):
                try:
                    os.sched_setscheduler(0, POLICIES[self.plan.policy], os.sched_param(priority))
                except OSError as exc:
                    errors.append(RealtimeRefused(_refusal(self.plan, priority, exc)))
                    return

        t = threading.Thread(target=probe, name="realtime-probe")
        t.start()
        t.join()
        if errors:
            raise errors[0]

    def grants(self) -> list[dict]:
        """Every thread that entered, by role then name, as plain dicts (the run's log and summary)."""
        with self._lock:
            grants = sorted(self._grants.values(), key=lambda g: (g.role, g.thread))
        return [asdict(g) for g in grants]


def _linux() -> bool:
    return hasattr(os, "sched_setscheduler")


def _read_back(role: ThreadRole, refused: str | None) -> ThreadGrant:
    name, tid = threading.current_thread().name, threading.get_native_id()
    if not _linux():
        return ThreadGrant(role.value, name, tid, "unknown", 0, refused)
    policy = os.sched_getscheduler(0)
    return ThreadGrant(role.value, name, tid, POLICY_NAMES.get(policy, str(policy)),
                       os.sched_getparam(0).sched_priority, refused)


def _refusal(plan: SchedulingPlan, priority: int | None, exc: OSError) -> str:
    if priority is None:
        return f"could not return to SCHED_OTHER ({exc.strerror})"
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_RTPRIO)
    return (f"[realtime] policy = \"{plan.policy}\" at priority {priority} refused ({exc.strerror}): the process "
            f"may take real-time priorities up to {soft} (RLIMIT_RTPRIO; the unit's LimitRTPRIO=) without "
            f"CAP_SYS_NICE")


_process = ThreadScheduling()


def configure(plan: SchedulingPlan) -> ThreadScheduling:
    """Set the process's plan (once, at start, before the threads it governs start); returns the registry."""
    global _process
    _process = ThreadScheduling(plan)
    return _process


def current() -> ThreadScheduling:
    return _process


def enter_thread(role: ThreadRole) -> ThreadGrant:
    """The calling thread takes ``role``'s scheduling under the process's plan (see ``configure``)."""
    return _process.enter(role)
