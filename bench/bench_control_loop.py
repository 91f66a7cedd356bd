"""The onboard 100 Hz loop in real time: period error and CPU time per cycle, with and without the work.

Feedback frames are first recorded from a lockstep run of the simulated vehicle (12 s on `base`), then
replayed on a python-can virtual bus at their original times by a feeder thread while the real
controller runs on its rate keeper — CAN receive thread, RxValidator, estimator, route planner (own
thread), tracker, ruckig, gate, packer, allow-listed transmitter and the runtime MCAP log, as onboard.
Peer, in the same run: the same loop with a controller that does nothing (the rate keeper and the
OS alone). Targets: p99 period error ≤ 1 ms (idle machine), ≤ 1 ms CPU per cycle.

    python bench/bench_control_loop.py [--seconds 10] [--live]

``--live`` adds two rows: the same controller with the live view serving its log (foundation/mcap/live_view.py)
and no client, and with a Foxglove WebSocket client subscribed to every channel (lab/viewer/live_client.py).

``--back-to-back`` adds two rows that split the cycle's CPU into what its code costs and what the wake-up
after the idle part of each period costs: the same controller (planner and log threads running) stepped
on the same frames, grouped into their 10 ms cycles, from this thread — once paced (a sleep to each
period's start, as the rate keeper does) and once back to back (no sleep: the next cycle starts on a warm
core and warm caches). No period error is measured there (no rate keeper, no CAN buses).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time

import can
import numpy as np

from lab.harness.lockstep_run import Run
from vehicle.can_io.receiver import CanReceiveThread
from vehicle.can_io.transmitter import CanTransmitter, allowed_ids_for_sender
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.runtime.build import CYCLE_NS, build_controller
from vehicle.runtime.realtime_loop import run_loop, use_realtime_switch_interval


def record_feedback(seconds: float) -> tuple[list[tuple[int, can.Message]], Run]:
    run = Run()
    frames: list[tuple[int, can.Message]] = []

    def tap(msg, now_ns):
        frames.append((now_ns, msg))
        return msg

    run.hil.feedback_filter = tap
    run.run(seconds)
    return frames, run


def feeder(bus: can.BusABC, frames, start_ns: int, stop: threading.Event) -> None:
    t0 = frames[0][0]
    for t, msg in frames:
        if stop.is_set():
            return
        delay = (start_ns + (t - t0) - time.monotonic_ns()) / 1e9
        if delay > 0:
            time.sleep(delay)
        bus.send(can.Message(arbitration_id=msg.arbitration_id, data=msg.data, is_extended_id=False))


class IdleController:
    def step(self, frames, now_ns):
        return []


def measure(controller, frames, seconds: float, allowed_ids, log=None) -> tuple[np.ndarray, np.ndarray, int, float]:
    """(period errors µs, loop-thread CPU µs per cycle, overruns, whole-process CPU µs per cycle — the
    loop plus the receive, planner, log-writer and feeder threads)."""
    channel = f"bench-{time.monotonic_ns()}"
    vehicle_bus = can.Bus(interface="virtual", channel=channel)
    controller_bus = can.Bus(interface="virtual", channel=channel)
    stop = threading.Event()
    feed = threading.Thread(target=feeder, args=(vehicle_bus, frames, time.monotonic_ns(), stop), daemon=True)
    feed.start()
    process_cpu_0 = time.process_time_ns()
    with CanReceiveThread(controller_bus) as receiver:
        stats = run_loop(controller, receiver, CanTransmitter(controller_bus, allowed_ids), CYCLE_NS,
                         threading.Event(), log=log, duration_s=seconds)
    process_cpu_us = (time.process_time_ns() - process_cpu_0) / 1e3 / max(1, stats.cycles)
    stop.set()
    feed.join()
    vehicle_bus.shutdown()
    controller_bus.shutdown()
    return (np.array(stats.period_errors_ns[1:]) / 1e3, np.array(stats.cpu_ns[1:]) / 1e3, stats.overruns,
            process_cpu_us)


def controller_row(run, frames, seconds: float, allowed, live=None):
    """``measure`` of the real controller with its runtime log (and the live view serving it, if given)."""
    with tempfile.TemporaryDirectory() as tmp:
        log = RuntimeLog(tmp, fsync=True, live=live)
        controller = build_controller(run.config, run.db, run.scenario.route_xy_m, run.controller.estimator.frame,
                                      log=log, threaded=True)
        row = measure(controller, frames, seconds, allowed, log)
        controller.planner.close()
        log.close()
    return row


def stepped_row(run, frames, seconds: float, paced: bool):
    """The controller's ``step`` on ``frames`` grouped into 10 ms cycles, called from this thread: paced to
    the period (sleeping to each cycle's start) or back to back. (no period errors, loop CPU µs per cycle,
    0 overruns, whole-process CPU µs per cycle)."""
    t0 = frames[0][0]
    cycles: dict[int, list] = {}
    for t, msg in frames:
        cycles.setdefault((t - t0) // CYCLE_NS, []).append(msg)
    n = min(max(cycles) + 1, int(round(seconds * 1e9 / CYCLE_NS)))
    with tempfile.TemporaryDirectory() as tmp:
        log = RuntimeLog(tmp, fsync=True)
        controller = build_controller(run.config, run.db, run.scenario.route_xy_m, run.controller.estimator.frame,
                                      log=log, threaded=True)
        cpu = []
        process_0, start = time.process_time_ns(), time.monotonic_ns()
        for k in range(n):
            if paced:
                delay = (start + k * CYCLE_NS - time.monotonic_ns()) / 1e9
                if delay > 0:
                    time.sleep(delay)
            t = time.thread_time_ns()
            controller.step(cycles.get(k, []), t0 + k * CYCLE_NS)  # the recorded clock, paced or not
            cpu.append(time.thread_time_ns() - t)
        process_us = (time.process_time_ns() - process_0) / 1e3 / n
        controller.planner.close()
        log.close()
    return np.zeros(0), np.array(cpu[1:]) / 1e3, 0, process_us


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--live", action="store_true", help="also with the live view, without and with a client")
    ap.add_argument("--policy", choices=("none", "fifo"), default="none",
                    help="[realtime] policy as onboard: fifo puts the loop at 40, CAN receive at 45, the rest "
                         "SCHED_RR 5 (needs root or RLIMIT_RTPRIO)")
    ap.add_argument("--back-to-back", action="store_true",
                    help="also the controller stepped from this thread, paced and back to back (the wake-up's cost)")
    ap.add_argument("--live-rate", type=float, help="the live view's max_topic_rate_hz (default: [live]'s; 0: all)")
    args = ap.parse_args()
    use_realtime_switch_interval()  # as `offroad run` does: 0.2 ms GIL hand-over, one BLAS thread
    frames, run = record_feedback(args.seconds + 2.0)
    run.close()
    print(f"{len(frames)} feedback frames recorded ({len(frames) / (args.seconds + 2.0):.0f}/s)")
    if args.policy != "none":  # per thread, as `offroad run` sets it (foundation/realtime/thread_scheduling.py)
        from foundation.realtime.thread_scheduling import SchedulingPlan, ThreadRole, configure, enter_thread

        configure(SchedulingPlan(args.policy, 40, 45, 5)).check()
        enter_thread(ThreadRole.CONTROL)  # this thread runs the measured loops
        print(f"scheduling: {args.policy}, the loop at 40, CAN receive 45, every other thread SCHED_RR 5")
    rows = []
    allowed = allowed_ids_for_sender(run.db)
    rows.append(("idle loop (peer)", *measure(IdleController(), frames, args.seconds, allowed)))
    rows.append(("controller + log", *controller_row(run, frames, args.seconds, allowed)))
    if args.back_to_back:
        rows.append(("stepped, paced", *stepped_row(run, frames, args.seconds, paced=True)))
        rows.append(("stepped, back2back", *stepped_row(run, frames, args.seconds, paced=False)))
    if args.live:
        from foundation.mcap.live_view import LiveConfig, LiveView

        rate = LiveConfig().max_topic_rate_hz if args.live_rate is None else args.live_rate
        print(f"live view: each topic at most {rate:g} Hz" if rate else "live view: every message")

        with LiveView("127.0.0.1", 0, max_topic_rate_hz=rate) as live:
            rows.append(("+ live, no client", *controller_row(run, frames, args.seconds, allowed, live)))
        with LiveView("127.0.0.1", 0, max_topic_rate_hz=rate) as live:  # the client in a process of its own, as Foxglove is
            client = subprocess.Popen([sys.executable, "-m", "lab.viewer.live_client", live.url,
                                       str(args.seconds + 4.0)], stdout=subprocess.PIPE, text=True)
            time.sleep(1.0)  # connected before the loop starts (its channels are advertised as they appear)
            rows.append(("+ live + client", *controller_row(run, frames, args.seconds, allowed, live)))
            counts = json.loads(client.communicate(timeout=120)[0])
            print(f"the client received {sum(counts.values())} messages on {len(counts)} topics")
    print(f"{'loop':18s} {'period err p50':>14s} {'p99 µs':>8s} {'loop cpu/cycle p50':>18s} {'p99 µs':>8s} "
          f"{'process cpu/cycle':>17s} {'overruns':>9s}")
    for name, err, cpu, over, process in rows:
        errors = f"{np.median(err):14.0f} {np.percentile(err, 99):8.0f}" if len(err) else f"{'-':>14s} {'-':>8s}"
        print(f"{name:18s} {errors} {np.median(cpu):18.0f} {np.percentile(cpu, 99):8.0f} {process:17.0f} {over:9d}")
    print(f"work/idle cpu ratio {np.median(rows[1][2]) / max(1e-9, np.median(rows[0][2])):.0f}×; "
          f"{len(rows[1][2])} cycles at 100 Hz")


if __name__ == "__main__":
    main()
