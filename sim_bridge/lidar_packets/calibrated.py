"""The simulated LiDAR as a calibrated Velodyne: rays where the calibration file puts each laser, and
packets in that model's format (HDL-64E, VLP-16, VLP-32C), so the onboard decoder, given the same
file, gives back the simulator's points (docs/lidar_packets.md "Models", "Simulating a calibrated sensor").

Ray directions. Laser i has elevation ``vert_correction[i]``; rows are rings (elevation order,
0 = uppermost, ``LaserCalibration.ring_of_laser``). Column j's firing has rotational position
α_j (vehicle/pointcloud/hdl64_packet: φ = −α). velodyne-decoder puts laser i of a firing at
α_j + Δ · τ_i − rot_correction[i], where Δ is the rotation between successive firings and τ_i the
laser's firing delay as a fraction of a firing period (VLP-16: i · 2.304 µs / 55.296 µs; VLP-32C:
⌊i/2⌋ · 2.304 µs / 55.296 µs; HDL-64E: 0). The simulator casts each ray in that direction:
φ_ij = φ_j − Δ · τ_i + rot_correction[i], which is what a spinning sensor with those lasers sees.
Only angle corrections are simulated: a calibration with distance or offset corrections is refused
(the simulator's sensor has none; a real file's are applied by the decoder to real packets).

Packets. Firing k = 0 … N−1 at α_k = k · 360°/N (our column (N − k) mod N), as the HDL-64E encoder.
HDL-64E: 6 firings per packet (upper block lasers 0–31, lower 32–63). VLP-32C: one firing of 32
lasers per block, 12 per packet. VLP-16: two 16-laser firings per block, 24 per packet (the
second's rotational position is not sent: the decoder interpolates it half-way to the next block,
so N must make whole packets). Dual return (VLPs): block pairs with the same rotational position,
the even block the last return, the odd block the strongest, 6 (VLP-32C) or 12 (VLP-16) firings per
packet. Factory bytes: return mode 0x37 / 0x38 / 0x39, product id 0x22 (VLP-16) / 0x28 (VLP-32C);
the HDL-64E's status bytes are sent as 00 00. For the VLPs N must be a multiple of the firings per
packet (no padding: a padded block would bend the decoder's interpolation); the HDL-64E pads as
``encode_scan`` does.
"""

from __future__ import annotations

import math

import numpy as np

from sim_bridge.sensors.lidar import Lidar, LidarScan
from sim_bridge.sim_config import LidarConfig
from vehicle.pointcloud.hdl64_packet import (
    LOWER_BLOCK_ID,
    UPPER_BLOCK_ID,
    rotational_position_from_azimuth_rad,
    timestamp_us_of_hour,
)
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.velodyne_stream import PRODUCT_ID, RETURN_MODE_BYTE

DEFAULT_INTENSITY = 100
_DSR_US, _FIRING_US = 2.304, 55.296


def firings_per_packet(model: str, dual: bool = False) -> int:
    single = {"hdl64e": 6, "vlp16": 24, "vlp32c": 12}[model]
    return single // 2 if dual else single


