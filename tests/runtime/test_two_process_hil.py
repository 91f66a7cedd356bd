"""HIL as on the bench: `offroad run` and `offroad vehicle-sim` as two processes on one CAN bus.

The kernel here has no CAN, so the bus is python-can's udp_multicast — only inside a private network
namespace this test makes (`unshare -n`, loopback up with multicast, 224.0.0.0/4 routed to it), so no
datagram can leave the machine. Where a namespace cannot be made (not root) the tests skip, saying why; the
SocketCAN tier runs the same two processes on vcan in a guest kernel (tests/socketcan/).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.logging.foxglove_checks import check_log as check_foxglove_log
from tests.logging.foxglove_checks import read_log
from vehicle.runtime.runtime_config import PlannerConfig

OFFROAD = str(Path(sys.executable).with_name("offroad"))
REPO = Path(__file__).resolve().parents[2]
GROUP = "239.74.163.2"
# The production configuration: input and plan timeouts of 3 periods (IMU 30 ms, the plan 300 ms), the
# controller's threads scheduled by their roles ([realtime] policy = "fifo": its loop SCHED_FIFO 40 and CAN
# receive 45) and the simulated vehicle as another real-time node on the same host (chrt -f 30), its LiDAR
# cast by Embree. The controller's other threads run at SCHED_RR 35 here, above the vehicle: they share the
# controller's interpreter lock, and one preempted by the vehicle while holding it held the loop and the
# receive thread with it (with them at RR 5: 2 of 5 runs stopped on 31–38 ms-old IMU frames). Measured on this
# 2-core host with other work beside it (load average 4, 2026-12-24), 6 runs: the vehicle at 1.00× real
# time, 0 loop overruns, engaged 1,087–1,088 of 1,200 cycles, no stop. (Before per-thread scheduling, with
# the whole host under SCHED_OTHER, the vehicle ran at 0.87–0.91× and 30 ms-old IMU frames stopped it within
# 0.2–6 s, so the test needed a bench profile of 10 periods and skipped below 0.7×.)
MIN_REAL_TIME_FACTOR = 0.95
# The simulated vehicle stands in for the vehicle's own hardware: it runs on a CPU of its own (the host's last),
# the controller on the rest. Sharing both cores, the controller's background threads (RR 35: the planner, the
# map builder, the log writer, whose numpy work runs outside the interpreter lock on both cores at once) held
# the vehicle (FIFO 30) off the CPU for tens of milliseconds: in 2 of 3 full-suite runs on this 2-core host
# (2026-12-24) the vehicle logged 328–351 overruns and the controller soft-stopped on 32–35 ms-old IMU frames.
_CPUS = os.cpu_count() or 1
VEHICLE_CPUS = f"taskset -c {_CPUS - 1}" if _CPUS >= 2 else ""
CONTROLLER_CPUS = f"taskset -c 0-{_CPUS - 2}" if _CPUS >= 2 else ""
REALTIME = '[realtime]\npolicy = "fifo"\nbackground_priority = 35\n'


def _namespace_available() -> str | None:
    try:
        r = subprocess.run(["unshare", "-n", "sh", "-c", "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo"],
                           capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"cannot run unshare: {exc}"
    return None if r.returncode == 0 else f"cannot make a network namespace: {r.stderr.strip() or r.returncode}"


SKIP = _namespace_available()
# Run alone (tests/exclusive_lock.py): its real-time factor and the production timeouts
pytestmark = [pytest.mark.skipif(SKIP is not None, reason=SKIP or ""), pytest.mark.exclusive]


def _hil(tmp_path: Path, body: str, timeout_s: float = 200) -> tuple[dict, dict, str]:
    # `offroad run` plans with the primitive planner (the default): it builds its behaviour clusters
    # (~6–10 s here, far longer on a loaded machine) before its 12 s loop starts, so the simulated
    # vehicle runs until `run` has exited and 1 s more (its --duration only bounds a hung test) —
    # a fixed vehicle duration once ended the vehicle under a slow-starting controller.
    (tmp_path / "sim.toml").write_text("[terrain]\nextent_m = 100.0\n[lidar]\ncaster = \"embree\"\n")
    (tmp_path / "run.toml").write_text(
        f'[can]\ninterface = "udp_multicast"\nchannel = "{GROUP}"\n'
        f'[route]\nfile = "{tmp_path / "route.gpx"}"\n[log]\ndirectory = "{tmp_path / "logs"}"\nfsync = false\n'
        '[lidar]\nsource = "udp"\nport = 2368\nazimuth_steps = 120\n'
        f'[control]\nsocket = "{tmp_path / "ctl.sock"}"\n' + REALTIME)
    script = f"""set -e
ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo
cd {tmp_path}
{VEHICLE_CPUS} chrt -f 30 {OFFROAD} vehicle-sim --scenario base --config sim.toml --bus udp_multicast:{GROUP} --duration 140 \\
    --write-route route.gpx --summary vs.json --lidar-port 2368 --lidar-steps 120 > vs.log 2>&1 &
