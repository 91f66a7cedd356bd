"""Per-thread real-time scheduling (foundation/realtime/thread_scheduling.py) and the memory lock: what each
role gets under a plan, and a priority or lock the process may not take refused at start by name.

The grants themselves need a kernel that lets the process take real-time priorities: they are tested as
root in the SocketCAN guest (tests/socketcan/test_realtime_threads.py). Here the refusals: a child process
without CAP_SYS_NICE and CAP_IPC_LOCK (``setpriv`` where we are root) and with RLIMIT_RTPRIO and
RLIMIT_MEMLOCK 0 (``prlimit``) — which any user may lower."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pydantic
import pytest

from foundation.config import load_config
from foundation.realtime.thread_scheduling import SchedulingPlan, ThreadRole, ThreadScheduling
from vehicle.runtime.runtime_config import RealtimeConfig, RuntimeConfig

EXAMPLE = Path(__file__).resolve().parents[2] / "deploy" / "config.example.toml"
OFFROAD = str(Path(sys.executable).with_name("offroad"))


def _unprivileged(cmd: list[str]) -> subprocess.CompletedProcess:
    """``cmd`` with no real-time or memory-lock limit and, as root, without the capabilities that bypass them."""
    prefix = ["prlimit", "--rtprio=0", "--memlock=0"]
    if os.geteuid() == 0:
        assert shutil.which("setpriv"), "setpriv (util-linux) is needed to drop CAP_SYS_NICE as root"
        prefix = ["setpriv", "--bounding-set=-sys_nice,-ipc_lock", "--inh-caps=-sys_nice,-ipc_lock", *prefix]
    return subprocess.run([*prefix, *cmd], capture_output=True, text=True, timeout=120)


def test_each_role_gets_its_priority_under_a_plan():
    plan = SchedulingPlan("fifo", control_priority=40, receive_priority=45, background_priority=5)
    assert plan.priority(ThreadRole.CONTROL) == 40 and plan.priority(ThreadRole.CAN_RECEIVE) == 45
    # every other role SCHED_RR 5: below the loop, above ordinary processes
    others = [r for r in ThreadRole if r not in (ThreadRole.CONTROL, ThreadRole.CAN_RECEIVE)]
    assert len(others) == 5 and all(plan.priority(r) == 5 and plan.os_policy(r) == os.SCHED_RR for r in others)
    assert plan.os_policy(ThreadRole.CONTROL) == os.SCHED_FIFO
    sched_other = SchedulingPlan("rr", background_priority=0)
    assert sched_other.priority(ThreadRole.LOG_WRITER) is None
    assert sched_other.os_policy(ThreadRole.CONTROL) == os.SCHED_RR
    assert SchedulingPlan("none").priority(ThreadRole.CONTROL) is None  # none: nothing is changed


def test_with_policy_none_a_thread_is_left_as_it_is_and_recorded():
    scheduling = ThreadScheduling(SchedulingPlan("none"))
    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    grants = []
    t = threading.Thread(target=lambda: grants.append(scheduling.enter(ThreadRole.PLANNER)), name="planner-test")
    t.start()
    t.join()
    g = grants[0]
    assert (g.role, g.thread, g.policy, g.priority, g.refused) == ("planner", "planner-test", "other", 0, None)
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before  # this thread untouched
    scheduling.enter(ThreadRole.CONTROL)
    assert [d["role"] for d in scheduling.grants()] == ["control", "planner"]  # by role, then name


def test_the_configuration_keeps_the_loop_above_the_background():
    with pytest.raises(pydantic.ValidationError, match="background_priority 40 must be below control_priority 40"):
        RealtimeConfig(policy="fifo", background_priority=40)
    with pytest.raises(pydantic.ValidationError, match="control_priority"):
        RealtimeConfig(policy="fifo", control_priority=0)  # 1..99, Linux's real-time range
    with pytest.raises(pydantic.ValidationError, match="policy"):
        RealtimeConfig(policy="deadline")
    cfg = load_config(EXAMPLE, RuntimeConfig).realtime  # the deployed choice
    assert (cfg.policy, cfg.control_priority, cfg.receive_priority, cfg.background_priority, cfg.lock_memory) == (
        "fifo", 40, 45, 5, True)


def test_a_real_time_priority_the_process_may_not_take_is_refused_naming_the_limit():
    code = ("from foundation.realtime.thread_scheduling import SchedulingPlan, ThreadScheduling\n"
            "ThreadScheduling(SchedulingPlan('fifo', 40, 45, 5)).check()\n")
    r = _unprivileged([sys.executable, "-c", code])
    assert r.returncode != 0
    # the lowest priority is tried first: 5, the background's
    assert "RealtimeRefused" in r.stderr and "priority 5 refused" in r.stderr and "RLIMIT_RTPRIO" in r.stderr
    assert "up to 0" in r.stderr  # the soft limit prlimit set


def test_offroad_run_refuses_a_real_time_plan_or_memory_lock_it_may_not_take(tmp_path):
    route = tmp_path / "route.csv"
    route.write_text("lat,lon\n50.0,8.0\n50.001,8.0\n")
    for section, words in (('policy = "fifo"', "RLIMIT_RTPRIO"), ("lock_memory = true", "RLIMIT_MEMLOCK")):
        cfg = tmp_path / "run.toml"
        cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "rt-refused"\n[route]\nfile = "{route}"\n'
                       f'[log]\ndirectory = "{tmp_path / "logs"}"\n[realtime]\n{section}\n')
        r = _unprivileged([OFFROAD, "run", "--config", str(cfg), "--duration", "1"])
        assert r.returncode == 2, r.stderr
        assert "offroad run: error:" in r.stderr and words in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / "logs").exists()  # refused before the bus or the log opened
