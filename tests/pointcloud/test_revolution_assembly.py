"""How packets become revolutions: lost packets, start-up fragments, reordering, consecutive scans."""

import dataclasses

import numpy as np

from sim_bridge.lidar_packets import encode_scan
from tests.pointcloud.conftest import calibration_of
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder

PERIOD_NS = 100_000_000  # 10 Hz


def _packets(ramp_scans, stamp_offset_ns=0):
    cfg, scan = ramp_scans[1024]
    scan = dataclasses.replace(scan, stamp_ns=scan.stamp_ns + stamp_offset_ns)
    return cfg, scan, encode_scan(scan, cfg, scan.stamp_ns)


def _feed(dec, packets):
    for p in packets:
        dec.add_packet(p)
    return dec.pop_revolutions()


def test_consecutive_scans_give_one_revolution_each(ramp_scans):
    cfg, scan, first = _packets(ramp_scans)
    _, _, second = _packets(ramp_scans, PERIOD_NS)
    dec = Hdl64Decoder(calibration_of(cfg))
    a, b = _feed(dec, first), _feed(dec, second)
    assert len(a) == 1 and len(b) == 1 and a[0].complete and b[0].complete
    assert b[0].timestamp_us - a[0].timestamp_us == 100_000  # 100 ms apart
    assert dec.counters.revolutions == 2 and dec.counters.incomplete == 0 and dec.counters.dropped == 0


def test_a_lost_packet_is_delivered_incomplete_with_its_columns_missing(ramp_scans):
    cfg, scan, first = _packets(ramp_scans)
    _, _, second = _packets(ramp_scans, PERIOD_NS)
    dec = Hdl64Decoder(calibration_of(cfg))
    lossy = first[:50] + first[51:]  # packet 50 = firings 300..305 = columns 1024 − 300 … 1024 − 305
    assert _feed(dec, lossy) == []  # not all columns seen: wait for the wrap
    revs = _feed(dec, second[:1])  # the next scan's first packet ends it (α wraps, and 100 ms gap)
    assert len(revs) == 1
    rev = revs[0]
    assert not rev.complete and rev.missing_columns == 6  # one packet = 6 columns
    pts = rev.points_sensor.reshape(64, 1024, 3)
    missing = [1024 - k for k in range(300, 306)]  # columns 724 … 719
    assert np.isnan(pts[:, missing]).all()
    keep = np.ones(1024, bool)
    keep[missing] = False
    want = scan.points_sensor.reshape(64, 1024, 3)[:, keep]
    assert np.array_equal(np.isnan(pts[:, keep, 0]), np.isnan(want[..., 0]))  # the rest as sent
    assert dec.counters.incomplete == 1 and dec.counters.revolutions == 1
    assert rev.to_frame(scan.stamp_ns).complete is False


def test_a_lost_last_packet_ends_at_the_next_scan(ramp_scans):
    cfg, _, first = _packets(ramp_scans)
    _, _, second = _packets(ramp_scans, PERIOD_NS)
    dec = Hdl64Decoder(calibration_of(cfg))
    assert _feed(dec, first[:-1]) == []
    (rev,) = _feed(dec, second[:1])
    assert rev.missing_columns == 1024 - 170 * 6  # 170 of 171 packets: 1020 columns, 4 missing


def test_a_start_up_fragment_is_dropped_and_counted(ramp_scans):
    cfg, _, first = _packets(ramp_scans)
    _, _, second = _packets(ramp_scans, PERIOD_NS)
    dec = Hdl64Decoder(calibration_of(cfg), min_column_fraction=0.5)
    assert _feed(dec, first[100:]) == []  # joined mid-revolution: 71 packets = 426 columns < 512
    revs = _feed(dec, second)
    assert len(revs) == 1 and revs[0].complete  # the next full revolution is unaffected
    assert dec.counters.dropped == 1 and dec.counters.revolutions == 1


def test_swapped_packets_still_make_the_same_complete_revolution(ramp_scans):
    cfg, _, first = _packets(ramp_scans)
    (in_order,) = _feed(Hdl64Decoder(calibration_of(cfg)), first)
    swapped = list(first)
    swapped[40], swapped[41] = swapped[41], swapped[40]  # α steps back by 2.1°: out of order, not a wrap
    (rev,) = _feed(Hdl64Decoder(calibration_of(cfg)), swapped)
    assert rev.complete
    np.testing.assert_array_equal(rev.points_sensor, in_order.points_sensor)


def test_a_sensor_restarting_mid_turn_is_not_taken_for_late_firings(ramp_scans):
    """After a complete revolution (α ends at 359.6°) the sensor pauses 1 s and resumes at α ≈ 211°:
    only 149° back, so no wrap, but the time gap says these firings start afresh."""
    cfg, _, first = _packets(ramp_scans)
    _, _, later = _packets(ramp_scans, 10 * PERIOD_NS)
    _, _, after = _packets(ramp_scans, 11 * PERIOD_NS)
    dec = Hdl64Decoder(calibration_of(cfg))
    assert len(_feed(dec, first)) == 1
    assert _feed(dec, later[100:]) == []  # packet 100 = firing 600: α = 600 · 360°/1024 = 210.9°
    assert dec.counters.late_firings == 0
    revs = _feed(dec, after)
    assert len(revs) == 1 and revs[0].complete
    assert dec.counters.dropped == 1  # the 71-packet fragment: 426 of 1024 columns < 50 %
