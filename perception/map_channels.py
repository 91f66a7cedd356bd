"""The perception channels of an MCAP log: the maps as a Foxglove Grid, and what they were built from.

/perception/maps      foxglove.Grid in frame map (the world frame; posed at the ego, yawed with it), float32 fields
                      elevation_m, roughness_m2, obstacle, potential, momentum, observed_level
/perception/map_info  JSON: the ego state, sensor mount, guide point, point counts and build time —
                      with the scan on /lidar/points and the route on /route, everything needed to
                      replay the step (`offroad maps` does)
metadata "perception.map_config": the MapConfig of the run, as JSON.
"""

from __future__ import annotations

import json

import numpy as np

from foundation.mcap import foxglove_messages as fm
from foundation.mcap.recorder import McapRecorder
from foundation.mcap.vehicle_frames import MAP, yaw_quaternion
from perception.ego_state import EgoState, SensorMount
from perception.map_config import MapConfig
from perception.map_stack import LAYER_NAMES, MapStack

MAPS = "/perception/maps"
MAP_INFO = "/perception/map_info"
CONFIG_METADATA = "perception.map_config"
GRID_FIELDS = (*LAYER_NAMES, "observed_level")

_VEC = {"type": "array", "items": {"type": "number"}}
MAP_INFO_SCHEMA = {"title": "offroad.MapInfo", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "scan_stamp_ns": {"type": "integer"},
    "ego": {"type": "object", "properties": {"position_m": _VEC, "roll_rad": {"type": "number"},
                                             "pitch_rad": {"type": "number"}, "yaw_rad": {"type": "number"},
                                             "velocity_xy_mps": _VEC}},
    "mount": {"type": "object", "properties": {"translation_m": _VEC, "rotation": {"type": "array"}}},
    "guide_point_map_xy_m": _VEC, "guide_point_world_xy_m": _VEC, "guide_kind": {"type": "string"},
    "points_in": {"type": "integer"}, "points_used": {"type": "integer"},
    "dropped_non_finite": {"type": "integer"}, "dropped_outside": {"type": "integer"},
    "cells_per_level": {"type": "array", "items": {"type": "integer"}},
    "obstacle_cells": {"type": "integer"}, "build_ms": {"type": "number"}}}


def map_to_world_xy(ego: EgoState, xy_map) -> np.ndarray:
    c, s = np.cos(ego.yaw_rad), np.sin(ego.yaw_rad)
    x, y = np.asarray(xy_map, dtype=np.float64).T
    return np.stack([ego.position_m[0] + c * x - s * y, ego.position_m[1] + s * x + c * y], axis=-1)


def write_config(rec: McapRecorder, config: MapConfig) -> None:
    rec.add_metadata(CONFIG_METADATA, {"json": json.dumps(config.model_dump(mode="json"))})


def write_maps(rec: McapRecorder, stack: MapStack, mount: SensorMount, scan_stamp_ns: int, build_ms: float,
               log_ns: int) -> None:
    g, ego = stack.geometry, stack.ego
    layers = {name: stack.layer(name) for name in LAYER_NAMES}
    layers["observed_level"] = stack.observed_level
    corner = map_to_world_xy(ego, (g.x_min_m, g.y_min_m))
    rec.write_proto(MAPS, fm.grid(layers, g.cell_m, tuple(corner), MAP, stack.stamp_ns,
                                  origin_z_m=float(ego.position_m[2]), orientation_xyzw=yaw_quaternion(ego.yaw_rad)),
                    log_ns)
    b = stack.binned
    rec.write_json(MAP_INFO, "offroad.MapInfo", MAP_INFO_SCHEMA, {
        "stamp_ns": stack.stamp_ns, "scan_stamp_ns": scan_stamp_ns,
        "ego": {"position_m": ego.position_m.tolist(), "roll_rad": ego.roll_rad, "pitch_rad": ego.pitch_rad,
                "yaw_rad": ego.yaw_rad, "velocity_xy_mps": ego.velocity_xy_mps.tolist()},
        "mount": {"translation_m": mount.translation_m.tolist(), "rotation": mount.rotation.tolist()},
        "guide_point_map_xy_m": stack.guide_point_xy_m.tolist(),
        "guide_point_world_xy_m": map_to_world_xy(ego, stack.guide_point_xy_m).tolist(),
        "guide_kind": stack.guide_kind, "points_in": b.points_in, "points_used": b.points_used,
        "dropped_non_finite": b.dropped_non_finite, "dropped_outside": b.dropped_outside,
        "cells_per_level": np.bincount(stack.observed_level.ravel(), minlength=g.levels + 1).tolist(),
        "obstacle_cells": int(stack.obstacle.sum()), "build_ms": build_ms}, log_ns)


def ego_from_info(info: dict) -> tuple[EgoState, SensorMount]:
    e, m = info["ego"], info["mount"]
    return (EgoState(np.array(e["position_m"]), e["roll_rad"], e["pitch_rad"], e["yaw_rad"],
                     np.array(e["velocity_xy_mps"])),
            SensorMount(np.array(m["translation_m"]), np.array(m["rotation"])))


def paired_map_records(grids: dict, infos: dict, required: tuple[str, ...], error: type[Exception], file,
                       lost: bool = False) -> list:
    """(info, layers, grid) of every recorded map stack in log-time order: each /perception/maps Grid with the
    /perception/map_info logged at the same time (the two are written together) and its fields as arrays.
    A Grid after the last info record is one a killed writer left without its info: left out. ``lost``: the log
    had damaged bytes (foundation/mcap/log_scan.py), where either of a pair may have been lost: an unpaired one
    is left out too. Otherwise ``error`` (naming ``file`` and the channel) where a Grid has no info record or
    lacks a ``required`` field."""
    out = []
    last_info = max(infos, default=None)
    for log_time in sorted(grids):
        info = infos.get(log_time)
        if info is None:
            if lost or last_info is None or log_time > last_info:
                continue
            raise error(f"{file}: channel {MAP_INFO}: no record for the Grid logged at {log_time} ns")
        layers = fm.grid_layers(grids[log_time])
        absent = [c for c in required if c not in layers]
        if absent:
            raise error(f"{file}: channel {MAPS}: the Grid has no field {', '.join(absent)}")
        out.append((info, layers, grids[log_time]))
    return out
