"""Write the weight experiments (weight_experiments.py) as CSV + Markdown tables and figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from foundation.output_file import save_figure
from lab.evaluation.selection_bound import selection_bound
from lab.evaluation.tables import markdown_table, write_table_csv
from lab.evaluation.weight_experiments import COST_NAMES, SCENARIOS, candidates, learned_weights, recovery, selection

SELECTION_TARGET_PCT = 95.0
COSINE_TARGET = 0.9
PAPER_SELECTION_PCT = {"base": 98.050, "ramp": 99.714, "cross": 97.023, "long_curve": 98.498, "undulate": 95.822,
                       "rough": 98.162}


def weights_report(runs, out: Path) -> str:
    rows = learned_weights(runs)
    keys = ["scenario", "frames", *COST_NAMES, "largest", *[f"paper_{n}" for n in COST_NAMES], "paper_largest"]
    write_table_csv(rows, keys, out / "weights.csv")
    _weights_figure(rows, recovery(runs), out / "weights.png")
    return ("Learned weights w/Σw per scenario (mean over the frames planned with learned weights) and the paper's "
            "table of optimal human-like weights:\n\n" + markdown_table(rows, keys, [
                "scenario", "frames", *COST_NAMES, "largest", *[f"paper {n}" for n in COST_NAMES], "paper largest"]))


def _difference_text(r: dict) -> str:
    """The learner less equal weights per frame with its 95 % interval: "-0.413 [-0.456, -0.371]"."""
    return f"{r['versus_equal']:+.3f} [{r['versus_equal_low']:+.3f}, {r['versus_equal_high']:+.3f}]"


def _versus_equal_interval(r: dict) -> str:
    """The table's cell: the difference and its verdict, or only the verdict where there is no interval."""
    if not np.isfinite(r["versus_equal_low"]):
        return r["against_equal_weights"]
    return f"{_difference_text(r)} {r['against_equal_weights']}"


def _versus_equal(r: dict) -> str:
    """The learner against equal weights, frame by frame, in words: "no better" where the interval holds 0."""
    if not np.isfinite(r["versus_equal_low"]):
        return f"against equal weights: {r['against_equal_weights']}"
    return (f"per frame, learned {r['learned_frame_cosine']:.3f} against equal weights {r['equal_frame_cosine']:.3f}, "
            f"difference {_difference_text(r)} — {r['against_equal_weights']} than equal weights")


