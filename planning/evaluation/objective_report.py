"""The learner's two objectives side by side on the same replays: eq. 18's expected distance (the paper's)
and the likelihood (planning/weights/likelihood_loss.py) — selection against the paper's rows and recovery
of the human's hidden weights, each re-learned from the cached frames (replay_cache.relearn), the rest of
the learner's configuration as given."""

from __future__ import annotations

from pathlib import Path

from planning.evaluation.replay_cache import relearn
from planning.evaluation.tables import markdown_table, write_table_csv
from planning.evaluation.weight_experiments import SCENARIOS, recovery, selection

OBJECTIVES = {"expected_distance": "expected distance (eq. 18, the paper's)", "likelihood": "likelihood"}


def objective_rows(runs, learner) -> list[dict]:
    """One row per (objective, measure): per scenario the selection % or the recovery cosine (✓: argmax agrees)."""
    rows = []
    for objective, name in OBJECTIVES.items():
        config = learner.model_copy(update={"objective": objective})
        relearned = [relearn(r, config) for r in runs]
        chosen, _ = selection(relearned)
        pct = {r["scenario"]: r["ours_is_optimal_pct"] for r in chosen}
        rows.append({"objective": name, "measure": "selection, optimal + joint %", **pct})
        rows.append({"objective": name, "measure": "recovery cosine (✓ argmax agrees)", **{
            r["scenario"]: (f"{r['cosine']:.3f}" + (" ✓" if r["argmax_agrees"] else "")) if r["frames"] else None
            for r in recovery(relearned)}})
        if objective == "expected_distance":  # the hidden weights' choice is the same for both objectives
            human = {r["scenario"]: r["hidden_is_optimal_pct"] for r in chosen}
    rows.append({"objective": "the human's hidden weights", "measure": "selection, optimal + joint %", **human})
    return rows


def objectives_report(runs, learner, out: Path) -> str:
    rows = objective_rows(runs, learner)
    keys = ["objective", "measure", *SCENARIOS]
    write_table_csv(rows, keys, out / "objectives.csv")
    default = OBJECTIVES[learner.objective]
    return ("The weight learner's objective, each re-learned on the same replayed frames (the rest of the learner as "
            f"onboard; onboard: {default}, σ = {learner.target_spread_m:g} m, min_scale {learner.min_scale:g} for the "
            "likelihood): selection against the paper's rows (the table above) and recovery of the human's hidden "
            "weights:\n\n" + markdown_table(rows, keys, keys, digits=1))
