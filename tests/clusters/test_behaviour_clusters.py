"""Γ(S_i) (§4.3.2): the junction, exact durations, start pose, the third primitive, dedup, m cap, determinism."""

from dataclasses import replace

import numpy as np
import pytest

from planning.clusters import BehaviourClusters, ClusterConfig, ClusterInputError, nearest_bin
from planning.clusters.arc_library import arc_library
from planning.clusters.diverse_subset import farthest_point_order
from planning.clusters.se2 import place_at

LIB = arc_library()  # speeds 0, 2, 4, 6, 8 m/s × curvatures −0.1 … 0.1 /m; 5 moves; 3 s at 0.1 s (31 samples)
CENTRE = (2, 2)  # 4 m/s, straight


def test_first_primitive_then_the_second_placed_on_its_end():
    c = BehaviourClusters(LIB).for_bin(*CENTRE)
    k = int(np.flatnonzero((c.start_offset_s == 0.0) & (c.primitives[:, 0] != c.primitives[:, 1]))[0])
    p, q, third = c.primitives[k]
    assert third == -1  # t0 = 0: two 3 s primitives cover 6 s exactly
    # points t = 0.1 … 3.0 are p's samples 1 … 30; t = 3.1 … 6.0 are q's samples 1 … 30 placed at p's end pose
    np.testing.assert_allclose(c.x_m[k, :30], LIB.states[p, 1:, 0], atol=1e-12)
    placed = place_at(LIB.states[q, 1:], LIB.states[p, -1, :3])
    np.testing.assert_allclose(np.stack([c.x_m[k, 30:], c.y_m[k, 30:], c.theta_rad[k, 30:]], -1), placed[:, :3],
                               atol=1e-12)


def test_the_junction_is_continuous():
    c = BehaviourClusters(LIB).for_bin(*CENTRE)
    dt = 0.1
    # between samples the vehicle moves ≈ v · dt and turns ≈ v κ dt (≤ 8 m/s · 0.1 s = 0.8 m, 8 · 0.1 · 0.1 = 0.08 rad);
    # a jump at a junction (3 s: sample 29 → 30) would break both — compare each step with its neighbours.
    step = np.hypot(np.diff(c.x_m, axis=1), np.diff(c.y_m, axis=1))
    mean_v = 0.5 * (c.speed_mps[:, 1:] + c.speed_mps[:, :-1])
    assert np.max(np.abs(step - mean_v * dt)) < 0.01  # trapezoid-integrated arcs: within 1 cm everywhere
    turn = np.diff(c.theta_rad, axis=1)
    mean_rate = 0.5 * (c.speed_mps[:, 1:] * c.curvature_per_m[:, 1:] + c.speed_mps[:, :-1] * c.curvature_per_m[:, :-1])
    assert np.max(np.abs(turn - mean_rate * dt)) < 1e-3
    assert np.max(np.abs(np.diff(c.speed_mps, axis=1))) < 0.2  # speed changes ≤ 2 m/s over 3 s, smoothly: no jump


def test_every_segment_lasts_exactly_the_horizon_and_starts_at_the_start_pose():
    c = BehaviourClusters(LIB).for_bin(*CENTRE)
    assert c.points == 60
    np.testing.assert_allclose(c.t_s[:, 0], 0.1)
    np.testing.assert_allclose(c.t_s[:, -1], 6.0)  # 60 points at 0.1 s: t = 0.1 … 6.0
    with_start = BehaviourClusters(LIB, ClusterConfig(include_start_point=True))
    pose = (10.0, -5.0, np.pi / 2)
    s = with_start.for_bin(*CENTRE, start_pose=pose)
    assert s.points == 61
    np.testing.assert_allclose(s.t_s[:, 0], 0.0)
    np.testing.assert_allclose(np.stack([s.x_m[:, 0], s.y_m[:, 0], s.theta_rad[:, 0]], -1), np.tile(pose, (len(s), 1)),
                               atol=1e-12)
    # the same candidates as at the origin, rotated by +90° and moved: (x, y) -> (10 − y, −5 + x)
    o = with_start.for_bin(*CENTRE)
    np.testing.assert_allclose(s.x_m, 10.0 - o.y_m, atol=1e-9)
    np.testing.assert_allclose(s.y_m, -5.0 + o.x_m, atol=1e-9)


def test_later_starts_need_and_get_a_holding_third_primitive():
    c = BehaviourClusters(LIB).for_bin(*CENTRE)
    late = c.start_offset_s > 0
    np.testing.assert_allclose(sorted(set(c.start_offset_s)), [0.0, 0.5, 1.0, 1.5, 2.0, 2.5])  # t0 within p's 3 s
    third = c.primitives[late, 2]
    assert np.all(third >= 0)
    assert set(LIB.behaviour[third]) == {"keep"}  # the holding primitive of each end bin
    np.testing.assert_array_equal(LIB.start_bin[third], LIB.end_bin[c.primitives[late, 1]])
    none = BehaviourClusters(LIB, ClusterConfig(extension="none")).for_bin(*CENTRE)
    assert set(none.start_offset_s) == {0.0} and np.all(none.primitives[:, 2] == -1)


