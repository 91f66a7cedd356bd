"""One perception step: a LiDAR scan, the ego state and the global route in; the map stack out.

The stage of docs/design.md §3: ``MapBuilder(config, mount).step(MapInputs, now_ns) -> MapStack``. It keeps
no state but the scan history of the accumulation (K = 1 by default: none), so a recorded log
replayed through it gives the recorded maps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.cell_statistics import BinnedCloud, bin_coordinates
from perception.cloud_transform import route_to_map, sensor_to_map
from perception.ego_state import EgoState, SensorMount
from perception.grid_geometry import GridGeometry
from perception.guide_point import guide_point
from perception.map_config import MapConfig
from perception.map_stack import MapStack
from perception.momentum_map import momentum_map
from perception.multires_fill import fill_from_coarser
from perception.obstacle_map import obstacle_map
from perception.potential_field import potential_field
from perception.scan_accumulator import ScanAccumulator


@dataclass(frozen=True)
class MapInputs:
    points_sensor: np.ndarray  # N × 3 float, sensor frame; NaN / inf rows allowed (dropped, counted)
    ego: EgoState
    route_world_xy_m: np.ndarray  # M × 2 global route, world frame


class MapBuilder:
    def __init__(self, config: MapConfig = MapConfig(), mount: SensorMount = SensorMount()):
        self.config = config
        self.mount = mount
        self.geometry = GridGeometry.from_config(config.grid)
        self._accumulator = ScanAccumulator(config.accumulation.scans)

    def statistics(self, inputs: MapInputs) -> BinnedCloud:
        """The per-cell statistics of every level (the points binned once)."""
        points = sensor_to_map(inputs.points_sensor, inputs.ego, self.mount)
        return bin_coordinates(self._accumulator.step(points, inputs.ego), self.geometry)

    def maps(self, binned: BinnedCloud, inputs: MapInputs, stamp_ns: int) -> MapStack:
        cfg, g = self.config, self.geometry
        filled = fill_from_coarser(binned, g, cfg.statistics.min_points_per_cell,
                                   cfg.statistics.unobserved_elevation_m, cfg.statistics.min_points_for_variance)
        obstacles = obstacle_map(filled, g.level_factors, cfg.obstacle)
        guide = guide_point(route_to_map(inputs.route_world_xy_m, inputs.ego), g)
        return MapStack(
            stamp_ns=stamp_ns, geometry=g, ego=inputs.ego,
            elevation_m=filled.mean_z_m, roughness_m2=filled.roughness_m2, obstacle=obstacles,
            potential=potential_field(g.centres_xy, guide.xy_m, obstacles, g.cell_m, cfg.potential_field),
            momentum=momentum_map(g.centres_xy, inputs.ego.velocity_xy_mps, cfg.momentum),
            max_difference_m=filled.max_difference_m, observed_level=filled.observed_level,
            guide_point_xy_m=guide.xy_m, guide_kind=guide.kind, binned=binned,
        )

    def step(self, inputs: MapInputs, now_ns: int) -> MapStack:
        return self.maps(self.statistics(inputs), inputs, now_ns)

    def reset(self) -> None:
        self._accumulator.reset()