def recovery_report(runs, out: Path, revealed: dict[str, dict] | None = None, pooled=None) -> tuple[str, list[str]]:
    """``revealed``: human_identifiability.identifiability of the same collection — how much of its weights
    the human's driving reveals at all (the best any learner could recover), beside what ours did;
    ``pooled``: the same runs planned with the learner's objective solved once per human terrain class
    (pooled_bound.pooled_run) — how much of them the learner's own frames reveal."""
    rows = recovery(runs)
    by_pooled = {r["scenario"]: r for r in recovery(pooled)} if pooled is not None else {}
    for r in rows:
        p = by_pooled.get(r["scenario"], {})
        if p.get("frames"):
            r.update({"pooled_cosine": p["cosine"], "pooled_argmax_agrees": p["argmax_agrees"],
                      **{f"pooled_{n}": p[f"learned_{n}"] for n in COST_NAMES}})
        ml = (revealed or {}).get(r["scenario"], {})
        if ml.get("decisions"):
            r.update({"human_decisions": ml["decisions"], "ml_cosine": ml["ml_cosine"],
                      "ml_argmax_agrees": ml["ml_argmax_agrees"],
                      **{f"ml_{n}": float(ml["ml_weights"][j]) for j, n in enumerate(COST_NAMES)},
                      **{f"influence_{n}": float(ml["influence"][j]) for j, n in enumerate(COST_NAMES)},
                      "influence": ", ".join(f"{x:.2f}" for x in ml["influence"])})
    keys = ["scenario", "frames", "cosine", "median_frame_cosine", "largest_learned", "largest_hidden", "argmax_agrees",
            "uniform_cosine", "learned_frame_cosine", "equal_frame_cosine", "versus_equal", "versus_equal_low",
            "versus_equal_high", "against_equal_weights", *[f"learned_{n}" for n in COST_NAMES], *[f"hidden_{n}" for n in COST_NAMES],
            "pooled_cosine", "pooled_argmax_agrees", *[f"pooled_{n}" for n in COST_NAMES], "human_decisions",
            "ml_cosine", "ml_argmax_agrees", *[f"ml_{n}" for n in COST_NAMES], *[f"influence_{n}" for n in COST_NAMES]]
    write_table_csv(rows, keys, out / "recovery.csv")
    for r in rows:
        if r["frames"]:
            r["versus_equal_text"] = _versus_equal_interval(r)
    verdicts = []
    for r in rows:
        if r["frames"] == 0:
            verdicts.append(f"recovery {r['scenario']}: no frames — NOT measured")
            continue
        ok = r["argmax_agrees"] and r["cosine"] >= COSINE_TARGET
        reveals = (f"; the human's own choices reveal cosine {r['ml_cosine']:.3f}"
                   f"{'' if r['ml_argmax_agrees'] else ' and not its largest weight'}" if "ml_cosine" in r else "")
        reveals += (f"; the learner's own frames, pooled per human terrain class, reveal {r['pooled_cosine']:.3f}"
                    f"{'' if r['pooled_argmax_agrees'] else ' and not its largest weight'}" if "pooled_cosine" in r else "")
        verdicts.append(f"recovery {r['scenario']}: cosine {r['cosine']:.3f} (target ≥ {COSINE_TARGET}), largest "
                        f"learned {r['largest_learned']} vs hidden {r['largest_hidden']} — {'met' if ok else 'NOT met'}"
                        + reveals + f"; equal weights score {r['uniform_cosine']:.3f}; " + _versus_equal(r))
    md = ("Learned weights against the simulated human's hidden weights over the same frames (beyond the paper), and "
          "how much of them the human's driving reveals at all: the maximum-likelihood weights of its own logged "
          "choices, re-made with its own lanes and its own feel of the true terrain (the best any learner could "
          "recover; lab/evaluation/human_identifiability.py), and each weight's influence on its choices "
          "(w_j · std J_j / T in nats, for w_h, w_r, w_Γ, w_s; near 0: no driving shows that weight). 'uniform "
          "cosine' is what equal weights (¼, ¼, ¼, ¼), learned from nothing, score against the same hidden means: "
          "any two positive weight vectors have cosine ≥ 0.5, so where it is near the target only the argmax "
          "tells a learner from none. 'learned − equal per frame': each frame's cosine of the learned weights "
          "against the hidden ones, less that of equal weights on the same frame, with its 95 % interval "
          "bootstrapped over blocks of 6 s of frames within each run; the verdict says 'no better' where the "
          "interval holds 0. 'pooled': the learner's objective solved once over every frame of each of the "
          "human's terrain classes instead of the last N (lab/evaluation/pooled_bound.py) — how much of the "
          "hidden weights the learner's own frames (prediction, candidates, map costs) reveal:\n\n"
          + markdown_table(rows, keys[:8] + ["versus_equal_text", "pooled_cosine", "pooled_argmax_agrees", "human_decisions", "ml_cosine",
                                             "ml_argmax_agrees", "influence"],
                           ["scenario", "frames", "cosine (means)", "median cosine per frame", "largest learned",
                            "largest hidden", "argmax agrees", "uniform cosine", "learned − equal per frame",
                            "pooled cosine",
                            "pooled argmax agrees", "human decisions", "human's ML cosine", "ML argmax agrees",
                            "influence (h, r, Γ, s)"]))
    return md, verdicts


def selection_report(runs, out: Path, figures: bool = True, pooled=None) -> tuple[str, list[str]]:
    """``pooled``: as recovery_report's — the selection its per-class pooled weights make, beside ours."""
    rows, series = selection(runs)
    by_pooled = {r["scenario"]: r for r in selection(pooled)[0]} if pooled is not None else {}
    bounds = {b["scenario"]: b for b in selection_bound(runs)}
    for r in rows:
        r["paper_pct"] = PAPER_SELECTION_PCT[r["scenario"]]
        b = bounds[r["scenario"]]
        r.update({k: b[k] for k in ("single_pct", "single_w", "per_frame_pct") if k in b})
        if by_pooled.get(r["scenario"], {}).get("frames"):
            r["pooled_is_optimal_pct"] = by_pooled[r["scenario"]]["ours_is_optimal_pct"]
    keys = ["scenario", "key_metric", "compared", "frames", "optimal", "joint_optimal", "non_optimal", "optimal_pct",
            "joint_pct", "ours_is_optimal_pct", "optimal_all", "joint_optimal_all", "non_optimal_all",
            "ours_is_optimal_pct_all", "hidden_frames", "hidden_is_optimal_pct", "hidden_is_optimal_pct_all",
            "pooled_is_optimal_pct", "single_pct", "single_w", "per_frame_pct", "paper_pct"]
    write_table_csv(rows, keys, out / "selection.csv")
    if figures:
        for scenario, s in series.items():
            if len(s["adaptive"]):
                _selection_figure(scenario, s, rows, out / f"selection_{scenario}.png")
    verdicts = [f"selection {r['scenario']}: optimal + joint optimal "
                + (f"{r['ours_is_optimal_pct']:.1f} % of {r['frames']} frames against {r['compared']} (target ≥ "
                   f"{SELECTION_TARGET_PCT} %, paper {r['paper_pct']:.1f} %) — "
                   f"{'met' if r['ours_is_optimal_pct'] >= SELECTION_TARGET_PCT else 'NOT met'}; against every "
                   f"other row {r['ours_is_optimal_pct_all']:.1f} %"
                   + (f"; the human's hidden weights on the same candidates {r['hidden_is_optimal_pct']:.1f} %"
                      if r["hidden_frames"] else "")
                   + (f"; the learner's own frames, pooled per human terrain class, support "
                      f"{r['pooled_is_optimal_pct']:.1f} %"
                      if "pooled_is_optimal_pct" in r else "")
                   + (f"; strictly better: ours {r['optimal_pct']:.1f} %, the bound — the best single weight "
                      f"vector {r['single_pct']:.1f} % {r['single_w']}, a per-frame choice of weights "
                      f"{r['per_frame_pct']:.1f} %" if "single_pct" in r else "")
                   if r["frames"] else "no frames — NOT measured") for r in rows]
    md = ("Per frame, the scenario's key metric of the adaptive planner's choice against the choices of the fixed-weight "
          "planners on the same candidates (paper §5.3.4) — the rows the paper compares in each scenario's "
          "candidate-cost table ('compared'), and, stricter than the paper, every other scenario's row; 'human's "
          "weights': the same for the candidate the simulated human's hidden weights choose among the same candidates "
          "(frames where they are known) — what a learner that recovered them exactly would score; 'pooled': the "
          "choices of the learner's objective solved once per human terrain class (lab/evaluation/pooled_bound.py), "
          "what the learner's own frames support — a likelihood solve, not a bound on selection. The bound "
          "(lab/evaluation/selection_bound.py, a search over the weight simplex in steps of 0.05), for the strictly "
          "better share ('optimal %'; optimal + joint is no bound where one row is compared — its own weights tie it "
          "on every frame): 'best single w' — the most frames one fixed weight vector makes optimal, and that "
          "vector; 'per-frame w' — the frames where some vector chooses better than the compared rows' best, the "
          "most any learner choosing new weights every frame reaches on these candidates:\n\n"
          + markdown_table(rows, keys[:10] + ["ours_is_optimal_pct_all", "hidden_is_optimal_pct",
                                              "hidden_is_optimal_pct_all", "pooled_is_optimal_pct", "single_pct",
                                              "single_w", "per_frame_pct", "paper_pct"],
                           ["scenario", "key metric", "compared", "frames", "optimal", "joint", "non-optimal",
                            "optimal %", "joint %", "ours optimal %", "ours optimal %, every other row",
                            "human's weights optimal %", "human's weights, every other row", "pooled optimal %",
                            "best single w optimal %", "best single w", "per-frame w optimal %", "paper %"],
                           digits=1))
    return md, verdicts


