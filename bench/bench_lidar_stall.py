"""Does decoding a real sensor's packet stream stall the 100 Hz loop? The onboard LiDAR source decodes on its
own receive thread (vehicle/pointcloud/udp_source.py, velodyne-decoder for VLP-16 / VLP-32C, our own decoder
for the HDL-64E); in CPython that thread shares the GIL with the control loop.

Another process sends a sensor's packets over loopback at the sensor's own rate (10 revolutions a second of
the model's columns, paced: sim_bridge/lidar_packets/udp_sender.py); this process runs a 100 Hz loop
(an absolute 10 ms schedule, as foundation/realtime/rate_keeper.py keeps) whose cycle is a fixed pure-Python workload of about the control
cycle's cost (``--work-us``), once with the source idle and once receiving. It prints the loop's period
error (how late each cycle starts) and its cycle time p50 / p99 in both runs, and the source's counters.

``--policy`` runs both under each ``[realtime]`` policy named, one after the other in this process, as
offroad run sets them (foundation/realtime/thread_scheduling.py): the plan is configured before the
source's receive thread starts, the loop runs on a thread of its own that enters ``ThreadRole.CONTROL``
(fifo / rr: priority 40), the receive thread enters ``SENSOR_RECEIVE`` (SCHED_RR 5); ``none`` changes
nothing. The threads' grants, read back from the kernel, are printed with the figures. A real-time
policy needs the privilege (root, or RLIMIT_RTPRIO ≥ 40); the loop sleeps every cycle (its workload is
held under half the period), and the sender process stays SCHED_OTHER, like a sensor off the machine.

    python bench/bench_lidar_stall.py --model vlp32c --seconds 10
    python bench/bench_lidar_stall.py --model hdl64e --policy none fifo
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import threading
import time

import numpy as np

PERIOD_NS = 10_000_000
COLUMNS = {"vlp16": 1800, "vlp32c": 1800, "hdl64e": 2048}  # columns per revolution at 10 Hz


def revolution(model: str) -> list[bytes]:
    """One revolution's packets of ``model``: a flat 20 m return on every laser (the simulator's encoder)."""
    from sim_bridge.lidar_packets.encoder import encode_scan
    from sim_bridge.sensors.lidar import LidarScan
    from sim_bridge.sim_config import LidarConfig
    from vehicle.pointcloud.laser_calibration import LaserCalibration

    steps = COLUMNS[model]
    if model == "hdl64e":
        cfg, cal = LidarConfig(beams=64, azimuth_steps=steps), None
        beams = 64
    else:
        cal = LaserCalibration.bundled(model)
        beams = cal.n_lasers
        cfg = LidarConfig(beams=beams, azimuth_steps=steps)
    ranges = np.full((beams, steps), 20.0, dtype=np.float32)
    scan = LidarScan(0, ranges, np.zeros((beams * steps, 3), np.float32), np.zeros(beams * steps, np.uint8))
    return encode_scan(scan, cfg, 0, calibration=cal)


def send(port: int, packets: list[bytes], seconds: float, ready) -> None:
    from sim_bridge.lidar_packets.udp_sender import LidarUdpSender

    sender = LidarUdpSender("127.0.0.1", port, revolution_period_s=0.1)
    ready.set()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        sender.send(packets)


def workload_reps(work_us: float) -> int:
    """Repetitions of the unit workload that take ~``work_us`` (timed for 50 ms, before any real-time policy)."""
    calib = time.perf_counter()
    n = 0
    while time.perf_counter() - calib < 0.05:
        sum(i * i for i in range(100))
        n += 1
    return max(1, int(work_us / (50_000 / n)))


def loop(seconds: float, reps: int) -> tuple[np.ndarray, np.ndarray]:
    """(period errors µs, cycle times µs) of a 100 Hz loop whose cycle is ``reps`` of the unit workload."""
    errors, cycles = [], []
    target = time.monotonic_ns()
    end = target + int(seconds * 1e9)
    while target < end:
        woke = time.monotonic_ns()
        errors.append(max(0, woke - target) / 1e3)  # how late this cycle starts against its absolute slot
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            sum(i * i for i in range(100))
        cycles.append((time.perf_counter_ns() - t0) / 1e3)
        target += PERIOD_NS
        remaining = target - time.monotonic_ns()
        if remaining > 0:
            time.sleep(remaining / 1e9)
    return np.asarray(errors), np.asarray(cycles)


def control_loop(seconds: float, reps: int) -> tuple[np.ndarray, np.ndarray]:
    """``loop`` on a thread of its own that takes the control loop's scheduling under the configured plan
    (the main thread, which forks the sender, keeps its own)."""
    from foundation.realtime.thread_scheduling import ThreadRole, enter_thread

    out: list = []

    def run() -> None:
        enter_thread(ThreadRole.CONTROL)
        out.append(loop(seconds, reps))

    thread = threading.Thread(target=run, name="control-loop")
    thread.start()
    thread.join()
    return out[0]


def grants_line(grants: list[dict]) -> str:
    """``control-loop fifo 40, lidar-udp-… rr 5``: what each thread ran under, as the kernel reported it."""
    seen = {}
    for g in grants:
        name = "lidar-udp" if g["thread"].startswith("lidar-udp") else g["thread"]
        seen[name] = f"{name} {g['policy']} {g['priority']}" + (f" (refused: {g['refused']})" if g["refused"] else "")
    return ", ".join(seen.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=sorted(COLUMNS), default="vlp32c")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--work-us", type=float, default=500.0, help="the loop's cycle workload (the control cycle's)")
    ap.add_argument("--policy", nargs="+", choices=("none", "fifo", "rr"), default=["none"],
                    help="[realtime] policy of each run, in this order (default: none)")
    args = ap.parse_args()
    if not 0 < args.work_us <= PERIOD_NS / 2e3:
        ap.error(f"--work-us must be in (0, {PERIOD_NS / 2e3:.0f}] µs: the loop must sleep every cycle")
    from foundation.realtime.thread_scheduling import RealtimeRefused, SchedulingPlan, configure
    from vehicle.runtime.realtime_loop import use_realtime_switch_interval

    use_realtime_switch_interval()  # as offroad run sets it
    from vehicle.pointcloud.configured_source import point_cloud_source
    from vehicle.pointcloud.lidar_config import LidarConfig as OnboardLidar

    packets = revolution(args.model)
    reps = workload_reps(args.work_us)
    rows = []
    for policy in args.policy:
        scheduling = configure(SchedulingPlan(policy=policy))  # before the threads it governs start
        try:
            scheduling.check()
        except RealtimeRefused as exc:
            sys.exit(f"bench_lidar_stall: {exc}")
        for label in ("idle", "receiving"):
            source = point_cloud_source(OnboardLidar(source="udp", model=args.model, host="127.0.0.1", port=0))
            proc = None
            try:
                if label == "receiving":
                    ready = mp.Event()
                    proc = mp.Process(target=send, args=(source.port, packets, args.seconds + 1.0, ready),
                                      daemon=True)
                    proc.start()
                    ready.wait(10)
                    time.sleep(0.5)
                errors, cycles = control_loop(args.seconds, reps)
                stats = source.stats
            finally:
                if proc is not None:
                    proc.join(5)
                source.close()
            rows.append((policy, label, errors, cycles, stats))
        print(f"policy {policy}: {grants_line(scheduling.grants())}")
    print(f"{args.model}: {len(packets)} packets per revolution, 10 revolutions/s; loop 100 Hz, "
          f"~{args.work_us:.0f} µs of work a cycle, {args.seconds:.0f} s each")
    print(f"{'policy':6s} {'':10s} {'late p50':>9s} {'late p99':>9s} {'cycle p50':>10s} {'cycle p99':>10s}  (µs)  "
          "source")
    for policy, label, e, c, st in rows:
        print(f"{policy:6s} {label:10s} {np.percentile(e, 50):9.0f} {np.percentile(e, 99):9.0f} "
              f"{np.percentile(c, 50):10.0f} {np.percentile(c, 99):10.0f}  {st}")


if __name__ == "__main__":
    main()
