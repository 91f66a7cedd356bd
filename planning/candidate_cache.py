"""Prepared behaviour clusters per bin, so a planning step costs only what depends on the map and route.

A bin's segments are fixed arrays in the map frame (planning/clusters), so their geometry-only cost
terms are prepared once per bin (planning/costs/prepared_candidates.py). ``warm_up`` prepares every bin
at start-up — the onboard planner does, so no planning step ever builds one: a first plan in a new bin
cost 44–92 ms on an idle machine and 222 ms under load, which made the plan stale (0.3 s) in the
two-process HIL run. All 45 bins of the tracked library (up to ~3,500 segments × 61 points each) take
~0.7 s and ~400 MB (bench/bench_planner.py prints both). ``bins_kept`` bounds the cache instead (least
recently used bins go) where memory is short; None keeps every bin. The rows of one step
(``BehaviourClusters.rows_for_state``) change only when the start state crosses a segment's tolerance,
so the last selection is reused while it stays the same.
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
                 bins_kept: int | None = None, track_gauge_m: float = 2.0):
        if bins_kept is not None and (isinstance(bins_kept, bool) or not isinstance(bins_kept, int) or bins_kept < 1):
            raise ValueError(f"bins_kept must be an integer ≥ 1 or None (keep every bin), got {bins_kept!r}")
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

    def warm_up(self) -> None:
        """Prepare every bin now (start-up; an empty one is an empty set), so no planning step pays for one.
        Refused when ``bins_kept`` could not hold them all (it would evict what it just built)."""
        bins = [(si, ci) for si in range(len(self.clusters.library.speed_bins_mps))
                for ci in range(len(self.clusters.library.curvature_bins_per_m))]
        if self.bins_kept is not None and len(bins) > self.bins_kept:
            raise ValueError(f"warm_up: the library has {len(bins)} bins, but bins_kept = {self.bins_kept}")
        for bin_ in bins:
            self._bin(bin_)

    @property
    def prepared_bytes(self) -> int:
        """Memory held by the prepared bins (their arrays)."""
        return sum(p.nbytes for p in self._bins.values())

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
        while self.bins_kept is not None and len(self._bins) > self.bins_kept:
            self._bins.popitem(last=False)
        return prepared