VS=$!
for i in $(seq 100); do [ -f route.gpx ] && break; sleep 0.1; done
{CONTROLLER_CPUS} {OFFROAD} run --config run.toml --duration 12 --engage-when-ready --summary run.json > run.log 2>&1 &
RUN=$!
{body}
wait $RUN
sleep 1
kill -TERM $VS
wait $VS
"""
    r = subprocess.run(["unshare", "-n", "bash", "-c", script], capture_output=True, text=True, timeout=timeout_s)
    logs = "".join(f"--- {n}\n{(tmp_path / n).read_text()}" for n in ("vs.log", "run.log") if (tmp_path / n).exists())
    assert r.returncode == 0, f"{r.stderr}\n{logs}"
    return (json.loads((tmp_path / "run.json").read_text()), json.loads((tmp_path / "vs.json").read_text()), logs)


def _hil_in_real_time(tmp_path: Path, body: str) -> tuple[dict, dict, str]:
    """``_hil``, with the real-time factor the simulated vehicle kept asserted (a slower vehicle makes stale
    inputs the controller rightly stops on: the test must then fail, saying so)."""
    run, vs, logs = _hil(tmp_path, body)
    assert vs["real_time_factor"] >= MIN_REAL_TIME_FACTOR, (vs["real_time_factor"], logs)
    return run, vs, logs


def _planned_distance_m(t_s: float, accel_mps2: float = PlannerConfig().accel_mps2,
                        cruise_mps: float = PlannerConfig().cruise_speed_mps) -> float:
    """The planner's speed profile ([planner] accel_mps2, cruise_speed_mps: 0.8 m/s², 5 m/s) integrated over
    t_s from rest."""
    t_ramp = cruise_mps / accel_mps2  # 6.25 s
    if t_s <= t_ramp:
        return 0.5 * accel_mps2 * t_s ** 2
    return 0.5 * accel_mps2 * t_ramp ** 2 + cruise_mps * (t_s - t_ramp)  # 15.6 m + 5 m/s after


def test_planned_distance_arithmetic():
    assert _planned_distance_m(5.0) == pytest.approx(0.4 * 25.0)  # ½ · 0.8 · 5² = 10 m
    assert _planned_distance_m(10.0) == pytest.approx(15.625 + 5.0 * 3.75)  # 34.4 m


def _engaged_segments_s(run: dict) -> list[float]:
    """How long each engagement lasted, in seconds of the controller's clock, from its events; the last one,
    open at the run's end, from the ENGAGED cycles left over."""
    transitions = [(t, d) for t, n, d in run["events"] if n == "transition"]
    closed = [(b[0] - a[0]) / 1e9 for a, b in zip(transitions, transitions[1:])
              if a[1].endswith("-> ENGAGED: engage request")]
    open_s = run["states"].get("ENGAGED", 0) * 0.01 - sum(closed)
    return closed + ([open_s] if transitions and transitions[-1][1].endswith("-> ENGAGED: engage request") else [])


