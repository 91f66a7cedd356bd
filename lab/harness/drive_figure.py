"""A picture of one closed-loop drive: the path over the terrain's shaded relief, coloured by speed, with
the route, the start, the standstills, the safety stops (the gate's transitions into SOFT_STOP or ESTOP,
where the vehicle was at that moment) and the goal — and, beside it, the perception maps the planner read
at one moment of the drive (M_h, M_r, M_f, M_u of paper §3.1, in the ego's map frame, the planned trajectory on top).

Written by `offroad demo` beside each run's log, so a drive can be judged at a glance before its MCAP log
is opened in Foxglove.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foundation.output_file import save_figure
from sim_bridge.terrain.scenario import Scenario

STANDING_MPS = 0.2  # a sample slower than this, after the start, is a stop on the picture


@dataclass(frozen=True)
class DriveTrace:
    """What the figure draws: the vehicle's path (world frame) with its speed, every 0.1 s, and the simulated
    time of each sample (``t_s``; None: safety stops cannot be placed on the path)."""

    x_m: np.ndarray
    y_m: np.ndarray
    speed_mps: np.ndarray
    t_s: np.ndarray | None = None


def is_safety_stop(name: str, detail: str) -> bool:
    """A safety event that is a stop: the gate's transition into SOFT_STOP or ESTOP (DemoSummary.safety_stops)."""
    return name == "transition" and ("-> SOFT_STOP" in detail or "-> ESTOP" in detail)


def safety_stop_points(trace: DriveTrace, events) -> np.ndarray:
    """(k, 2): where the vehicle was (its sample nearest in time) at each safety stop of ``events``, the
    controller's (stamp_ns, name, detail) safety events; none where the trace has no times."""
    stamps = [t for t, name, detail in events if is_safety_stop(name, detail)]
    if not stamps or trace.t_s is None or len(trace.t_s) == 0:
        return np.zeros((0, 2))
    k = np.abs(np.asarray(trace.t_s)[None, :] - np.asarray(stamps, dtype=np.float64)[:, None] / 1e9).argmin(axis=1)
    return np.column_stack([trace.x_m[k], trace.y_m[k]])


def stop_points(trace: DriveTrace) -> np.ndarray:
    """(k, 2) where the vehicle came to a stand after it had moved (the first sample of each stand)."""
    moving = trace.speed_mps >= STANDING_MPS
    if not moving.any():
        return np.zeros((0, 2))
    after_start = np.arange(len(moving)) > np.argmax(moving)
    starts = after_start & ~moving & np.concatenate([[False], moving[:-1]])
    return np.column_stack([trace.x_m[starts], trace.y_m[starts]])


def drive_figure(scenario: Scenario, trace: DriveTrace, maps, plan_xy_m: np.ndarray | None, title: str,
                 out_png: Path, safety_events=()) -> Path:
    """Write the figure to ``out_png``. ``maps``: a map stack of the drive (None: the terrain panel alone);
    ``plan_xy_m``: the plan made on it, world frame (None: none drawn); ``safety_events``: the controller's
    (stamp_ns, name, detail) safety events, whose stops are marked on the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LightSource

    h = scenario.heightmap
    extent = (h.origin_x_m, h.origin_x_m + h.size_x_m, h.origin_y_m, h.origin_y_m + h.size_y_m)
    layers = [] if maps is None else [("M_h elevation (m)", maps.elevation_m, "terrain"),
                                      ("M_r roughness (m²)", maps.roughness_m2, "magma"),
                                      ("M_f potential field", maps.potential, "viridis"),
                                      ("M_u ego momentum", maps.momentum, "coolwarm")]
    fig = plt.figure(figsize=(13.0, 6.2) if layers else (7.0, 6.2), dpi=110)
    grid = fig.add_gridspec(2, 3 if layers else 1, width_ratios=[2.2, 1, 1] if layers else [1])
    ax = fig.add_subplot(grid[:, 0])
    relief = LightSource(azdeg=315, altdeg=45).hillshade(h.heights_m.astype(np.float64), vert_exag=2.0,
                                                         dx=h.cell_m, dy=h.cell_m)
    ax.imshow(relief, cmap="gray", origin="lower", extent=extent, vmin=0.0, vmax=1.0)
    route = scenario.route_xy_m
    ax.plot(route[:, 0], route[:, 1], "--", color="white", lw=1.2, label="route")
    path = ax.scatter(trace.x_m, trace.y_m, c=trace.speed_mps, cmap="plasma", s=4, vmin=0.0,
                      vmax=max(float(np.max(trace.speed_mps, initial=0.0)), 1.0), label="driven")
    fig.colorbar(path, ax=ax, shrink=0.7, label="speed (m/s)")
    if len(trace.x_m):
        ax.plot(trace.x_m[0], trace.y_m[0], "o", color="white", ms=7, mec="black", label="start")
    stops = stop_points(trace)
    if len(stops):
        ax.plot(stops[:, 0], stops[:, 1], "o", mfc="none", mec="cyan", ms=8, label="standstills")
    safety = safety_stop_points(trace, safety_events)
    if len(safety):
        ax.plot(safety[:, 0], safety[:, 1], "X", color="red", ms=11, mec="white", label="safety stops")
    ax.plot(*route[-1], "*", color="lime", ms=16, mec="black", label="goal")
    if maps is not None:
        e = maps.ego.position_m
        ax.plot(e[0], e[1], "s", color="red", ms=7, mec="white", label="maps at")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower right", fontsize=8, framealpha=0.7)
    ax.set_aspect("equal")
    if layers:
        g = maps.geometry
        map_extent = (g.x_min_m, g.x_max_m, g.y_min_m, g.y_max_m)
        local = None
        if plan_xy_m is not None and len(plan_xy_m):
            c, s = np.cos(maps.ego.yaw_rad), np.sin(maps.ego.yaw_rad)
            d = np.asarray(plan_xy_m, dtype=np.float64) - maps.ego.position_m[:2]
            local = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
        for i, (name, layer, cmap) in enumerate(layers):
            m = fig.add_subplot(grid[i // 2, 1 + i % 2])
            shown = m.imshow(np.asarray(layer, dtype=np.float64), cmap=cmap, origin="lower", extent=map_extent)
            fig.colorbar(shown, ax=m, shrink=0.75)
            if local is not None:
                m.plot(local[:, 0], local[:, 1], color="white", lw=1.5)
            m.plot(0.0, 0.0, ">", color="red", ms=6)
            m.set_title(name, fontsize=9)
            m.tick_params(labelsize=7)
    fig.tight_layout()
    out_png = save_figure(fig, out_png)
    plt.close(fig)
    return out_png
