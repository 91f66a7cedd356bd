"""Each supported model with its vendor calibration: the simulator's packets decode back to its points.

Tolerance of the round trip (stated once, used by every test here): a point may move by
    res / 2                      along the ray (range rounded to the model's distance unit: 1 mm HDL-64E / VLP-16,
                                 2 mm VLP-32C)
  + r · 1.3e-4 rad               across it: the packet's 0.01° rotational position (87 µrad) and
                                 velodyne-decoder's 0.01° angle tables (another ≤ 87 µrad along the
                                 azimuth, √(2)·87 ≈ 123 µrad), rounded up
  + 1e-4 m                       float32 coordinates at ≤ 80 m (2⁻²⁴ · 80 ≈ 5 µm, generously).
At r = 80 m: 1 mm + 10.4 mm + 0.1 mm = 11.5 mm.
"""

import math

import numpy as np
import pytest

from sim_bridge.lidar_packets import angles_only, encode_calibrated, ray_directions
from sim_bridge.lidar_packets.calibrated import firings_per_packet
from vehicle.pointcloud.laser_calibration import CalibrationError, LaserCalibration
from vehicle.pointcloud.lidar_config import LidarConfig, lidar_calibration, packet_decoder
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

STEPS = 480  # 0.75° columns: whole packets for every model (480 = 20 · 24 = 40 · 12 = 80 · 6)
STAMP_NS = 2 * 3_600_000_000_000 + 500_000_000  # 02:00:00.5
ANGLE_SLACK_RAD = 1.3e-4
FLOAT_SLACK_M = 1e-4


def _tolerance(r, resolution_m):
    return resolution_m / 2 + r * ANGLE_SLACK_RAD + FLOAT_SLACK_M


def _decode(decoder, packets):
    for p in packets:
        decoder.add_packet(p)
    return decoder.pop_revolutions()


def _ranges(lasers, seed):
    rng = np.random.default_rng(seed)
    r = rng.uniform(2.0, 80.0, (lasers, STEPS))
    r[rng.random(r.shape) < 0.05] = np.nan  # 5 % no return
    return r