def test_controller_drives_the_simulated_vehicle_over_the_bus(tmp_path):
    # a safety driver at the control socket engages again after any stop (tests/socketcan/reengage.py): this
    # 2-core virtual machine's own pauses (a busy loop on it, idle otherwise, saw gaps of up to 26.7 ms in 20 s,
    # 2026-12-25) plus the IMU's 10 ms period pass the production limit of 30 ms now and then (3 of 8 runs
    # alone soft-stopped once on 31 ms-old IMU frames); how often a host holds its timing is bench/'s to measure
    driver = (f"{sys.executable} -I {REPO / 'tests' / 'socketcan' / 'reengage.py'} --socket {tmp_path / 'ctl.sock'} "
              f"--pid $RUN --report {tmp_path / 'reengage.json'}")
    run, vs, logs = _hil_in_real_time(tmp_path, driver)
    print(f"udp_multicast HIL, production timeouts: vehicle {vs['real_time_factor']:.2f}x real time, states "
          f"{run['states']}, {run['overruns']} overruns, {vs['distance_m']:.1f} m; transitions "
          f"{[d for _, n, d in run['events'] if n == 'transition']}")
    # 12 s of controller: ready from its start, engaged by the driver within a poll (0.2 s) or by
    # --engage-when-ready after 1 s settled; without a stop ~11 s engaged or more
    # (1100 of 1200 cycles). A loaded host skips cycles (counted as overruns: measured 1106 cycles, 473
    # overruns, 993 engaged beside a test run and two simulator drives), so the engaged share is asserted,
    # ≥ 85 % (11 / 12 = 92 %), with the loop at ≥ 80 % of its 100 Hz.
    # Engaged by request; every other transition a stop on a stale input (named: which frame, how old) or its
    # end. Each such stop costs its soft stop's ramp (≤ 5 m/s at 1.5 m/s², ~3.5 s) and the driver's poll
    # (0.2 s), so the engaged or stopping share is asserted, ≥ 85 % less 0.5 s a stop.
    transitions = [d for _, n, d in run["events"] if n == "transition"]
    stops = [t for t in transitions if not t.endswith("-> ENGAGED: engage request")]
    assert transitions[0] == "DISENGAGED -> ENGAGED: engage request", (transitions, logs)
    assert all("inputs stale" in t or t == "SOFT_STOP -> DISENGAGED: stopped" for t in stops), (transitions, logs)
    cycles = sum(run["states"].values())
    moving = run["states"].get("ENGAGED", 0) + run["states"].get("SOFT_STOP", 0)
    assert cycles >= 0.8 * 1200 and moving >= 0.85 * cycles - 50 * len(stops), (run["states"], transitions, logs)
    # The vehicle lives on the simulation clock: behind real time (the host stalled it; each resync drops
    # the lag) it drives only real_time_factor × the engaged time. Engaged 10.8 s at factor 0.87 (the worst
    # measured) -> 9.4 s: 15.6 + 5 × 3.15 = 31.4 m planned, 29.9 m driven (the route's curves slow it);
    # at 0.99 -> 37.9 m planned, 35.3 m driven. So ≥ 80 % of the plan (the factor itself asserted ≥ 0.95).
    # With stops, the plan from rest again in each engagement: the sum over them
    planned = sum(_planned_distance_m(t_s * vs["real_time_factor"]) for t_s in _engaged_segments_s(run))
    assert vs["distance_m"] >= 0.8 * planned, (vs, planned, logs)
    # one enabled command a cycle engaged (and in a soft stop's ramp: ENABLE stays 1), each followed by the
    # ECU — so at least one a cycle engaged, less the cycles skipped (≥ 80 %)
    assert vs["active_commands"] >= 0.8 * run["states"]["ENGAGED"] and vs["max_target_mps"] > 1.0, (vs, logs)
    assert run["rx_rejections"] == {} and vs["rx_rejections"] == {}  # every frame's CRC and counter good
    assert run["tx_refused"] == 0  # (overruns are timing: measured in bench/, not asserted here)
    # HDL-64E packets over UDP on loopback: 10 Hz × 12 s = 120 revolutions of the sim clock at factor 1, 104
    # at 0.87. Every one arrives whole (no malformed datagram, no socket error) and is either built into a
    # map stack or superseded in the source's one-frame slot by a newer one before the planner's poll (those
    # before the loop started are superseded too, so the sum counts what arrived while the source was open): ≥ 80 %.
    lidar = run["lidar"]
    assert lidar["malformed_packets"] == 0 and lidar["receive_errors"] == 0, lidar
    arrived = run["maps_built"] + lidar["superseded_frames"]
    assert arrived >= 0.8 * 120 * vs["real_time_factor"], (run["maps_built"], lidar, vs["real_time_factor"])
    # The planner polls at 10 Hz on its clock and the revolutions come at 10 Hz on the sim's: a revolution
    # landing near the poll instant goes, by either host's jitter, to this cycle or the next, so one cycle
    # finds two (the older superseded, the newer built) and the next none. With jitter under a period that loses
    # at most every other one: ≥ 50 % of the 120 are built (measured 95 and 113 of 120 at factor 1.00).
    assert run["maps_built"] >= 0.5 * 120 * vs["real_time_factor"], (run["maps_built"], lidar)
    assert vs["timeout_events_ms"] and vs["timeout_events_ms"][0] <= 110.0  # after `run` exits
    info = subprocess.run([OFFROAD, "log", "info", run["log_files"][0]], capture_output=True, text=True)
    assert info.returncode == 0 and "/can/rx" in info.stdout and "/estimator/state" in info.stdout
    # The run log opens in Foxglove's 3D panel (docs/foxglove.md): every schema known, every frame resolving
    # to map through /tf at its message's time, the vehicle, its cloud, the maps, the plan and the candidates
    log = read_log(run["log_files"][0])
    used = check_foxglove_log(log)
    assert set(used) == {"map", "lidar", "gnss"}, used
    for topic in ("/tf", "/tf_static", "/gnss/fix", "/lidar/points", "/perception/maps", "/route/scene",
                  "/planning/plan_scene", "/planning/candidates"):
        assert topic in log, (topic, sorted(log))
    # one cloud per [log] point_cloud_every = 10 map stacks: ≥ maps_built // 10 - 1 (the first before /tf)
    assert len(log["/lidar/points"][3]) >= run["maps_built"] // 10 - 1, (len(log["/lidar/points"][3]), run["maps_built"])