def test_exact_duplicates_are_removed():
    # The centre bin: 5 first × 5 second primitives = 25 pairs, × 6 starts = 150 segments. keep+keep from any start is
    # the same straight 4 m/s line: 6 segments, 1 kept. Duplicating a primitive in the library adds only copies.
    bc = BehaviourClusters(LIB, ClusterConfig(dedup_tolerance_m=0.0))
    segs = bc.segments(*CENTRE)
    assert segs.generated == 150
    p = int(LIB.for_bin(*CENTRE)[0])
    doubled = replace(LIB, **{f: np.concatenate([getattr(LIB, f), getattr(LIB, f)[p:p + 1]]) for f in
                              ("states", "start_bin", "end_bin", "behaviour", "feasible")})
    bd = BehaviourClusters(doubled, ClusterConfig(dedup_tolerance_m=0.0))
    assert bd.segments(*CENTRE).generated > segs.generated
    assert len(bd.segments(*CENTRE).states) == len(segs.states)  # every extra segment was an exact copy
    np.testing.assert_array_equal(farthest_point_order(np.array([[[0.0, 0.0]], [[0.0, 0.0]], [[1.0, 0.0]]]), 0.0),
                                  [0, 2])  # [A, A, B] -> A, B


def test_near_duplicate_tolerance():
    # points (0, 0), (0.03, 0), (1, 0): with 5 cm tolerance the second is a near-duplicate of the first
    f = np.array([[[0.0, 0.0]], [[0.03, 0.0]], [[1.0, 0.0]]])
    np.testing.assert_array_equal(farthest_point_order(f, 0.05), [0, 2])
    np.testing.assert_array_equal(farthest_point_order(f, 0.01), [0, 2, 1])


def test_the_cap_is_respected_deterministically_and_keeps_a_spread():
    full = BehaviourClusters(LIB).for_bin(*CENTRE)
    capped = BehaviourClusters(LIB, ClusterConfig(max_candidates=10)).for_bin(*CENTRE)
    again = BehaviourClusters(LIB, ClusterConfig(max_candidates=10)).for_bin(*CENTRE)
    assert len(capped) == 10 < len(full)
    np.testing.assert_array_equal(capped.x_m, again.x_m)
    np.testing.assert_array_equal(capped.primitives, again.primitives)
    # the ten are candidates of the full set
    full_rows = {tuple(np.round(r, 9)) for r in np.concatenate([full.x_m, full.y_m], axis=1)}
    assert all(tuple(np.round(r, 9)) in full_rows for r in np.concatenate([capped.x_m, capped.y_m], axis=1))
    # farthest-point order: the hard left and right turns (end y of ± tens of metres) are among the first ten
    assert capped.y_m[:, -1].max() > 0.8 * full.y_m[:, -1].max()
    assert capped.y_m[:, -1].min() < 0.8 * full.y_m[:, -1].min()


def test_the_start_state_filter():
    bc = BehaviourClusters(LIB)  # tolerance 0.5 bins: 1 m/s, 0.025 /m
    c = bc.for_state(4.6, 0.01)
    assert c.bin == (2, 2)
    v0 = c.speed_mps[:, 0] - (c.speed_mps[:, 1] - c.speed_mps[:, 0])  # first point is t = 0.1: extrapolate to t = 0
    ok = (np.abs(v0 - 4.6) <= 1.0 + 0.05) | (c.start_offset_s == 0)
    assert ok.all()
    assert len(c) < len(bc.for_bin(2, 2))  # mid-primitive starts at other speeds were dropped
    assert nearest_bin(LIB.speed_bins_mps, LIB.curvature_bins_per_m, 100.0, -3.0) == (4, 0)
    with pytest.raises(ClusterInputError, match="finite"):
        bc.for_state(np.nan, 0.0)


def test_bad_configuration_and_library_are_named():
    with pytest.raises(ClusterInputError, match="start_step_s"):
        BehaviourClusters(LIB, ClusterConfig(start_step_s=0.15))
    with pytest.raises(ClusterInputError, match="dt_s"):
        BehaviourClusters(LIB, ClusterConfig(dt_s=0.2))
    with pytest.raises(ClusterInputError, match="outside"):
        BehaviourClusters(LIB).for_bin(7, 0)
    with pytest.raises(ClusterInputError, match="start pose"):
        BehaviourClusters(LIB).for_bin(*CENTRE, start_pose=(0.0, np.inf, 0.0))


def test_a_bin_whose_successors_are_missing_is_counted_not_hidden():
    # Only "accelerate" primitives: from the top speed bin (8 m/s) none exists; from 6 m/s the successor bin (8 m/s)
    # has none, so 6 m/s primitives have no continuation: counted, and no segment.
    lib = arc_library(moves={"accelerate": (1, 0)})
    segs = BehaviourClusters(lib).segments(3, 2)
    assert segs.no_continuation == 1 and len(segs.states) == 0
    assert len(BehaviourClusters(lib).for_bin(3, 2)) == 0
