"""The ground stops or slows the vehicle while its tracks keep turning: the speed re-aligned to GNSS.

The synthetic drive (synthetic_drive.py) at 5 m/s on a straight; at 6.0 s the ground takes the speed to
0 (or to half) within 0.2 s while both belts keep turning at 5 m/s. Odometry is the filter's most
confident speed sensor, so without the rule it keeps the speed, gates out the GNSS velocity and then the
fixes as outliers, and the estimate runs away. GNSS epochs every 0.1 s, delivered one 10 ms cycle late.
"""

import numpy as np
import pytest

from tests.estimation.conftest import new_estimator
from tests.estimation.synthetic_drive import SensorModel, cycle_inputs, make_truth, position_errors, run

REALIGNED = 651  # cycle of 6.51 s: the fix stamped 6.50 s, delivered one cycle late (see the arithmetic below)


def _drive(frame, stop, model: SensorModel, **config):
    truth = make_truth(10.0, stop)
    return run(new_estimator(frame, **config), cycle_inputs(truth, model, frame)), truth


def _speed_errors(outputs, truth) -> np.ndarray:
    return np.abs(np.array([o.speed_mps for o in outputs]) - truth.speed_mps[:len(outputs)])


def test_a_vehicle_stopped_dead_with_its_tracks_turning_is_estimated_standing(frame):
    outputs, truth = _drive(frame, (6.0, 0.0), SensorModel(belts_hold_from_s=6.0))
    first = next(k for k, o in enumerate(outputs) if o.speed_realignments)
    # The velocity innovation passes the gate (NIS > 13.8 at S ≈ 0.3² + P_v: |Δv| ≳ 1.1 m/s) from the fix
    # of 6.1 s (the speed down by ~2.5 m/s); the innovations of a 0.3 s window agree within 0.5 m/s only
    # once the stop is over (6.2 … 6.5 s all ≈ −4.7 m/s): the fix of 6.5 s re-aligns, applied at 6.51 s.
    assert first == REALIGNED
    last = outputs[-1]
    assert last.speed_realignments == 1
    # the fixes of 6.2 … 6.4 s were gated out with it (the estimate ~0.4 … 1.4 m ahead); 6.5's re-initialised
    assert last.gnss_rejected == 4 and last.gnss_reinitialisations == 1
    assert _speed_errors(outputs, truth)[REALIGNED:].max() < 0.3  # standing: GNSS velocity alone, σ 0.3 m/s
    assert position_errors(outputs, truth)[REALIGNED + 10:].max() < 0.1  # the RTK fixes again (σ 0.02 m)
    assert all(o.healthy for o in outputs[100:])  # never an outage of gnss_outage_s = 1 s
    # the belts say 5 m/s to a standing vehicle: every odometry sample after it is gated out (50 Hz),
    # and the slip (0.06 there, unobservable standing) is left as it was
    assert last.odometry_rejected >= 0.95 * (1000 - REALIGNED) / 2
    assert last.track_slip == pytest.approx(outputs[REALIGNED - 1].track_slip, abs=0.02)


def test_without_the_rule_the_estimate_runs_on_with_the_tracks(frame):
    # gnss_speed_realign_after_s = 0 turns it off: the estimator before the rule (docs/estimation.md)
    outputs, truth = _drive(frame, (6.0, 0.0), SensorModel(belts_hold_from_s=6.0), gnss_speed_realign_after_s=0.0)
    assert outputs[-1].speed_realignments == 0
    assert _speed_errors(outputs, truth)[700:].min() > 4.0  # it still believes the belts' ~4.7 m/s
    assert position_errors(outputs, truth)[800] > 5.0  # ~4.7 m/s × 2 s ahead by 8 s
    # fixes rejected from 6.2 s, the last accepted 6.1 s: degraded (and unhealthy) 1 s later, by 7.11 s
    unhealthy = [k for k, o in enumerate(outputs) if k > 100 and not o.healthy]
    assert unhealthy[0] == 711 and unhealthy == list(range(711, len(outputs)))


def test_slowed_to_half_the_belts_slip_is_re_estimated_and_odometry_fuses_again(frame):
    outputs, truth = _drive(frame, (6.0, 0.5), SensorModel(belts_hold_from_s=6.0))
    assert next(k for k, o in enumerate(outputs) if o.speed_realignments) == REALIGNED
    # belt 5 × (1 + tiny turn slip) m/s over ground 2.5 m/s: slip = 5 / 2.5 − 1 = 1.0
    assert outputs[900].track_slip == pytest.approx(1.0, abs=0.05)
    assert _speed_errors(outputs, truth)[REALIGNED:].max() < 0.15
    assert position_errors(outputs, truth)[REALIGNED + 10:].max() < 0.1
    # the belts agree with v (1 + slip) at once: no odometry sample is gated out after it
    assert outputs[-1].odometry_rejected == outputs[REALIGNED].odometry_rejected == 0
    assert all(o.healthy for o in outputs[100:])


def test_scattered_gnss_velocities_are_rejected_without_re_aligning(frame):
    # one second of the receiver's velocity ±3 m/s east alternately (multipath): every one rejected, and
    # their innovations spread 6 m/s apart, far beyond the 0.5 m/s that would mean the belts are slipping
    scatter = {round(6.0 + 0.1 * i, 1): (3.0 if i % 2 else -3.0, 0.0) for i in range(10)}
    outputs, truth = _drive(frame, None, SensorModel(gnss_velocity_offset=scatter))
    last = outputs[-1]
    assert last.gnss_velocity_rejected == 10 and last.speed_realignments == 0
    assert _speed_errors(outputs, truth)[500:].max() < 0.3  # odometry carries the speed through
    assert last.gnss_rejected == 0 and all(o.healthy for o in outputs[100:])
