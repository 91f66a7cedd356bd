"""The estimator from NMEA alone (no INS, IMU or odometry): what it waits for, initialisation from the
course over ground once moving or from a dual-antenna heading at once, outages, and a position jump the
χ² gate rejects. Streams: the synthetic drive measured by the simulator's GNSS (seed 0: 0.02 m RTK noise,
0.03 m/s velocity noise) and written as NMEA."""

import math

import numpy as np
import pytest

from sim_bridge.sim_config import GnssConfig, GnssJump, GnssOutage
from tests.gnss.nmea_drive import nmea_stream, run_nmea

TICKS_PER_S = 100


def error_m(out, truth, k):
    return float(np.hypot(out.x_m - truth.x_m[k], out.y_m - truth.y_m[k]))


def test_waits_for_a_fix_then_for_speed_and_starts_from_the_course(frame, truth):
    outputs, _ = run_nmea(truth, frame, nmea_stream(truth, frame))
    assert outputs[0].waiting_for == ("waiting for: GNSS fix with ≥ 4 satellites (none received); "
                                      "heading (HDT/THS or course over ground above 1.0 m/s)")
    # standing (0 … 1 s) the fixes are good, the heading is missing: the ground speed is the 0.03 m/s noise
    standing = outputs[50]
    assert not standing.initialised and not standing.healthy
    assert standing.waiting_for.startswith("waiting for: heading (HDT/THS or course over ground above 1.0 m/s; "
                                           "ground speed 0.0")
    first = next(k for k, o in enumerate(outputs) if o.initialised)
    # speed 1.25 (t − 1) m/s reaches 1.0 m/s at 1.8 s; the fix of 1.8 s (noise 0.03 m/s) reads 1.0025 m/s and
    # ends its epoch 20 ms later (epoch_gap_s): tick 182. The one before, of 1.7 s, read 0.83 m/s.
    assert first == 182
    assert outputs[181].waiting_for == ("waiting for: heading (HDT/THS or course over ground above 1.0 m/s; "
                                        "ground speed 0.83 m/s)")
    o = outputs[first]
    assert o.initialised_from == "course_over_ground" and o.waiting_for == ""
    assert o.yaw_rad == pytest.approx(0.3, abs=0.03 / 1.0 * 3)  # COG 1σ ≈ 0.03 m/s / 1 m/s: within 3σ
    assert o.speed_mps == pytest.approx(1.0025, abs=1e-3)  # the fix's ground speed along the course
    # then at 5 m/s the ground velocity holds the yaw within 0.01 rad, the position within 0.15 m (the
    # estimate has no roll: the 1.6 m mast leans up to 1.6 · 0.05 = 0.08 m sideways)
    assert all(error_m(outputs[k], truth, k) < 0.15 for k in range(first, len(outputs)))
    assert outputs[-1].yaw_rad == pytest.approx(0.3, abs=0.01)
    assert outputs[-1].healthy and outputs[-1].stale_sensors == () and outputs[-1].gnss_rejected == 0


def test_a_dual_antenna_heading_starts_it_standing(frame, truth):
    outputs, decoder = run_nmea(truth, frame, nmea_stream(truth, frame, heading=True))
    # 81 epochs (0 … 8 s); the last one's fix is still pending when the drive ends at 8.0 s, its HDT is not
    assert decoder.stats.headings == 81 and decoder.stats.fixes == 80
    o = outputs[2]  # the fix of 0 s ends its epoch at 20 ms; the HDT of that burst was taken at once
    assert o.initialised and not outputs[1].initialised and o.initialised_from == "gnss_heading"
    # HDT written to 0.001° (1.7e-5 rad), turned by the convergence at the frame origin (the fix's own cell
    # differs by 3.5e-6 rad)
    assert o.yaw_rad == pytest.approx(0.3, abs=1e-4)
    assert outputs[-1].heading_rejected == 0 and outputs[-1].yaw_rad == pytest.approx(0.3, abs=2e-3)


def test_attitude_only_keeps_waiting_for_the_ins(frame, truth):
    outputs, _ = run_nmea(truth, frame, nmea_stream(truth, frame), initial_heading_sources=("attitude",))
    assert not any(o.initialised for o in outputs)
    assert outputs[-1].waiting_for == "waiting for: heading (INS attitude)"


def test_outage_degrades_and_the_next_fix_is_accepted(frame, truth):
    gnss = GnssConfig(outages=[GnssOutage(start_s=5.0, duration_s=1.5)])  # epochs 5.0 … 6.4 s: 15 without a fix
    outputs, decoder = run_nmea(truth, frame, nmea_stream(truth, frame, gnss))
    assert outputs[-1].gnss_no_fix == 15 and decoder.stats.fixes == 80  # a no-fix GGA is still an epoch (the
    # 81st, of 8.0 s, is pending at the end)
    # the last accepted fix is that of 4.9 s: degraded once more than gnss_outage_s = 1 s has passed
    assert not outputs[590].degraded and outputs[591].degraded and not outputs[591].healthy
    # 1.6 s of dead reckoning at 5 m/s; the fix of 6.5 s (tick 652 once its epoch ends) passes the gate
    assert outputs[652].degraded is False and outputs[652].gnss_rejected == 0
    assert outputs[-1].healthy and error_m(outputs[-1], truth, len(outputs) - 1) < 0.1


def test_position_jump_is_gated_out(frame, truth):
    gnss = GnssConfig(jumps=[GnssJump(start_s=3.0, duration_s=0.5, east_m=5.0)])  # epochs 3.0 … 3.4 s
    outputs, _ = run_nmea(truth, frame, nmea_stream(truth, frame, gnss))
    o = outputs[-1]
    # 5 fixes 5 m east: NIS ≈ 5² / (0.02² + P) ≫ chi2.ppf(0.999, 2) = 13.8, all five rejected; too short
    # for a re-initialisation (3 s) and too far for the drift rule (1.5 m)
    assert o.gnss_rejected == 5 and o.gnss_reinitialisations == 0
    assert max(error_m(outputs[k], truth, k) for k in range(300, 360)) < 0.15
    assert outputs[-1].healthy and math.isfinite(outputs[-1].last_gnss_nis)
