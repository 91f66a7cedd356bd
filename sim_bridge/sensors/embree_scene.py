"""The terrain as an Embree scene (Intel's Embree through ``embreex``): what the LiDAR sees, outside pybullet.

The LiDAR sees what pybullet's terrain collision group holds: the terrain tiles ``load_terrain``
creates (the vehicle is in another group, so its own body is never hit; the scenarios place no other
bodies). This scene holds those same triangles (``terrain_mesh``: every tile's, same vertices, same
diagonal), so physics stays in pybullet while the rays go to Embree.

Precision: Embree works in float32. The vertices are stored relative to the map's centre, so a
coordinate's rounding is at most 2⁻²⁴ of half the map's size (10 µm on a 320 m map) whatever the
map's offset in the world frame; pybullet holds the same vertices in float32 world coordinates. The
scene is robust (watertight triangle tests): a ray through an edge two triangles share hits one of
them, never neither.

Cost: embreex copies every vertex and triangle into Embree one by one, and the BVH is built on
commit: 5.5–8 s in all for the 320 m, 0.2 m map's 5.1 M triangles (bench/bench_lidar.py), which then
hold about 130 bytes each (0.7 GB). So there is one scene per heightmap (``terrain_scene``), shared
by every caster on it and dropped with the heightmap; its helper processes
(sim_bridge/sensors/embree_team.py) are forked from it once and shared the same way.
"""

from __future__ import annotations

import os
import weakref

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

from sim_bridge.sensors.embree_team import EmbreeTeam
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.world.terrain_body import terrain_mesh


class EmbreeTerrainScene:
    """``heightmap``'s terrain mesh in one committed Embree scene, with the map's centre as its origin."""

    def __init__(self, heightmap: Heightmap):
        vertices, triangles = terrain_mesh(heightmap)
        self.offset = np.array([heightmap.origin_x_m + heightmap.size_x_m / 2,
                                heightmap.origin_y_m + heightmap.size_y_m / 2,
                                float(np.median(heightmap.heights_m))])
        self.triangles = len(triangles)
        self._scene = rtcore_scene.EmbreeScene(robust=True)
        TriangleMesh(self._scene, (vertices - self.offset).astype(np.float32), triangles.astype(np.int32))
        self._scene.run(np.zeros((1, 3), np.float32), np.array([[0.0, 0.0, -1.0]], np.float32))  # commits the BVH
        self._teams: dict[int, EmbreeTeam] = {}

    def team(self, helpers: int) -> EmbreeTeam:
        """This process and ``helpers`` helper processes casting on this scene, forked on first use
        (by this process: a team inherited from a process this one was forked from is not its own)."""
        team = self._teams.get(helpers)
        if team is None or team.owner != os.getpid():
            team = self._teams[helpers] = EmbreeTeam(self._scene, helpers)
        return team


_SCENES: dict[int, EmbreeTerrainScene] = {}


def terrain_scene(heightmap: Heightmap) -> EmbreeTerrainScene:
    """The scene of ``heightmap``: built on first use, kept while the heightmap lives."""
    key = id(heightmap)
    scene = _SCENES.get(key)
    if scene is None:
        scene = _SCENES[key] = EmbreeTerrainScene(heightmap)
        weakref.finalize(heightmap, _SCENES.pop, key, None)  # runs before the id can be reused
    return scene
