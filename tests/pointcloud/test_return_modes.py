"""Strongest / last / dual return: what each configuration takes from the packets."""

import numpy as np
import pydantic
import pytest

from sim_bridge.lidar_packets import encode_calibrated, ray_directions
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.lidar_config import LidarConfig, packet_decoder
from vehicle.pointcloud.velodyne_stream import StreamStatus, VelodyneStreamDecoder

STEPS = 240  # 1.5° columns: whole dual-return packets (12 firings VLP-16, 6 VLP-32C)


def _decode(decoder, packets):
    for p in packets:
        decoder.add_packet(p)
    return decoder.pop_revolutions()


def _two_returns(lasers, seed):
    """Strongest at 10–40 m; the last return 5–20 m behind it, except a quarter where there is only one
    return (NaN: the packet repeats the strongest in the last block)."""
    rng = np.random.default_rng(seed)
    strongest = rng.uniform(10.0, 40.0, (lasers, STEPS))
    last = strongest + rng.uniform(5.0, 20.0, strongest.shape)
    last[rng.random(strongest.shape) < 0.25] = np.nan
    return strongest, last


@pytest.mark.parametrize("model", ["vlp16", "vlp32c"])
def test_dual_stream_gives_each_configured_return(model):
    cal = LaserCalibration.bundled(model)
    strongest, last = _two_returns(cal.n_lasers, seed=4)
    packets = encode_calibrated(strongest, cal, 0, return_mode="dual", last_ranges_m=last)
    assert all(p[1204] == 0x39 for p in packets)  # return-mode byte: dual
    n_cells = cal.n_lasers * STEPS
    rays = ray_directions(cal, STEPS)
    tol = cal.distance_resolution_m / 2 + 60.0 * 1.3e-4 + 1e-4  # the round-trip tolerance at ≤ 60 m (8.9 mm)

    (s,) = _decode(VelodyneStreamDecoder(cal, STEPS, "strongest"), packets)
    assert s.points_sensor.shape == (n_cells, 3)
    assert np.all(np.linalg.norm(s.points_sensor - rays * strongest.reshape(-1, 1), axis=1) <= tol)

    (lst,) = _decode(VelodyneStreamDecoder(cal, STEPS, "last"), packets)
    want_last = np.where(np.isnan(last), strongest, last).reshape(-1, 1)  # one return: it is also the last
    assert np.all(np.linalg.norm(lst.points_sensor - rays * want_last, axis=1) <= tol)

    (d,) = _decode(VelodyneStreamDecoder(cal, STEPS, "dual"), packets)
    assert d.points_sensor.shape == (2 * n_cells, 3)  # two organised grids, strongest first
    assert np.array_equal(d.ring[:n_cells], d.ring[n_cells:])
    np.testing.assert_array_equal(d.points_sensor[:n_cells], s.points_sensor)
    second = d.points_sensor[n_cells:]
    only_one = np.isnan(last.reshape(-1))
    assert np.isnan(second[only_one]).all()  # no second point where the last return is the strongest
    assert np.all(np.linalg.norm(second[~only_one] - (rays * last.reshape(-1, 1))[~only_one], axis=1) <= tol)
    # ≈ 75 % of the cells have a distinct last return: 0.25 of 3840 (VLP-16) / 7680 (VLP-32C) cells repeat
    assert 0.70 < np.mean(~only_one) < 0.80


@pytest.mark.parametrize("mode, byte", [("strongest", 0x37), ("last", 0x38)])
def test_single_return_stream_serves_its_own_mode_and_dual_is_refused(mode, byte):
    cal = LaserCalibration.bundled("vlp16")
    r = np.full((16, STEPS), 12.0)
    packets = encode_calibrated(r, cal, 0, return_mode=mode)
    assert packets[0][1204] == byte and packets[0][1205] == 0x22  # mode byte, product id VLP-16
    (rev,) = _decode(VelodyneStreamDecoder(cal, STEPS, mode), packets)
    assert rev.complete and np.isfinite(rev.points_sensor).all()
    other = "last" if mode == "strongest" else "strongest"
    for wanted in (other, "dual"):  # a single-return stream cannot give the other return, nor two
        dec = VelodyneStreamDecoder(cal, STEPS, wanted)
        assert dec.add_packet(packets[0]) == StreamStatus.WRONG_RETURN_MODE
        assert _decode(dec, packets[1:]) == []
        assert (dec.counters.wrong_return_mode, dec.counters.malformed) == (len(packets), len(packets))


def test_hdl64e_dual_is_refused_by_the_configuration_and_last_decodes_as_sent():
    with pytest.raises(pydantic.ValidationError, match="dual is decoded for the VLP-16 / VLP-32C only"):
        LidarConfig(model="hdl64e", return_mode="dual")
    cfg = LidarConfig(model="hdl64e", return_mode="last", azimuth_steps=STEPS)  # the sensor's single-return setting
    packets = encode_calibrated(np.full((64, STEPS), 8.0), LaserCalibration.evenly_spaced("hdl64e", 2.0, -24.8), 0)
    (rev,) = _decode(packet_decoder(cfg), packets)
    assert rev.complete and np.allclose(np.linalg.norm(rev.points_sensor, axis=1), 8.0, atol=1e-3)
    assert LidarConfig(model="vlp32c", return_mode="dual").return_mode == "dual"
