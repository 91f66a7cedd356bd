"""A spinning multi-beam LiDAR (HDL-64-like) by pybullet ``rayTestBatch``.

Model: beams at elevations evenly spaced over [lower_fov, upper_fov], azimuth steps over 360°.
``scan`` casts all rays at the scan time from the current pose (no motion skew within a revolution:
at 8 m/s a 0.1 s revolution moves the sensor 0.8 m, which a deskew step would remove on a real
sensor); ``scan_rays`` casts one sector, so a caller that sweeps the sectors over the revolution
(SimulatedVehicle's ``lidar_sweep``) gets a real scan's motion skew. Range noise is Gaussian; returns
beyond max range, below min range, off the terrain or lost at random (dropout) are "no return": NaN in
the organised output, as real drivers report them.

Speed: each ray is first clipped to the height slab [z_min, z_max] of the terrain within range
(from per-block bounds of the heightmap). No surface exists outside that slab, so the returns are
exactly those of the full ray, but rays that cannot hit anything (up into the sky) are never cast and
grazing rays start and stop at the slab. pybullet's rayTestBatch costs ~0.6 µs per ray even for a
ray that hits nothing and ~1.1 µs for one that hits (its result tuples), so skipping rays matters;
a ray lost to dropout is not cast at all.

Bracketing: Bullet's BVH walk follows a ray to its end even after the first hit, so a long grazing
ray costs far more than the hit needs. Each ray is first cast from the slab entry only to a little
past where the previous scan saw its return (plus twice the distance the sensor moved, plus a
margin); only rays that find nothing there are cast again over the rest of their length. The
closest hit on [t_near, t_b] is, when it exists, the closest hit on the whole ray, so the returns
are exactly those of the full rays whatever the prediction — the prediction only changes the time.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.sim_config import LidarConfig
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.world.terrain_body import TERRAIN_COLLISION_GROUP

_HIT_FRACTION = operator.itemgetter(2)
MAX_RAYS_PER_BATCH = 16383  # pybullet's limit for one rayTestBatch call
BOUNDS_BLOCK_M = 10.0
SLAB_MARGIN_M = 0.05
BRACKET_MARGIN_M = 0.5


class HeightBounds:
    """Min/max terrain height over square blocks, to bound the terrain within a radius quickly."""

    def __init__(self, heightmap: Heightmap, block_m: float = BOUNDS_BLOCK_M):
        h = heightmap.heights_m
        b = max(1, int(round(block_m / heightmap.cell_m)))
        ny, nx = h.shape
        pad = np.pad(h, ((0, (-ny) % b + 1), (0, (-nx) % b + 1)), mode="edge")
        # Blocks overlap their neighbour's first sample, so a block bounds every triangle it touches.
        blocks_y, blocks_x = (pad.shape[0] - 1) // b, (pad.shape[1] - 1) // b
        view_min = np.full((blocks_y, blocks_x), np.inf)
        view_max = np.full((blocks_y, blocks_x), -np.inf)
        for j in range(blocks_y):
            rows = pad[j * b: (j + 1) * b + 1]
            for i in range(blocks_x):
                cell = rows[:, i * b: (i + 1) * b + 1]
                view_min[j, i], view_max[j, i] = cell.min(), cell.max()
        self._min, self._max = view_min, view_max
        self._block_m = b * heightmap.cell_m
        self._origin = (heightmap.origin_x_m, heightmap.origin_y_m)

    def within(self, x_m: float, y_m: float, radius_m: float) -> tuple[float, float]:
        """(z_min, z_max) of the terrain within ``radius_m`` (square) of (x, y)."""
        i0 = int(max(0, np.floor((x_m - radius_m - self._origin[0]) / self._block_m)))
        j0 = int(max(0, np.floor((y_m - radius_m - self._origin[1]) / self._block_m)))
        i1 = int(np.floor((x_m + radius_m - self._origin[0]) / self._block_m)) + 1
        j1 = int(np.floor((y_m + radius_m - self._origin[1]) / self._block_m)) + 1
        lo, hi = self._min[j0:j1, i0:i1], self._max[j0:j1, i0:i1]
        if lo.size == 0:
            return float("inf"), float("-inf")
        return float(lo.min()), float(hi.max())


@dataclass(frozen=True)
class LidarScan:
    stamp_ns: int
    ranges_m: np.ndarray  # (beams, azimuth_steps) float32, NaN = no return
    points_sensor: np.ndarray  # (beams * azimuth_steps, 3) float32 in the sensor frame, NaN rows = no return
    ring: np.ndarray  # (beams * azimuth_steps,) uint8 beam index

    @property
    def valid(self) -> np.ndarray:
        return np.isfinite(self.points_sensor[:, 0])


class Lidar:
    def __init__(self, client: BulletClient, config: LidarConfig, rng: np.random.Generator, heightmap: Heightmap):
        self._client = client
        self._bounds = HeightBounds(heightmap)
        self.config = config
        self._rng = rng
        elevation = np.deg2rad(np.linspace(config.upper_fov_deg, config.lower_fov_deg, config.beams))
        azimuth = np.linspace(0.0, 2 * np.pi, config.azimuth_steps, endpoint=False)
        el, az = np.meshgrid(elevation, azimuth, indexing="ij")
        self.directions_sensor = np.stack(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1
        ).reshape(-1, 3)
        self.ring = np.repeat(np.arange(config.beams, dtype=np.uint8), config.azimuth_steps)
        self._previous_range: np.ndarray | None = None  # true range of each ray in the last scan (NaN: none)
        self._previous_origin: np.ndarray | None = None
        self.recast_rays = 0  # rays of the last scan that missed their bracket and were cast again

    @property
    def rays_per_scan(self) -> int:
        return len(self.directions_sensor)

    def scan(self, origin_world: np.ndarray, rotation_world: np.ndarray, stamp_ns: int) -> LidarScan:
        """Cast every ray from ``origin_world`` with the sensor's rotation (sensor -> world)."""
        return self.scan_rays(origin_world, rotation_world, stamp_ns, None)

    def column_rays(self, first_column: int, columns: int) -> np.ndarray:
        """Ray indices of azimuth columns [first, first + columns) of every beam (a sector of the sweep)."""
        cfg = self.config
        cols = np.arange(first_column, first_column + columns) % cfg.azimuth_steps
        return (np.arange(cfg.beams)[:, None] * cfg.azimuth_steps + cols[None, :]).ravel()

    def scan_rays(self, origin_world: np.ndarray, rotation_world: np.ndarray, stamp_ns: int,
                  rays: np.ndarray | None) -> LidarScan:
        """Cast the rays ``rays`` (indices; None: all) from this pose; the others come back NaN.

        A spinning sensor sweeps its columns over the revolution: casting one sector per control
        cycle from that cycle's pose gives the motion skew of a real scan and spreads the cost."""
        cfg = self.config
        n_all = self.rays_per_scan
        idx = np.arange(n_all) if rays is None else np.asarray(rays, dtype=np.intp)
        dirs_world = self.directions_sensor[idx] @ rotation_world.T
        n_rays = len(idx)
        z_min, z_max = self._bounds.within(origin_world[0], origin_world[1], cfg.max_range_m)
        t_near, t_far = _slab_interval(origin_world[2], dirs_world[:, 2], z_min - SLAB_MARGIN_M,
                                       z_max + SLAB_MARGIN_M, cfg.max_range_m)
        no_return = self._rng.random(n_rays) < cfg.dropout_probability  # lost rays need no casting
        cast = np.nonzero((t_far > t_near) & ~no_return)[0]
        t_end = self._bracket_end(origin_world, idx, t_far)[cast]
        t_lo, t_hi = t_near[cast], t_far[cast]
        fraction = self._cast(origin_world, dirs_world[cast], t_lo, t_end)
        hit = fraction < 1.0  # pybullet reports a miss as hit fraction 1.0 (and object id -1)
        t_hit = np.where(hit, t_lo + fraction * (t_end - t_lo), np.nan)
        again = np.nonzero(~hit & (t_end < t_hi))[0]
        self.recast_rays = len(again)
        if len(again):
            rest = self._cast(origin_world, dirs_world[cast[again]], t_end[again], t_hi[again])
            found = rest < 1.0
            t_hit[again[found]] = t_end[again[found]] + rest[found] * (t_hi[again[found]] - t_end[again[found]])
        true_range = np.full(n_rays, np.nan)
        true_range[cast] = t_hit
        if self._previous_range is None:
            self._previous_range = np.full(n_all, np.nan)
            self._previous_origin = np.full((n_all, 3), np.nan)
        self._previous_range[idx] = true_range
        self._previous_origin[idx] = origin_world
        ranges_sub = true_range + self._rng.normal(0.0, cfg.range_noise_std_m, n_rays)
        no_return |= ~np.isfinite(ranges_sub) | (ranges_sub < cfg.min_range_m) | (ranges_sub > cfg.max_range_m)
        ranges = np.full(n_all, np.nan)
        ranges[idx] = np.where(no_return, np.nan, ranges_sub)
        points = (self.directions_sensor * ranges[:, None]).astype(np.float32)
        return LidarScan(stamp_ns, ranges.reshape(cfg.beams, cfg.azimuth_steps).astype(np.float32), points, self.ring)

    def _bracket_end(self, origin: np.ndarray, idx: np.ndarray, t_far: np.ndarray) -> np.ndarray:
        """Where the first cast of each ray stops: past its previous return, or the ray's end."""
        if self._previous_range is None:
            return t_far
        moved = np.linalg.norm(np.asarray(origin) - self._previous_origin[idx], axis=1)
        guess = self._previous_range[idx] + (2.0 * moved + BRACKET_MARGIN_M)
        return np.where(np.isfinite(guess), np.minimum(guess, t_far), t_far)

    def _cast(self, origin: np.ndarray, dirs: np.ndarray, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
        """Hit fraction of each segment origin + dirs · [t_from, t_to] (1.0: no hit)."""
        starts = origin + dirs * t_from[:, None]
        ends = origin + dirs * t_to[:, None]
        fraction = np.empty(len(dirs))
        for s in range(0, len(dirs), MAX_RAYS_PER_BATCH):
            results = self._client.rayTestBatch(
                np.ascontiguousarray(starts[s:s + MAX_RAYS_PER_BATCH]),
                np.ascontiguousarray(ends[s:s + MAX_RAYS_PER_BATCH]),
                numThreads=self.config.threads, collisionFilterMask=TERRAIN_COLLISION_GROUP,
            )
            fraction[s:s + len(results)] = np.fromiter(map(_HIT_FRACTION, results), np.float64, len(results))
        return fraction


def _slab_interval(z0: float, dz: np.ndarray, z_lo: float, z_hi: float, max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Ray parameter interval [t_near, t_far] ∩ [0, max_range] inside the slab z_lo ≤ z ≤ z_hi.

    Empty (t_far ≤ t_near) where the ray never enters the slab."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = (z_lo - z0) / dz
        t_hi = (z_hi - z0) / dz
    flat = dz == 0.0
    inside = z_lo <= z0 <= z_hi
    t_enter = np.where(flat, 0.0 if inside else np.inf, np.minimum(t_lo, t_hi))
    t_exit = np.where(flat, np.inf if inside else -np.inf, np.maximum(t_lo, t_hi))
    return np.maximum(t_enter, 0.0), np.minimum(t_exit, max_range)
