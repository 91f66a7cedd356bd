"""`offroad eval prediction`: ADE / FDE of every method of the paper's prediction table against the
recorded futures of a test split — overall and per scenario — as CSV and as Markdown next to the
paper's figures, with each row's ratio to the LSTM-only baseline (the issue's target: the full model
≤ 0.5 ×; the paper: 0.19 × ADE, 0.34 × FDE)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planning.dataset.dataset_files import DatasetFiles
from planning.evaluation.prediction_methods import PAPER, Method
from planning.prediction.inference import constant_velocity, predict
from planning.prediction.metrics import displacement_errors
from planning.prediction.model_file import load_model


@dataclass
class MethodResult:
    method: Method
    predictions: np.ndarray  # (N, H, 2) on the test indices
    ade: np.ndarray          # (N,) against the recorded future
    fde: np.ndarray          # (N,)
    model_file: Path | None
    label_ade: np.ndarray | None = None  # (N,) against the fitted label (what the networks are trained on)
    label_fde: np.ndarray | None = None


def evaluate_methods(methods: list[Method], model_files: dict[str, Path], ds: DatasetFiles,
                     idx: np.ndarray) -> list[MethodResult]:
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
        out.append(MethodResult(m, pred, ade, fde, path, *displacement_errors(pred, label)))
    return out


def table_rows(results: list[MethodResult], scenarios: list[str]) -> list[dict]:
    """One row per method and scope ('all' and each scenario): samples, ADE, FDE, ratios to LSTM-only."""
    scen = np.asarray(scenarios)
    scopes = ["all", *sorted(set(scenarios))]
    base = {r.method.name: r for r in results}.get("history_lstm")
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
            rows.append(row)
    return rows


def write_csv(rows: list[dict], path: Path) -> None:
    keys = ["method", "scenario", "samples", "ade_m", "fde_m", "ade_vs_lstm_only", "fde_vs_lstm_only",
            "label_ade_m", "label_fde_m", "paper_ade_m", "paper_fde_m"]
    with open(path, "w", newline="") as f:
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
             f"against the futures fitted to their behaviour clusters, the networks' training target.", "",
             "| method | ADE | FDE | ADE / LSTM-only | FDE / LSTM-only | ADE, FDE vs label | paper ADE | paper FDE |",
             "|---|---|---|---|---|---|---|---|"]
    titles = {r.method.name: r.method.title for r in results}
    for r in overall:
        lines.append(f"| {titles[r['method']]} | {_fmt(r['ade_m'])} | {_fmt(r['fde_m'])} | "
                     f"{_fmt(r.get('ade_vs_lstm_only'), 2)} | {_fmt(r.get('fde_vs_lstm_only'), 2)} | "
                     f"{_fmt(r.get('label_ade_m'))}, {_fmt(r.get('label_fde_m'))} | "
                     f"{_fmt(r['paper_ade_m'])} | {_fmt(r['paper_fde_m'])} |")
    scopes = sorted({r["scenario"] for r in rows} - {"all"})
    if scopes:
        lines += ["", "ADE per scenario (m; samples in brackets):", "",
                  "| method | " + " | ".join(scopes) + " |", "|---|" + "---|" * len(scopes)]
        for name in titles:
            cells = {r["scenario"]: r for r in rows if r["method"] == name}
            lines.append(f"| {titles[name]} | " + " | ".join(f"{cells[s]['ade_m']:.3f} ({cells[s]['samples']})"
                                                              for s in scopes) + " |")
    return "\n".join(lines) + "\n"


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
            out.append(f"{name}: ADE {r['ade_m']:.3f} vs {full['ade_m']:.3f}, FDE {r['fde_m']:.3f} vs "
                       f"{full['fde_m']:.3f} — {'worse than the full model' if worse else 'NOT worse in both'}")
    return out
