"""Accuracy and robustness on the synthetic drive: steady state, a GNSS outage, GNSS jumps, re-initialisation.

Figures (seed 0, default config): steady-state position error RMS ≈ 0.019 m, max ≈ 0.05 m (GNSS noise
0.02 m); after a 5 s outage during a turn the dead-reckoned error is ≈ 0.70 m with a reported
position_std of ≈ 0.40 m, so the first fix after the outage passes the gate (NIS ≈ 2.7).
"""

import numpy as np
import pytest

from tests.estimation.conftest import drive
from tests.estimation.synthetic_drive import position_errors

SETTLED = 500  # cycles (5 s): initialised at t = 0, converged well before the vehicle moves fast


def test_steady_state_position_error(nominal, truth):
    outputs, _ = nominal
    e = position_errors(outputs, truth)[SETTLED:]
    rms, worst = float(np.sqrt(np.mean(e ** 2))), float(e.max())
    print(f"steady state: position error RMS {rms:.4f} m, max {worst:.4f} m")
    # RTK noise is 0.02 m 1σ per axis (0.028 m horizontal RMS); filtering must not make it worse
    assert rms < 0.03
    assert worst < 0.10
    assert all(o.healthy and not o.degraded for o in outputs[SETTLED:])


def test_steady_state_heading_speed_and_consistency(nominal, truth):
    outputs, _ = nominal
    o = outputs[SETTLED:]
    yaw_error = np.array([(x.yaw_rad - t + np.pi) % (2 * np.pi) - np.pi for x, t in zip(o, truth.yaw_rad[SETTLED:])])
    speed_error = np.array([x.speed_mps for x in o]) - truth.speed_mps[SETTLED:]
    assert np.max(np.abs(yaw_error)) < 0.005  # INS yaw noise 0.002 rad: within 2.5σ of one raw sample
    assert np.sqrt(np.mean(speed_error ** 2)) < 0.06  # 3 % slip at 5 m/s would be 0.15 m/s uncorrected
    last = outputs[-1]
    # 10 Hz for 60 s = 600 fixes (t = 0 … 59.9; the one at 59.9 is delivered at 59.91 < 60.0), none gated out
    assert last.gnss_accepted == 600 and last.gnss_rejected == 0
    assert last.gnss_velocity_rejected == 0 and last.speed_realignments == 0  # the 3 % turn slip is tracked
    nis = [x.last_gnss_nis for x in outputs[SETTLED::10]]
    assert 1.0 < np.mean(nis) < 3.0  # χ²(2) has mean 2: the covariance is neither over- nor under-confident
    # the speed and velocity agree: v_world = speed · (cos yaw, sin yaw)
    assert last.velocity_xy_mps == pytest.approx([last.speed_mps * np.cos(last.yaw_rad),
                                                  last.speed_mps * np.sin(last.yaw_rad)])


def test_five_second_outage_dead_reckons_and_flags_degraded(frame, truth):
    # no fix for t ∈ [10, 15) s, entering the first turn (the hardest case: the slip changes unobserved)
    outputs, _ = drive(frame, truth, gnss_outage_s=(10.0, 15.0))
    e = position_errors(outputs, truth)
    end = 1500  # cycle of t = 15.00 s: the first fix after the outage is stamped here, delivered at 15.01
    print(f"outage: error at its end {e[end]:.3f} m, reported std {outputs[end].position_std_m:.3f} m")
    assert e[end] < 1.0
    assert outputs[end].position_std_m > e[end] / 3.0  # the covariance covers the error (< 3σ)
    # last accepted fix stamped 9.9 s; degraded when now − 9.9 s > 1.0 s: from the cycle at 10.91 s
    assert not outputs[1090].degraded and outputs[1090].healthy
    assert all(o.degraded and not o.healthy for o in outputs[1091:1501])
    # the first fix after the outage (stamp 15.00 s, delivered at 15.01 s) is accepted and clears the flag
    assert not outputs[1501].degraded and outputs[1501].gnss_rejected == 0
    assert e[1501] < 0.1 and e[1600] < 0.05


