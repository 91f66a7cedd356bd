"""What a run's logs hold for replaying the planner: each map stack as recorded (/perception/maps with
its /perception/map_info: the ego state it was built in), the route (/route) and the map grid
(/perception/map_config, or the metadata ``perception.map_config`` of `offroad sim` logs). Pass every
file of a rotated run: the route is written once, at its start. A file that is not MCAP, breaks off, or lacks
one of them is a ReplayError naming the file and the channel."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.Grid_pb2 import Grid

from foundation.mcap.log_scan import scan_log
from foundation.mcap.run_context import MAP_CONFIG, ROUTE
from perception.ego_state import EgoState
from perception.grid_geometry import GridGeometry
from perception.map_channels import CONFIG_METADATA, MAP_INFO, MAPS, ego_from_info, paired_map_records
from perception.map_config import MapConfig

LAYERS = ("elevation_m", "roughness_m2", "potential", "momentum")


class ReplayError(ValueError):
    """A log the planner cannot be replayed on; the message names the file and what is missing."""


@dataclass(frozen=True)
class RecordedStack:
    """A map stack as recorded: the layers the planner and the network read, on the run's grid."""

    stamp_ns: int
    geometry: GridGeometry
    ego: EgoState
    elevation_m: np.ndarray
    roughness_m2: np.ndarray
    potential: np.ndarray
    momentum: np.ndarray

    def layer(self, name: str) -> np.ndarray:
        if name not in LAYERS:
            raise KeyError(f"a recorded stack holds {', '.join(LAYERS)}, not {name!r}")
        return getattr(self, name)


@dataclass(frozen=True)
class RecordedRun:
    files: tuple[Path, ...]
    stacks: list[RecordedStack]  # in time order
    route_xy_m: np.ndarray  # (n, 2) world frame
    map_config: MapConfig


def read_recorded_run(files) -> RecordedRun:
    files = tuple(Path(f) for f in files)
    if not files:
        raise ReplayError("no log files given")
    grids: dict[int, Grid] = {}
    infos: dict[int, dict] = {}
    route = None
    config = None
    lost = False
    for path in files:
        if not path.exists():
            raise ReplayError(f"{path}: no such log file")

        def on_message(channel, message, path=path):
            nonlocal route, config
            try:
                if channel.topic == MAPS:
                    grids[message.log_time] = Grid.FromString(message.data)
                elif channel.topic == MAP_INFO:
                    infos[message.log_time] = json.loads(message.data)
                elif channel.topic == MAP_CONFIG:
                    config = MapConfig.model_validate(json.loads(message.data))
                else:
                    r = json.loads(message.data)
                    route = np.column_stack([r["x_m"], r["y_m"]]).astype(np.float64)
            except Exception as exc:  # noqa: BLE001 - an undecodable message is named with its channel
                raise ReplayError(f"{path}: channel {channel.topic}: a message does not decode "
                                  f"({type(exc).__name__}: {exc})") from exc

        try:
            scan = scan_log(path, on_message, topics=(MAPS, MAP_INFO, ROUTE, MAP_CONFIG))
        except ReplayError:
            raise
        except (OSError, ValueError) as exc:
            raise ReplayError(f"{path}: not a readable MCAP log ({exc})") from exc
        # a killed or damaged log is read up to its last complete record, past what did not read
        lost = lost or bool(scan.damaged) or scan.truncated is not None
        config = config or _map_config(path)
    if not grids:
        raise ReplayError(f"{files[0]}: channel {MAPS} holds no map stack (record with [recording] maps = true)")
    if route is None:
        raise ReplayError(f"{files[0]}: no {ROUTE} channel: the planner needs the route the run followed "
                          f"(written once at a run's start: pass all of its files)")
    config = config or MapConfig()
    geometry = GridGeometry.from_config(config.grid)
    stacks = []
    for info, layers, _ in paired_map_records(grids, infos, LAYERS, ReplayError, files[0], lost=lost):
        if layers["elevation_m"].shape != geometry.shape:
            raise ReplayError(f"{files[0]}: channel {MAPS}: grids of {layers['elevation_m'].shape} cells, the run's "
                              f"map configuration gives {geometry.shape}")
        ego, _ = ego_from_info(info)
        stacks.append(RecordedStack(int(info["stamp_ns"]), geometry, ego,
                                    *(layers[c].astype(np.float64) for c in LAYERS)))
    return RecordedRun(files, stacks, route, config)


def _map_config(path: Path) -> MapConfig | None:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        for record in make_reader(fh).iter_metadata():
            if record.name == CONFIG_METADATA:
                return MapConfig.model_validate(json.loads(record.metadata["json"]))
    return None
