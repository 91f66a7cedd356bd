"""Prepared behaviour clusters per bin, so a planning step costs only what depends on the map and route.

A bin's segments are fixed arrays in the map frame (planning/clusters), so their geometry-only cost
terms are prepared once per bin (planning/costs/prepared_candidates.py) and kept for the
``bins_kept`` most recently used bins (a bin holds up to ~2,500 segments × 61 points; all 45 bins of
the tracked library would take ~1 GB). The rows of one step (``BehaviourClusters.rows_for_state``)
change only when the start state crosses a segment's tolerance, so the last selection is reused while
it stays the same.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np


from perception.grid_geometry import GridGeometry
from planning.clusters import BehaviourClusters
from planning.costs import CostConfig
from planning.costs.prepared_candidates import PreparedCandidates


class PreparedClusterCache:
    def __init__(self, clusters: BehaviourClusters, geometry: GridGeometry, config: CostConfig = CostConfig(),
                 bins_kept: int = 8, track_gauge_m: float = 2.0):
        if bins_kept < 1:
            raise ValueError(f"bins_kept must be ≥ 1, got {bins_kept}")
        self.clusters = clusters
        self.geometry = geometry
        self.config = config
        self.bins_kept = bins_kept
        self.track_gauge_m = track_gauge_m
        self.bin_builds = 0
        self._bins: OrderedDict[tuple[int, int], PreparedCandidates] = OrderedDict()
        self._last_key: tuple | None = None
        self._last: PreparedCandidates | None = None
        self._last_rows = np.zeros(0, dtype=np.intp)

    def for_state(self, speed_mps: float, curvature_per_m: float
                  ) -> tuple[tuple[int, int], np.ndarray, PreparedCandidates]:
        """The bin of the state, the rows of its segments and their prepared candidates
        (``BehaviourClusters.rows_for_state``, order kept)."""
        bin_, rows = self.clusters.rows_for_state(speed_mps, curvature_per_m)
        key = (bin_, rows.tobytes())
        if key != self._last_key:
            self._last = self._bin(bin_).take(rows)
            self._last_key = key
            self._last_rows = rows
        return bin_, self._last_rows, self._last

    def _bin(self, bin_: tuple[int, int]) -> PreparedCandidates:
        if bin_ in self._bins:
            self._bins.move_to_end(bin_)
            return self._bins[bin_]
        prepared = PreparedCandidates.build(self.clusters.all_segments(*bin_), self.geometry, self.config,
                                            self.track_gauge_m)
        self.bin_builds += 1
        self._bins[bin_] = prepared
        while len(self._bins) > self.bins_kept:
            self._bins.popitem(last=False)
        return prepared
