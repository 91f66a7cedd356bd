"""`offroad eval prediction`: ADE / FDE of every method of the paper's prediction table against the
recorded futures of a test split — overall and per scenario — as CSV and as Markdown next to the
paper's figures, with each row's ratio to the LSTM-only baseline (the issue's target: the full model
≤ 0.5 ×; the paper: 0.19 × ADE, 0.34 × FDE). Where methods were also trained with other seeds, a second
table compares them averaged over their seeds, with an interval that holds the training's noise too."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foundation.output_file import atomic_path
from lab.dataset.dataset_files import DatasetFiles
from lab.evaluation.paired_difference import difference_over_seeds, paired_difference
from lab.evaluation.prediction_methods import PAPER, Method
from lab.training.inference import constant_velocity, predict
from lab.training.metrics import displacement_errors
from lab.training.model_file import load_model


@dataclass
class MethodResult:
    method: Method
    predictions: np.ndarray  # (N, H, 2) on the test indices
    ade: np.ndarray          # (N,) against the recorded future
    fde: np.ndarray          # (N,)
    model_file: Path | None
    label_ade: np.ndarray | None = None  # (N,) against the fitted label (what the networks are trained on)
    label_fde: np.ndarray | None = None
    seed_ade: np.ndarray | None = None   # (S, N): each training seed's errors, row 0 the model above
    seed_fde: np.ndarray | None = None

    @property
    def seeds(self) -> int:
        return 1 if self.seed_ade is None else len(self.seed_ade)

    def seed_errors(self, metric: str) -> np.ndarray:
        """(S, N) per-seed errors of ``metric`` ('ade' or 'fde'); (1, N) for a method of one seed."""
        seeded = self.seed_ade if metric == "ade" else self.seed_fde
        return getattr(self, metric)[None] if seeded is None else seeded


def evaluate_methods(methods: list[Method], model_files: dict[str, Path], ds: DatasetFiles,
                     idx: np.ndarray, seed_files: dict[str, list[Path]] | None = None) -> list[MethodResult]:
    """Every method's predictions and errors on ``idx``; ``seed_files``: the same methods trained with
    other seeds (prediction_methods.seed_model_paths), whose errors go with the method's own."""
    truth = ds.samples["future_xy"][idx]
    label = ds.samples["label_xy"][idx]
    out = []
    for m in methods:
        if m.train is None:
            pred, path = constant_velocity(ds, idx), None
        else:
            path = model_files[m.name]
            model, _ = load_model(path)
            pred = predict(model, ds, idx)
        ade, fde = displacement_errors(pred, truth)
        result = MethodResult(m, pred, ade, fde, path, *displacement_errors(pred, label))
        others = (seed_files or {}).get(m.name, []) if m.train is not None else []
        if others:
            errors = [displacement_errors(predict(load_model(f)[0], ds, idx), truth) for f in others]
            result.seed_ade = np.stack([ade, *(e[0] for e in errors)])
            result.seed_fde = np.stack([fde, *(e[1] for e in errors)])
        out.append(result)
    return out


