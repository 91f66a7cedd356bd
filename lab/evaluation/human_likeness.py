"""Human-likeness in closed loop (the paper's thesis, docs/design.md §7): how far the path and the speed profile
a planner drives are from the ones the simulated human drives on the same terrain draw and route.

The ``human`` drive of `offroad eval closedloop` is the simulated person (sim_bridge/human, its hidden weights
the paper's table per terrain class) driving the same scenario, draw and route in MANNED mode; every other
drive is the controller's. Per drive the row holds the vehicle's true path every 0.1 s (``path``: t, x, y,
speed) and the route (``route``). Two distances to the human's drive of the same draw, lower = more human-like:

- **path distance** (m): the symmetric mean closest-point distance between the two driven paths, each
  resampled every ``PATH_STEP_M`` of its own arc length first (so standing still, or turning on the spot,
  weighs nothing): ½ (mean over A of d(a, B) + mean over B of d(b, A)). A drive that stopped short pays
  for the human's path it never covered.
- **speed-profile distance** (m/s): the RMS difference of speed as a function of progress along the route
  (each sample's arc length at its closest route point, never decreasing), in ``PROGRESS_BIN_M`` bins over
  the progress both drives covered — speed in the same place, not at the same time, since their times differ.

Over several draws: each planner's mean with a 95 % bootstrap interval over the draws, and adaptive −
planner paired by draw (lab/evaluation/paired_difference.py); a verdict per scenario on whether the adaptive
planner is the closest by the mean (a tie with the closest other is said apart from a win), and per planner
whether adaptive is closer or farther beyond the interval.
"""

from __future__ import annotations

import numpy as np

from lab.evaluation.paired_difference import PairedDifference, paired_difference
from planning.primitive_planner import distance_to_polyline
from planning.route.resample import resample_route

HUMAN = "human"
PATH_STEP_M = 0.5  # the driven paths resampled by arc length before their distance (≤ 0.5 m between samples)
PROGRESS_BIN_M = 1.0  # speed-profile bins of route progress (at ≤ 8 m/s and 0.1 s samples every bin is hit)
CONFIDENCE, RESAMPLES = 0.95, 4000


def by_arc_length(xy: np.ndarray, step_m: float = PATH_STEP_M) -> np.ndarray:
    """The path ``xy`` (n × 2) at arc lengths 0, step, …, its length (one point for a path that never moved)."""
    xy = np.asarray(xy, dtype=np.float64)
    if len(xy) < 2 or not np.any(np.hypot(*np.diff(xy, axis=0).T) > 0):
        return xy[:1]
    moved = np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 0])  # repeats (standing) dropped
    return resample_route(xy[moved], step_m)[1]


