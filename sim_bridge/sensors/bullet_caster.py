"""Closest-hit ray casting by pybullet's ``rayTestBatch``: the LiDAR's reference caster.

It asks pybullet itself, so it sees exactly the bodies of the terrain collision group (the terrain
tiles; the vehicle is in another group) — the surface the vehicle drives on. It costs about 0.6 µs
per ray that hits nothing and 1.1 µs per ray that hits (its result tuples), and Bullet's BVH walk
follows a ray to its end even after the first hit, which is why ``Lidar`` clips and brackets the
rays before casting them. ``EmbreeTerrainCaster`` casts the same rays on the same triangles several
times faster; this one stays selectable (``LidarConfig.caster = "pybullet"``) as the reference the
tests and bench/bench_lidar.py compare it against.
"""

from __future__ import annotations

import operator

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.world.terrain_body import TERRAIN_COLLISION_GROUP

MAX_RAYS_PER_BATCH = 16383  # pybullet's limit for one rayTestBatch call
_HIT_FRACTION = operator.itemgetter(2)


class BulletRayCaster:
    """Casts segments against the bodies of ``client`` in the terrain collision group."""

    def __init__(self, client: BulletClient, threads: int):
        self._client = client
        self._threads = threads

    def closest_hits(self, origin: np.ndarray, dirs: np.ndarray, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
        """Ray parameter t of each ray's first hit on origin + t · dirs, t in [t_from, t_to]; NaN where none.

        ``origin`` (3,) world; ``dirs`` (3, m) unit directions, one row per axis."""
        starts, ends = np.empty((len(t_from), 3)), np.empty((len(t_from), 3))
        for k in range(3):
            starts[:, k] = dirs[k] * t_from + origin[k]
            ends[:, k] = dirs[k] * t_to + origin[k]
        fraction = np.empty(len(t_from))
        for s in range(0, len(t_from), MAX_RAYS_PER_BATCH):
            results = self._client.rayTestBatch(
                starts[s:s + MAX_RAYS_PER_BATCH], ends[s:s + MAX_RAYS_PER_BATCH],
                numThreads=self._threads, collisionFilterMask=TERRAIN_COLLISION_GROUP,
            )
            fraction[s:s + len(results)] = np.fromiter(map(_HIT_FRACTION, results), np.float64, len(results))
        # pybullet reports a miss as hit fraction 1.0 (and object id -1)
        return np.where(fraction < 1.0, t_from + fraction * (t_to - t_from), np.nan)