def table_rows(results: list[MethodResult], scenarios: list[str], runs: np.ndarray | None = None) -> list[dict]:
    """One row per method and scope ('all' and each scenario): samples, ADE, FDE, ratios to LSTM-only; with
    ``runs`` (each sample's run), an ablation's overall row also holds its ADE and FDE minus the full
    model's on the same samples, with a 95 % block-bootstrap interval (paired_difference.py), and where
    either was trained with more seeds, the seed-averaged difference with the interval over seeds too."""
    scen = np.asarray(scenarios)
    scopes = ["all", *sorted(set(scenarios))]
    by_name = {r.method.name: r for r in results}
    base, full = by_name.get("history_lstm"), by_name.get("full")
    rows = []
    for r in results:
        for s in scopes:
            sel = np.ones(len(scen), bool) if s == "all" else scen == s
            ade, fde = float(r.ade[sel].mean()), float(r.fde[sel].mean())
            row = {"method": r.method.name, "scenario": s, "samples": int(sel.sum()), "ade_m": ade, "fde_m": fde}
            if r.label_ade is not None:
                row["label_ade_m"], row["label_fde_m"] = float(r.label_ade[sel].mean()), float(r.label_fde[sel].mean())
            if base is not None:
                row["ade_vs_lstm_only"] = ade / float(base.ade[sel].mean())
                row["fde_vs_lstm_only"] = fde / float(base.fde[sel].mean())
            paper = PAPER.get(r.method.name)
            row["paper_ade_m"], row["paper_fde_m"] = paper if (paper and s == "all") else (None, None)
            if s == "all" and runs is not None and full is not None and r.method.name.startswith("without_"):
                for k, mine, theirs in (("ade", r.ade, full.ade), ("fde", r.fde, full.fde)):
                    d = paired_difference(mine, theirs, runs)
                    row[f"{k}_minus_full_m"], row[f"{k}_minus_full_low_m"], row[f"{k}_minus_full_high_m"] = (
                        d.mean, d.low, d.high)
            if s == "all":
                row["seeds"] = r.seeds
                if r.seeds > 1:
                    row["ade_seed_mean_m"] = float(r.seed_errors("ade").mean())
                    row["fde_seed_mean_m"] = float(r.seed_errors("fde").mean())
            if (s == "all" and runs is not None and full is not None and r.method.name.startswith("without_")
                    and max(r.seeds, full.seeds) > 1):
                for k in ("ade", "fde"):
                    d = difference_over_seeds(r.seed_errors(k), full.seed_errors(k), runs)
                    row[f"{k}_seeds_minus_full_m"], row[f"{k}_seeds_minus_full_low_m"] = d.mean, d.low
                    row[f"{k}_seeds_minus_full_high_m"] = d.high
            rows.append(row)
    return rows


DIFFERENCE_KEYS = tuple(f"{k}_{over}minus_full{b}_m" for over in ("", "seeds_") for k in ("ade", "fde")
                        for b in ("", "_low", "_high"))


def _difference(row: dict, k: str, over: str = "") -> str:
    """'+0.052 (+0.031 … +0.074)': an ablation's error minus the full model's, with its 95 % interval
    (``over = "seeds_"``: the seed-averaged errors')."""
    key = f"{k}_{over}minus_full"
    if row.get(f"{key}_m") is None:
        return "—"
    if not np.isfinite(row[f"{key}_low_m"]):
        return f"{row[f'{key}_m']:+.3f} (one block: no interval)"
    return f"{row[f'{key}_m']:+.3f} ({row[f'{key}_low_m']:+.3f} … {row[f'{key}_high_m']:+.3f})"


def write_csv(rows: list[dict], path: Path) -> None:
    keys = ["method", "scenario", "samples", "ade_m", "fde_m", "ade_vs_lstm_only", "fde_vs_lstm_only",
            "label_ade_m", "label_fde_m", "paper_ade_m", "paper_fde_m", "seeds", "ade_seed_mean_m",
            "fde_seed_mean_m", *DIFFERENCE_KEYS]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else (f"{r[k]:.4f}" if isinstance(r[k], float) else r[k]))
                        for k in keys})


def _fmt(v, digits=3):
    return "—" if v is None else f"{v:.{digits}f}"