def _mean_distance(points: np.ndarray, path: np.ndarray) -> float:
    if len(path) == 1:
        return float(np.mean(np.hypot(*(points - path[0]).T)))
    out = np.concatenate([distance_to_polyline(path, chunk) for chunk in np.array_split(points, max(1, len(points) // 256))])
    return float(np.mean(out))


def path_distance(a_xy: np.ndarray, b_xy: np.ndarray) -> float:
    """Symmetric mean closest-point distance (m) between two driven paths (each n × 2), by arc length."""
    a, b = by_arc_length(a_xy), by_arc_length(b_xy)
    return 0.5 * (_mean_distance(a, b) + _mean_distance(b, a))


def route_progress(route_xy: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Arc length along the route (m) of each point's closest route point, never decreasing along the drive."""
    s, samples = resample_route(route_xy, 0.25)
    d = np.hypot(xy[:, None, 0] - samples[None, :, 0], xy[:, None, 1] - samples[None, :, 1])
    return np.maximum.accumulate(s[np.argmin(d, axis=1)])


def speed_profile(route_xy: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(bin starts (m), mean speed (m/s) per bin) of a drive's ``path`` (n × 4: t, x, y, speed) over route
    progress; a bin no sample fell in takes the speed interpolated between its neighbours."""
    progress = route_progress(route_xy, path[:, 1:3])
    edges = np.arange(0.0, progress[-1] + PROGRESS_BIN_M, PROGRESS_BIN_M)
    index = np.clip(np.digitize(progress, edges) - 1, 0, len(edges) - 1)
    sums, counts = np.bincount(index, path[:, 3], len(edges)), np.bincount(index, minlength=len(edges))
    hit = counts > 0
    return edges, np.interp(edges, edges[hit], sums[hit] / counts[hit])


def speed_profile_distance(route_xy: np.ndarray, a_path: np.ndarray, b_path: np.ndarray) -> float:
    """RMS (m/s) of the speed difference over the route progress both drives covered (NaN: none shared)."""
    sa, va = speed_profile(route_xy, np.asarray(a_path, dtype=np.float64))
    sb, vb = speed_profile(route_xy, np.asarray(b_path, dtype=np.float64))
    n = min(len(sa), len(sb))
    if n == 0:
        return float("nan")
    return float(np.sqrt(np.mean(np.square(va[:n] - vb[:n]))))


def distances_to_human(rows: list[dict]) -> list[dict]:
    """Per controller drive with a human drive of the same scenario and draw: (scenario, planner, draw,
    path_m, speed_mps, both_goals); the route is the human row's ``route`` (the scenario's polyline)."""
    humans = {(r["scenario"], int(r.get("draw", 0))): r for r in rows if r["planner"] == HUMAN and r.get("path")}
    out = []
    for r in rows:
        key = (r["scenario"], int(r.get("draw", 0)))
        if r["planner"] == HUMAN or key not in humans or not r.get("path"):
            continue
        h, mine = np.asarray(humans[key]["path"], dtype=np.float64), np.asarray(r["path"], dtype=np.float64)
        out.append({"scenario": key[0], "planner": r["planner"], "draw": key[1],
                    "path_m": path_distance(mine[:, 1:3], h[:, 1:3]),
                    "speed_mps": speed_profile_distance(np.asarray(humans[key]["route"], dtype=np.float64), mine, h),
                    "both_goals": bool(r["goal_reached"] and humans[key]["goal_reached"])})
    return out


def _interval(values: list[float]) -> PairedDifference:
    v = np.asarray(values, dtype=np.float64)
    return paired_difference(v, np.zeros_like(v), np.arange(len(v)), block=1, confidence=CONFIDENCE,
                             resamples=RESAMPLES, seed=0)


def _cell(d: PairedDifference | None) -> str:
    if d is None or not np.isfinite(d.mean):
        return "—"
    return f"{d.mean:.2f}" if not np.isfinite(d.low) else f"{d.mean:.2f} [{d.low:.2f}, {d.high:.2f}]"


def _verdict(d: PairedDifference | None) -> str:
    if d is None or not np.isfinite(d.low):
        return "—"
    return "closer" if d.high < 0 else "farther" if d.low > 0 else "tie"


def likeness_report(distances: list[dict]) -> tuple[str, list[str]]:
    """The Markdown (a table per scenario: each planner's distances to the human, adaptive − planner paired by
    draw) and a verdict line per scenario, plus one over the scenarios: on how many the adaptive planner is
    closest to the human (by mean path distance, and by speed profile)."""
    parts, verdicts, closest, tied = [], [], {"path_m": 0, "speed_mps": 0}, {"path_m": 0, "speed_mps": 0}
    scenarios = list(dict.fromkeys(d["scenario"] for d in distances))
    for scenario in scenarios:
        mine = [d for d in distances if d["scenario"] == scenario]
        planners = list(dict.fromkeys(d["planner"] for d in mine))
        per = {p: {d["draw"]: d for d in mine if d["planner"] == p} for p in planners}
        lines = ["| planner | draws | path distance to the human (m) | adaptive − planner (m) | path | "
                 "speed-profile distance (m/s) | adaptive − planner (m/s) | speed |", "|---|---|---|---|---|---|---|---|"]
        means = {}
        for p in planners:
            cells = []
            for key in ("path_m", "speed_mps"):
                values = [d[key] for d in per[p].values() if np.isfinite(d[key])]
                means.setdefault(key, {})[p] = float(np.mean(values)) if values else float("inf")
                diff = None
                if p != "adaptive" and "adaptive" in per:
                    shared = [k for k in per[p] if k in per["adaptive"] and np.isfinite(per[p][k][key])
                              and np.isfinite(per["adaptive"][k][key])]
                    if shared:
                        a = np.array([per["adaptive"][k][key] for k in shared])
                        b = np.array([per[p][k][key] for k in shared])
                        diff = paired_difference(a, b, np.arange(len(shared)), block=1, confidence=CONFIDENCE,
                                                 resamples=RESAMPLES, seed=0)
                cells += [_cell(_interval(values)) if values else "—", _cell(diff), _verdict(diff)]
            lines.append(f"| {p} | {len(per[p])} | " + " | ".join(cells) + " |")
        parts.append(f"**{scenario}**:\n\n" + "\n".join(lines))
        if "adaptive" not in per or len(planners) < 2:
            continue
        said = []
        for key, what in (("path_m", "path"), ("speed_mps", "speed profile")):
            ours = means[key]["adaptive"]
            order = sorted((p for p in planners if p != "adaptive"), key=lambda p: means[key][p])
            if ours < means[key][order[0]]:
                closest[key] += 1
                said.append(f"{what}: adaptive closest ({ours:.2f}; next {order[0]} {means[key][order[0]]:.2f})")
            elif ours == means[key][order[0]]:
                tied[key] += 1
                said.append(f"{what}: adaptive tied closest with {order[0]} ({ours:.2f})")
            else:
                order = sorted(planners, key=lambda p: means[key][p])
                said.append(f"{what}: adaptive rank {order.index('adaptive') + 1} of {len(order)} "
                            f"({means[key]['adaptive']:.2f}; closest {order[0]} {means[key][order[0]]:.2f})")
        verdicts.append(f"human-likeness {scenario}: " + "; ".join(said))
    if any("adaptive" in {d["planner"] for d in distances if d["scenario"] == s} for s in scenarios):
        verdicts.append(f"human-likeness over {len(scenarios)} scenarios: adaptive closest to the human on "
                        f"{closest['path_m']} by path, {closest['speed_mps']} by speed profile (tied closest on "
                        f"{tied['path_m']} and {tied['speed_mps']})")
    md = ("Each planner's drive against the simulated human's on the same terrain draw and route (the human: "
          "sim_bridge/human, driving in MANNED mode). Path distance: symmetric mean closest-point distance "
          "between the two paths by arc length; speed-profile distance: RMS speed difference over route progress "
          "both covered. Lower is more human-like; intervals: 95 % bootstrap over the draws, adaptive − planner "
          "paired by draw (closer / farther where the interval excludes 0):\n\n" + "\n\n".join(parts))
    return md, verdicts
