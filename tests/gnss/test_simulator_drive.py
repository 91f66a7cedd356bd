"""A drive of the simulated vehicle (pybullet, the flat `base` scenario on a 60 m terrain) whose GNSS goes out
as NMEA: the simulator's GNSS sensor measures the antenna on the vehicle's true pose every 100 ms (as
sim_bridge/simulated_vehicle.py does, seed 0), nmea_sentences.py writes the epoch, one epoch in ten is
corrupted, a 0.3 s multipath jump sits at 4 s. The decoder and the estimator see only the bytes."""

import datetime

import numpy as np
import pytest

from can_dbc.database import load_database
from can_dbc.values import DriveMode
from sim_bridge.sensors.gnss import Gnss
from sim_bridge.sensors.nmea_sentences import epoch_from_measurement, epoch_sentences
from sim_bridge.sim_config import GnssConfig, GnssJump, SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario
from tests.gnss.nmea_drive import GNSS_ONLY, START_UTC
from vehicle.estimation import EstimatorConfig, EstimatorInputs, StateEstimator
from vehicle.gnss import NmeaConfig, NmeaDecoder, with_nmea
from vehicle.gnss.grid_north import GridNorth

TICK_NS = 10_000_000
TICKS = 600  # 6 s


@pytest.fixture(scope="module")
def drive():
    scenario = make_scenario("base", extent_m=60.0)
    config = SimConfig(terrain=TerrainConfig(extent_m=60.0))
    gnss_config = GnssConfig(jumps=[GnssJump(start_s=4.0, duration_s=0.3, north_m=4.0)])  # epochs 4.0, 4.1, 4.2
    ticks = []
    with SimulatedVehicle(scenario, config, load_database(), mode=DriveMode.MANNED) as vehicle:
        gnss = Gnss(gnss_config, vehicle.frame, np.random.default_rng(0))
        north = GridNorth(vehicle.frame)
        decoder = NmeaDecoder(NmeaConfig(), vehicle.frame)
        est = StateEstimator(EstimatorConfig(**GNSS_ONLY), vehicle.frame, 2.0)
        vehicle.driver_targets = (3.0, 3.0)  # both tracks at 3 m/s: straight ahead
        for k in range(TICKS):
            now = k * TICK_NS
            truth = vehicle.truth()
            if k % 10 == 0:
                antenna = truth.position_m + vehicle.rotation(truth) @ np.array([0.0, 0.0, 1.6])
                m = gnss.measure(antenna, truth.velocity_mps, now, now / 1e9)
                epoch = epoch_from_measurement(m, north, START_UTC + datetime.timedelta(seconds=now / 1e9))
                data = "".join(epoch_sentences(epoch)).encode()
                if (k // 10) % 10 == 7:  # epochs 0.7, 1.7, …, 5.7 s: the GGA's checksum digit flipped
                    star = data.index(b"*")
                    data = data[:star + 1] + (b"0" if data[star + 1:star + 2] != b"0" else b"1") + data[star + 2:]
                decoder.feed(data, now)
            decoder.flush_if_quiet(now)
            out = est.step(with_nmea(EstimatorInputs(), decoder.take()), now)
            ticks.append((out, truth.position_m.copy(), float(np.hypot(*truth.velocity_mps[:2])),
                          float(truth.rpy_rad[2])))
            vehicle.step(now)
    return ticks, decoder


def test_starts_from_the_course_once_moving_and_tracks_the_vehicle(drive):
    ticks, decoder = drive
    first = next(k for k, (o, *_) in enumerate(ticks) if o.initialised)
    before, *_ = ticks[first - 1]
    assert before.waiting_for.startswith("waiting for: heading (HDT/THS or course over ground above 1.0 m/s; "
                                         "ground speed 0.")
    out, _, speed, yaw = ticks[first]
    assert out.initialised_from == "course_over_ground" and speed >= 1.0 - 3 * 0.03  # 1 m/s less 3σ of noise
    assert out.yaw_rad == pytest.approx(yaw, abs=0.1)  # COG 1σ ≈ 0.03 / 1.1 m/s = 0.03 rad: within 3σ
    errors = [float(np.hypot(o.x_m - p[0], o.y_m - p[1])) for o, p, _, _ in ticks[first:]]
    assert max(errors) < 0.2  # the 1.6 m mast leans ≤ 0.035 rad here: ≤ 0.06 m the estimate cannot see
    last, _, speed, yaw = ticks[-1]
    assert last.healthy and last.speed_mps == pytest.approx(speed, abs=0.1) and last.yaw_rad == pytest.approx(yaw,
                                                                                                           abs=0.03)
    # 60 epochs (0.0 … 5.9 s), 4 sentences each; 6 GGAs with a wrong checksum make 6 epochs without a fix
    s = decoder.stats
    assert s.rejected_checksum == 6 and s.rejected == 6 and s.epochs_without_gga == 6 and s.fixes == 60 - 6


def test_the_jump_is_rejected_by_the_gate(drive):
    ticks, _ = drive
    out = ticks[-1][0]
    assert out.gnss_rejected == 3 and out.gnss_reinitialisations == 0  # the fixes of 4.0, 4.1, 4.2 s
    errors = [float(np.hypot(o.x_m - p[0], o.y_m - p[1])) for o, p, _, _ in ticks[400:440]]
    assert max(errors) < 0.2  # never pulled towards the fixes 4 m north
