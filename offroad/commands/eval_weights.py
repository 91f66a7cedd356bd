"""`offroad eval weights|recovery|refusals|selection|candidates|all --logs COLLECTION --out OUT`: the weight
experiments on a MANNED collection (`offroad collect --out COLLECTION`), each run replayed once with the
adaptive planner (cached in OUT/replays/; `--jobs N` runs at once on the process pool, or as Ray tasks with
`--ray local|HOST:PORT`: lab/evaluation/replay_cache.py). `all` writes every table and figure and OUT/RESULTS.md with
each figure next to the paper's (and, with --prediction DIR, the prediction table of
`offroad eval prediction --out DIR`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from offroad.arg_types import non_negative_float, positive_float, positive_int
from offroad.commands.ray_option import add_ray_option

WEIGHT_COMMANDS = {
    "weights": "the learned weights per scenario (the paper's table of optimal human-like weights)",
    "recovery": "learned weights against the simulated human's hidden weights (cosine, argmax)",
    "selection": "per-frame optimal / joint optimal / non-optimal selection against the fixed-weight planners",
    "refusals": "the learner's refused solves by cause and by what their window held (candidates per frame, the "
                "prediction's distance to the nearest)",
    "candidates": "candidate costs and totals under each scenario's weights, one table per scenario",
    "objectives": "selection and recovery of the learner with each objective (eq. 18's expected distance, the "
                  "likelihood) on the same replays",
    "all": "every experiment, tables + figures, and RESULTS.md",
}


def _timing_arguments(e, prefix: str = "") -> None:
    e.add_argument(f"--{prefix}scenario", default="base", help="the scenario driven for the timing (default base)")
    # within `eval all` (a prefix) 0 skips the timing; alone, a timing run needs a duration
    e.add_argument(f"--{prefix}seconds", type=non_negative_float if prefix else positive_float, default=60.0,
                   help="simulated seconds of the timing run (0: no timing)" if prefix else "simulated seconds")
    e.add_argument("--sim-config", type=Path, help="simulator configuration TOML of the timing run")


REPLAY_JOBS_HELP = "runs replayed at once, each in its own process (default 1: one after the other, here)"
TIMING_HELP = "per-stage latency (maps, network, weights, planner, control, perception → command) p50/p99"


def add_weight_parsers(sub) -> None:
    from offroad.commands.eval_closed_loop import add_closed_loop_arguments, add_closed_loop_parser

    add_closed_loop_parser(sub)
    t = sub.add_parser("timing", help=TIMING_HELP, description=TIMING_HELP)
    t.add_argument("--out", type=Path, required=True, help="directory for timing.csv / .md (the run's logs are not kept)")
    _timing_arguments(t)
    t.add_argument("--learner", type=Path, help="WeightConfig TOML: the weight learner of the timed drive "
                                                "(default: the onboard one)")
    for name, text in WEIGHT_COMMANDS.items():
        e = sub.add_parser(name, help=text, description=text)
        e.add_argument("--logs", type=Path, required=True, help="an `offroad collect --out` directory (MANNED runs)")
        e.add_argument("--out", type=Path, required=True, help="directory for the tables, figures and replays")
        e.add_argument("--model", type=Path, help="the CNN-LSTM (.pt or ONNX directory; default: the shipped one)")
        e.add_argument("--max-frames", type=int, help="replay only the first N map stacks of each run (quick runs)")
        e.add_argument("--learner", type=Path, help="WeightConfig TOML: the weight learner evaluated (default: "
                                                    "the onboard one); the cached replays are reused; in `all` "
                                                    "also the timing run's and the adaptive drives' learner")
        e.add_argument("--no-figures", action="store_true")
        e.add_argument("--no-progress", action="store_true")
        e.add_argument("--cache", type=Path, help="where the replays are kept (default OUT/replays; a replay "
                                                  "there is reused)")
        if name != "all":  # `all` has them from the closed loop's options: one --jobs / --ray for both sweeps
            e.add_argument("--jobs", type=positive_int, default=1, help=REPLAY_JOBS_HELP)
            add_ray_option(e)
        if name != "all":  # the results page is the onboard chain's: the network's prediction, the maps' costs
            e.add_argument("--predictor", choices=("network", "recorded"), default="network",
                           help="what the learner learns from: the CNN-LSTM's prediction (network, default) or the "
                                "human's recorded future in its place (recorded: how far the prediction bounds the "
                                "learner); a cache holds one kind")
            e.add_argument("--learner-costs", choices=("maps", "terrain"), default="maps",
                           help="the costs the learner weighs: the planner's from the LiDAR maps (maps, default) or "
                                "J_h and J_r felt on the collection's true terrain (terrain: how far the maps' costs "
                                "bound the learner); a cache holds one kind")
        if name == "all":
            e.add_argument("--results", type=Path, help="the results page (default OUT/RESULTS.md; the repository's "
                                                        "is docs/RESULTS.md with --out docs/results)")
            e.add_argument("--prediction", type=Path,
                           help="an `offroad eval prediction --out` directory whose table goes into RESULTS.md")
            _timing_arguments(e, "timing-")
            add_closed_loop_arguments(e, "closedloop-")


def run_timing_command(args: argparse.Namespace) -> int:
    from foundation.config import load_config
    from foundation.output_file import atomic_write_text
    from lab.evaluation.timing_eval import run_timing, timing_report
    from planning.weights.weight_config import WeightConfig

    learner = load_config(args.learner, WeightConfig) if args.learner else None
    args.out.mkdir(parents=True, exist_ok=True)
    md, verdicts = timing_report(run_timing(args.scenario, args.seconds, args.sim_config, learner), args.out,
                                 args.scenario, args.seconds)
    atomic_write_text(args.out / "timing.md", md + "\n")
    print(md)
    for v in verdicts:
        print(v)
    return 0


def run_weight_command(args: argparse.Namespace) -> int:
    from foundation.output_file import atomic_write_text
    from lab.evaluation import weight_report as wr
    from lab.evaluation.replay_cache import replayed_runs

    if args.eval_command == "timing":
        return run_timing_command(args)
    if args.eval_command == "closedloop":
        from offroad.commands.eval_closed_loop import run_closed_loop_command

        return run_closed_loop_command(args)

    if args.max_frames is not None and args.max_frames < 1:
        raise ValueError(f"--max-frames must be ≥ 1, got {args.max_frames}")
    args.out.mkdir(parents=True, exist_ok=True)
    runs = replayed_runs(args.logs, args.cache or args.out / "replays", model=args.model, max_frames=args.max_frames,
                         progress=not args.no_progress, predictor=getattr(args, "predictor", "network"),
                         cost_source=getattr(args, "learner_costs", "maps"), jobs=args.jobs, ray_address=args.ray)
    if not runs:
        raise ValueError(f"{args.logs}: the collection holds no run")
    from foundation.config import load_config
    from lab.evaluation.replay_cache import relearn
    from planning.weights.weight_config import WeightConfig

    learner = load_config(args.learner, WeightConfig) if args.learner else WeightConfig()
    replays, runs = runs, [relearn(r, learner) for r in runs]  # the learner as configured, on the replays' frames
    pooled = None
    if args.eval_command in ("recovery", "selection", "all"):
        from lab.evaluation.pooled_bound import pooled_run

        pooled = [pooled_run(r, learner)[0] for r in runs]  # what the learner's own frames reveal
    parts, verdicts = {}, []
    cmd = args.eval_command
    if cmd in ("weights", "all"):
        parts["weights"] = wr.weights_report(runs, args.out)
    if cmd in ("recovery", "all"):
        from lab.evaluation.human_identifiability import identifiability

        parts["recovery"], v = wr.recovery_report(runs, args.out, identifiability(args.logs), pooled)
        verdicts += v
    if cmd in ("refusals", "all"):
        from lab.evaluation.refusal_report import refusals_report

        parts["refusals"] = refusals_report(replays, args.out, learner)
    if cmd in ("selection", "all"):
        parts["selection"], v = wr.selection_report(runs, args.out, figures=not args.no_figures, pooled=pooled)
        verdicts += v
    if cmd in ("objectives", "all"):
        from lab.evaluation.objective_report import objectives_report

        parts["objectives"] = objectives_report(replays, learner, args.out)
    if cmd in ("candidates", "all"):
        parts["candidates"] = wr.candidates_report(runs, args.out)
    if cmd == "all" and args.timing_seconds > 0:
        from lab.evaluation.timing_eval import run_timing, timing_report

        stages = run_timing(args.timing_scenario, args.timing_seconds, args.sim_config, learner)
        parts["timing"], v = timing_report(stages, args.out, args.timing_scenario, args.timing_seconds)
        verdicts += v
    if cmd == "all" and args.closedloop_seconds > 0:
        from offroad.commands.eval_closed_loop import closed_loop_part

        parts["closedloop"], v = closed_loop_part(args, args.out, "closedloop-")
        verdicts += v
    for name, md in parts.items():
        atomic_write_text(args.out / f"{name}.md", md + "\n")
    if cmd == "all":
        from lab.evaluation.results_page import results_page

        page = args.results or args.out / "RESULTS.md"
        atomic_write_text(page, results_page(parts, verdicts, runs, args, page))
    for md in parts.values():
        print(md + "\n")
    for v in verdicts:
        print(v)
    return 0
