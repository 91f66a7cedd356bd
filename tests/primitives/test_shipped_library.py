"""Checks over every primitive of the two shipped libraries (planning/primitives/data/*.npz)."""

import math

import numpy as np
import pytest

from lab.primitive_build.vehicle_models import make_model
from lab.primitive_build.verify import CvodesVerifier

T_S = 3.0  # duration of every primitive


def _idx(lib, name: str) -> int:
    return lib.behaviour_names.index(name)


def _bin(lib, speed_mps: float, curvature_per_m: float) -> tuple[int, int]:
    return (int(np.flatnonzero(np.isclose(lib.speed_bins_mps, speed_mps))[0]),
            int(np.flatnonzero(np.isclose(lib.curvature_bins_per_m, curvature_per_m))[0]))


def _entry(lib, behaviour: str, speed_mps: float, curvature_per_m: float) -> int:
    i_v, i_k = _bin(lib, speed_mps, curvature_per_m)
    return lib.index(i_v, i_k, _idx(lib, behaviour))


def test_size_bins_and_sampling(shipped):
    lib = shipped
    # ≥ 9 speed bins over 0 … 30 km/h × 5 curvature bins × ≥ 9 behaviours, all kept with the mask
    assert len(lib.speed_bins_mps) >= 9 and lib.speed_bins_mps[0] == 0.0
    assert lib.speed_bins_mps[-1] == pytest.approx(30 / 3.6)
    assert len(lib.curvature_bins_per_m) == 5 and len(lib.behaviour_names) >= 9
    assert lib.size == len(lib.speed_bins_mps) * 5 * len(lib.behaviour_names) >= 9 * 5 * 9
    assert lib.feasible.shape == (lib.size,) and lib.feasible.dtype == np.bool_
    np.testing.assert_allclose(lib.t_s, np.arange(31) * 0.1)  # 3 s at 0.1 s: 31 samples
    assert lib.states.shape == (lib.size, 31, 5) and lib.controls.shape == (lib.size, 30, 2)
    assert lib.states.dtype == np.float32
    # more than half of the entries are drivable; the rest are infeasible by construction (see the report)
    assert lib.feasible.sum() > lib.size / 2
    assert np.all(np.isnan(lib.states[~lib.feasible]))


def test_every_feasible_primitive_reintegrates_with_cvodes_within_1_cm_and_within_bounds(shipped):
    lib = shipped
    verifier = CvodesVerifier(make_model(lib.vehicle, lib.config), lib.config)
    worst = 0.0
    for p in np.flatnonzero(lib.feasible):
        check = verifier.verify(lib.states[p], lib.controls[p])
        assert check.ok, f"{lib.vehicle} primitive {p}: {check.reason}"
        worst = max(worst, check.max_position_error_m)
    assert worst < 0.01  # the 1 cm of issue #5 (measured: ~2e-6 m, float32 storage)


def test_bounds_by_hand(shipped):
    lib = shipped
    f = lib.feasible
    s, u = lib.states[f].astype(float), lib.controls[f].astype(float)
    v, k = s[..., 3], s[..., 4]
    tol = 1e-4
    assert v.min() >= -tol and v.max() <= 30 / 3.6 + tol  # 0 ≤ v ≤ 8.33 m/s
    assert np.max(np.abs(v * v * k)) <= 3.0 * (1 + tol)  # |v²κ| ≤ 3 m/s²
    assert np.max(np.abs(u[..., 0])) <= 1.5 + tol  # |a| ≤ 1.5 m/s²
    # jerk at every sample, junctions included (zero control before and after): |Δa| / 0.1 s ≤ 5 m/s³
    a = np.pad(u[..., 0], ((0, 0), (1, 1)))
    assert np.max(np.abs(np.diff(a, axis=1))) / 0.1 <= 5.0 * (1 + tol)
    if lib.vehicle == "tracked":
        b_eff = 2.0 / (2 * (1 - 0.1))  # B / (2 (1 − s)) = 1.111 m
        assert np.max(v * (1 + b_eff * np.abs(k))) <= 30 / 3.6 + tol  # outer track ≤ 8.33 m/s
    else:
        delta = np.arctan(2.8 * k)  # δ = atan(L κ)
        assert np.max(np.abs(delta)) <= 0.6 + tol
        assert np.max(np.abs(u[..., 1])) <= 0.5 + tol  # |δ̇| ≤ 0.5 rad/s


def test_start_at_origin_and_end_exactly_on_bins(shipped):
    lib = shipped
    f = np.flatnonzero(lib.feasible)
    s = lib.states[f]
    np.testing.assert_array_equal(s[:, 0, :3], 0.0)  # own start frame
    np.testing.assert_allclose(s[:, 0, 3], lib.speed_bins_mps[lib.start_bin[f, 0]], atol=1e-6)
    np.testing.assert_allclose(s[:, 0, 4], lib.curvature_bins_per_m[lib.start_bin[f, 1]], atol=1e-6)
    # smooth transition: the end state is a bin, so the next primitive starts exactly there
    np.testing.assert_allclose(s[:, -1, 3], lib.speed_bins_mps[lib.end_bin[f, 0]], atol=1e-5)
    np.testing.assert_allclose(s[:, -1, 4], lib.curvature_bins_per_m[lib.end_bin[f, 1]], atol=1e-5)


