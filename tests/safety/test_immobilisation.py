"""The immobilisation monitor: tracks driving, the vehicle not moving, for ``after_s`` without a break.

Defaults: after 3.0 s; a drive is a forward (mean) or turning (half-difference) track speed ≥ 0.3 m/s; not
achieved at ≤ 20 % of it (forward: or ≤ 0.1 m/s); gauge 2 m, so tracks at ∓0.5 m/s turn at 0.5 rad/s."""

from __future__ import annotations

import math

import pytest

from vehicle.safety.immobilisation import ImmobilisationConfig, ImmobilisationMonitor

CYCLE_NS = 10_000_000


def _run(monitor, seconds, left, right, ground, yaw_rate, start_ns=0):
    """Step every 10 ms for ``seconds``; (the last status, the time of the first immobilised cycle or None)."""
    first = None
    status = None
    for k in range(int(round(seconds / 0.01))):
        now = start_ns + k * CYCLE_NS
        status = monitor.step(left, right, ground, yaw_rate, now)
        if status.immobilised and first is None:
            first = now
    return status, first


def test_tracks_driving_a_standing_vehicle_are_immobilised_after_3_s():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    # tracks 1.5 m/s, GNSS 0.02 m/s (≤ max(0.2 · 1.5, 0.1) = 0.3): not achieved from t = 0; immobilised at
    # the first cycle 3.0 s after it, t = 3.00 s (cycle 300), and not before
    status, first = _run(m, 4.0, 1.5, 1.5, 0.02, 0.0)
    assert first == 3_000_000_000
    assert status.immobilised and m.immobilisations == 1  # one run, counted once
    assert status.detail.startswith("tracks at 1.50 / 1.50 m/s for 4.0 s, the vehicle moving 0.02 m/s")


def test_a_slipping_vehicle_that_still_moves_is_not_immobilised():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    # 50 % slip: tracks 2.0 m/s, ground 1.0 m/s > 0.2 · 2.0 = 0.4 → achieved
    status, first = _run(m, 10.0, 2.0, 2.0, 1.0, 0.0)
    assert first is None and not status.immobilised and status.detail == ""
    # 85 % slip at a crawl: tracks 2.0, ground 0.3 ≤ 0.4 → not achieved: immobilised after 3 s
    status, first = _run(m, 3.5, 2.0, 2.0, 0.3, 0.0, start_ns=20_000_000_000)
    assert first == 23_000_000_000


def test_a_break_in_the_run_starts_it_again():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    _, first = _run(m, 2.0, 1.5, 1.5, 0.0, 0.0)  # 2 s standing …
    assert first is None
    m.step(1.5, 1.5, 0.5, 0.0, 2_000_000_000)  # … one cycle moving at 0.5 > 0.3 …
    _, first = _run(m, 2.9, 1.5, 1.5, 0.0, 0.0, start_ns=2_010_000_000)  # … 2.9 s standing: 2.9 < 3.0
    assert first is None
    _, first = _run(m, 1.0, 1.5, 1.5, 0.0, 0.0, start_ns=4_910_000_000)
    assert first == 2_010_000_000 + 3_000_000_000  # 3.0 s after the run's first cycle


def test_slow_tracks_and_standing_still_are_no_drive():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    # 0.25 m/s forward, half difference 0: below 0.3 — a creep, no judgement
    assert _run(m, 5.0, 0.25, 0.25, 0.0, 0.0)[1] is None
    assert _run(m, 5.0, 0.0, 0.0, 0.0, 0.0)[1] is None
    # the GNSS floor: tracks 0.4 m/s, ground 0.09 m/s ≤ max(0.08, 0.1) → not achieved
    assert _run(m, 3.5, 0.4, 0.4, 0.09, 0.0, start_ns=10_000_000_000)[1] == 13_000_000_000  # 3.0 s on


def test_a_turn_on_the_spot_is_judged_by_the_yaw_rate():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    # tracks ∓0.5 m/s: forward 0 (no drive), turning 0.5 ≥ 0.3 → ω_t = 2 · 0.5 / 2 = 0.5 rad/s
    # turning at 0.3 rad/s > 0.2 · 0.5 = 0.1: achieved, although the ground speed is 0
    assert _run(m, 10.0, -0.5, 0.5, 0.0, 0.3)[1] is None
    # turning at 0.05 ≤ 0.1: the pivot is stuck
    assert _run(m, 3.5, -0.5, 0.5, 0.0, 0.05, start_ns=20_000_000_000)[1] == 23_000_000_000
    # driving forward and turning: both components must fail. Forward 1.0 achieved (ground 0.8) while the
    # turn (0.4 → ω_t 0.4) is not (yaw 0): no immobilisation
    m2 = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    assert _run(m2, 10.0, 0.6, 1.4, 0.8, 0.0)[1] is None


def test_what_cannot_be_seen_never_stops_the_vehicle():
    m = ImmobilisationMonitor(ImmobilisationConfig(), 2.0)
    # GNSS velocity stale (None) for a forward drive: no judgement, however long
    assert _run(m, 10.0, 1.5, 1.5, None, 0.0)[1] is None
    # no yaw rate for a turn on the spot
    assert _run(m, 10.0, -0.5, 0.5, 0.0, None)[1] is None
    # non-finite or non-number inputs: no judgement, no exception
    for bad in (math.nan, math.inf, "1.5", None, True):
        assert not m.step(bad, 1.5, 0.0, 0.0, 0).immobilised
        assert not m.step(1.5, 1.5, bad, 0.0, 0).immobilised


def test_bad_configuration_is_refused_with_the_field_named():
    from pydantic import ValidationError

    with pytest.raises(ValueError, match="track_gauge_m must be a positive number, got 0"):
        ImmobilisationMonitor(ImmobilisationConfig(), 0)
    with pytest.raises(ValidationError, match="after_s"):
        ImmobilisationConfig(after_s=0.1)
    with pytest.raises(ValidationError, match="max_motion_fraction"):
        ImmobilisationConfig(max_motion_fraction=1.0)
