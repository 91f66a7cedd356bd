"""Closest-hit ray casting on the terrain by Embree: the LiDAR's default caster.

The rays go to an Embree scene of the very triangles pybullet's terrain tiles hold
(sim_bridge/sensors/embree_scene.py), so they return what ``rayTestBatch`` returns — the same hits
and misses, ranges within float32 rounding (under a millimetre), but for the rare ray that only
touches a crest before it enters the terrain (tests/sim/test_embree_lidar.py) — 7 to 9 times
faster per scan (bench/bench_lidar.py), while physics stays in pybullet.

Each ray is sent from its segment's start, relative to the map's centre, for the segment's length,
so t carries the rounding of one float32 distance no longer than the segment. ``processes`` cores
cast at once: this process and processes − 1 helpers forked on the same scene take the batch chunk
by chunk (sim_bridge/sensors/embree_team.py).
"""

from __future__ import annotations

import numpy as np

from sim_bridge.sensors.embree_scene import EmbreeTerrainScene
from sim_bridge.sensors.embree_team import CAPACITY


class EmbreeRayCaster:
    """Casts segments on ``scene`` with ``processes`` cores (this process and processes − 1 helpers)."""

    def __init__(self, scene: EmbreeTerrainScene, processes: int):
        if processes < 1:
            raise ValueError(f"processes must be >= 1, got {processes}")
        self._scene = scene
        self.processes = processes
        scene.team(processes - 1)  # forked now, not during the first scan

    def closest_hits(self, origin: np.ndarray, dirs: np.ndarray, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
        """Ray parameter t of each ray's first hit on origin + t · dirs, t in [t_from, t_to]; NaN where none.

        ``origin`` (3,) world; ``dirs`` (3, m) unit directions, one row per axis."""
        m = len(t_from)
        lengths = (t_to - t_from).astype(np.float32)
        reached = np.empty(m, dtype=np.float32)
        team = self._scene.team(self.processes - 1)
        rows, start = team.rows, origin - self._scene.offset
        for b in range(0, m, CAPACITY):
            part, n = slice(b, b + CAPACITY), min(CAPACITY, m - b)
            for k in range(3):
                rows[k, :n] = dirs[k, part] * t_from[part] + start[k]
                rows[3 + k, :n] = dirs[k, part]
            rows[6, :n] = lengths[part]
            team.cast(n)
            reached[part] = rows[6, :n]
        # A hit exactly at a segment's end reads as a miss, as rayTestBatch's hit fraction 1.0 does.
        return np.where(reached < lengths, t_from + reached, np.nan)
