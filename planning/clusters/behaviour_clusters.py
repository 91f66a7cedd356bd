"""Behaviour trajectory clusters Γ(S_i) (paper §4.3.2).

    "We first concatenate the primitives, i.e. B(S_i) + B(S_{i+1}). Rotations and translations are
    applied at the junctions of primitives to ensure smoothness. We then extract trajectory segments
    starting from any moment of B(S_i), with a duration equivalent to the predicted vehicle
    trajectory, to generate behavior trajectory clusters with no starting point constraint."

For the bin S_i: every feasible primitive p of B(S_i) is joined to every feasible q of B(end_bin(p))
— q rotated and translated onto p's end pose, so position and heading are continuous at the junction
(v and κ are continuous because the library ends p on the bin q starts from). Segments of
``duration_s`` start at t0 = 0, start_step, … within p; each segment is moved so that its first point
is the start pose (the ego: map origin heading +x, or an explicit pose): "no starting point
constraint". With 3 s primitives a 6 s segment from t0 > 0 runs past q's end: ``extension = "hold"``
appends the primitive of end_bin(q) that holds its state (see ClusterConfig), "none" drops such
segments. Near-duplicates are removed and m capped by farthest-point order (diverse_subset.py).

The segments of a bin depend only on the library and the configuration, so they are built once per
bin (on first use, or all at once with ``warm_up``) and kept in this object; a call then only filters,
selects and places them. Their farthest-point order, nearly all of the build, is kept in files as well
(segment_orders.py): ``warm_up`` takes it from there where it has been computed before.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planning.clusters.candidates import Candidates
from planning.clusters.cluster_config import ClusterConfig
from planning.clusters.diverse_subset import farthest_point_order
from planning.clusters.se2 import place_at, relative_to
from planning.clusters.segment_orders import SHIPPED_DIR, load_orders, orders_file, orders_key, save_orders

TIME_EPS = 1e-9


class ClusterInputError(ValueError):
    """A library or configuration the clusters cannot use (time grid, bins), or a non-finite state."""


@dataclass(frozen=True)
class BinSegments:
    """All segments of one bin, each in its own start frame, in farthest-point (selection) order."""

    states: np.ndarray  # (n, H + 1, 5): the start point (t = 0) included
    primitives: np.ndarray  # (n, 3)
    start_offset_s: np.ndarray  # (n,)
    generation_index: np.ndarray  # (n,) position in generation order (outputs are sorted by it)
    generated: int  # segments before near-duplicate removal
    no_continuation: int  # primitives of B(S_i) whose end bin holds no feasible primitive (no segment)


def nearest_bin(speed_bins_mps: np.ndarray, curvature_bins_per_m: np.ndarray, speed_mps: float,
                curvature_per_m: float) -> tuple[int, int]:
    """(speed index, curvature index) of the bin nearest to the state (ties: the lower index)."""
    if not (np.isfinite(speed_mps) and np.isfinite(curvature_per_m)):
        raise ClusterInputError(f"start state must be finite, got v = {speed_mps} m/s, κ = {curvature_per_m} /m")
    return (int(np.argmin(np.abs(np.asarray(speed_bins_mps) - speed_mps))),
            int(np.argmin(np.abs(np.asarray(curvature_bins_per_m) - curvature_per_m))))


class BehaviourClusters:
    """Γ(S_i) from a primitive library (``states (P, N, 5)``, ``t_s (N,)``, ``start_bin``/``end_bin (P, 2)``,
    ``feasible (P,)``, ``speed_bins_mps``, ``curvature_bins_per_m``, ``for_bin(si, ci) -> indices``)."""

    def __init__(self, library, config: ClusterConfig = ClusterConfig()):
        self.library = library
        self.config = config
        t = np.asarray(library.t_s, dtype=np.float64)
        if t.ndim != 1 or len(t) < 2 or not np.allclose(np.diff(t), config.dt_s, rtol=0, atol=TIME_EPS):
            raise ClusterInputError(f"library samples must be every dt_s = {config.dt_s} s, got t_s {t[:3]}…")
        self._n = len(t)
        self._h = _whole(config.duration_s / config.dt_s, "duration_s", config)
        step = _whole(config.start_step_s / config.dt_s, "start_step_s", config)
        self._starts = np.arange(0, self._n - 1, step)  # t0 anywhere in p, before its end (there q begins)
        self._feature_idx = np.unique(np.append(np.arange(0, self._h + 1, _whole(
            config.dedup_sample_step_s / config.dt_s, "dedup_sample_step_s", config)), self._h))
        states = np.asarray(library.states, dtype=np.float64)
        if states.ndim != 3 or states.shape[1:] != (self._n, 5):
            raise ClusterInputError(f"library states must be (P, {self._n}, 5), got {states.shape}")
        self._states = states
        self._feasible = np.asarray(library.feasible, dtype=bool)
        self._end_bin = np.asarray(library.end_bin, dtype=np.intp)
        self._speed_bins = np.asarray(library.speed_bins_mps, dtype=np.float64)
        self._curvature_bins = np.asarray(library.curvature_bins_per_m, dtype=np.float64)
        self._cache: dict[tuple[int, int], BinSegments] = {}
        self._known_orders: dict[tuple[int, int], tuple[np.ndarray, int]] = {}  # stored, not yet used (warm_up)
        self._orders_refused = 0
        self._holds: dict[tuple[int, int], int] = {}

    @property
    def points(self) -> int:
        """H: points per candidate."""
        return self._h + 1 if self.config.include_start_point else self._h

    def warm_up(self, cache_dir: str | Path | None = None) -> str:
        """Build every bin's segments now (start-up), so no planning step pays for it. Their farthest-point
        order comes from the stored orders of this library and configuration where some are found — shipped
        with the package, else in ``cache_dir`` (segment_orders.py) — and is computed otherwise, then stored
        in ``cache_dir`` where one is given (one that cannot be written only means computing again next
        time). Returns where the orders came from: "shipped", "cache" or "computed" ("built": every bin was
        built already)."""
        bins = [(si, ci) for si in range(len(self._speed_bins)) for ci in range(len(self._curvature_bins))]
        todo = [b for b in bins if b not in self._cache]
        if not todo:
            return "built"
        key = orders_key(self.library, self.config)
        vehicle = str(getattr(self.library, "vehicle", "library"))
        source, stored = "computed", None
        for name, directory in (("shipped", SHIPPED_DIR), ("cache", cache_dir)):
            if directory is not None:
                stored = load_orders(orders_file(directory, vehicle, key), key)
                if stored is not None:
                    source = name
                    break
        self._known_orders = {b: stored[b] for b in todo if b in stored} if stored is not None else {}
        try:
            for b in todo:
                self.segments(*b)
            if self._orders_refused or not set(todo) <= set(stored or {}):
                source = "computed"  # some bin's order was not stored, or no longer fits (a changed generation)
        finally:
            self._known_orders, self._orders_refused = {}, 0
        if source == "computed" and cache_dir is not None:
            try:
                save_orders(orders_file(cache_dir, vehicle, key), key, self.selection_orders())
            except OSError:
                pass  # a read-only or full cache: computed again at the next start
        return source

    def selection_orders(self) -> dict[tuple[int, int], tuple[np.ndarray, int]]:
        """{bin: (its segments' farthest-point order, segments generated)} of every bin built so far, as
        segment_orders.py stores them."""
        return {b: (s.generation_index, s.generated) for b, s in self._cache.items()}

    def for_state(self, speed_mps: float, curvature_per_m: float, start_pose=(0.0, 0.0, 0.0)) -> Candidates:
        """Γ(S_i) for the ego's actual (v, κ): the nearest bin's segments, filtered by start state
        (``start_tolerance_bins``), at most ``max_candidates``, placed at ``start_pose`` (x, y, θ)."""
        bin_, rows = self.rows_for_state(speed_mps, curvature_per_m)
        return self._place(self.segments(*bin_), rows, bin_, start_pose)

    def rows_for_state(self, speed_mps: float, curvature_per_m: float) -> tuple[tuple[int, int], np.ndarray]:
        """The nearest bin and the rows of its ``segments(...)`` that ``for_state`` returns, in its order —
        for callers that keep per-bin data (planning/costs/prepared_candidates.py) and only pick rows."""
        bin_ = nearest_bin(self._speed_bins, self._curvature_bins, speed_mps, curvature_per_m)
        segs = self.segments(*bin_)
        keep = np.ones(len(segs.states), dtype=bool)
        tol = self.config.start_tolerance_bins
        if tol is not None:
            keep = (np.abs(segs.states[:, 0, 3] - speed_mps) <= tol * _spacing(self._speed_bins)) & \
                   (np.abs(segs.states[:, 0, 4] - curvature_per_m) <= tol * _spacing(self._curvature_bins))
            keep |= segs.start_offset_s == 0.0
        return bin_, self._chosen(segs, np.flatnonzero(keep))

    def for_bin(self, speed_idx: int, curvature_idx: int, start_pose=(0.0, 0.0, 0.0)) -> Candidates:
        """Γ(S_i) of a bin (no start-state filter), at most ``max_candidates``, placed at ``start_pose``."""
        segs = self.segments(speed_idx, curvature_idx)
        return self._place(segs, self._chosen(segs, np.arange(len(segs.states))), (int(speed_idx), int(curvature_idx)),
                           start_pose)

    def all_segments(self, speed_idx: int, curvature_idx: int) -> Candidates:
        """Every segment of the bin (no filter, no cap) at the origin pose, row k = ``segments(...)`` row k."""
        return self._place(self.segments(speed_idx, curvature_idx), None, (int(speed_idx), int(curvature_idx)),
                           (0.0, 0.0, 0.0))

    def segments(self, speed_idx: int, curvature_idx: int) -> BinSegments:
        key = (int(speed_idx), int(curvature_idx))
        if not (0 <= key[0] < len(self._speed_bins) and 0 <= key[1] < len(self._curvature_bins)):
            raise ClusterInputError(f"bin {key} outside the library's {len(self._speed_bins)} × "
                                    f"{len(self._curvature_bins)} bins")
        if key not in self._cache:
            self._cache[key] = self._build(*key)
        return self._cache[key]

    # -- building ---------------------------------------------------------------------------------

    def _usable(self, speed_idx: int, curvature_idx: int) -> np.ndarray:
        if not (0 <= speed_idx < len(self._speed_bins) and 0 <= curvature_idx < len(self._curvature_bins)):
            return np.zeros(0, dtype=np.intp)
        idx = np.asarray(self.library.for_bin(int(speed_idx), int(curvature_idx)), dtype=np.intp)
        return idx[self._feasible[idx]]

    def _hold(self, speed_idx: int, curvature_idx: int) -> int:
        """The primitive of the bin that ends where it starts with the least change of v and κ; −1: none."""
        key = (int(speed_idx), int(curvature_idx))
        if key not in self._holds:
            self._holds[key] = self._find_hold(*key)
        return self._holds[key]

    def _find_hold(self, speed_idx: int, curvature_idx: int) -> int:
        idx = self._usable(speed_idx, curvature_idx)
        idx = idx[np.all(self._end_bin[idx] == (speed_idx, curvature_idx), axis=1)]
        if len(idx) == 0:
            return -1
        s = self._states[idx]
        change = np.abs(s[:, :, 3] - s[:, :1, 3]).sum(axis=1) + np.abs(s[:, :, 4] - s[:, :1, 4]).sum(axis=1)
        return int(idx[np.argmin(change)])

    def _build(self, speed_idx: int, curvature_idx: int) -> BinSegments:
        h = self._h
        chains, pair, k, prims, no_continuation = self._generate(speed_idx, curvature_idx)
        generated = len(pair)
        if generated == 0:
            empty = np.zeros((0, h + 1, 5))
            return BinSegments(empty, np.zeros((0, 3), dtype=np.intp), np.zeros(0), np.zeros(0, dtype=np.intp),
                               0, no_continuation)
        # every chain point some segment is cut from: a non-finite one makes that segment non-finite
        last = np.full(len(chains), -1)
        np.maximum.at(last, pair, k + h)
        if not np.all(np.isfinite(chains[np.arange(chains.shape[1])[None, :] <= last[:, None]])):
            raise ClusterInputError(f"bin ({speed_idx}, {curvature_idx}): library primitives hold non-finite states")
        order, stored_generated = self._known_orders.pop((speed_idx, curvature_idx), (None, 0))
        if order is not None and not (stored_generated == generated and _fits(order, generated)):
            order, self._orders_refused = None, self._orders_refused + 1
        if order is None:
            features = _cut(chains, pair, k, self._feature_idx)[..., :2]
            order = farthest_point_order(features, self.config.dedup_tolerance_m)
        return BinSegments(_cut(chains, pair[order], k[order], np.arange(h + 1)), prims[order],
                           k[order] * self.config.dt_s, order, generated, no_continuation)

    def _generate(self, speed_idx: int, curvature_idx: int):
        """The bin's segments in generation order — for each first primitive p, each second q, each start k —
        as (chains (pairs, 3N − 2, 5): p + q (+ the holding third), NaN past a chain's end; each segment's
        pair and start sample k; its primitives (n, 3); no_continuation). The segments themselves are cut
        from the chains for the rows wanted only (``_cut``); the chains of all pairs are joined as whole
        arrays — the same element-wise arithmetic as one pair at a time, ~10× faster."""
        n, h = self._n, self._h
        pairs = []
        no_continuation = 0
        for p in self._usable(speed_idx, curvature_idx):
            second = self._usable(*self._end_bin[p])
            if len(second) == 0:
                no_continuation += 1
                continue
            for q in second:
                pairs.append((p, q, self._hold(*self._end_bin[q]) if self.config.extension == "hold" else -1))
        if not pairs:
            none = np.zeros(0, dtype=np.intp)
            return np.zeros((0, 3 * n - 2, 5)), none, none, np.zeros((0, 3), dtype=np.intp), no_continuation
        first, second, third = np.asarray(pairs, dtype=np.intp).T
        chains = np.full((len(pairs), 3 * n - 2, 5), np.nan)
        chains[:, :2 * n - 1] = _join(self._states[first], self._states[second])
        held = np.flatnonzero(third >= 0)
        if len(held):
            chains[held] = _join(chains[held, :2 * n - 1], self._states[third[held]])
        length = np.where(third >= 0, 3 * n - 2, 2 * n - 1)
        pair, start = np.nonzero(self._starts[None, :] + h < length[:, None])  # pair-major, then start
        k = self._starts[start]
        prims = np.stack([first[pair], second[pair], np.where(k + h > 2 * (n - 1), third[pair], -1)], axis=1)
        return chains, pair, k, prims, no_continuation

    def _chosen(self, segs: BinSegments, allowed: np.ndarray) -> np.ndarray:
        """At most ``max_candidates`` of the allowed rows (``allowed`` is in selection order), in generation order."""
        chosen = allowed[: self.config.max_candidates]
        return chosen[np.argsort(segs.generation_index[chosen], kind="stable")]

    def _place(self, segs: BinSegments, rows: np.ndarray | None, bin_: tuple[int, int], start_pose) -> Candidates:
        """The segments ``rows`` (None: all, in order) placed at ``start_pose``."""
        pose = np.asarray(start_pose, dtype=np.float64)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ClusterInputError(f"start pose must be 3 finite numbers (x, y, θ), got {start_pose}")
        first = 0 if self.config.include_start_point else 1
        if rows is None:  # every row: place_at copies a slice (one copy of the bin's states, not two)
            s, rows = place_at(segs.states[:, first:], pose), np.arange(len(segs.states))
        else:
            s = place_at(segs.states[rows, first:], pose)
        t = np.broadcast_to(np.arange(first, self._h + 1) * self.config.dt_s, s.shape[:2]).copy()
        return Candidates(s[..., 0], s[..., 1], s[..., 2], s[..., 3], s[..., 4], t, segs.primitives[rows],
                          segs.start_offset_s[rows], bin_)


def _join(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """``second`` (its own start frame) rotated and translated onto ``first``'s end pose, appended (junction
    once); both (..., N, 5), a stack of chains at once."""
    own = relative_to(second, second[..., 0, :3])  # a primitive starts at its frame's origin; make sure of it
    return np.concatenate([first, place_at(own[..., 1:, :], first[..., -1, :3])], axis=-2)


def _cut(chains: np.ndarray, pair: np.ndarray, k: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Samples ``points`` (after its start) of the segments starting at sample ``k`` of chain ``pair``, each
    in its own start frame: (n, len(points), 5)."""
    rows = (pair * chains.shape[1] + k)[:, None] + points  # whole 5-value points: take, not a 3-d fancy index
    return relative_to(np.take(chains.reshape(-1, 5), rows, axis=0), chains[pair, k, :3])


def _fits(order: np.ndarray, generated: int) -> bool:
    """A stored order fits the regenerated segments: distinct rows of them, the first generated first."""
    return (order.ndim == 1 and 0 < len(order) <= generated and int(order[0]) == 0
            and int(order.min()) >= 0 and int(order.max()) < generated and len(np.unique(order)) == len(order))


def _whole(ratio: float, name: str, config: ClusterConfig) -> int:
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-6:
        raise ClusterInputError(f"{name} must be a whole number of dt_s = {config.dt_s} s, got {ratio:g} samples")
    return k


def _spacing(bins: np.ndarray) -> float:
    return float(np.mean(np.diff(bins))) if len(bins) > 1 else np.inf
