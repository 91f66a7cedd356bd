"""The last K scans, ego-motion compensated into the current map frame (default K = 1, as in the paper).

Each scan's finite points are kept in the world frame with the pose they were taken at; at the next
scan they are moved into that scan's map frame, so a static surface stays where it is while the
vehicle moves. (Within one revolution there is no deskew: a revolution is taken as cast from one pose.)
"""

from __future__ import annotations

from collections import deque

import numpy as np

from perception.cloud_transform import map_to_world, world_to_map
from perception.ego_state import EgoState


class ScanAccumulator:
    def __init__(self, scans: int):
        if scans < 1:
            raise ValueError(f"scans must be ≥ 1, got {scans}")
        self._history: deque[np.ndarray] = deque(maxlen=scans - 1) if scans > 1 else deque(maxlen=0)
        self.scans = scans

    def step(self, xyz_map: np.ndarray, ego: EgoState) -> np.ndarray:
        """The current scan (3 × N map-frame rows) plus the previous K−1 scans moved into this map frame."""
        if self.scans == 1:
            return xyz_map
        previous = [world_to_map(p, ego) for p in self._history]
        finite = xyz_map[:, np.isfinite(xyz_map).all(axis=0)]
        self._history.append(map_to_world(finite, ego))
        return np.concatenate([xyz_map, *previous], axis=1) if previous else xyz_map

    def reset(self) -> None:
        self._history.clear()
