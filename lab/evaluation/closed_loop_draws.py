"""Closed-loop drives over several terrain draws (`offroad eval closedloop --draws N`): the verdicts with
confidence that docs/design.md §7 asks for.

Per scenario and planner: goals reached and safety stops over the draws, and the scenario's key metric
(closed_loop_eval.CLOSED_LOOP_KEY; lower is better for both) as its mean over the draws that reached the
goal, with a 95 % bootstrap interval over those draws. The adaptive planner against each fixed row: the
paired difference adaptive − fixed on the draws where both reached the goal (the same terrain, seed and
route per draw, so the terrain's own variation cancels), its 95 % bootstrap interval over the draws
(lab/evaluation/paired_difference.py, one draw per block), and a verdict — better where the interval lies
below 0, worse where above, a tie where it holds 0 (and no verdict from fewer than two shared draws).
Missing a goal the other reached counts against a planner whatever the metric says.
"""

from __future__ import annotations

import numpy as np

from lab.evaluation.closed_loop_eval import CLOSED_LOOP_KEY
from lab.evaluation.human_likeness import HUMAN
from lab.evaluation.paired_difference import PairedDifference, mean_interval, paired_difference

CONFIDENCE = 0.95
RESAMPLES = 4000


def compare(adaptive: dict[int, dict], fixed: dict[int, dict], metric: str) -> tuple[str, PairedDifference | None, int]:
    """(verdict, paired difference adaptive − fixed, shared draws) over the draws both drove."""
    draws = sorted(set(adaptive) & set(fixed))
    goals_a = sum(adaptive[k]["goal_reached"] for k in draws)
    goals_f = sum(fixed[k]["goal_reached"] for k in draws)
    if goals_a < goals_f:
        return "worse (fewer goals)", None, 0
    both = [k for k in draws if adaptive[k]["goal_reached"] and fixed[k]["goal_reached"]]
    if goals_a > goals_f and len(both) < 2:
        return "better (more goals)", None, len(both)
    if len(both) < 2:
        return "no verdict (fewer than 2 shared draws)", None, len(both)
    d = paired_difference(np.array([adaptive[k][metric] for k in both]), np.array([fixed[k][metric] for k in both]),
                          np.arange(len(both)), block=1, confidence=CONFIDENCE, resamples=RESAMPLES, seed=0)
    if goals_a > goals_f:
        return "better (more goals)", d, len(both)
    verdict = "better" if d.high < 0 else "worse" if d.low > 0 else "tie"
    return verdict, d, len(both)


def _fmt(d: PairedDifference | None) -> str:
    if d is None or not np.isfinite(d.mean):
        return "—"
    if not np.isfinite(d.low):
        return f"{d.mean:.3f}"
    return f"{d.mean:.3f} [{d.low:.3f}, {d.high:.3f}]"


def draw_summary(rows: list[dict]) -> tuple[str, list[str]]:
    """The Markdown (a table per scenario: each planner over the draws, and adaptive − that planner) and the
    verdict lines: per scenario, the adaptive planner's goals and stops, against the best fixed row (the
    lowest mean of the key metric) and against the base row."""
    parts, verdicts = [], []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        metric = CLOSED_LOOP_KEY[scenario]
        by_planner: dict[str, dict[int, dict]] = {}
        for r in rows:
            if r["scenario"] == scenario:
                by_planner.setdefault(r["planner"], {})[int(r.get("draw", 0))] = r
        adaptive = by_planner.get("adaptive")
        lines = [f"| planner | draws | goals | safety stops | {metric}: mean [95 % interval] over the goals | "
                 f"adaptive − planner [95 %] | verdict for adaptive |", "|---|---|---|---|---|---|---|"]
        comparisons = {}
        for planner, drives in by_planner.items():
            done = [d[metric] for d in drives.values() if d["goal_reached"]]
            stops = sum(int(d["safety_stops"]) for d in drives.values())
            cell, verdict = "—", "—"
            if planner == HUMAN:
                verdict = "the reference (not ranked)"
            elif adaptive is not None and planner != "adaptive":
                verdict, diff, _ = compare(adaptive, drives, metric)
                comparisons[planner] = (verdict, diff, float(np.mean(done)) if done else float("inf"))
                cell = _fmt(diff)
            lines.append(f"| {planner} | {len(drives)} | {len(done)} | {stops} | {_fmt(mean_interval(done))} | "
                         f"{cell} | {verdict} |")
        parts.append(f"**{scenario}** (key metric: {metric}, lower is better):\n\n" + "\n".join(lines))
        if adaptive is None:
            continue
        goals = sum(d["goal_reached"] for d in adaptive.values())
        stops = sum(int(d["safety_stops"]) for d in adaptive.values())
        solves = sum(int(d.get("weight_solves") or 0) for d in adaptive.values())
        refused = sum(int(d.get("weight_refused") or 0) for d in adaptive.values())
        line = (f"closed loop {scenario} over {len(adaptive)} draws: adaptive reached {goals} goals, {stops} safety "
                f"stops, {refused} of {solves} weight solves refused")
        if comparisons:
            best = min(comparisons, key=lambda p: comparisons[p][2])
            line += f"; against the best fixed row ({best}) {comparisons[best][0]}"
            if "fixed:base" in comparisons:
                line += f"; against fixed:base {comparisons['fixed:base'][0]}"
        verdicts.append(line)
    md = ("Each scenario driven in the simulator over CAN (lockstep, `offroad demo`) on several terrain draws "
          "(draw k: the configuration's seed + k; every planner drives the same draws), with the adaptive weights "
          "and with fixed rows of the paper's table (and `human`, the simulated person: the reference, not "
          "ranked). Intervals: 95 % percentile bootstrap over the draws; the "
          "adaptive planner's difference is paired by draw:\n\n" + "\n\n".join(parts))
    return md, verdicts
