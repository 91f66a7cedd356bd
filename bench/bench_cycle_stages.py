"""Where the 100 Hz cycle's CPU goes, stage by stage, under bench_control_loop.py's conditions (the real
controller, its runtime log, the receive, planner and log-writer threads, feedback replayed on a virtual bus).

Each stage's method is wrapped to add its loop-thread CPU (``time.thread_time_ns``) to the cycle's sum; the
table gives, per stage, the mean, p50 and p99 of that sum per cycle. ``GIL wait`` is the step's wall time
less its CPU: the time the loop thread was runnable but held off (by the GIL's hand-over to another thread,
or the OS running another process). The wrappers add ~0.3 µs a call, so the total reads a little above the
bench's loop CPU.

    python bench/bench_cycle_stages.py [--seconds 8]
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time

import numpy as np

import bench_control_loop as loop_bench
from vehicle.can_io import receiver as receiver_module
from vehicle.can_io import transmitter as transmitter_module
from vehicle.logging import record_batch
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.runtime import log_records
from vehicle.runtime.build import build_controller
from vehicle.runtime.realtime_loop import use_realtime_switch_interval

CONTROLLER_STAGES = ("rx.accept", "estimator.step", "planner.offer", "planner.latest", "tracker.step",
                     "retimer.step", "immobilisation.step", "gate.step", "encoder.encode", "feedback.add",
                     "feedback.take")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args()
    use_realtime_switch_interval()
    frames, run = loop_bench.record_feedback(args.seconds + 2.0)
    run.close()
    allowed = loop_bench.allowed_ids_for_sender(run.db)
    acc: dict[str, int] = collections.defaultdict(int)
    per: dict[str, list[int]] = collections.defaultdict(list)
    tt = time.thread_time_ns

    def wrap(obj, attr: str, name: str) -> None:
        f = getattr(obj, attr)

        def timed(*a, **k):
            t = tt()
            try:
                return f(*a, **k)
            finally:
                acc[name] += tt() - t
        setattr(obj, attr, timed)

    wrap(transmitter_module.CanTransmitter, "send", "transmitter.send")
    wrap(receiver_module.CanReceiveThread, "drain", "receiver.drain")
    for attr in ("write_can_frame", "write_decoded", "send"):
        wrap(record_batch.RecordBatch, attr, "log." + attr)
    wrap(log_records, "write_cycle", "log.write_cycle")
    wrap(log_records, "write_timing", "log.write_timing")
    with tempfile.TemporaryDirectory() as tmp:
        log = RuntimeLog(tmp, fsync=True)
        c = build_controller(run.config, run.db, run.scenario.route_xy_m, run.controller.estimator.frame,
                             log=log, threaded=True)
        for path in CONTROLLER_STAGES:
            owner, attr = path.split(".")
            wrap(getattr(c, {"immobilisation": "immobilisation"}.get(owner, owner)), attr, path)
        wrap(log, "batch", "log.batch")
        step = c.step

        def timed_step(frames_in, now_ns):
            w, t = time.perf_counter_ns(), tt()
            try:
                return step(frames_in, now_ns)
            finally:
                cpu = tt() - t
                acc["step (total)"] += cpu
                acc["GIL wait (step wall - cpu)"] += time.perf_counter_ns() - w - cpu
                for k, v in acc.items():
                    per[k].append(v)
                acc.clear()
        c.step = timed_step
        row = loop_bench.measure(c, frames, args.seconds, allowed, log)
        c.planner.close()
        log.close()
    err, cpu = row[0], row[1]
    print(f"loop cpu/cycle p50 {np.median(cpu):.0f} p99 {np.percentile(cpu, 99):.0f} µs; period error p50 "
          f"{np.median(err):.0f} p99 {np.percentile(err, 99):.0f} µs; process cpu/cycle {row[3]:.0f} µs")
    n = len(per["step (total)"])
    print(f"{'stage':28s} {'mean µs':>8s} {'p50':>6s} {'p99':>6s}")
    for k in sorted(per, key=lambda k: -sum(per[k])):
        v = np.array(per[k][:n] + [0] * (n - len(per[k]))) / 1e3
        print(f"{k:28s} {v.sum() / n:8.1f} {np.median(v):6.0f} {np.percentile(v, 99):6.0f}")


if __name__ == "__main__":
    main()
