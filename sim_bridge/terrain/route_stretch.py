"""A stretch of a scenario: a length of its route on the terrain around it, cut from the full-size world.

The closed-loop evaluation drives many short drives. Shrinking the world to shorten them also shrinks its
layout — a built-in scenario is drawn for 320 m and scales with the extent, so in a 100 m world the
long_curve's radius is 28 m, not 90 m — and the CNN-LSTM, trained on 320 m worlds, then predicts on
geometry it never saw (measured 2026-12-25 on long_curve: the prediction 0.39 / 0.83 / 2.58 m off the
route over its first 1 s / 1–3 s / 3–6 s in the 100 m world, 0.08 / 0.15 / 0.44 m over the first 120 m of
the 320 m one).
A stretch keeps the full-size world's terrain and route as they are and cuts out ``length_m`` of the route,
centred on the part of it that crosses the scenario's own terrain class (the ramp, the crossing; the
route's middle where the class covers all of it or none), with the terrain within ``margin_m`` of that
stretch: the same ground, at the same world coordinates, at the cost of a short drive.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from planning.route.resample import arc_lengths
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, TerrainClass, start_on_route


def stretch_span(scenario: Scenario, length_m: float) -> tuple[float, float]:
    """(start, end) arc length of the stretch: ``length_m`` long, centred on the route's span over terrain of
    a class other than BASE (its middle where every point or none is of such a class), kept within the route."""
    s = arc_lengths(scenario.route_xy_m)
    own = np.flatnonzero(scenario.class_at(*scenario.route_xy_m.T) != TerrainClass.BASE)
    centre = 0.5 * (s[own[0]] + s[own[-1]]) if 0 < len(own) < len(s) else 0.5 * s[-1]
    start = float(np.clip(centre - 0.5 * length_m, 0.0, s[-1] - length_m))
    return start, start + length_m


def route_between(route_xy_m: np.ndarray, start_m: float, end_m: float) -> np.ndarray:
    """The route from arc length ``start_m`` to ``end_m``: both ends interpolated, its points between kept."""
    s = arc_lengths(route_xy_m)
    inside = (s > start_m + 1e-6) & (s < end_m - 1e-6)
    ends = np.stack([np.interp([start_m, end_m], s, route_xy_m[:, k]) for k in (0, 1)], axis=1)
    return np.concatenate([ends[:1], route_xy_m[inside], ends[1:]])


def route_stretch(scenario: Scenario, length_m: float, margin_m: float) -> Scenario:
    """``scenario`` cut to ``length_m`` of its route (``stretch_span``) and the terrain within ``margin_m`` of it
    (clipped to the world): the same heights and classes at the same world coordinates, the start on the
    stretch's first point facing along it. A route no longer than ``length_m`` is returned whole.
    ``ValueError`` for a length or margin that is not positive."""
    if not (np.isfinite(length_m) and length_m > 0):
        raise ValueError(f"stretch length must be a positive number of metres, got {length_m}")
    if not (np.isfinite(margin_m) and margin_m > 0):
        raise ValueError(f"stretch margin must be a positive number of metres, got {margin_m}")
    if scenario.route_length_m <= length_m:
        return scenario
    start_m, end_m = stretch_span(scenario, length_m)
    route = route_between(scenario.route_xy_m, start_m, end_m)
    hm = scenario.heightmap
    ny, nx = hm.shape
    lo = np.floor((route.min(axis=0) - margin_m - (hm.origin_x_m, hm.origin_y_m)) / hm.cell_m).astype(int)
    hi = np.ceil((route.max(axis=0) + margin_m - (hm.origin_x_m, hm.origin_y_m)) / hm.cell_m).astype(int)
    i0, j0 = np.maximum(lo, 0)
    i1, j1 = np.minimum(hi, (nx - 1, ny - 1))
    heights = Heightmap(np.ascontiguousarray(hm.heights_m[j0:j1 + 1, i0:i1 + 1]), hm.cell_m,
                        float(hm.origin_x_m + i0 * hm.cell_m), float(hm.origin_y_m + j0 * hm.cell_m))
    return dataclasses.replace(
        scenario, heightmap=heights, classes=np.ascontiguousarray(scenario.classes[j0:j1 + 1, i0:i1 + 1]),
        route_xy_m=route, start=start_on_route(route),
        metadata={**scenario.metadata, "stretch": {"start_m": round(start_m, 3), "end_m": round(end_m, 3),
                                                   "margin_m": margin_m,
                                                   "route_length_m": round(scenario.route_length_m, 3)}})
