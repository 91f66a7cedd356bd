"""Load a Heightmap into pybullet as a grid of triangle-mesh tiles.

Meshes rather than a pybullet heightfield because of the LiDAR: its grazing rays walk hundreds of
heightfield cells but few mesh BVH nodes, so a 64 × 1024-ray scan over 100 m costs several times
less on meshes. pybullet limits one mesh to 131,072 vertices, so the map is cut into tiles of
``tile_samples``² (default 257² = 65,536) that share their edge samples (no seams). Triangles split
each cell along the diagonal from (i+1, j) to (i, j+1), as Heightmap.height_at does, so the surface
the vehicle and the LiDAR touch is exactly that one.
"""

from __future__ import annotations

import numpy as np
from pybullet_utils.bullet_client import BulletClient

from sim_bridge.terrain.heightmap import Heightmap

TERRAIN_COLLISION_GROUP = 0x1
DEFAULT_TILE_SAMPLES = 257
MAX_MESH_VERTICES = 131_072  # pybullet's B3_MAX_NUM_VERTICES


def tile_mesh(heights: np.ndarray, x0_m: float, y0_m: float, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) and triangle indices (3·M,) of one tile of heights (rows = y)."""
    ny, nx = heights.shape
    jj, ii = np.mgrid[0:ny, 0:nx]
    vertices = np.stack([x0_m + ii.ravel() * cell_m, y0_m + jj.ravel() * cell_m, heights.ravel()], axis=1)
    a = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    b, c, d = a + 1, a + nx, a + nx + 1  # b = (i+1, j), c = (i, j+1), d = (i+1, j+1)
    indices = np.stack([a, b, c, b, d, c], axis=1).ravel()
    return vertices, indices


def terrain_mesh(heightmap: Heightmap) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) and triangles (M, 3) of the whole map: the triangles of every tile ``load_terrain``
    creates (tiles share their edge samples and split each cell the same way), for a ray caster that
    sees the terrain pybullet holds without going through pybullet."""
    vertices, indices = tile_mesh(heightmap.heights_m.astype(np.float64), heightmap.origin_x_m,
                                  heightmap.origin_y_m, heightmap.cell_m)
    return vertices, indices.reshape(-1, 3)


def load_terrain(client: BulletClient, heightmap: Heightmap, lateral_friction: float = 0.8,
                 tile_samples: int = DEFAULT_TILE_SAMPLES) -> list[int]:
    """Create static mesh bodies covering ``heightmap``; returns their body ids."""
    if tile_samples < 3 or tile_samples ** 2 > MAX_MESH_VERTICES:
        raise ValueError(f"tile_samples must be in [3, {int(MAX_MESH_VERTICES ** 0.5)}], got {tile_samples}")
    h = heightmap.heights_m.astype(np.float64)
    ny, nx = h.shape
    step = tile_samples - 1
    bodies = []
    for j0 in range(0, ny - 1, step):
        for i0 in range(0, nx - 1, step):
            tile = h[j0:min(j0 + tile_samples, ny), i0:min(i0 + tile_samples, nx)]
            vertices, indices = tile_mesh(tile, heightmap.origin_x_m + i0 * heightmap.cell_m,
                                          heightmap.origin_y_m + j0 * heightmap.cell_m, heightmap.cell_m)
            shape = client.createCollisionShape(client.GEOM_MESH, vertices=vertices.tolist(), indices=indices.tolist(),
                                                flags=client.GEOM_FORCE_CONCAVE_TRIMESH)
            body = client.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape)
            client.changeDynamics(body, -1, lateralFriction=lateral_friction)
            client.setCollisionFilterGroupMask(body, -1, TERRAIN_COLLISION_GROUP, 0xFFFF)
            bodies.append(body)
    return bodies
