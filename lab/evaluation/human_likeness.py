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

from lab.evaluation.paired_difference import PairedDifference, mean_interval, paired_difference
from planning.primitive_planner import distance_to_polyline
from planning.route.localisation import earliest_nearest
from planning.route.resample import resample_route

HUMAN = "human"
PATH_STEP_M = 0.5  # the driven paths resampled by arc length before their distance (≤ 0.5 m between samples)
PROGRESS_BIN_M = 1.0  # speed-profile bins of route progress (at ≤ 8 m/s and 0.1 s samples every bin is hit)
SEARCH_AHEAD_M = 25.0  # route progress searched this far ahead of the last (0.1 s samples move ≤ 1 m)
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
    """Arc length along the route (m) of each point's closest route point, searched forward of the last one
    only (``SEARCH_AHEAD_M``), and there on the earliest pass as near as the nearest (within 2 m of it:
    planning/route/localisation.py), so a route that comes back near itself is not skipped along."""
    s, samples = resample_route(route_xy, 0.25)
    out = np.empty(len(xy))
    k = earliest_nearest(np.hypot(samples[:, 0] - xy[0, 0], samples[:, 1] - xy[0, 1]))
    for i, (x, y) in enumerate(xy):
        hi = int(np.searchsorted(s, s[k] + SEARCH_AHEAD_M)) + 1
        k += earliest_nearest(np.hypot(samples[k:hi, 0] - x, samples[k:hi, 1] - y))  # the nearest of the first pass
        out[i] = s[k]
    return out


