"""Simulated scan -> packets -> decoder reproduces the scan within the format's quantisation."""

import numpy as np
import pytest

from sim_bridge.lidar_packets import encode_scan
from tests.pointcloud.conftest import SCAN_STAMP_NS, calibration_of
from tests.pointcloud.packet_quantisation import AZIMUTH_QUANTUM_RAD, FLOAT32_SLACK_M, RANGE_QUANTUM_M
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder


def _decode(cfg, packets):
    dec = Hdl64Decoder(calibration_of(cfg))
    for p in packets:
        dec.add_packet(p)
    return dec, dec.pop_revolutions()


@pytest.mark.parametrize("steps, n_packets", [(1024, 171), (1000, 167)])  # ceil(1024/6) = 171, ceil(1000/6) = 167
def test_round_trip_reproduces_the_scan(ramp_scans, steps, n_packets):
    cfg, scan = ramp_scans[steps]
    packets = encode_scan(scan, cfg, scan.stamp_ns)
    assert len(packets) == n_packets and all(len(p) == 1206 for p in packets)
    dec, revolutions = _decode(cfg, packets)
    assert len(revolutions) == 1  # delivered on the last packet, without waiting for the next scan
    rev = revolutions[0]
    assert rev.complete and rev.missing_columns == 0
    assert rev.timestamp_us == (SCAN_STAMP_NS // 1000) % 3_600_000_000  # 1_234_500 µs past 05:00
    assert rev.to_frame(SCAN_STAMP_NS + 50_000_000).stamp_ns == SCAN_STAMP_NS  # hour recovered 50 ms later
    np.testing.assert_array_equal(rev.ring, scan.ring)
    sim_valid = scan.valid
    assert np.array_equal(np.isfinite(rev.points_sensor[:, 0]), sim_valid)  # no-return preserved, nothing invented
    assert sim_valid.sum() > 0.5 * 64 * steps  # a real test: most rays hit the ramp terrain
    got = rev.points_sensor[sim_valid].astype(np.float64)
    want = scan.points_sensor[sim_valid].astype(np.float64)
    r_want = scan.ranges_m.ravel()[sim_valid].astype(np.float64)
    # range: rounded to 2 mm units, so off by ≤ 1 mm
    assert np.max(np.abs(np.linalg.norm(got, axis=1) - r_want)) <= RANGE_QUANTUM_M + FLOAT32_SLACK_M
    # position: ≤ 1 mm along the ray + r · 0.005° across it (the azimuth's 0.01° rounding)
    bound = RANGE_QUANTUM_M + r_want * AZIMUTH_QUANTUM_RAD + FLOAT32_SLACK_M
    assert np.all(np.linalg.norm(got - want, axis=1) <= bound)
    assert dec.counters.malformed == 0 and dec.counters.late_firings == 0


def test_columns_on_whole_hundredths_of_a_degree_lose_only_the_range_quantum(ramp_scans):
    """1000 columns are 0.36° apart = 36 units exactly: no azimuth rounding, so ≤ 1 mm everywhere."""
    cfg, scan = ramp_scans[1000]
    _, (rev,) = _decode(cfg, encode_scan(scan, cfg, scan.stamp_ns))
    v = scan.valid
    err = np.linalg.norm(rev.points_sensor[v].astype(np.float64) - scan.points_sensor[v], axis=1)
    assert err.max() <= RANGE_QUANTUM_M + FLOAT32_SLACK_M


def test_intensity_is_carried_and_zero_for_no_return(ramp_scans):
    cfg, scan = ramp_scans[1024]
    rng = np.random.default_rng(3)
    image = rng.integers(1, 256, size=(64, 1024), dtype=np.uint8)
    _, (rev,) = _decode(cfg, encode_scan(scan, cfg, scan.stamp_ns, intensity=image))
    v = scan.valid
    np.testing.assert_array_equal(rev.intensity[v], image.ravel()[v])
    assert np.all(rev.intensity[~v] == 0)
