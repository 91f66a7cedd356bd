"""Why the weight learner refuses its solves: every solve of the replayed runs, refused or adopted, beside what
its window held — how many candidates each frame left the weights to choose among, and how far the
prediction lies from the nearest of them (d of eq. 16).

A solve is refused where its fit goes flat (Σw < min_scale: "not confident", or every weight at 0: "no
direction"): the candidates near the prediction (eq. 19's target q) are no cheaper on any cost than the others.
Two things make that likely, and this report counts each: a window whose frames kept few candidates (a
median below FEW_CANDIDATES: the stages leave the weights little to tell apart) and a window whose prediction
passes far from every candidate (a median nearest distance above FAR_M: the target then spreads over
candidates none of which follows it). The rest — many candidates, one of them near the prediction — are
refusals of the costs themselves: the prediction goes where no cost says it should.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from lab.evaluation.replay_cache import learner_frame_at
from lab.evaluation.tables import markdown_table, write_table_csv
from lab.evaluation.weight_experiments import SCENARIOS
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_frame import WeightFrame
from planning.weights.weight_learner import WeightLearner
from planning.weights.weight_solver import REFUSAL_CAUSES, refusal_cause

FEW_CANDIDATES = 20  # a window's median candidates per frame below this: few for the weights to choose among
FAR_M = 1.0  # a window's median distance from the prediction to its nearest candidate above this: far
WINDOW_KINDS = ("many, near", "few, near", "many, far", "few, far")


def window_kind(frames: list[WeightFrame]) -> str:
    """Which of WINDOW_KINDS a solve's window is (module docstring)."""
    few = float(np.median([len(f) for f in frames])) < FEW_CANDIDATES
    far = float(np.median([float(np.min(f.distances_m)) for f in frames])) > FAR_M
    return f"{'few' if few else 'many'}, {'far' if far else 'near'}"


def run_solves(run, config: WeightConfig | None = None) -> list[tuple[bool, str, str]]:
    """(adopted, refusal cause or "", window kind) of every solve the learner of ``config`` makes on the run's
    frames, in order — the same solves as replay_cache.relearn's."""
    config = (config or WeightConfig()).model_copy(update={"threaded": False})
    learner = WeightLearner(config, threaded=False)
    solves = []
    for k in range(len(run.stamp_ns)):
        frame = learner_frame_at(run, k)
        sol = learner.submit(frame) if frame is not None else None
        if sol is not None:
            solves.append((sol.ok, "" if sol.ok else refusal_cause(sol.reason), window_kind(learner.window())))
    return solves


def refusal_rows(runs, config: WeightConfig | None = None) -> list[dict]:
    """Per scenario: solves, refused (share, by cause), and per window kind its share of the solves and how many
    of its solves were refused."""
    by_scenario: dict[str, list] = {}
    for run in runs:
        by_scenario.setdefault(run.scenario, []).extend(run_solves(run, config))
    rows = []
    for scenario in [s for s in SCENARIOS if s in by_scenario] + sorted(set(by_scenario) - set(SCENARIOS)):
        solves = by_scenario[scenario]
        n = len(solves)
        refused = [s for s in solves if not s[0]]
        causes = Counter(s[1] for s in refused)
        row = {"scenario": scenario, "solves": n, "refused": len(refused),
               "refused_pct": 100.0 * len(refused) / n if n else float("nan"),
               **{f"cause_{c.replace(' ', '_')}": causes.get(c, 0) for c in REFUSAL_CAUSES}}
        for kind in WINDOW_KINDS:
            of_kind = [s for s in solves if s[2] == kind]
            key = kind.replace(", ", "_")
            row[f"{key}_pct_of_solves"] = 100.0 * len(of_kind) / n if n else float("nan")
            row[f"{key}_refused_pct"] = (100.0 * sum(not s[0] for s in of_kind) / len(of_kind)
                                        if of_kind else float("nan"))
        rows.append(row)
    return rows


def refusals_report(runs, out: Path, config: WeightConfig | None = None) -> str:
    """refusals.csv and the Markdown table: the refusals by cause and by window kind."""
    rows = refusal_rows(runs, config)
    kinds = [k.replace(", ", "_") for k in WINDOW_KINDS]
    keys = ["scenario", "solves", "refused", "refused_pct", *[f"cause_{c.replace(' ', '_')}" for c in REFUSAL_CAUSES],
            *[f"{k}_{part}" for k in kinds for part in ("pct_of_solves", "refused_pct")]]
    write_table_csv(rows, keys, out / "refusals.csv")
    for r in rows:
        r["causes"] = ", ".join(f"{c} {r[f'cause_' + c.replace(' ', '_')]}" for c in REFUSAL_CAUSES
                                if r[f"cause_{c.replace(' ', '_')}"]) or "—"
        for k in kinds:
            share, refused = r[f"{k}_pct_of_solves"], r[f"{k}_refused_pct"]
            r[k] = f"{share:.0f} % of solves, {refused:.0f} % refused" if np.isfinite(refused) else "none"
    headers = ["scenario", "solves", "refused %", "by cause", *[f"{k}" for k in WINDOW_KINDS]]
    return (f"The weight learner's refused solves by cause, and by what the solve's window held: candidates per frame "
            f"(median; few: < {FEW_CANDIDATES}) and the prediction's distance to the nearest candidate (median; far: "
            f"> {FAR_M:g} m). A solve is refused where the fit goes flat: the candidates near the prediction are no "
            f"cheaper on any cost than the rest (lab/evaluation/refusal_report.py).\n\n"
            + markdown_table(rows, ["scenario", "solves", "refused_pct", "causes", *kinds], headers, digits=1))
