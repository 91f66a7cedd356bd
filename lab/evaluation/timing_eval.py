"""`offroad eval timing`: per-stage latency of the paper's onboard chain on this machine (paper §5: network
108 ms, weights 37 ms, planning 24 ms; the whole cycle 169 ms), from an adaptive closed-loop run in
lockstep (`offroad demo --weights adaptive`): maps (perception), network (one streaming tick), weights
(one eq. 21 solve — onboard on its own thread, here inline, so the planning cycle below includes it), the
primitive planner's step, a control cycle without planning, and a planning cycle of the controller —
LiDAR stack → maps → network → weights → plan → tracking → CAN frames, the perception → command time.
The drive runs in the onboard process's BLAS setup (one thread, lab/harness/demo_runner.py), so the
times are those of `offroad run`'s process, not of a numpy default that the vehicle never runs."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from lab.evaluation.tables import markdown_table, write_table_csv

PAPER_MS = {"network": 108.0, "weights": 37.0, "planner": 24.0, "planning cycle (maps → command)": 169.0}
TARGET_P99_MS = {"weights": 10.0, "planning cycle (maps → command)": 50.0}


def timing_rows(stage_ms: dict[str, list[float]]) -> list[dict]:
    order = ["maps", "network", "weights", "planner", "control cycle (no plan)", "planning cycle (maps → command)"]
    rows = []
    for name in order:
        v = np.asarray(stage_ms.get(name, []), dtype=np.float64)
        rows.append({"stage": name, "samples": len(v), "p50_ms": float(np.median(v)) if len(v) else None,
                     "p99_ms": float(np.percentile(v, 99)) if len(v) else None,
                     "target_p99_ms": TARGET_P99_MS.get(name), "paper_ms": PAPER_MS.get(name)})
    return rows


def timing_report(stage_ms: dict[str, list[float]], out: Path, scenario: str, seconds: float) -> tuple[str, list[str]]:
    rows = timing_rows(stage_ms)
    keys = ["stage", "samples", "p50_ms", "p99_ms", "target_p99_ms", "paper_ms"]
    write_table_csv(rows, keys, out / "timing.csv")
    verdicts = []
    for r in rows:
        if r["target_p99_ms"] is not None:
            ok = r["p99_ms"] is not None and r["p99_ms"] <= r["target_p99_ms"]
            verdicts.append(f"timing {r['stage']}: p99 {r['p99_ms'] if r['p99_ms'] is not None else float('nan'):.1f} ms "
                            f"(target ≤ {r['target_p99_ms']:g} ms, paper {r['paper_ms']:g} ms) — "
                            f"{'met' if ok else 'NOT met'}")
    md = (f"Per-stage latency on this machine (2 cores), `{scenario}` driven {seconds:.0f} s with adaptive weights in "
          f"lockstep (weights solved inline: the planning cycle includes them; BLAS in one thread, as `offroad run` "
          f"sets it):\n\n"
          + markdown_table(rows, keys, ["stage", "samples", "p50 (ms)", "p99 (ms)", "target p99 (ms)", "paper (ms)"],
                           digits=2))
    return md, verdicts


def run_timing(scenario: str, seconds: float, sim_config_path: Path | None, learner=None) -> dict[str, list[float]]:
    """The adaptive closed loop's per-stage times; ``learner``: its WeightConfig (None: the onboard one)."""
    from foundation.config import load_config
    from lab.harness.demo_runner import run_demo
    from sim_bridge.scenario_source import load_scenario
    from sim_bridge.sim_config import SimConfig

    config = load_config(sim_config_path, SimConfig) if sim_config_path else SimConfig()
    s = load_scenario(scenario, config.terrain, config.seed, None, None, None, None)
    with tempfile.TemporaryDirectory(prefix="offroad-timing-") as logs:  # the run's logs are not results
        summary = run_demo(s, config, logs, max_s=seconds, progress=False, weight_mode="adaptive", learner=learner)
    return summary.stage_ms
