"""A spinning multi-beam LiDAR (HDL-64-like), cast on the terrain by Embree or by pybullet.

Model: beams at elevations evenly spaced over [lower_fov, upper_fov], azimuth steps over 360°.
``scan`` casts all rays at the scan time from the current pose (no motion skew within a revolution:
at 8 m/s a 0.1 s revolution moves the sensor 0.8 m, which a deskew step would remove on a real
sensor); ``scan_rays`` casts one sector, so a caller that sweeps the sectors over the revolution
(SimulatedVehicle's ``lidar_sweep``) gets a real scan's motion skew; ``cast_rays`` returns just
that sector's ranges (what the sweep uses: no scan-sized arrays per sector). Range noise is Gaussian; returns
beyond max range, below min range, off the terrain or lost at random (dropout) are "no return": NaN in
the organised output, as real drivers report them.

Casters (``LidarConfig.caster``): "embree" (the default, sim_bridge/sensors/embree_caster.py) casts
on an Embree scene of the same triangles pybullet's terrain holds, on ``LidarConfig.threads`` cores;
"pybullet" (sim_bridge/sensors/bullet_caster.py) asks pybullet's ``rayTestBatch``, the reference.
Both see the terrain only, never the vehicle, and return the same hits and misses and the same ranges
to float32 rounding, but for the rare ray that only touches a crest (within µm) before entering the
terrain, which pybullet's float32 world coordinates can count as the hit (tests/sim/test_embree_lidar.py).

Speed: each ray is first clipped to the height slab [z_min, z_max] of the terrain within range
(from per-block bounds of the heightmap). No surface exists outside that slab, so the returns are
exactly those of the full ray, but rays that cannot hit anything (up into the sky) are never cast and
grazing rays start and stop at the slab; a ray lost to dropout is not cast at all.

Bracketing: each ray is first cast from the slab entry only to a little past where the previous scan
saw its return (plus twice the distance the sensor moved, plus a margin); only rays that find nothing
there are cast again over the rest of their length. The closest hit on [t_near, t_b] is, when it
exists, the closest hit on the whole ray, so the returns are exactly those of the full rays whatever
the prediction — the prediction only changes the time. It matters most to pybullet, whose BVH walk
follows a ray to its end even after the first hit; Embree prunes what lies beyond the closest hit
found so far, so a bracket saves it only the nodes it would visit beyond it before finding that hit
(a few per cent of its time).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.sensors.bullet_caster import MAX_RAYS_PER_BATCH, BulletRayCaster
from sim_bridge.sim_config import LidarConfig
from sim_bridge.terrain.heightmap import Heightmap

__all__ = ["MAX_RAYS_PER_BATCH", "HeightBounds", "Lidar", "LidarScan", "RayCaster", "make_caster"]

BOUNDS_BLOCK_M = 10.0
SLAB_MARGIN_M = 0.05
BRACKET_MARGIN_M = 0.5
BRACKET_ORIGINS = 64  # origins remembered for the brackets: a sweep recasts each ray every 10 casts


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


class RayCaster(Protocol):
    def closest_hits(self, origin: np.ndarray, dirs: np.ndarray, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
        """Ray parameter t of each ray's first hit on origin + t · dirs, t in [t_from, t_to]; NaN where none.

        ``origin`` (3,) world; ``dirs`` (3, m) unit directions, one row per axis."""


def make_caster(name: str, client: BulletClient, heightmap: Heightmap, threads: int) -> RayCaster:
    """The caster ``LidarConfig.caster`` names, on the terrain of ``client`` / ``heightmap``, using
    ``threads`` cores (0: all)."""
    cores = threads or os.cpu_count() or 1
    if name == "embree":
        # embreex is only needed by this caster (the simulator's extra)
        from sim_bridge.sensors.embree_caster import EmbreeRayCaster
        from sim_bridge.sensors.embree_scene import terrain_scene

        return EmbreeRayCaster(terrain_scene(heightmap), cores if hasattr(os, "fork") else 1)
    if name == "pybullet":
        return BulletRayCaster(client, threads)
    raise ValueError(f"unknown LiDAR caster {name!r} (embree, pybullet)")


class Lidar:
    """Array layout: the per-ray arithmetic runs on one contiguous row per axis ((3, n)), because
    numpy broadcasts a (n, 3) array against a per-ray (n, 1) column or a (3,) vector several times
    slower than it runs three length-n rows; only ``directions_sensor`` and the scan's points are (n, 3)."""

    def __init__(self, client: BulletClient, config: LidarConfig, rng: np.random.Generator, heightmap: Heightmap):
        self._bounds = HeightBounds(heightmap)
        self.config = config
        self._rng = rng
        self.caster = make_caster(config.caster, client, heightmap, config.threads)
        elevation = np.deg2rad(np.linspace(config.upper_fov_deg, config.lower_fov_deg, config.beams))
        azimuth = np.linspace(0.0, 2 * np.pi, config.azimuth_steps, endpoint=False)
        el, az = np.meshgrid(elevation, azimuth, indexing="ij")
        self.directions_sensor = np.stack(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1
        ).reshape(-1, 3)
        self.ring = np.repeat(np.arange(config.beams, dtype=np.uint8), config.azimuth_steps)
        self._previous_range: np.ndarray | None = None  # true range of each ray when last cast (NaN: none)
        self._previous_slot: np.ndarray | None = None  # (n,) row of _origins each ray was last cast from
        self._origins: np.ndarray | None = None  # (BRACKET_ORIGINS, 3) origins of the last casts, a ring
        self._casts = 0
        self.recast_rays = 0  # rays of the last scan that missed their bracket and were cast again

    @property
    def directions_sensor(self) -> np.ndarray:
        """(n, 3) unit ray directions in the sensor frame, ring-major (row = beam · azimuth_steps + column)."""
        return self._directions

    @directions_sensor.setter
    def directions_sensor(self, directions: np.ndarray) -> None:
        self._directions = np.ascontiguousarray(directions, dtype=np.float64)
        self._rows = np.ascontiguousarray(self._directions.T)  # (3, n)
        self._sector_rows: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}  # column_rays' (ids, rows)

    @property
    def rays_per_scan(self) -> int:
        return len(self._directions)

    def scan(self, origin_world: np.ndarray, rotation_world: np.ndarray, stamp_ns: int) -> LidarScan:
        """Cast every ray from ``origin_world`` with the sensor's rotation (sensor -> world)."""
        return self.scan_rays(origin_world, rotation_world, stamp_ns, None)

    def column_rays(self, first_column: int, columns: int) -> np.ndarray:
        """Ray indices of azimuth columns [first, first + columns) of every beam (a sector of the sweep)."""
        return self._sector(first_column, columns)[0]

    def _sector(self, first_column: int, columns: int) -> tuple[np.ndarray, np.ndarray]:
        """The ray indices of a sector (``column_rays``) and their (3, m) sensor-frame directions, made
        once per sector: a sweep casts the same ten sectors every revolution."""
        key = (first_column, columns)
        got = self._sector_rows.get(key)
        if got is None:
            cfg = self.config
            cols = np.arange(first_column, first_column + columns) % cfg.azimuth_steps
            ids = (np.arange(cfg.beams)[:, None] * cfg.azimuth_steps + cols[None, :]).ravel()
            ids.flags.writeable = False
            got = self._sector_rows[key] = (ids, np.ascontiguousarray(self._rows[:, ids]))
        return got

    def scan_rays(self, origin_world: np.ndarray, rotation_world: np.ndarray, stamp_ns: int,
                  rays: np.ndarray | None) -> LidarScan:
        """Cast the rays ``rays`` (indices; None: all) from this pose; the others come back NaN.

        A spinning sensor sweeps its columns over the revolution: casting one sector per control
        cycle from that cycle's pose gives the motion skew of a real scan and spreads the cost."""
        cfg = self.config
        n_all = self.rays_per_scan
        ranges_sub = self.cast_rays(origin_world, rotation_world, rays)
        if rays is None:
            ranges = ranges_sub
        else:
            ranges = np.full(n_all, np.nan)
            ranges[np.asarray(rays, dtype=np.intp)] = ranges_sub
        return LidarScan(stamp_ns, ranges.reshape(cfg.beams, cfg.azimuth_steps).astype(np.float32),
                         self.points_of(ranges), self.ring)

    def points_of(self, ranges: np.ndarray) -> np.ndarray:
        """(n, 3) float32 sensor-frame points of a whole scan's ``ranges`` (any shape of n, NaN = no return):
        each direction times its range, rounded to float32 once — axis by axis, without an (n, 3) float64
        product in between."""
        flat = ranges.reshape(-1)
        points = np.empty((len(flat), 3), dtype=np.float32)
        for k in range(3):
            np.multiply(self._rows[k], flat, out=points[:, k], casting="same_kind")
        return points

    def cast_rays(self, origin_world: np.ndarray, rotation_world: np.ndarray, rays: np.ndarray | None) -> np.ndarray:
        """The measured ranges (float64, NaN = no return) of the rays ``rays`` (indices; None: all) cast
        from this pose, in the order of ``rays``: what ``scan_rays`` returns for them, without the
        scan-sized arrays around them (a sweep's sector is a tenth of a scan)."""
        cfg = self.config
        origin = np.asarray(origin_world, dtype=np.float64)
        if rays is None:
            sel, rows = slice(None), self._rows
        else:
            sel = np.asarray(rays, dtype=np.intp)
            cached = self._sector_rows.get((int(sel[0]), len(sel) // cfg.beams)) if len(sel) else None
            rows = cached[1] if cached is not None and np.array_equal(cached[0], sel) else self._rows[:, sel]
        dirs = np.einsum("ij,jn->in", np.asarray(rotation_world, dtype=np.float64), rows)
        n_rays = dirs.shape[1]
        z_min, z_max = self._bounds.within(origin[0], origin[1], cfg.max_range_m)
        t_near, t_far = _slab_interval(origin[2], dirs[2], z_min - SLAB_MARGIN_M, z_max + SLAB_MARGIN_M,
                                       cfg.max_range_m)
        no_return = self._rng.random(n_rays) < cfg.dropout_probability  # lost rays need no casting
        cast = np.nonzero((t_far > t_near) & ~no_return)[0]
        t_lo, t_hi = t_near[cast], t_far[cast]
        t_end = self._bracket_end(origin, cast if rays is None else sel[cast], t_lo, t_hi)
        dirs_cast = _columns(dirs, cast)
        t_hit = self.caster.closest_hits(origin, dirs_cast, t_lo, t_end)
        again = np.nonzero(np.isnan(t_hit) & (t_end < t_hi))[0]
        self.recast_rays = len(again)
        if len(again):
            t_hit[again] = self.caster.closest_hits(origin, _columns(dirs_cast, again), t_end[again], t_hi[again])
        true_range = np.full(n_rays, np.nan)
        true_range[cast] = t_hit
        self._remember(origin, sel, true_range)
        ranges_sub = true_range + self._rng.normal(0.0, cfg.range_noise_std_m, n_rays)
        no_return |= ~np.isfinite(ranges_sub) | (ranges_sub < cfg.min_range_m) | (ranges_sub > cfg.max_range_m)
        ranges_sub[no_return] = np.nan
        return ranges_sub

    def _bracket_end(self, origin: np.ndarray, ray_ids: np.ndarray, t_near: np.ndarray, t_far: np.ndarray) -> np.ndarray:
        """Where the first cast of rays ``ray_ids`` stops, within [t_near, t_far]: past their previous
        return, or their end.

        A ray's previous origin is one of the last ``BRACKET_ORIGINS`` casts' (its slot); a ray not
        cast for longer reads a newer origin's distance, which can only cost it a second cast."""
        if self._previous_range is None:
            return t_far
        gap = self._origins - origin
        pad = 2.0 * np.sqrt(np.einsum("ij,ij->i", gap, gap)) + BRACKET_MARGIN_M  # per slot
        guess = self._previous_range[ray_ids] + pad[self._previous_slot[ray_ids]]
        return np.fmax(np.fmin(guess, t_far), t_near)  # NaN guess (no previous return): the whole ray

    def _remember(self, origin: np.ndarray, sel, true_range: np.ndarray) -> None:
        """Keep this cast's true ranges and origin for the next cast's brackets."""
        if self._previous_range is None:
            self._previous_range = np.full(self.rays_per_scan, np.nan)
            self._previous_slot = np.zeros(self.rays_per_scan, dtype=np.intp)
            self._origins = np.full((BRACKET_ORIGINS, 3), np.nan)
        slot = self._casts % BRACKET_ORIGINS
        self._casts += 1
        self._origins[slot] = origin
        self._previous_range[sel] = true_range
        self._previous_slot[sel] = slot


def _columns(rows: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The columns ``index`` of (3, n) ``rows``, gathered row by row (contiguous output)."""
    out = np.empty((3, len(index)))
    for k in range(3):
        np.take(rows[k], index, out=out[k])
    return out


def _slab_interval(z0: float, dz: np.ndarray, z_lo: float, z_hi: float, max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Ray parameter interval [t_near, t_far] ∩ [0, max_range] inside the slab z_lo ≤ z ≤ z_hi.

    Empty (t_far ≤ t_near) where the ray never enters the slab."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / dz
        t_lo = (z_lo - z0) * inverse
        t_hi = (z_hi - z0) * inverse
    t_enter, t_exit = np.minimum(t_lo, t_hi), np.maximum(t_lo, t_hi)
    flat = dz == 0.0
    if flat.any():  # level rays: inside the slab over their whole length, or never
        inside = z_lo <= z0 <= z_hi
        t_enter[flat], t_exit[flat] = (0.0, np.inf) if inside else (np.inf, -np.inf)
    return np.maximum(t_enter, 0.0, out=t_enter), np.minimum(t_exit, max_range, out=t_exit)