def candidates_report(runs, out: Path) -> str:
    tables = candidates(runs)
    parts = []
    for scenario, rows in tables.items():
        keys = ["candidate", "chosen_by", "J_h", "J_r", "J_Γ", "J_s", *[f"f_{n}" for n in SCENARIOS], "f_adaptive"]
        write_table_csv(rows, keys, out / f"candidates_{scenario}.csv")
        parts.append(f"**{scenario}** — the candidates chosen by each planner in one frame, their normalised costs "
                     f"and their totals f under each weight row:\n\n" + markdown_table(rows, keys))
    return "\n\n".join(parts)


def _weights_figure(rows, rec_rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows), figsize=(3 * len(rows), 3), sharey=True)
    hidden = {r["scenario"]: r for r in rec_rows}
    x = np.arange(4)
    for ax, r in zip(np.atleast_1d(axes), rows):
        learned = [r[n] if r[n] is not None else 0.0 for n in COST_NAMES]
        ax.bar(x - 0.27, learned, 0.27, label="learned", color="tab:red")
        h = hidden[r["scenario"]]
        ax.bar(x, [h.get(f"hidden_{n}", 0.0) for n in COST_NAMES], 0.27, label="human (hidden)", color="tab:gray")
        ax.bar(x + 0.27, [r[f"paper_{n}"] for n in COST_NAMES], 0.27, label="paper", color="tab:blue")
        ax.set_xticks(x, COST_NAMES)
        ax.set_title(f"{r['scenario']} ({r['frames']} frames)", fontsize=9)
    np.atleast_1d(axes)[0].set_ylabel("w / Σw")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def _selection_figure(scenario, s, rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    row = next(r for r in rows if r["scenario"] == scenario)
    fig, ax = plt.subplots(figsize=(8, 3))
    compared = {f"fixed:{n}" for n in row["compared"].split(", ")}
    for name, v in s.items():
        if name == "adaptive":
            continue
        if name in compared:  # the rows the paper compares: solid; the others dotted
            ax.plot(v, lw=0.9, alpha=0.8, label=name)
        else:
            ax.plot(v, lw=0.6, alpha=0.4, ls=":", label=name)
    ax.plot(s["adaptive"], color="red", lw=1.4, label="adaptive (ours)")
    unit = {"height": "mean |slope|", "roughness": "mean roughness (m²)", "deviation": "mean deviation (m)"}
    ax.set_xlabel("frame")
    ax.set_ylabel(unit[row["key_metric"]])
    ax.set_title(f"{scenario}: ours optimal {row['ours_is_optimal_pct']:.1f} % of {row['frames']} frames against "
                 f"{row['compared']} ({row['ours_is_optimal_pct_all']:.1f} % against every other row)", fontsize=9)
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
