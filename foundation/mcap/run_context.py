"""The route on /route (JSON, once per run at its start): what a replay of the run's planner needs,
with the map grid the run's maps were built on (/perception/map_config)."""

from __future__ import annotations

import numpy as np

ROUTE = "/route"
MAP_CONFIG = "/perception/map_config"
ROUTE_SCHEMA = {"title": "offroad.Route", "type": "object", "properties": {
    "scenario": {"type": "string"}, "origin_lat_deg": {"type": "number"}, "origin_lon_deg": {"type": "number"},
    "utm_zone": {"type": "integer"}, "latitude_deg": {"type": "array"}, "longitude_deg": {"type": "array"},
    "x_m": {"type": "array"}, "y_m": {"type": "array"}}}
MAP_CONFIG_SCHEMA = {"title": "offroad.MapConfig", "type": "object"}


def write_run_context(log, route_xy_m, map_config, now_ns: int, name: str = "") -> None:
    """The route (world frame, metres) and the map configuration, at the start of a run."""
    xy = np.asarray(route_xy_m, dtype=np.float64)
    log.write_json(ROUTE, "offroad.Route", ROUTE_SCHEMA, {"scenario": name, "x_m": xy[:, 0].tolist(),
                                                          "y_m": xy[:, 1].tolist()}, now_ns)
    log.write_json(MAP_CONFIG, "offroad.MapConfig", MAP_CONFIG_SCHEMA, map_config.model_dump(mode="json"), now_ns)
