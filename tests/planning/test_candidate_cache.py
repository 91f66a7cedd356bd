"""The prepared-cluster cache: every bin prepared at start-up, so a plan never builds one."""

from __future__ import annotations

import numpy as np
import pytest

from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.candidate_cache import PreparedClusterCache
from planning.clusters import BehaviourClusters, ClusterConfig
from planning.primitives.library import PrimitiveLibrary, default_library_path


@pytest.fixture(scope="module")
def clusters():
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    c = BehaviourClusters(lib, ClusterConfig(start_step_s=0.1, include_start_point=True))
    c.warm_up()
    return c


def _bins_with_segments(clusters) -> list[tuple[int, int]]:
    lib = clusters.library
    return [(si, ci) for si in range(len(lib.speed_bins_mps)) for ci in range(len(lib.curvature_bins_per_m))
            if len(clusters.segments(si, ci).states)]


def test_warm_up_prepares_every_bin_once_and_planning_steps_build_none(clusters):
    cache = PreparedClusterCache(clusters, GridGeometry.from_config(GridConfig()))
    cache.warm_up()
    bins = _bins_with_segments(clusters)
    # The shipped tracked library: 9 speed × 5 curvature = 45 bins, each prepared exactly once; 8 of them
    # (the fast, tight turns) hold no feasible primitive and are empty sets.
    assert len(bins) == 37 and cache.bin_builds == 45
    speeds, curvatures = clusters.library.speed_bins_mps, clusters.library.curvature_bins_per_m
    rng = np.random.default_rng(5)
    for _ in range(200):  # 200 random start states across the whole library: nothing is built any more
        bin_, rows, prepared = cache.for_state(rng.uniform(speeds[0], speeds[-1]),
                                               rng.uniform(curvatures[0], curvatures[-1]))
        assert len(prepared) == len(rows)
    assert cache.bin_builds == 45
    # Its memory is reported: every prepared bin holds at least its coordinates, 5 × n × 61 float64.
    n_segments = sum(len(clusters.segments(*b).states) for b in bins)
    assert cache.prepared_bytes >= 5 * n_segments * 61 * 8


def test_a_bounded_cache_evicts_and_refuses_a_warm_up_it_cannot_hold(clusters):
    geometry = GridGeometry.from_config(GridConfig())
    small = PreparedClusterCache(clusters, geometry, bins_kept=2)
    with pytest.raises(ValueError, match="the library has 45 bins, but bins_kept = 2"):
        small.warm_up()
    speeds, curvatures = clusters.library.speed_bins_mps, clusters.library.curvature_bins_per_m
    small = PreparedClusterCache(clusters, geometry, bins_kept=2)
    for si in (0, 1, 2, 0):  # speeds 0, 1, 2, then 0 again: evicted after the third -> built again
        small.for_state(float(speeds[si]), float(curvatures[2]))
    assert small.bin_builds == 4
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="bins_kept must be an integer ≥ 1 or None"):
            PreparedClusterCache(clusters, geometry, bins_kept=bad)
