"""Terrain: heightmaps, terrain classes, the six scenario generators and DEM loading."""

from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, StartPose, TerrainClass

__all__ = ["Heightmap", "Scenario", "StartPose", "TerrainClass"]