def test_behaviours_do_what_their_names_say(shipped):
    lib = shipped
    beh, f, s = lib.behaviour, lib.feasible, lib.states
    moving = f & (lib.start_bin[:, 0] > 0)
    straight = lib.curvature_bins_per_m[lib.start_bin[:, 1]] == 0.0
    acc = f & (beh == _idx(lib, "accelerate"))
    assert acc.any() and np.all(s[acc, -1, 3] > s[acc, 0, 3] + 0.9)  # one bin up: ≥ 1 m/s faster
    dec = f & (beh == _idx(lib, "decelerate"))
    assert dec.any() and np.all(s[dec, -1, 3] < s[dec, 0, 3] - 0.9)
    stop = f & (beh == _idx(lib, "stop"))
    assert stop.any() and np.all(np.abs(s[stop, -1, 3]) < 1e-5)  # stop ends at v = 0
    for name, sign in (("turn_left", 1), ("turn_left_sharp", 1), ("turn_right", -1), ("turn_right_sharp", -1)):
        sel = moving & straight & (beh == _idx(lib, name))
        assert sel.any() and np.all(sign * s[sel, -1, 2] > 0), name  # left: θ > 0 at the end, right: θ < 0
        assert np.all(sign * s[sel, -1, 4] > 0), name
    for name, sign in (("shift_left", 1), ("shift_right", -1)):
        sel = moving & straight & (beh == _idx(lib, name))
        assert sel.any(), name
        # displaced 1 m to its side, heading back to θ = 0, still straight
        np.testing.assert_allclose(s[sel, -1, 1], sign * 1.0, atol=1e-4)
        np.testing.assert_allclose(s[sel, -1, 2], 0.0, atol=1e-5)
        np.testing.assert_allclose(s[sel, -1, 4], 0.0, atol=1e-5)


def test_keep_is_the_constant_arc(shipped):
    lib = shipped
    p = _entry(lib, "keep", 4.0, 0.04)
    assert lib.feasible[p]
    # s = v T = 12 m, θ = κ s = 0.48 rad, x = sin θ / κ = 11.5408 m, y = (1 − cos θ) / κ = 2.8260 m
    theta = 0.04 * 12.0
    np.testing.assert_allclose(lib.states[p, -1, :3], [math.sin(theta) / 0.04, (1 - math.cos(theta)) / 0.04, theta],
                               atol=1e-4)
    np.testing.assert_allclose(lib.controls[p], 0.0, atol=1e-6)  # zero controls: zero cost


def test_stopping_distance_limit_by_hand(shipped):
    lib = shipped
    # with |a| ≤ 1.5 m/s² and a jump ≤ j Δt = 0.5 m/s² per sample (0 before and after the primitive) the
    # most speed 30 samples can shed is 0.1 s · (0.5 + 1.0 + 26 · 1.5 + 1.0 + 0.5) = 4.2 m/s:
    # stop from 4 m/s is feasible, from 5 m/s (and from 30 km/h) it is not.
    assert lib.feasible[_entry(lib, "stop", 4.0, 0.0)]
    assert not lib.feasible[_entry(lib, "stop", 5.0, 0.0)]
    assert not lib.feasible[_entry(lib, "stop", 30 / 3.6, 0.0)]
    # nothing accelerates beyond the top bin
    assert not lib.feasible[_entry(lib, "accelerate", 30 / 3.6, 0.0)]
    # tracked: no curve at top speed, the outer track would run 8.333 · (1 + 0.04 · 1.111) = 8.70 > 8.33 m/s;
    # wheeled: v²κ = 69.4 · 0.04 = 2.78 ≤ 3 m/s², δ = atan(2.8 · 0.04) = 0.11 rad ≤ 0.6: it may curve
    assert lib.feasible[_entry(lib, "keep", 30 / 3.6, 0.04)] == (lib.vehicle == "wheeled")


def test_for_bin(shipped):
    lib = shipped
    i_v, i_k = _bin(lib, 3.0, 0.0)
    idx = lib.for_bin(i_v, i_k)
    first = (i_v * 5 + i_k) * len(lib.behaviour_names)  # p = (speed · n_κ + κ) · n_behaviour + behaviour
    assert np.all((idx >= first) & (idx < first + len(lib.behaviour_names)))
    np.testing.assert_array_equal(idx, first + np.flatnonzero(lib.feasible[first:first + len(lib.behaviour_names)]))
    assert np.all(lib.start_bin[idx] == (i_v, i_k)) and np.all(lib.feasible[idx])
    with pytest.raises(IndexError, match="outside"):
        lib.for_bin(len(lib.speed_bins_mps), 0)