def firing_delay_fraction(calibration: LaserCalibration) -> np.ndarray:
    """(L,) τ_i: laser i's firing delay as a fraction of the time between firings (laser-id order)."""
    i = np.arange(calibration.n_lasers)
    if calibration.model == "vlp16":
        return i * _DSR_US / _FIRING_US
    if calibration.model == "vlp32c":
        return (i // 2) * _DSR_US / _FIRING_US
    return _hdl64e_delay_fraction().copy()


_HDL64E_DELAY: np.ndarray | None = None


def _hdl64e_delay_fraction() -> np.ndarray:
    """τ of each HDL-64E laser as velodyne-decoder models the HDL-64E's firing times: read once by
    decoding a probe revolution (72 firings, 5° apart, every laser at 20 m, no angle corrections) and
    measuring how far behind its firing's rotational position each laser's point lands."""
    global _HDL64E_DELAY
    if _HDL64E_DELAY is None:
        from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

        n = 72
        probe = LaserCalibration.evenly_spaced("hdl64e", 2.0, -24.8)
        ring = probe.ring_of_laser
        decoder = VelodyneStreamDecoder(probe, n)
        for payload in encode_calibrated(np.full((64, n), 20.0), probe, 0):
            decoder.add_packet(payload)
        (rev,) = decoder.pop_revolutions()
        p = rev.points_sensor.reshape(64, n, 3)
        phi = np.arctan2(p[..., 1], p[..., 0])
        lag = ((np.arange(n) * (2 * np.pi / n))[None, :] - phi + np.pi) % (2 * np.pi) - np.pi
        _HDL64E_DELAY = np.median(lag, axis=1)[ring] / (2 * np.pi / n)
    return _HDL64E_DELAY


def ray_directions(calibration: LaserCalibration, azimuth_steps: int) -> np.ndarray:
    """(L · N, 3) unit rays in the sensor frame, ring-major (row = ring · N + column)."""
    n = int(azimuth_steps)
    laser = calibration.laser_of_ring  # (L,) laser id of each ring
    el = calibration.vert_correction_rad[laser][:, None]
    step = 2 * math.pi / n
    phi = (np.arange(n) * step)[None, :] - step * firing_delay_fraction(calibration)[laser][:, None] \
        + calibration.rot_correction_rad[laser][:, None]
    return np.stack([np.cos(el) * np.cos(phi), np.cos(el) * np.sin(phi), np.broadcast_to(np.sin(el), phi.shape)],
                    axis=-1).reshape(-1, 3)


def _check_simulable(calibration: LaserCalibration) -> None:
    if calibration.has_range_corrections:
        raise ValueError(f"{calibration.source}: the simulated {calibration.model} has angle corrections only; "
                         "this calibration has distance / offset corrections (use its angles, see "
                         "sim_bridge.lidar_packets.calibrated.angles_only)")


def angles_only(calibration: LaserCalibration) -> LaserCalibration:
    """The same lasers with every distance and offset correction removed (what the simulator can play)."""
    keep = ("laser_id", "rot_correction", "vert_correction")
    records = tuple({k: r[k] for k in keep if k in r} for r in calibration.lasers)
    return LaserCalibration(calibration.model, calibration.vert_correction_rad, calibration.rot_correction_rad,
                            calibration.distance_resolution_m, records, f"{calibration.source} (angles only)")


class CalibratedLidar(Lidar):
    """``Lidar`` casting the calibration's rays (``ray_directions``); ``config.beams`` must be its laser count."""

    def __init__(self, client, config: LidarConfig, calibration: LaserCalibration, rng: np.random.Generator,
                 heightmap):
        if config.beams != calibration.n_lasers:
            raise ValueError(f"LidarConfig.beams = {config.beams}, the {calibration.model} calibration has "
                             f"{calibration.n_lasers} lasers")
        _check_simulable(calibration)
        super().__init__(client, config, rng, heightmap)
        self.calibration = calibration
        self.directions_sensor = ray_directions(calibration, config.azimuth_steps)


def encode_calibrated(ranges_m: np.ndarray, calibration: LaserCalibration, stamp_ns: int,
                      intensity: np.ndarray | None = None, return_mode: str = "strongest",
                      last_ranges_m: np.ndarray | None = None, last_intensity: np.ndarray | None = None) -> list[bytes]:
    """A (L, N) range image (rows = rings, NaN = no return) as the calibration's model's packets.

    ``return_mode`` "dual" (VLPs only) also sends ``last_ranges_m`` (NaN: the last return is the
    strongest one; the packet then repeats the strongest). Raises ValueError for what the format
    cannot carry, naming the value."""
    _check_simulable(calibration)
    model, lasers = calibration.model, calibration.n_lasers
    ranges = np.asarray(ranges_m, dtype=np.float64)
    if ranges.ndim != 2 or ranges.shape[0] != lasers:
        raise ValueError(f"ranges_m must be ({lasers}, N) for the {model}, got {ranges.shape}")
    n = ranges.shape[1]
    dual = return_mode == "dual"
    if return_mode not in RETURN_MODE_BYTE or (dual and model == "hdl64e"):
        raise ValueError(f"return_mode {return_mode!r} cannot be encoded for the {model}")
    fpp = firings_per_packet(model, dual)
    if model != "hdl64e" and n % fpp:
        raise ValueError(f"the simulated {model} needs azimuth_steps a multiple of {fpp} (whole packets), got {n}")
    res = calibration.distance_resolution_m
    units = _units(ranges, res)
    level = _level(units, intensity, (lasers, n))
    if dual:
        if last_ranges_m is None:
            raise ValueError("dual return needs last_ranges_m")
        last = np.asarray(last_ranges_m, dtype=np.float64)
        if last.shape != ranges.shape:
            raise ValueError(f"last_ranges_m must have shape {ranges.shape}, got {last.shape}")
        last_units = _units(last, res)
        last_level = _level(last_units, last_intensity, (lasers, n))
        same = last_units == 0
        last_units, last_level = np.where(same, units, last_units), np.where(same, level, last_level)
    ring = calibration.ring_of_laser  # laser id -> row
    n_packets = math.ceil(n / fpp)
    k = np.minimum(np.arange(n_packets * fpp), n - 1)
    real = np.arange(n_packets * fpp) < n
    column = (n - k) % n
    alpha = rotational_position_from_azimuth_rad(column * (2 * np.pi / n))
    # (firing, laser) in laser-id order
    d = np.where(real[:, None], units[ring][:, column].T, 0)
    lv = np.where(real[:, None], level[ring][:, column].T, 0)
    if dual:
        ld_all = np.where(real[:, None], last_units[ring][:, column].T, 0)
        ll_all = np.where(real[:, None], last_level[ring][:, column].T, 0)
    timestamp = timestamp_us_of_hour(stamp_ns)
    tail = bytes([RETURN_MODE_BYTE[return_mode], PRODUCT_ID[model]]) if model != "hdl64e" else b"\x00\x00"
    out = []
    for p in range(n_packets):
        f = slice(p * fpp, (p + 1) * fpp)
        blocks = []  # (block id, azimuth, 32 distances, 32 intensities)
        if model == "hdl64e":
            for a, dist, li in zip(alpha[f], d[f], lv[f]):
                blocks += [(UPPER_BLOCK_ID, a, dist[:32], li[:32]), (LOWER_BLOCK_ID, a, dist[32:], li[32:])]
        elif model == "vlp32c":
            if dual:
                for a, dist, li, dl, il in zip(alpha[f], d[f], lv[f], ld_all[f], ll_all[f]):
                    blocks += [(UPPER_BLOCK_ID, a, dl, il), (UPPER_BLOCK_ID, a, dist, li)]
            else:
                blocks += [(UPPER_BLOCK_ID, a, dist, li) for a, dist, li in zip(alpha[f], d[f], lv[f])]
        else:  # vlp16: two firings per block
            a2, d2, l2 = alpha[f][0::2], d[f].reshape(-1, 32), lv[f].reshape(-1, 32)
            if dual:
                ld, ll = ld_all[f].reshape(-1, 32), ll_all[f].reshape(-1, 32)
                for a, dist, li, dl, il in zip(a2, d2, l2, ld, ll):
                    blocks += [(UPPER_BLOCK_ID, a, dl, il), (UPPER_BLOCK_ID, a, dist, li)]
            else:
                blocks += [(UPPER_BLOCK_ID, a, dist, li) for a, dist, li in zip(a2, d2, l2)]
        out.append(_packet(blocks, timestamp, tail))
    return out


def encode_lidar_scan(scan: LidarScan, calibration: LaserCalibration, stamp_ns: int | None = None,
                      return_mode: str = "strongest") -> list[bytes]:
    """A ``CalibratedLidar`` scan as packets (stamped ``scan.stamp_ns`` unless ``stamp_ns`` is given)."""
    return encode_calibrated(scan.ranges_m, calibration, scan.stamp_ns if stamp_ns is None else stamp_ns,
                             return_mode=return_mode)


_RECORD = np.dtype([("distance", "<u2"), ("intensity", "u1")])


def _packet(blocks: list, timestamp_us: int, tail: bytes) -> bytes:
    parts = []
    for block_id, azimuth, dist, level in blocks:
        rec = np.zeros(32, dtype=_RECORD)
        rec["distance"], rec["intensity"] = dist, level
        parts.append(int(block_id).to_bytes(2, "little") + int(azimuth).to_bytes(2, "little") + rec.tobytes())
    payload = b"".join(parts) + int(timestamp_us).to_bytes(4, "little") + tail
    assert len(payload) == 1206
    return payload


def _units(ranges: np.ndarray, resolution_m: float) -> np.ndarray:
    finite = np.isfinite(ranges)
    units = np.zeros(ranges.shape, dtype=np.int64)
    units[finite] = np.rint(ranges[finite] / resolution_m)
    bad = finite & ((units < 1) | (units > 0xFFFF))
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(f"range {ranges[r, c]} m at ring {r}, column {c} cannot be encoded: "
                         f"{resolution_m} to {0xFFFF * resolution_m:.2f} m ({int(bad.sum())} such ranges)")
    return units.astype(np.uint16)


def _level(units: np.ndarray, intensity: np.ndarray | None, shape: tuple) -> np.ndarray:
    if intensity is None:
        return np.where(units > 0, DEFAULT_INTENSITY, 0).astype(np.uint8)
    level = np.asarray(intensity)
    if level.shape != shape or level.dtype != np.uint8:
        raise ValueError(f"intensity must be a {shape} uint8 image, got {level.shape} {level.dtype}")
    return np.where(units > 0, level, 0).astype(np.uint8)