def markdown(results: list[MethodResult], rows: list[dict], dataset: str) -> str:
    overall = [r for r in rows if r["scenario"] == "all"]
    n = overall[0]["samples"] if overall else 0
    lines = [f"ADE / FDE (m) against the recorded 6 s futures of {n} test samples ({dataset}); 'vs label': "
             f"against the futures fitted to their behaviour clusters (the paper's training target; "
             f"TrainConfig.target chooses ours).", "",
             "| method | ADE | FDE | ADE / LSTM-only | FDE / LSTM-only | ADE, FDE vs label | ADE − full (95 %) | "
             "FDE − full (95 %) | paper ADE | paper FDE |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    titles = {r.method.name: r.method.title for r in results}
    for r in overall:
        lines.append(f"| {titles[r['method']]} | {_fmt(r['ade_m'])} | {_fmt(r['fde_m'])} | "
                     f"{_fmt(r.get('ade_vs_lstm_only'), 2)} | {_fmt(r.get('fde_vs_lstm_only'), 2)} | "
                     f"{_fmt(r.get('label_ade_m'))}, {_fmt(r.get('label_fde_m'))} | "
                     f"{_difference(r, 'ade')} | {_difference(r, 'fde')} | "
                     f"{_fmt(r['paper_ade_m'])} | {_fmt(r['paper_fde_m'])} |")
    scopes = sorted({r["scenario"] for r in rows} - {"all"})
    if scopes:
        lines += ["", "ADE per scenario (m; samples in brackets):", "",
                  "| method | " + " | ".join(scopes) + " |", "|---|" + "---|" * len(scopes)]
        for name in titles:
            cells = {r["scenario"]: r for r in rows if r["method"] == name}
            lines.append(f"| {titles[name]} | " + " | ".join(f"{cells[s]['ade_m']:.3f} ({cells[s]['samples']})"
                                                              for s in scopes) + " |")
    lines += seeds_markdown(results, overall)
    return "\n".join(lines) + "\n"


def seeds_markdown(results: list[MethodResult], overall: list[dict]) -> list[str]:
    """The table over training seeds (none where every method has one seed): each method's ADE per seed,
    its seed means, and an ablation's seed-averaged difference from the full model."""
    if not any(r.seeds > 1 for r in results):
        return []
    lines = ["", "Over training seeds: each method's errors averaged over the seeds it was trained with (the "
             "first is the table's model); the difference's 95 % interval comes from a bootstrap over the "
             "seeds and the test blocks together, so it holds the training's noise as far as these seeds "
             "show it (lab/evaluation/paired_difference.py, difference_over_seeds).", "",
             "| method | seeds | ADE per seed | ADE, mean of seeds | FDE, mean of seeds | ADE − full (95 %) | "
             "FDE − full (95 %) |", "|---|---|---|---|---|---|---|"]
    by_row = {r["method"]: r for r in overall}
    for res in results:
        if res.method.train is None:
            continue
        row = by_row[res.method.name]
        ades, fde = res.seed_errors("ade").mean(axis=1), res.seed_errors("fde").mean()
        lines.append(f"| {res.method.title} | {res.seeds} | {', '.join(f'{v:.3f}' for v in ades)} | "
                     f"{ades.mean():.3f} | {fde:.3f} | {_difference(row, 'ade', 'seeds_')} | "
                     f"{_difference(row, 'fde', 'seeds_')} |")
    return lines


def check_targets(rows: list[dict]) -> list[str]:
    """The issue's targets on the overall rows, one line each: 'met' or 'NOT met' with the figures."""
    overall = {r["method"]: r for r in rows if r["scenario"] == "all"}
    full = overall.get("full")
    if full is None or "ade_vs_lstm_only" not in full:
        return ["targets: need the full model and the LSTM-only baseline"]
    out = []
    for k in ("ade", "fde"):
        ratio = full[f"{k}_vs_lstm_only"]
        out.append(f"full model {k.upper()} {ratio:.2f} × LSTM-only (target ≤ 0.5): {'met' if ratio <= 0.5 else 'NOT met'}")
    for name, r in overall.items():
        if name.startswith("without_"):
            worse = r["ade_m"] > full["ade_m"] and r["fde_m"] > full["fde_m"]
            line = (f"{name}: ADE {r['ade_m']:.3f} vs {full['ade_m']:.3f}, FDE {r['fde_m']:.3f} vs "
                    f"{full['fde_m']:.3f} — {'worse than the full model' if worse else 'NOT worse in both'}")
            if r.get("ade_minus_full_m") is not None:
                line += (f"; ADE − full {_difference(r, 'ade')}, FDE − full {_difference(r, 'fde')} m (95 % block "
                         f"bootstrap over the test samples): " + _verdict(r, "", "the test set's noise"))
            if r.get("ade_seeds_minus_full_m") is not None:
                line += (f"; over {r.get('seeds', 1)} and {full.get('seeds', 1)} training seeds (this row's, the full "
                         f"model's): ADE − full {_difference(r, 'ade', 'seeds_')}, FDE − full "
                         f"{_difference(r, 'fde', 'seeds_')} m (95 %, seeds and test blocks): "
                         + _verdict(r, "seeds_", "the training's and the test set's noise"))
            out.append(line)
    return out


def _verdict(row: dict, over: str, noise: str) -> str:
    """Whether an ablation's ADE and FDE differences (``over``: '' or 'seeds_') are both above 0 beyond ``noise``."""
    if not np.isfinite(row[f"ade_{over}minus_full_low_m"]):
        return f"too few samples to tell it from {noise}"
    sure = all(row[f"{k}_{over}minus_full_low_m"] > 0 for k in ("ade", "fde"))
    return f"worse beyond {noise}" if sure else f"not worse beyond {noise}"
