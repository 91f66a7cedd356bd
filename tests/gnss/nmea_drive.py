"""NMEA streams of a synthetic drive (tests/estimation/synthetic_drive.py's truth) as the simulator's GNSS
measures it (sim_bridge/sensors/gnss.py: noise, outages, jumps) and a receiver writes it
(sim_bridge/sensors/nmea_sentences.py), and the loop that runs them through the decoder into the estimator.

Each 10 Hz epoch's sentences arrive as one burst at the epoch's tick; the decoder ends the epoch once the
line has been quiet for ``epoch_gap_s`` (20 ms: two control cycles later).
"""

from __future__ import annotations

import datetime

import numpy as np

from sim_bridge.sensors.gnss import Gnss
from sim_bridge.sensors.nmea_sentences import epoch_from_measurement, epoch_sentences
from sim_bridge.sim_config import GnssConfig
from tests.estimation.synthetic_drive import ANTENNA_BODY_M, GAUGE_M, TICK_NS, Truth, rotation
from vehicle.estimation import EstimatorConfig, EstimatorInputs, StateEstimator
from vehicle.gnss import NmeaConfig, NmeaDecoder, with_nmea
from vehicle.gnss.grid_north import GridNorth

START_UTC = datetime.datetime(2026, 12, 24, 6, 0, 0, tzinfo=datetime.timezone.utc)
GNSS_ONLY = dict(expected_sensors=(), initial_heading_sources=("gnss_heading", "course_over_ground"))


def nmea_stream(truth: Truth, frame, gnss: GnssConfig = GnssConfig(), seed: int = 0, heading: bool = False,
                types: tuple[str, ...] = ("GGA", "RMC", "VTG", "HDT", "GST")) -> dict[int, bytes]:
    """{tick index: the bytes of the epoch sent at that tick} for every 10th tick (10 Hz)."""
    sensor = Gnss(gnss, frame, np.random.default_rng(seed))
    north = GridNorth(frame)
    out = {}
    for k in range(0, len(truth.t_s), 10):
        r = rotation(truth.roll_rad[k], truth.pitch_rad[k], truth.yaw_rad[k])
        antenna = np.array([truth.x_m[k], truth.y_m[k], 0.0]) + r @ ANTENNA_BODY_M
        velocity = truth.speed_mps[k] * np.array([np.cos(truth.yaw_rad[k]), np.sin(truth.yaw_rad[k]), 0.0])
        t_s = k * TICK_NS / 1e9
        m = sensor.measure(antenna, velocity, k * TICK_NS, t_s)
        epoch = epoch_from_measurement(m, north, START_UTC + datetime.timedelta(seconds=t_s),
                                       float(truth.yaw_rad[k]) if heading else None)
        out[k] = "".join(epoch_sentences(epoch, types=types)).encode("ascii")
    return out


def run_nmea(truth: Truth, frame, stream: dict[int, bytes], nmea: NmeaConfig = NmeaConfig(), **estimator):
    """(outputs per tick, decoder) of the stream through NmeaDecoder -> with_nmea -> StateEstimator (GNSS
    only unless ``estimator`` says otherwise)."""
    decoder = NmeaDecoder(nmea, frame)
    est = StateEstimator(EstimatorConfig(**{**GNSS_ONLY, **estimator}), frame, GAUGE_M)
    outputs = []
    for k in range(len(truth.t_s)):
        now = k * TICK_NS
        if k in stream:
            decoder.feed(stream[k], now)
        decoder.flush_if_quiet(now)
        outputs.append(est.step(with_nmea(EstimatorInputs(), decoder.take()), now))
    return outputs, decoder