@pytest.mark.parametrize("model, n_packets", [("vlp16", 480 // 24), ("vlp32c", 480 // 12), ("hdl64e", 480 // 6)])
def test_round_trip_with_the_bundled_calibration(model, n_packets):
    cal = LaserCalibration.bundled(model)
    if model == "hdl64e":
        assert cal.has_range_corrections  # the S3 file has distance / offset corrections the simulator cannot play
        cal = angles_only(cal)
    r = _ranges(cal.n_lasers, seed=1)
    packets = encode_calibrated(r, cal, STAMP_NS)
    assert len(packets) == n_packets and all(len(p) == 1206 for p in packets)
    (rev,) = _decode(VelodyneStreamDecoder(cal, STEPS), packets)
    assert rev.complete and rev.timestamp_us == STAMP_NS // 1000 % 3_600_000_000  # 500 000 µs into the hour
    want = ray_directions(cal, STEPS) * r.reshape(-1, 1)  # what the simulator's CalibratedLidar casts
    got = rev.points_sensor
    assert np.array_equal(np.isnan(got[:, 0]), np.isnan(want[:, 0]))  # no return stays no return, row for row
    ok = ~np.isnan(want[:, 0])
    err = np.linalg.norm(got[ok] - want[ok], axis=1)
    assert np.all(err <= _tolerance(r.reshape(-1)[ok], cal.distance_resolution_m))
    # rows are rings in elevation order, ring 0 uppermost: mean elevation decreases down the rows
    el = np.arcsin(got[:, 2] / np.linalg.norm(got, axis=1)).reshape(cal.n_lasers, STEPS)
    assert np.all(np.diff(np.nanmedian(el, axis=1)) <= 1e-9)
    assert np.array_equal(rev.ring.reshape(cal.n_lasers, STEPS)[:, 0], np.arange(cal.n_lasers))


def test_the_vlp16_interleaved_lasers_come_out_in_elevation_order():
    cal = LaserCalibration.bundled("vlp16")
    # laser ids alternate −15°, +1°, −13°, +3°, …: laser 1 (+1°) is ring 7, laser 15 (+15°) ring 0
    assert cal.ring_of_laser[15] == 0 and cal.ring_of_laser[0] == 15 and cal.ring_of_laser[1] == 7
    assert math.isclose(math.degrees(cal.vert_correction_rad[cal.laser_of_ring[0]]), 15.0, abs_tol=1e-6)


def test_hdl64e_own_decoder_and_velodyne_decoder_agree_on_the_simulators_sensor():
    """The evenly spaced HDL-64E (no file): the project's decoder and velodyne-decoder give the same points."""
    cfg = LidarConfig(azimuth_steps=STEPS)  # hdl64e, +2.0° … −24.8°, no file
    cal = lidar_calibration(cfg)
    r = _ranges(64, seed=2)
    packets = encode_calibrated(r, cal, STAMP_NS)
    (own,) = _decode(packet_decoder(cfg), packets)
    (ref,) = _decode(VelodyneStreamDecoder(cal, STEPS), packets)
    ok = ~np.isnan(own.points_sensor[:, 0])
    assert np.array_equal(ok, ~np.isnan(ref.points_sensor[:, 0]))
    # velodyne-decoder adds the HDL-64E's per-laser firing delay (up to 0.93 of a 0.75° column); our decoder
    # does not, and the simulator's CalibratedLidar casts with it: compare each to the rays it expects
    own_want = ray_directions(LaserCalibration.evenly_spaced("hdl64e", 2.0, -24.8), STEPS)
    assert np.all(np.abs(np.linalg.norm(own.points_sensor[ok], axis=1) - r.reshape(-1)[ok]) <= 0.001 + FLOAT_SLACK_M)
    err_ref = np.linalg.norm(ref.points_sensor[ok] - (own_want * r.reshape(-1, 1))[ok], axis=1)
    assert np.all(err_ref <= _tolerance(r.reshape(-1)[ok], 0.002))


def _db_xml(cal: LaserCalibration) -> str:
    """An HDL-64E db.xml (degrees, centimetres) holding ``cal``'s numbers."""
    items = []
    for rec in cal.lasers:
        items.append(
            "<item><px>"
            f"<id_>{rec['laser_id']}</id_>"
            f"<rotCorrection_>{math.degrees(rec['rot_correction'])!r}</rotCorrection_>"
            f"<vertCorrection_>{math.degrees(rec['vert_correction'])!r}</vertCorrection_>"
            f"<distCorrection_>{rec.get('dist_correction', 0.0) * 100!r}</distCorrection_>"
            f"<distCorrectionX_>{rec.get('dist_correction_x', 0.0) * 100!r}</distCorrectionX_>"
            f"<distCorrectionY_>{rec.get('dist_correction_y', 0.0) * 100!r}</distCorrectionY_>"
            f"<vertOffsetCorrection_>{rec.get('vert_offset_correction', 0.0) * 100!r}</vertOffsetCorrection_>"
            f"<horizOffsetCorrection_>{rec.get('horiz_offset_correction', 0.0) * 100!r}</horizOffsetCorrection_>"
            f"<focalDistance_>{rec.get('focal_distance', 0.0) * 100!r}</focalDistance_>"
            f"<focalSlope_>{rec.get('focal_slope', 0.0)!r}</focalSlope_>"
            "</px></item>")
    mins = "".join(f"<item>{rec.get('min_intensity', 0)}</item>" for rec in cal.lasers)
    maxs = "".join(f"<item>{rec.get('max_intensity', 255)}</item>" for rec in cal.lasers)
    return ('<?xml version="1.0" encoding="UTF-8" standalone="yes" ?>\n<!DOCTYPE boost_serialization>\n'
            '<boost_serialization signature="serialization::archive" version="4"><DB tracking_level="0">'
            f'<distLSB_>0.2</distLSB_><points_ class_id="0"><count>64</count>{"".join(items)}</points_>'
            f'<minIntensity_><count>64</count>{mins}</minIntensity_><maxIntensity_><count>64</count>{maxs}'
            '</maxIntensity_></DB></boost_serialization>')


def test_an_hdl64e_db_xml_reads_as_the_same_calibration_as_its_yaml(tmp_path):
    yml = LaserCalibration.bundled("hdl64e")
    path = tmp_path / "db.xml"
    path.write_text(_db_xml(yml))
    xml = LaserCalibration.from_file("hdl64e", path)
    np.testing.assert_allclose(xml.vert_correction_rad, yml.vert_correction_rad, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xml.rot_correction_rad, yml.rot_correction_rad, rtol=0, atol=1e-12)
    for a, b in zip(xml.lasers, yml.lasers):
        for key in ("dist_correction", "vert_offset_correction", "horiz_offset_correction"):
            assert math.isclose(a[key], b[key], abs_tol=1e-12)  # cm -> m: 122.8 cm -> 1.228 m
    # decoding with either gives the same points (all corrections applied by velodyne-decoder)
    r = _ranges(64, seed=3)
    packets = encode_calibrated(r, angles_only(yml), STAMP_NS)
    (a,) = _decode(VelodyneStreamDecoder(xml, STEPS), packets)
    (b,) = _decode(VelodyneStreamDecoder(yml, STEPS), packets)
    np.testing.assert_allclose(a.points_sensor, b.points_sensor, rtol=0, atol=1e-5, equal_nan=True)
    # and the distance correction is applied: a point far out moves out by about dist_correction (≥ 1 m for
    # some lasers of this file), so these differ from the angles-only decode by far more than the tolerance
    (plain,) = _decode(VelodyneStreamDecoder(angles_only(yml), STEPS), packets)
    moved = np.nanmax(np.abs(np.linalg.norm(b.points_sensor, axis=1) - np.linalg.norm(plain.points_sensor, axis=1)))
    assert moved > 0.5


def test_bad_calibration_files_are_refused_naming_the_file(tmp_path):
    short = tmp_path / "short.yml"
    short.write_text("distance_resolution: 0.002\nlasers:\n  - {laser_id: 0, vert_correction: 0.1}\n")
    with pytest.raises(CalibrationError, match=r"short.yml: 1 lasers, the vlp16 has 16"):
        LaserCalibration.from_file("vlp16", short)
    broken = tmp_path / "db.xml"
    broken.write_text("<DB><points_>")
    with pytest.raises(CalibrationError, match="db.xml: not XML"):
        LaserCalibration.from_file("hdl64e", broken)
    with pytest.raises(CalibrationError, match="cannot read"):
        LaserCalibration.from_file("vlp32c", tmp_path / "missing.yml")
    with pytest.raises(ValueError, match="distance / offset corrections"):
        encode_calibrated(np.full((64, STEPS), 10.0), LaserCalibration.bundled("hdl64e"), 0)
    with pytest.raises(ValueError, match="multiple of 24"):
        encode_calibrated(np.full((16, 100), 10.0), LaserCalibration.bundled("vlp16"), 0)
    assert firings_per_packet("vlp16") == 24 and firings_per_packet("vlp32c", dual=True) == 6
