"""The label of a sample (paper §3.2): the driven future fitted to the closest behaviour trajectory of
the ego's cluster Γ(S_i) — the trajectory family the planner chooses from, so a prediction and the
planner's candidates speak one language.

Γ(S_i) is the cluster of the ego's state bin at the sample's time (speed, and curvature = yaw rate /
speed; planning/clusters), placed at the ego (the origin of its frame); "closest" is the least mean L2
distance over the H future points (eq. 8's metric). The fit error is kept: how well the family spans
what the person drove.
"""

from __future__ import annotations

import numpy as np

from planning.clusters import BehaviourClusters

MIN_SPEED_FOR_CURVATURE_MPS = 0.5  # below this κ = ω / v is noise: the state counts as straight


class ClusterLabeler:
    def __init__(self, clusters: BehaviourClusters, horizon: int):
        if clusters.points < horizon + 1:
            raise ValueError(f"clusters hold {clusters.points} points per trajectory, a label needs {horizon + 1} "
                             f"(the start and {horizon} future points)")
        self.clusters = clusters
        self.horizon = horizon
        curvatures = np.asarray(clusters.library.curvature_bins_per_m, dtype=np.float64)
        self._kappa_range = (float(curvatures.min()), float(curvatures.max()))

    def label(self, future_xy: np.ndarray, speed_mps: float, yaw_rate_radps: float) -> tuple[np.ndarray, float, int]:
        """(label (H, 2), mean L2 fit error in m, index in Γ(S_i)) for a future (H, 2) in the ego frame."""
        v = max(0.0, float(speed_mps))
        kappa = float(yaw_rate_radps) / v if v >= MIN_SPEED_FOR_CURVATURE_MPS else 0.0
        kappa = min(max(kappa, self._kappa_range[0]), self._kappa_range[1])
        cands = self.clusters.for_state(v, kappa)
        if len(cands) == 0:
            return np.full((self.horizon, 2), np.nan), np.inf, -1
        h = self.horizon
        xy = np.stack([cands.x_m[:, 1:h + 1], cands.y_m[:, 1:h + 1]], axis=-1)  # (m, H, 2), point 0 is the ego
        error = np.linalg.norm(xy - future_xy[None], axis=2).mean(axis=1)
        k = int(np.argmin(error))
        return xy[k].copy(), float(error[k]), k
