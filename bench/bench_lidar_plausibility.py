"""The plausibility check of a Velodyne packet (vehicle/pointcloud/packet_plausibility.py), µs per packet, against
the whole of ``VelodyneStreamDecoder``'s per-packet work without it (the peer: the same packets, the check off),
for each model, in one run.

    python bench/bench_lidar_plausibility.py [--revolutions 20]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sim_bridge.lidar_packets import encode_calibrated
from sim_bridge.lidar_packets.calibrated import angles_only
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

STEPS = 1200


def per_packet_us(model: str, revolutions: int, checked: bool) -> np.ndarray:
    cal = angles_only(LaserCalibration.bundled(model))
    rng = np.random.default_rng(3)
    packets = [p for r in range(revolutions)
               for p in encode_calibrated(rng.uniform(2, 80, (cal.n_lasers, STEPS)), cal, r * 100_000_000)]
    decoder = VelodyneStreamDecoder(cal, STEPS, "strongest")
    if not checked:  # the peer: the checks made no-ops
        decoder._firing_sequence.ok = lambda azimuths, dual=False: True
        decoder._timestamps.check = lambda t: None
    out = np.empty(len(packets))
    for k, p in enumerate(packets):
        t0 = time.perf_counter()
        decoder._check(p)
        out[k] = (time.perf_counter() - t0) * 1e6
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--revolutions", type=int, default=20)
    args = ap.parse_args()
    for model in ("hdl64e", "vlp16", "vlp32c"):
        on = per_packet_us(model, args.revolutions, True)
        off = per_packet_us(model, args.revolutions, False)
        print(f"{model:7s} {len(on):6d} packets  _check with plausibility {np.percentile(on, 50):5.2f} µs p50 "
              f"{np.percentile(on, 99):6.2f} p99; without {np.percentile(off, 50):5.2f} p50 {np.percentile(off, 99):6.2f} "
              f"p99; the check adds {np.percentile(on, 50) - np.percentile(off, 50):5.2f} µs p50")


if __name__ == "__main__":
    main()
