"""Per-thread real-time scheduling granted for real (root in the guest; foundation/realtime/thread_scheduling.py):
each role's policy and priority read back from the kernel by thread id, a thread started from a real-time
one given its own role's, and the memory lock holding pages touched after it (MCL_FUTURE | MCL_ONFAULT).
Each in threads or a child process of its own: the test process's main thread keeps its scheduling."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

from foundation.realtime.thread_scheduling import SchedulingPlan, ThreadRole, ThreadScheduling


def _kernel_says(tid: int) -> tuple[int, int]:
    return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority


def test_each_thread_runs_under_its_roles_policy_and_one_it_starts_under_its_own():
    scheduling = ThreadScheduling(SchedulingPlan("fifo", control_priority=40, receive_priority=45,
                                                 background_priority=5))
    seen: dict[str, tuple[int, int]] = {}

    def child(role: ThreadRole) -> None:
        scheduling.enter(role)
        seen[role.value] = _kernel_says(threading.get_native_id())

    def loop() -> None:  # as `offroad run`'s main thread: real time first, then it starts the others
        scheduling.enter(ThreadRole.CONTROL)
        seen["control"] = _kernel_says(threading.get_native_id())
        inherited = []
        t = threading.Thread(target=lambda: inherited.append(_kernel_says(threading.get_native_id())))
        t.start()
        t.join()
        seen["inherited"] = inherited[0]
        for role in (ThreadRole.CAN_RECEIVE, ThreadRole.LOG_WRITER, ThreadRole.PLANNER):
            t = threading.Thread(target=child, args=(role,), name=role.value)
            t.start()
            t.join()

    t = threading.Thread(target=loop, name="loop")
    t.start()
    t.join()
    assert seen["control"] == (os.SCHED_FIFO, 40)
    assert seen["inherited"] == (os.SCHED_FIFO, 40)  # what a thread gets from the loop before it takes a role
    assert seen["can-receive"] == (os.SCHED_FIFO, 45)  # above the loop
    assert seen["log-writer"] == seen["planner"] == (os.SCHED_RR, 5)  # below both, not the loop's 40
    grants = {g["role"]: g for g in scheduling.grants()}
    assert (grants["log-writer"]["policy"], grants["log-writer"]["priority"]) == ("rr", 5)
    assert all(g["refused"] is None for g in grants.values())

    background_other = ThreadScheduling(SchedulingPlan("fifo", background_priority=0))

    def loop_then_writer() -> None:
        background_other.enter(ThreadRole.CONTROL)
        t = threading.Thread(target=lambda: (background_other.enter(ThreadRole.LOG_WRITER),
                                             seen.update(other=_kernel_says(threading.get_native_id()))))
        t.start()
        t.join()

    t = threading.Thread(target=loop_then_writer)
    t.start()
    t.join()
    assert seen["other"] == (os.SCHED_OTHER, 0)  # background_priority 0: back to SCHED_OTHER from the loop's FIFO


def test_the_memory_lock_holds_pages_touched_after_it():
    code = """
import numpy as np
from foundation.realtime.memory_lock import lock_process_memory, locked_bytes
lock_process_memory()
before = locked_bytes()
a = np.ones(64 * 2**20 // 8)  # 64 MiB, every page touched
print(before, locked_bytes())
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    before, after = map(int, r.stdout.split())
    assert before > 0  # the pages the interpreter had touched
    assert after - before >= 64 * 2**20 * 0.95  # the 64 MiB array touched after the lock, locked too
