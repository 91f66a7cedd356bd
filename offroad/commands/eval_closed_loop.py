"""`offroad eval closedloop --out OUT [--scenarios all|a,b] [--planners all|adaptive,fixed:X] [--jobs N] [--ray A]`:
every scenario driven in the simulator with adaptive weights and with each fixed-weight row
(lab/evaluation/closed_loop_eval.py); `offroad eval all` runs it too (its --closedloop-* options)."""

from __future__ import annotations

import argparse
from pathlib import Path

from lab.evaluation.closed_loop_eval import DEFAULT_SECONDS, DEFAULT_SIM_CONFIG
from offroad.arg_types import non_negative_float, positive_float, positive_int
from offroad.commands.ray_option import add_ray_option

CLOSED_LOOP_HELP = ("drive every scenario in the simulator with adaptive weights and with each fixed-weight row: "
                    "time to goal, RMS vertical accel, max roll/pitch, mean deviation, safety stops")


def add_closed_loop_arguments(e: argparse.ArgumentParser, prefix: str = "") -> None:
    """The drive options; ``prefix`` "closedloop-" in `eval all` (where --sim-config is the timing run's)."""
    e.add_argument(f"--{prefix}scenarios", default="all", help="comma-separated scenarios, or all (default)")
    e.add_argument(f"--{prefix}planners", default="all",
                   help="comma-separated planners (adaptive, fixed:SCENARIO, human: the simulated person, the reference of "
                        "the human-likeness table), or all (default: adaptive, every row and human)")
    # within `eval all` (a prefix) 0 skips the closed loop; alone, a drive needs time
    e.add_argument(f"--{prefix}seconds", type=non_negative_float if prefix else positive_float,
                   default=DEFAULT_SECONDS,
                   help="simulated seconds a drive may take to reach its goal" + (" (0: no closed loop)" if prefix else ""))
    e.add_argument(f"--{prefix}sim-config", type=Path, default=DEFAULT_SIM_CONFIG,
                   help="simulator configuration TOML of the drives (world size, LiDAR, seed; default "
                        "lab/evaluation/configs/closedloop_sim.toml: 100 m stretches of the 320 m worlds)")
    e.add_argument(f"--{prefix}logs", type=Path, help="keep every drive's MCAP here (default: not kept)")
    e.add_argument(f"--{prefix}selection", choices=["stages", "costs"],
                   help="the primitive planner's candidate selection ([planner] selection; default: its default)")
    e.add_argument(f"--{prefix}draws", type=positive_int, default=1,
                   help="terrain draws per scenario and planner (draw k: the simulator configuration's seed + k); "
                        "more than one reports each planner over the draws with 95 %% intervals")
    e.add_argument("--jobs", type=positive_int, default=1,
                   help="drives at once, each in its own process" + (" (and runs replayed at once)" if prefix else ""))
    add_ray_option(e)


def add_closed_loop_parser(sub) -> None:
    e = sub.add_parser("closedloop", help=CLOSED_LOOP_HELP, description=CLOSED_LOOP_HELP)
    e.add_argument("--out", type=Path, required=True, help="directory for closedloop.csv / .md / .png")
    add_closed_loop_arguments(e)
    e.add_argument("--learner", type=Path, help="WeightConfig TOML: the weight learner of the adaptive drives "
                                                "(default: the onboard one)")
    e.add_argument("--resume", action="store_true",
                   help="keep the drives already in OUT/closedloop_drives (an interrupted run), drive the rest")
    e.add_argument("--no-figures", action="store_true")
    e.add_argument("--no-progress", action="store_true")


def _choices(text: str, every: list[str], what: str) -> list[str]:
    if text == "all":
        return list(every)
    chosen = [t.strip() for t in text.split(",") if t.strip()]
    if not chosen:
        raise ValueError(f"--{what}: name at least one, or all")
    return chosen


def closed_loop_part(args: argparse.Namespace, out: Path, prefix: str = "") -> tuple[str, list[str]]:
    """Drive as the options say and write the report into ``out``: (Markdown, verdicts)."""
    from foundation.config import load_config
    from foundation.output_file import atomic_write_text
    from lab.evaluation.closed_loop_eval import all_planners, closed_loop_report, run_closed_loop
    from planning.paper_weights import PAPER_WEIGHTS
    from planning.weights.weight_config import WeightConfig
    from sim_bridge.sim_config import SimConfig

    opt = lambda name: getattr(args, (prefix + name).replace("-", "_"))  # noqa: E731
    scenarios = _choices(opt("scenarios"), list(PAPER_WEIGHTS), prefix + "scenarios")
    planners = _choices(opt("planners"), all_planners(), prefix + "planners")
    sim_config = load_config(opt("sim-config"), SimConfig)
    learner = load_config(args.learner, WeightConfig) if getattr(args, "learner", None) else None  # eval all's too
    rows = run_closed_loop(scenarios, planners, sim_config, opt("seconds"), args.jobs, opt("logs"),
                           progress=not args.no_progress, learner=learner, rows_dir=out / "closedloop_drives",
                           ray_address=args.ray, resume=getattr(args, "resume", False), selection=opt("selection"),
                           draws=opt("draws"))
    out.mkdir(parents=True, exist_ok=True)
    md, verdicts = closed_loop_report(rows, out, figures=not args.no_figures)
    atomic_write_text(out / "closedloop.md", md + "\n")
    return md, verdicts


def run_closed_loop_command(args: argparse.Namespace) -> int:
    md, verdicts = closed_loop_part(args, args.out)
    print(md)
    for v in verdicts:
        print(v)
    return 0
