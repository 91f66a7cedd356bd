"""HIL on SocketCAN: `offroad run` and `offroad vehicle-sim` as two processes on one vcan link, the controller with
its production timeouts (3 periods), the vehicle the simulator's kinematic tracks (no pybullet, no LiDAR: the
guest's memory-heavy work is 10–25× slower). Engaged, driven and stopped; candump captures the same traffic the
controller's log recorded, frame for frame; the link going down mid-drive stops the vehicle within the ECU's
command timeout, and what follows when it comes back up."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import can

from offroad.commands.log import export_can

OFFROAD = str(Path(sys.executable).with_name("offroad"))
# candump's socket receive buffer (-r; candump forces it past rmem_max as root): the kernel drops a frame where a
# socket's queue is full, and candump runs SCHED_OTHER under a controller at SCHED_FIFO on the guest's one CPU.
# Measured in the guest (2026-12-25, 40,000 frames sent to a socket that read none): the default 212,992 bytes
# queue 278 frames (768 bytes each, the last one past the limit: ⌈212,992 / 768⌉ = 278), 0.6 s of the link's
# 480 frames a second (the DBC's cycle times: 360 from the simulated vehicle and e-stop unit, 120 from the
# controller) — a stall CI met (the capture short of frames the controller's log held); 8 MiB (the kernel
# doubles it: 16 MiB) queues 21,846 (⌈16,777,216 / 768⌉), 45 s of the link.
CAPTURE_BUFFER_BYTES = 8 * 1024 * 1024


def _drive(tmp_path: Path, vcan: str, run_s: float, during: str = "") -> tuple[dict, dict, Path, str]:
    """The controller as the unit runs it: ``[realtime] policy = "fifo"`` — its control loop and CAN receive
    thread real time, every other thread SCHED_RR 5 — and its memory locked. The vehicle runs SCHED_OTHER —
    the guest has one CPU for both. ``during``: a shell line run while the controller does ($RUN its pid)."""
    (tmp_path / "run.toml").write_text(
        f'[can]\ninterface = "socketcan"\nchannel = "{vcan}"\n[route]\nfile = "{tmp_path / "route.gpx"}"\n'
        f'[log]\ndirectory = "{tmp_path / "logs"}"\nfsync = false\n[planner]\nkind = "route"\n'
        f'[lidar]\nsource = "none"\n[control]\nsocket = "{tmp_path / "ctl.sock"}"\n'
        f'[realtime]\npolicy = "fifo"\nlock_memory = true\nbackground_priority = 5\n')
    script = f"""set -e
cd {tmp_path}
candump -l -d -r {CAPTURE_BUFFER_BYTES} {vcan} > candump.out 2>&1 &
DUMP=$!
{OFFROAD} vehicle-sim --scenario base --world kinematic --bus socketcan:{vcan} --duration 600 \\
    --write-route route.gpx --summary vs.json > vs.log 2>&1 &