def speed_profile(route_xy: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Mean speed (m/s) per ``PROGRESS_BIN_M`` bin of route progress from the start, up to the bin the drive
    ended in, of a drive's ``path`` (n × 4: t, x, y, speed); a bin no sample fell in takes the speed
    interpolated between its neighbours. Speed is unsigned: reversing counts in the bin progress holds."""
    progress = route_progress(route_xy, path[:, 1:3])
    index = (progress // PROGRESS_BIN_M).astype(np.intp)
    bins = int(index[-1]) + 1
    sums, counts = np.bincount(index, path[:, 3], bins), np.bincount(index, minlength=bins)
    hit = counts > 0
    centres = np.arange(bins)
    return np.interp(centres, centres[hit], sums[hit] / counts[hit])


def speed_profile_distance(route_xy: np.ndarray, a_path: np.ndarray, b_path: np.ndarray) -> float:
    """RMS (m/s) of the speed difference over route progress up to the farther of the two drives' ends; past a
    drive's end its speed is 0 (a drive that stopped short pays for the stretch it never drove)."""
    va = speed_profile(route_xy, np.asarray(a_path, dtype=np.float64))
    vb = speed_profile(route_xy, np.asarray(b_path, dtype=np.float64))
    n = max(len(va), len(vb))
    va, vb = np.pad(va, (0, n - len(va))), np.pad(vb, (0, n - len(vb)))
    return float(np.sqrt(np.mean(np.square(va - vb))))


def _finite_path(row: dict) -> np.ndarray:
    """The row's path as an (n, 4) array; ValueError naming the drive for one that is empty or not finite."""
    path = np.asarray(row["path"], dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 4 or len(path) == 0 or not np.all(np.isfinite(path)):
        raise ValueError(f"closed-loop drive {row['scenario']} / {row['planner']} / draw {row.get('draw', 0)}: "
                         f"its path must be finite (t, x, y, speed) rows, got shape {path.shape}")
    return path


def distances_to_human(rows: list[dict]) -> list[dict]:
    """Per controller drive with a human drive of the same scenario and draw: (scenario, planner, draw,
    path_m, speed_mps); the route is the human row's ``route`` (the scenario's polyline)."""
    humans = {(r["scenario"], int(r.get("draw", 0))): r for r in rows if r["planner"] == HUMAN and r.get("path")}
    out = []
    for r in rows:
        key = (r["scenario"], int(r.get("draw", 0)))
        if r["planner"] == HUMAN or key not in humans or not r.get("path"):
            continue
        h, mine = _finite_path(humans[key]), _finite_path(r)
        out.append({"scenario": key[0], "planner": r["planner"], "draw": key[1],
                    "path_m": path_distance(mine[:, 1:3], h[:, 1:3]),
                    "speed_mps": speed_profile_distance(np.asarray(humans[key]["route"], dtype=np.float64), mine, h)})
    return out


def _cell(d: PairedDifference | None) -> str:
    if d is None or not np.isfinite(d.mean):
        return "—"
    return f"{d.mean:.2f}" if not np.isfinite(d.low) else f"{d.mean:.2f} [{d.low:.2f}, {d.high:.2f}]"


def _verdict(d: PairedDifference | None) -> str:
    if d is None or not np.isfinite(d.low):
        return "—"
    return "closer" if d.high < 0 else "farther" if d.low > 0 else "tie"


def _paired(per: dict, a: str, b: str, key: str) -> PairedDifference | None:
    """a − b on ``key`` paired by draw over the draws both have finite (None: no such draw)."""
    shared = [k for k in per[b] if k in per[a] and np.isfinite(per[a][k][key]) and np.isfinite(per[b][k][key])]
    if not shared:
        return None
    return paired_difference(np.array([per[a][k][key] for k in shared]), np.array([per[b][k][key] for k in shared]),
                             np.arange(len(shared)), block=1, confidence=CONFIDENCE, resamples=RESAMPLES, seed=0)


def _closest(per: dict, planners: list[str], key: str, what: str) -> tuple[str, str]:
    """(outcome, text) for the adaptive planner on ``key``: "win" (the lowest mean, and below the runner-up
    beyond the paired interval), "tie" (the lowest or an equal mean, but the interval holds 0 or there is no
    interval — one draw: closest by the mean only), or "rank" (another is lower). Means over the draws every
    planner has."""
    draws = set.intersection(*(set(k for k, d in per[p].items() if np.isfinite(d[key])) for p in planners))
    if not draws:
        return "none", f"{what}: no draw every planner drove"
    means = {p: float(np.mean([per[p][k][key] for k in draws])) for p in planners}
    ours = means["adaptive"]
    runner = min((p for p in planners if p != "adaptive"), key=lambda p: means[p])
    if ours > means[runner]:
        order = sorted(planners, key=lambda p: means[p])
        return "rank", (f"{what}: adaptive rank {order.index('adaptive') + 1} of {len(order)} ({ours:.2f}; closest "
                        f"{order[0]} {means[order[0]]:.2f})")
    d = _paired(per, "adaptive", runner, key)
    if ours < means[runner] and d is not None and np.isfinite(d.high) and d.high < 0:
        return "win", f"{what}: adaptive closest ({ours:.2f}; next {runner} {means[runner]:.2f}, beyond the interval)"
    why = "one draw, no interval" if d is None or not np.isfinite(d.high) else "the interval holds 0"
    if ours == means[runner]:
        return "tie", f"{what}: adaptive tied closest with {runner} ({ours:.2f}; {why})"
    return "tie", (f"{what}: adaptive closest by the mean only ({ours:.2f}; next {runner} {means[runner]:.2f}; "
                   f"{why})")


def likeness_report(distances: list[dict]) -> tuple[str, list[str]]:
    """The Markdown (a table per scenario: each planner's distances to the human, adaptive − planner paired by
    draw) and a verdict line per scenario, plus one over the scenarios: on how many the adaptive planner is
    the closest to the human beyond the interval, and on how many it is tied closest (by path distance, and by
    speed profile) — a tie is never counted as a win."""
    parts, verdicts = [], []
    counts = {key: {"win": 0, "tie": 0} for key in ("path_m", "speed_mps")}
    scenarios = list(dict.fromkeys(d["scenario"] for d in distances))
    for scenario in scenarios:
        mine = [d for d in distances if d["scenario"] == scenario]
        planners = list(dict.fromkeys(d["planner"] for d in mine))
        per = {p: {d["draw"]: d for d in mine if d["planner"] == p} for p in planners}
        lines = ["| planner | draws | path distance to the human (m) | adaptive − planner (m) | path | "
                 "speed-profile distance (m/s) | adaptive − planner (m/s) | speed |", "|---|---|---|---|---|---|---|---|"]
        for p in planners:
            cells = []
            for key in ("path_m", "speed_mps"):
                values = [d[key] for d in per[p].values() if np.isfinite(d[key])]
                diff = _paired(per, "adaptive", p, key) if p != "adaptive" and "adaptive" in per else None
                mean = mean_interval(values, CONFIDENCE, RESAMPLES) if values else None
                cells += [_cell(mean), _cell(diff), _verdict(diff)]
            lines.append(f"| {p} | {len(per[p])} | " + " | ".join(cells) + " |")
        parts.append(f"**{scenario}**:\n\n" + "\n".join(lines))
        if "adaptive" not in per or len(planners) < 2:
            continue
        said = []
        for key, what in (("path_m", "path"), ("speed_mps", "speed profile")):
            outcome, text = _closest(per, planners, key, what)
            counts[key][outcome] = counts[key].get(outcome, 0) + 1
            said.append(text)
        verdicts.append(f"human-likeness {scenario}: " + "; ".join(said))
    if any("adaptive" in {d["planner"] for d in distances if d["scenario"] == s} for s in scenarios):
        verdicts.append(f"human-likeness over {len(scenarios)} scenarios: adaptive closest to the human beyond the "
                        f"interval on {counts['path_m']['win']} by path, {counts['speed_mps']['win']} by speed profile; "
                        f"closest by the mean only or tied (not beyond the interval) on {counts['path_m']['tie']} and "
                        f"{counts['speed_mps']['tie']}")
    md = ("Each planner's drive against the simulated human's on the same terrain draw and route (the human: "
          "sim_bridge/human, driving in MANNED mode). Path distance: symmetric mean closest-point distance "
          "between the two paths by arc length; speed-profile distance: RMS speed difference over route progress "
          "up to the farther drive's end (0 m/s past a drive's own end). Lower is more human-like; intervals: 95 % "
          "bootstrap over the draws, adaptive − planner paired by draw (closer / farther where the interval "
          "excludes 0; a tie otherwise):\n\n" + "\n\n".join(parts))
    return md, verdicts