def test_single_twenty_metre_jump_is_rejected(frame, truth, nominal):
    outputs, _ = drive(frame, truth, gnss_offset={20.0: (20.0, 0.0)})
    reference, _ = nominal
    assert outputs[-1].gnss_rejected == 1 and outputs[-1].gnss_accepted == 599  # 600 fixes − the jump
    assert outputs[2001].last_gnss_nis > 1e4  # (20 m / ~0.03 m)² ≈ 4e5 ≫ gate 13.8
    moved = max(np.hypot(a.x_m - b.x_m, a.y_m - b.y_m) for a, b in zip(outputs[1990:2200], reference[1990:2200]))
    assert moved < 0.2
    assert position_errors(outputs, truth)[1990:2200].max() < 0.2


def test_one_second_of_jumped_fixes_is_rejected_without_reinitialising(frame, truth):
    jump = {round(40.0 + 0.1 * i, 1): (20.0, 0.0) for i in range(10)}  # fixes at 40.0 … 40.9 s
    outputs, _ = drive(frame, truth, gnss_offset=jump)
    last = outputs[-1]
    assert last.gnss_rejected == 10 and last.gnss_reinitialisations == 0
    assert position_errors(outputs, truth)[3990:4300].max() < 0.2
    # last accepted fix 39.9 s, next 41.0 s (delivered 41.01 s): degraded while now − 39.9 s > 1.0 s,
    # i.e. the cycles 40.91 … 41.00 s (indices 4091 … 4100), and only those
    degraded = [k for k in range(3990, 4300) if outputs[k].degraded]
    assert degraded == list(range(4091, 4101))


def test_persistent_consistent_offset_reinitialises_from_gnss(frame, truth):
    # From 20 s on the receiver (truly) reports 20 m east, 5 m north of the truth: the "vehicle moved" case.
    shift = {round(20.0 + 0.1 * i, 1): (20.0, 5.0) for i in range(400)}
    outputs, _ = drive(frame, truth, gnss_offset=shift)
    last = outputs[-1]
    # rejections from 20.0 s; at the fix of 23.0 s the streak has lasted 3.0 s ≥ gnss_reinit_after_s:
    # 31 fixes (20.0 … 23.0) are rejected, the 31st re-initialises, the rest are accepted
    assert last.gnss_reinitialisations == 1 and last.gnss_rejected == 31
    shifted_error = np.hypot(np.array([o.x_m for o in outputs]) - (truth.x_m + 20.0),
                             np.array([o.y_m for o in outputs]) - (truth.y_m + 5.0))
    assert shifted_error[2400:].max() < 0.1  # follows the fixes after the re-initialisation



def test_a_small_consistent_offset_is_the_estimates_drift_and_reinitialises_before_degrading(frame, truth):
    # From 20 s the fixes sit 0.9 m east of where the filter had the vehicle (as after a track slipped on
    # rough ground: the odometry dead-reckoned it ahead). If the gate rejects them, they are within
    # gnss_drift_reinit_m = 1.5 m of the estimate and agree: the drift rule re-initialises after 0.5 s —
    # before gnss_outage_s = 1.0 s would mark the estimator degraded (and the gate stop the vehicle).
    shift = {round(20.0 + 0.1 * i, 1): (0.9, 0.0) for i in range(400)}
    outputs, _ = drive(frame, truth, gnss_offset=shift)
    last = outputs[-1]
    # rejected 20.0 … 20.5 s (6 fixes); at 20.5 s the streak has lasted 0.5 s: the 6th re-initialises
    assert last.gnss_reinitialisations == 1 and last.gnss_rejected == 6
    assert not any(o.degraded for o in outputs[2000:])  # never an outage of 1 s
    shifted_error = np.hypot(np.array([o.x_m for o in outputs]) - (truth.x_m + 0.9),
                             np.array([o.y_m for o in outputs]) - truth.y_m)
    assert shifted_error[2200:].max() < 0.1  # on the fixes from 22 s