VS=$!
for i in $(seq 300); do [ -f route.gpx ] && break; sleep 0.1; done
{OFFROAD} run --config run.toml --duration {run_s} --engage-when-ready --summary run.json > run.log 2>&1 &
RUN=$!
{during}
wait $RUN
sleep 0.5
kill -TERM $VS; wait $VS
kill -INT $DUMP 2>/dev/null || true  # candump ends by itself where the link went down under it
wait $DUMP || true
"""
    r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=900)
    logs = "".join(f"--- {n}\n{(tmp_path / n).read_text()[-3000:]}" for n in ("vs.log", "run.log")
                   if (tmp_path / n).exists())
    assert r.returncode == 0, f"{r.stderr}\n{logs}"
    return (json.loads((tmp_path / "run.json").read_text()), json.loads((tmp_path / "vs.json").read_text()),
            _capture(tmp_path), logs)


def _capture(tmp_path: Path) -> Path:
    """candump's log file (``-l`` names it by the date), after checking that its socket dropped no frame:
    ``-d`` reports each drop as a DROPCOUNT line — in the log file itself where ``-l`` has turned its standard
    output off (can-utils 2020.11), on its standard output otherwise — so both are read."""
    (capture,) = tmp_path.glob("candump-*.log")
    lines = (tmp_path / "candump.out").read_text().splitlines() + capture.read_text().splitlines()
    drops = [line for line in lines if line.startswith("DROPCOUNT")]
    assert not drops, drops  # the capture's own socket overflowed: the capture is not the link's
    return capture


def test_engaged_driven_and_stopped_over_vcan_with_candump_matching_the_log(vcan, tmp_path):
    # a safety driver at the control socket engages whenever the gate stands DISENGAGED (reengage.py)
    driver = tmp_path / "reengage.json"
    during = (f"{sys.executable} -I {Path(__file__).with_name('reengage.py')} --socket {tmp_path / 'ctl.sock'} "
              f"--pid $RUN --report {driver}")
    run, vs, capture, logs = _drive(tmp_path, vcan, 20.0, during=during)
    transitions = [d for _, n, d in run["events"] if n == "transition"]
    engagements = [t for t in transitions if t == "DISENGAGED -> ENGAGED: engage request"]
    # measured in the guest (2026-12-24): on an otherwise idle host engaged 13.7–17 s of 20, 54–73 m driven, no
    # stop, the vehicle at 0.64–0.75× real time (one guest CPU for both processes). Measured 2026-12-25 on the
    # same kind of machine: every system call of the guest traps to the host (59 µs, clock reads included),
    # the two processes take ~97 % of the guest's CPU, the vehicle runs at 0.70–0.95× real time and its IMU
    # frames come 30 ms late within 0.2–1.1 s of an engagement; a cycle may come 2.8 s late at the start (the
    # ECU's command timeout inferred, an e-stop before any engagement). The production limits trip and the gate
    # stops, naming why. What must hold either way: the drive, under as many engagements as the driver needed,
    # and that every other transition is one of the gate's own stops, for a named cause, or its clearing
    assert engagements, (transitions, logs)
    assert all(_a_safety_stop(t) for t in transitions if t not in engagements), transitions
    driven = json.loads(driver.read_text())
    assert driven["engaged_seen"]  # the driver saw the gate engaged
    assert run["rx_rejections"] == {} and vs["rx_rejections"] == {}, logs  # every CRC and counter good
    # driven under the controller's commands: the vehicle's ECU followed enabled commands with a track speed
    # above zero, and the vehicle moved under them (the kinematic world moves only on its targets). How far
    # is the guest's CPU: idle host 2026-12-24 72.9–73.9 m; 2026-12-25, the vehicle at 0.57–0.95× real time
    # and engagements of 0.2–1.1 s, 0.00004–29.6 m over a run (docs/hil.md, "What the guest's one CPU
    # allows"). The distance that the planner's ramp gives for the time engaged is asserted where the
    # processes have a CPU each, tests/runtime/test_two_process_hil.py
    assert vs["active_commands"] >= 1 and vs["max_target_mps"] > 0.0, (vs, logs)
    assert vs["distance_m"] > 0.0, (vs, logs)
    # on the way out three inactive commands: the vehicle's targets fall to zero, it comes to a stand
    assert vs["command_timeouts"] >= 1  # the ECU's 100 ms timeout after the controller exited
    exported = tmp_path / "export.log"
    count, _ = export_can(run["log_files"][0], "candump", exported)
    ours = Counter((m.arbitration_id, bytes(m.data)) for m in can.CanutilsLogReader(exported))
    theirs = Counter((m.arbitration_id, bytes(m.data)) for m in can.CanutilsLogReader(capture))
    # every frame the controller received or sent is on candump's capture, as often (candump saw more: the
    # vehicle's frames before the controller opened its socket and after it closed)
    assert sum(ours.values()) == count and not (ours - theirs), (list((ours - theirs).items())[:5], count)
    sent = Counter(k for k in ours if k[0] in (0x100, 0x101))
    assert sent  # the controller's own commands and heartbeats are among them
    # each thread ran under its role's scheduling ([realtime] policy = "fifo", background_priority = 5)
    granted = {(g["role"], g["policy"], g["priority"]) for g in run["threads"]}
    assert {("control", "fifo", 40), ("can-receive", "fifo", 45), ("log-writer", "rr", 5), ("planner", "rr", 5),
            ("service", "rr", 5)} <= granted, run["threads"]
    assert run["locked_bytes"] > 0  # lock_memory = true: mlockall held
    print(f"two-process HIL over {vcan}: {run['cycles']} cycles, states {run['states']}, cycle CPU p50 "
          f"{run['cycle_cpu_us_p50']:.0f} µs, period error p99 {run['period_error_us_p99']:.0f} µs; vehicle "
          f"{vs['real_time_factor']:.2f}× real time, {vs['distance_m']:.2f} m in {len(engagements)} engagements "
          f"({vs['active_commands']} enabled commands followed, up to {vs['max_target_mps']:.2f} m/s) "
          f"({driven['acknowledged']} of the driver's {driven['requests']} engage requests answered ok); "
          f"{count} frames logged")


def _a_safety_stop(transition: str) -> bool:
    return any(cause in transition for cause in ("inputs stale", "CAN bus lost", "COMMAND_TIMEOUT", "stopped",
                                                 "e-stop cleared"))


def test_the_link_going_down_mid_drive_stops_the_vehicle(vcan, tmp_path):
    # 0.5 s after the controller first says ENGAGED (its control socket), the link goes down for 1 s
    fault = tmp_path / "fault.json"
    during = (f"{sys.executable} -I {Path(__file__).with_name('link_fault.py')} --socket {tmp_path / 'ctl.sock'} "
              f"--pid $RUN --link {vcan} --report {fault} --delay-s 0.5 --down-s 1.0")
    run, vs, _, logs = _drive(tmp_path, vcan, 20.0, during=during)
    seen = json.loads(fault.read_text())
    assert seen["engaged_seen"] and seen["alive_at_down"], (seen, logs)
    assert run["tx_bus_errors"] > 0, logs  # the controller's sends failed while it was down (ENETDOWN), counted
    # the vehicle's ECU zeroed its targets on its own, 100 ms after the last valid command (its timeout, checked
    # each 10 ms cycle: measured 110 ms on an idle host; the guest's scheduling adds to it under load). It
    # holds in any gate state: the controller sends a command every cycle, engaged or not
    first_timeout_ms = vs["timeout_events_ms"][0]
    assert 100.0 <= first_timeout_ms <= 300.0, (vs["timeout_events_ms"], logs)
    stops = [(t, d) for t, n, d in run["events"] if n == "transition"]
    transitions = [d for _, d in stops]
    # engaged by request before the link went down (--engage-when-ready or the watcher, which stops asking once
    # it has seen the gate engaged: one engagement, two where the gate's own stop came between them); every
    # other transition the gate's own stop or its clearing (a cycle late at the start, see the test above); left
    # for a named cause; with the link back it does not engage again by itself
    engaged_at = [k for k, (t, d) in enumerate(stops) if d == "DISENGAGED -> ENGAGED: engage request"]
    assert engaged_at and all(stops[k][0] < seen["down_ns"] for k in engaged_at), transitions
    assert all(_a_safety_stop(d) for k, d in enumerate(transitions) if k not in engaged_at), transitions
    assert len(engaged_at) <= 2, transitions  # the watcher's and the auto-engage's, each at most once
    last = engaged_at[-1]
    assert len(stops) > last + 1 and transitions[last + 1].startswith("ENGAGED -> "), (transitions, seen)
    left_at_ns = stops[last + 1][0]
    if seen["state_before_down"] == "ENGAGED":
        # engaged when the link went down (some time while `ip` ran: 435 ms measured from its start in the
        # guest, process start included): the gate stops on the lost link — inputs stale after 3 periods
        # (30 ms) or the bus lost — and within 300 ms of the link being down for sure, allowing the guest's
        # scheduling under a loaded host
        assert seen["down_ns"] <= left_at_ns <= seen["down_done_ns"] + 300e6, (stops, seen)
    else:
        # a host loaded by other work tripped a production limit first (see the test above): a stop of its own
        assert left_at_ns < seen["down_ns"], (stops, seen)
    print(f"link down: the ECU's targets zeroed {first_timeout_ms:.0f} ms after the last command; "
          f"{run['tx_bus_errors']} sends failed; gate {seen['state_before_down']} at the edge, "
          f"left ENGAGED {(left_at_ns - seen['down_ns']) / 1e6:+.0f} ms from it (`ip` took "
          f"{(seen['down_done_ns'] - seen['down_ns']) / 1e6:.0f} ms); transitions {transitions}")
