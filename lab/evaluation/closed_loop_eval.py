"""`offroad eval closedloop` (beyond the paper, docs/design.md §7): every scenario driven in the simulator, over
CAN, to its goal — with the adaptive weights (the paper's planner: the CNN-LSTM's prediction → eq. 21)
and with each fixed-weight row of the paper's table. Per drive: goal reached and when, distance, mean
deviation from the route, RMS vertical acceleration, max roll / pitch, safety stops (SOFT_STOP / ESTOP
transitions of the gate), the share of cycles engaged and, for adaptive, the mean of the learned weights its plans used.
The ``human`` drive is the simulated person driving the same draw and route (MANNED; the controller records
and never engages): the reference of the human-likeness table (lab/evaluation/human_likeness.py), which
compares every drive's path and speed profile (each row's ``path``, not in the CSV) with it.

Each drive is the lockstep closed loop of `offroad demo` (lab/harness/demo_runner.py): deterministic for
a scenario, seed and planner, one process per drive (pybullet keeps one world per process), ``jobs`` at
a time, or as Ray tasks (``ray_address``, lab/cluster): each drive writes its row to a file of its own in
``rows_dir`` (a path every node shares), which ``resume`` keeps. The key metric per scenario is docs/design.md §7's, in its closed-loop form: deviation for base /
long_curve, RMS vertical acceleration (what height variation and roughness do to the vehicle) for the
others; the adaptive planner's rank on it among the planners that reached the goal is reported.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from foundation.output_file import save_figure
from lab.cluster.run_tasks import run_tasks
from lab.evaluation.human_likeness import HUMAN, distances_to_human, likeness_report
from lab.evaluation.tables import markdown_table, write_table_csv
from lab.replay.replay_runner import parse_planner
from planning.paper_weights import PAPER_WEIGHTS

DEFAULT_SECONDS = 120.0  # simulated seconds a drive may take (the 100 m stretches' drives take 31–37 s)
DEFAULT_SIM_CONFIG = Path(__file__).parent / "configs" / "closedloop_sim.toml"  # 100 m stretches of 320 m worlds

CLOSED_LOOP_KEY = {"base": "mean_deviation_m", "long_curve": "mean_deviation_m",
                   "ramp": "rms_vertical_accel_mps2", "undulate": "rms_vertical_accel_mps2",
                   "rough": "rms_vertical_accel_mps2", "cross": "rms_vertical_accel_mps2"}
TABLE_KEYS = ["scenario", "planner", "goal_reached", "time_to_goal_s", "distance_m", "mean_deviation_m",
        "rms_vertical_accel_mps2", "max_roll_deg", "max_pitch_deg", "safety_stops", "engaged_fraction",
        "mean_learned_weights", "simulated_s", "wall_s"]
# closedloop.csv: each drive's terrain draw and seed, and the weight learner's solves and refusals by cause
KEYS = TABLE_KEYS[:2] + ["draw", "seed"] + TABLE_KEYS[2:] + ["weight_solves", "weight_refused", "weight_refused_by_cause"]
HEADERS = ["scenario", "planner", "goal", "time to goal (s)", "distance (m)", "mean deviation (m)",
           "RMS vertical accel (m/s²)", "max roll (°)", "max pitch (°)", "safety stops", "engaged",
           "learned, mean over the plans (w_h, w_r, w_Γ, w_s)", "simulated (s)", "wall (s)"]


@dataclass(frozen=True)
class Drive:
    """One closed-loop drive: ``planner`` is "adaptive", "fixed:SCENARIO" (that scenario's paper row) or
    "human" (the simulated person drives, seeded with the draw's seed)."""

    scenario: str
    planner: str
    sim_config: dict  # SimConfig.model_dump(): picklable for the worker process
    max_s: float
    logs: str | None  # where the drive's MCAP goes (None: a temporary directory, deleted)
    learner: dict | None = None  # WeightConfig.model_dump() of the adaptive drives (None: the onboard default)
    selection: str | None = None  # [planner] selection of the drives (None: PlannerConfig's default)
    draw: int = 0  # the terrain draw: the scenario and the simulator seeded with sim_config's seed + draw


def all_planners() -> list[str]:
    """The adaptive planner, every fixed row of the paper's table, and the human they are measured against."""
    return ["adaptive"] + [f"fixed:{s}" for s in PAPER_WEIGHTS] + [HUMAN]


def check_planner(spec: str) -> None:
    """ValueError naming the choices for a planner that is none of adaptive, fixed:SCENARIO, human."""
    if spec != HUMAN:
        try:
            parse_planner(spec)
        except ValueError as e:
            raise ValueError(f"{e}, or '{HUMAN}'") from None


def drive(d: Drive) -> dict:
    """Drive ``d`` in this process; its row of the table."""
    from lab.harness.demo_runner import run_demo
    from planning.weights.weight_config import WeightConfig
    from sim_bridge.scenario_source import load_scenario
    from sim_bridge.sim_config import SimConfig

    from sim_bridge.human.human_config import HumanConfig
    from sim_bridge.human.human_driver import HumanDriver

    kind, weights = (HUMAN, None) if d.planner == HUMAN else parse_planner(d.planner)
    config = SimConfig(**d.sim_config)
    if d.draw:
        config = config.model_copy(update={"seed": config.seed + d.draw})
    scenario = load_scenario(d.scenario, config.terrain, config.seed)
    human = HumanDriver(scenario, HumanConfig(seed=config.seed)) if kind == HUMAN else None
    prefix = "closedloop_" + d.planner.replace(":", "_")
    with tempfile.TemporaryDirectory(prefix="offroad-closedloop-") as tmp:
        s = run_demo(scenario, config, d.logs or tmp, max_s=d.max_s, progress=False, prefix=prefix,
                     weight_mode="adaptive" if kind == "adaptive" else "fixed", fixed_weights=weights,
                     learner=WeightConfig(**d.learner) if d.learner is not None else None, selection=d.selection,
                     human=human)
    return {"scenario": d.scenario, "planner": d.planner, "draw": d.draw, "seed": config.seed,
            "goal_reached": s.goal_reached_s is not None,
            "time_to_goal_s": s.goal_reached_s, "distance_m": s.distance_m,
            "mean_deviation_m": s.mean_route_deviation_m, "rms_vertical_accel_mps2": s.rms_vertical_accel_mps2,
            "max_roll_deg": s.max_roll_deg, "max_pitch_deg": s.max_pitch_deg, "safety_stops": len(s.safety_stops),
            "engaged_fraction": s.engaged_fraction,
            "mean_learned_weights": ("(" + ", ".join(f"{w:.2f}" for w in s.mean_learned_weights) + ")")
            if s.mean_learned_weights is not None else None,
            "weight_solves": s.weight_solves, "weight_refused": s.weight_failures,
            "weight_refused_by_cause": "; ".join(f"{c}: {n}" for c, n in sorted(s.weight_refusals.items())) or None,
            "simulated_s": s.simulated_s, "wall_s": s.wall_s,
            "path": [[round(v, 3) for v in p] for p in s.trace], "route": scenario.route_xy_m.round(3).tolist()}


def drive_name(d: Drive) -> str:
    """The name of a drive's row file: scenario and planner (``fixed:ramp`` → ``fixed_ramp``), the draw past the
    first, and the selection where one was asked for (so ``--resume`` never mixes two selections' drives)."""
    return (f"{d.scenario}__{d.planner.replace(':', '_')}" + (f"__draw{d.draw}" if d.draw else "")
            + (f"__{d.selection}" if d.selection else ""))


def run_closed_loop(scenarios: list[str], planners: list[str], sim_config, max_s: float, jobs: int = 1,
                    logs: Path | None = None, progress: bool = True, learner=None, rows_dir: Path | None = None,
                    ray_address: str | None = None, resume: bool = False, selection: str | None = None,
                    draws: int = 1) -> list[dict]:
    """Every (scenario, planner) driven; rows in the order asked; ``learner``: the WeightConfig of the
    adaptive drives (None: the onboard default); ``selection``: the planner's candidate selection (None: its
    default); ``draws``: terrain draws per (scenario, planner), draw k seeded with the configuration's seed + k
    (every planner drives the same draws). Each drive's row is a file in ``rows_dir`` (None: a
    temporary directory); ``resume`` keeps the rows already there; ``ray_address``: the drives as Ray
    tasks (lab/cluster/sweep.py). ``ValueError`` on an unknown scenario or planner (before anything is
    driven) or ``jobs`` < 1."""
    unknown = [s for s in scenarios if s not in PAPER_WEIGHTS]
    if unknown:
        raise ValueError(f"unknown scenario(s) {', '.join(unknown)}; scenarios: {', '.join(PAPER_WEIGHTS)}")
    for p in planners:
        check_planner(p)
    if jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {jobs}")
    if draws < 1:
        raise ValueError(f"--draws must be >= 1, got {draws}")
    if not (math.isfinite(max_s) and max_s > 0):
        raise ValueError(f"--seconds must be a positive number, got {max_s}")
    if logs is not None:
        logs.mkdir(parents=True, exist_ok=True)
    learner_dump = learner.model_dump() if learner is not None else None
    logs_at = str(logs.resolve()) if logs is not None else None  # a Ray worker's directory is not ours
    drives = [Drive(s, p, sim_config.model_dump(), max_s, logs_at, learner_dump, selection, k)
              for s in scenarios for p in planners for k in range(draws)]
    bar = tqdm(total=len(drives), disable=not progress, desc="closed loop", unit="drive")
    with tempfile.TemporaryDirectory(prefix="offroad-closedloop-rows-") as tmp:
        rows = run_tasks(drive, drives, Path(rows_dir).resolve() if rows_dir is not None else Path(tmp), drive_name,
                         jobs, ray_address, resume, on_done=lambda _: bar.update(1))
    bar.close()
    return rows


def _ranked(rows: list[dict], scenario: str) -> tuple[list[dict], dict | None, str]:
    """(the planners' drives of ``scenario`` that reached the goal — the human is the reference, not one —, the
    adaptive one among them or None, the key metric)."""
    metric = CLOSED_LOOP_KEY[scenario]
    done = [r for r in rows if r["scenario"] == scenario and r["goal_reached"] and r["planner"] != HUMAN]
    return done, next((r for r in done if r["planner"] == "adaptive"), None), metric


def adaptive_rank(rows: list[dict], scenario: str) -> tuple[int | None, int, str]:
    """(rank of the adaptive drive on the scenario's key metric among the drives that reached the goal —
    1 = best —, how many reached it, the metric); rank None when the adaptive drive did not reach it."""
    done, ours, metric = _ranked(rows, scenario)
    if ours is None:
        return None, len(done), metric
    return 1 + sum(r[metric] < ours[metric] for r in done if r is not ours), len(done), metric


def adaptive_ties(rows: list[dict], scenario: str) -> int:
    """How many other planners that reached the goal have the adaptive drive's key metric exactly (a shared
    rank is a tie, not a win)."""
    done, ours, metric = _ranked(rows, scenario)
    return sum(r[metric] == ours[metric] for r in done if r is not ours) if ours is not None else 0


def closed_loop_report(rows: list[dict], out: Path, figures: bool = True) -> tuple[str, list[str]]:
    """closedloop.csv, the Markdown (one table per scenario) and a verdict line per scenario; with several
    terrain draws, the summary over them with intervals instead (closed_loop_draws.py); where a human drove,
    the human-likeness tables after them (human_likeness.py)."""
    write_table_csv([{"draw": 0, "seed": None, "weight_solves": None, "weight_refused": None,
                      "weight_refused_by_cause": None} | r for r in rows], KEYS, out / "closedloop.csv")
    if len({r.get("draw", 0) for r in rows}) > 1:
        from lab.evaluation.closed_loop_draws import draw_summary

        md, verdicts = draw_summary(rows)
    else:
        md, verdicts = _single_draw_report(rows)
        if figures and rows:
            closed_loop_figure(rows, out / "closedloop.png")  # beside the tables; RESULTS.md links it
    distances = distances_to_human(rows)
    if distances:
        like_md, like_verdicts = likeness_report(distances)
        md += "\n\n**Human-likeness** (the paper's thesis): " + like_md
        verdicts += like_verdicts
    return md, verdicts


def _single_draw_report(rows: list[dict]) -> tuple[str, list[str]]:
    parts, verdicts = [], []
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        mine = [r for r in rows if r["scenario"] == scenario]
        rank, done, metric = adaptive_rank(rows, scenario)
        tied = adaptive_ties(rows, scenario) if rank is not None else 0
        parts.append(f"**{scenario}** (key metric: {metric}):\n\n" + markdown_table(mine, TABLE_KEYS, HEADERS, digits=2))
        if any(r["planner"] == "adaptive" for r in mine):
            verdicts.append(f"closed loop {scenario}: adaptive " + (
                f"reached the goal, {metric} rank {rank} of {done} planners that did"
                + (f" (tied with {tied})" if tied else "") if rank is not None
                else f"did NOT reach the goal ({done} of {sum(r['planner'].startswith('fixed:') for r in mine)} "
                     f"fixed rows did)"))
    md = ("Each scenario driven in the simulator over CAN (lockstep, `offroad demo`) with the adaptive weights "
          "and with each fixed row of the paper's table (`fixed:X` = scenario X's row)"
          + (", and by the simulated human (`human`, the reference, not ranked)" if any(r["planner"] == HUMAN for r in rows)
             else "") + ":\n\n" + "\n\n".join(parts))
    return md, verdicts


def closed_loop_figure(rows: list[dict], path: Path) -> Path:
    """Four panels (time to goal, RMS vertical accel, max roll, mean deviation): a bar per planner per
    scenario; a drive that missed its goal is hatched and drawn at its simulated time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    panels = [("time_to_goal_s", "time to goal (s)"), ("rms_vertical_accel_mps2", "RMS vertical accel (m/s²)"),
              ("max_roll_deg", "max roll (°)"), ("mean_deviation_m", "mean deviation (m)")]
    fig, axes = plt.subplots(2, 2, figsize=(13, 8))
    width = 0.8 / len(planners)
    colours = plt.get_cmap("tab10")
    for ax, (key, label) in zip(axes.flat, panels):
        for j, p in enumerate(planners):
            for i, s in enumerate(scenarios):
                r = next((r for r in rows if r["scenario"] == s and r["planner"] == p), None)
                if r is None:
                    continue
                value = r[key] if r[key] is not None else r["simulated_s"]
                ax.bar(i + (j - (len(planners) - 1) / 2) * width, value, width,
                       color="0.75" if p == HUMAN else colours(j % 10), hatch=None if r["goal_reached"] else "//",
                       edgecolor="black", linewidth=0.3,
                       label=("human (the reference)" if p == HUMAN else p) if i == 0 else None)
        ax.set_xticks(np.arange(len(scenarios)), scenarios)
        ax.set_ylabel(label)
    axes.flat[0].legend(fontsize=7, ncol=2, title="hatched: goal missed", title_fontsize=7)
    fig.suptitle("closed loop: adaptive vs fixed-weight rows" + (" (grey: the simulated human, the reference)"
                                                                 if HUMAN in planners else ""))
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
