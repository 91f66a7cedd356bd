"""A simulated scan -> HDL-64E data packets, as the real sensor would put it on the wire.

Firing order: the real sensor's rotational position α increases with time, so the scan's columns go
out as k = 0, 1, …, N−1 with α_k = k · 360°/N, i.e. our columns j = 0, N−1, N−2, …, 1 (φ = −α,
vehicle/pointcloud/hdl64_packet). Six firings per packet: ceil(N / 6) packets; when N is not a
multiple of 6 the last packet is padded with firings that repeat the last real firing's rotational
position and have every distance and intensity zero (the decoder skips them).

Time: the simulator casts every ray of a scan at one instant, so every packet of a scan carries the
same time stamp, ``stamp_ns`` as µs since the top of the hour (sub-µs truncated).

Intensity: the simulator has no reflectivity model; returns get ``DEFAULT_INTENSITY`` unless an
intensity image is given; no-returns get 0 (distance 0 = no return on the HDL-64E).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sim_bridge.sensors.lidar import LidarScan
from sim_bridge.sim_config import LidarConfig
from vehicle.pointcloud.hdl64_packet import (
    DISTANCE_UNIT_M,
    FIRINGS_PER_PACKET,
    LASERS,
    LASERS_PER_BLOCK,
    LOWER_BLOCK_ID,
    MAX_DISTANCE_M,
    MAX_DISTANCE_UNITS,
    PACKET_DTYPE,
    UPPER_BLOCK_ID,
    rotational_position_from_azimuth_rad,
    timestamp_us_of_hour,
)
from vehicle.pointcloud.laser_calibration import LaserCalibration

DEFAULT_INTENSITY = 100


def packets_per_scan(azimuth_steps: int) -> int:
    """ceil(azimuth_steps / 6): 171 for 1024 columns."""
    return math.ceil(azimuth_steps / FIRINGS_PER_PACKET)


def encode_scan(scan: LidarScan, config: LidarConfig, stamp_ns: int,
                intensity: np.ndarray | None = None, calibration: LaserCalibration | None = None) -> list[bytes]:
    """The scan's packets in firing order, each a 1206-byte UDP payload.

    ``calibration``: None = the HDL-64E with the config's evenly spaced lasers (below); a
    ``LaserCalibration`` = that model's packets for a scan cast by ``CalibratedLidar`` with the same
    calibration (rows = rings), see sim_bridge/lidar_packets/calibrated.py.

    ``stamp_ns``: the sensor-clock time written into every packet (usually ``scan.stamp_ns``).
    ``intensity``: optional (64, N) uint8 image; None = ``DEFAULT_INTENSITY`` for every return.
    Raises ValueError for a scan the format cannot carry (not 64 beams, shape not the config's, a
    range below one 2 mm unit or beyond 131.07 m, a negative stamp), naming the value."""
    n = config.azimuth_steps
    if calibration is not None:
        from sim_bridge.lidar_packets.calibrated import encode_calibrated

        if np.shape(scan.ranges_m) != (calibration.n_lasers, n):
            raise ValueError(f"scan.ranges_m has shape {np.shape(scan.ranges_m)}, the {calibration.model} "
                             f"calibration and LidarConfig say ({calibration.n_lasers}, {n})")
        return encode_calibrated(scan.ranges_m, calibration, stamp_ns, intensity)
    if config.beams != LASERS:
        raise ValueError(f"the HDL-64E format carries exactly {LASERS} beams; LidarConfig.beams = {config.beams}")
    if config.max_range_m > MAX_DISTANCE_M:
        raise ValueError(f"LidarConfig.max_range_m = {config.max_range_m} exceeds the HDL-64E packet's "
                         f"{MAX_DISTANCE_M:.2f} m (uint16 × 2 mm)")
    ranges = np.asarray(scan.ranges_m, dtype=np.float64)
    if ranges.shape != (LASERS, n):
        raise ValueError(f"scan.ranges_m has shape {ranges.shape}, LidarConfig says ({LASERS}, {n})")
    units = _distance_units(ranges)
    if intensity is None:
        level = np.where(units > 0, DEFAULT_INTENSITY, 0).astype(np.uint8)
    else:
        level = np.asarray(intensity)
        if level.shape != (LASERS, n) or level.dtype != np.uint8:
            raise ValueError(f"intensity must be a ({LASERS}, {n}) uint8 image, got {level.shape} {level.dtype}")
        level = np.where(units > 0, level, 0).astype(np.uint8)
    timestamp_us = timestamp_us_of_hour(stamp_ns)

    column, real, template = _layout(n)
    # block ids and rotational positions; every laser record and stamp still zero (copied as bytes: a
    # structured array's own copy goes field by field, ten times slower)
    packets = template.copy().view(PACKET_DTYPE)
    lasers = packets["blocks"]["lasers"]  # (packet, block, 32) view; blocks alternate upper, lower per firing
    n_packets = len(packets)
    for field, image in (("distance", units), ("intensity", level)):
        by_firing = image[:, column].T  # (firing, 64): lasers 0–31 go to the upper block, 32–63 to the lower
        by_firing[~real] = 0  # padding firings carry no returns
        lasers[field] = by_firing.reshape(n_packets, 2 * FIRINGS_PER_PACKET, LASERS_PER_BLOCK)
    packets["timestamp_us"] = timestamp_us
    data = packets.tobytes()
    size = PACKET_DTYPE.itemsize
    return [data[i * size:(i + 1) * size] for i in range(n_packets)]


@functools.lru_cache(maxsize=8)
def _layout(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For ``n`` columns: the scan column of each firing, which firings are real (not padding), and the
    bytes of the packets with only their block ids and rotational positions set (read-only: copied per
    scan)."""
    n_packets = packets_per_scan(n)
    firings = n_packets * FIRINGS_PER_PACKET
    k = np.minimum(np.arange(firings), n - 1)  # padding repeats the last real firing's azimuth …
    real = np.arange(firings) < n  # … with no returns
    column = (n - k) % n
    alpha = rotational_position_from_azimuth_rad(column * (2 * np.pi / n))
    packets = np.zeros(n_packets, dtype=PACKET_DTYPE)
    shape = (n_packets, FIRINGS_PER_PACKET)
    for half, block_id in ((0, UPPER_BLOCK_ID), (1, LOWER_BLOCK_ID)):
        blocks = packets["blocks"][:, half::2]  # (packet, firing) view: upper blocks are 0, 2, …, lower 1, 3, …
        blocks["block_id"] = block_id
        blocks["azimuth"] = alpha.reshape(shape)
    template = packets.view(np.uint8)
    for a in (column, real, template):
        a.flags.writeable = False
    return column, real, template


def _distance_units(ranges_m: np.ndarray) -> np.ndarray:
    """Ranges (NaN = no return) -> uint16 2 mm units (0 = no return); ValueError for unencodable ranges."""
    finite = np.isfinite(ranges_m)
    # whole units, still float64; no-returns 0 (never rounded: np.rint is ~40× slower on a NaN)
    units = np.rint(np.divide(ranges_m, DISTANCE_UNIT_M, out=np.zeros(ranges_m.shape), where=finite))
    bad = finite & ((units < 1) | (units > MAX_DISTANCE_UNITS))
    if bad.any():
        ring, col = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(f"range {ranges_m[ring, col]} m at ring {ring}, column {col} cannot be encoded: the HDL-64E "
                         f"carries {DISTANCE_UNIT_M} to {MAX_DISTANCE_M:.2f} m ({int(bad.sum())} such ranges)")
    return units.astype(np.uint16)  # exact: whole numbers within [0, 65535]
