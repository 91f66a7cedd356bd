"""The learner's two objectives side by side on the same replays: eq. 18's expected distance (the paper's)
and the likelihood (planning/weights/likelihood_loss.py) — selection against the paper's rows and recovery
of the human's hidden weights, each re-learned from the cached frames (replay_cache.relearn), the rest of
the learner's configuration as given; and each objective solved once over every frame of each of the human's
terrain classes (pooled_bound.py: what the learner's own frames reveal about constant per-class weights)."""

from __future__ import annotations

from pathlib import Path

from lab.evaluation.pooled_bound import pooled_run
from lab.evaluation.replay_cache import relearn
from lab.evaluation.tables import markdown_table, write_table_csv
from lab.evaluation.weight_experiments import SCENARIOS, recovery, selection

OBJECTIVES = {"expected_distance": "expected distance (eq. 18, the paper's)", "likelihood": "likelihood"}
POOLED = ", solved once per human terrain class (what the frames reveal)"


def objective_rows(runs, learner) -> list[dict]:
    """One row per (objective, measure): per scenario the selection % or the recovery cosine (✓: argmax agrees),
    for each objective re-learned, then for each solved once per terrain class of the human (pooled_bound.py)."""
    rows = []
    for objective, name in OBJECTIVES.items():
        config = learner.model_copy(update={"objective": objective})
        relearned = [relearn(r, config) for r in runs]
        chosen = _measured(rows, name, relearned)
        if objective == "expected_distance":  # the hidden weights' choice is the same for both objectives
            human = {r["scenario"]: r["hidden_is_optimal_pct"] for r in chosen}
    for objective, name in OBJECTIVES.items():
        config = learner.model_copy(update={"objective": objective})
        _measured(rows, name + POOLED, [pooled_run(r, config)[0] for r in runs])
    rows.append({"objective": "the human's hidden weights", "measure": "selection, optimal + joint %", **human})
    return rows


def _measured(rows: list[dict], name: str, runs) -> list[dict]:
    """Appends ``runs``' selection and recovery rows under ``name``; returns the selection table."""
    chosen, _ = selection(runs)
    rows.append({"objective": name, "measure": "selection, optimal + joint %",
                 **{r["scenario"]: r["ours_is_optimal_pct"] for r in chosen}})
    rows.append({"objective": name, "measure": "recovery cosine (✓ argmax agrees)", **{
        r["scenario"]: (f"{r['cosine']:.3f}" + (" ✓" if r["argmax_agrees"] else "")) if r["frames"] else None
        for r in recovery(runs)}})
    return chosen


def objectives_report(runs, learner, out: Path) -> str:
    rows = objective_rows(runs, learner)
    keys = ["objective", "measure", *SCENARIOS]
    write_table_csv(rows, keys, out / "objectives.csv")
    default = OBJECTIVES[learner.objective]
    return ("The weight learner's objective, each re-learned on the same replayed frames (the rest of the learner as "
            f"onboard; onboard: {default}, σ = {learner.target_spread_m:g} m, min_scale {learner.min_scale:g} for the "
            "likelihood): selection against the paper's rows (the table above) and recovery of the human's hidden "
            "weights. 'Solved once per human terrain class': the objective over every frame of each of the human's "
            "terrain classes in a run instead of the last N (the class is the human's ground truth, evaluation "
            "only; lab/evaluation/pooled_bound.py) — the weights a learner of eq. 21's form would settle on "
            "had it known where the human's class changes, the most its frames say about the human's constant "
            "per-class weights. (A windowed learner's mean weights can still score a higher recovery cosine: the "
            "mean of scattered window directions lies nearer the simplex's centre, and equal weights already score "
            "the recovery table's 'uniform cosine'.)\n\n" + markdown_table(rows, keys, keys, digits=1))