def test_a_frozen_controller_process_is_stopped_by_the_ecu_within_100_ms(tmp_path):
    # Freeze it 4 s after its loop has started (the log grows past 200 kB; the planner's start-up before
    # that takes seconds), i.e. while engaged.
    body = ("for i in $(seq 600); do [ $(cat logs/*.mcap 2>/dev/null | wc -c) -gt 200000 ] && break; sleep 0.1; done\n"
            "sleep 4\nkill -STOP $RUN\nsleep 1.5\nkill -CONT $RUN")
    run, vs, logs = _hil_in_real_time(tmp_path, body)
    # The first command timeout is the SIGSTOP: the ECU zeroes its targets 100 ms (+ its 10 ms cycle)
    # after the last command it received.
    assert vs["command_timeouts"] >= 2, logs  # the freeze, then the end of `run`
    assert vs["timeout_events_ms"][0] <= 110.0
    transitions = [e[2] for e in run["events"] if e[1] == "transition"]
    assert sum("-> ENGAGED" in t for t in transitions) == 1  # after the freeze: stopped, never re-engaged
    # Resumed, its first cycle comes 1.5 s after its last, beyond the ECU's 100 ms command timeout: it knows the
    # ECU has zeroed (as the VEHICLE_STATUS frames waiting in its socket say, once read): an ESTOP — zero at once,
    # enable off — not a soft stop's ramp from the 1.5 s-old setpoint. (A stop on a stale plan or an unhealthy
    # estimator alone once let a resumed controller drive on: its planner and estimator had caught up before its
    # first cycle.)
    stop = transitions[[i for i, t in enumerate(transitions) if "-> ENGAGED" in t][0] + 1]
    assert stop.startswith("ENGAGED -> ESTOP: ") and "vehicle fault COMMAND_TIMEOUT" in stop, (transitions, logs)
