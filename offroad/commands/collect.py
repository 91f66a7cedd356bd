"""`offroad collect --scenarios all --minutes M --out DIR`: training logs from MANNED driving (issue #6).

The simulated human (sim_bridge/human) drives each scenario's route in MANNED mode while the onboard
controller does what it does on the real vehicle when a person drives: it records — CAN frames,
estimator state, the perception maps from every LiDAR revolution — and never commands. Scenarios are
driven in turn, each run with a new seed for the human's choices and noise and each pass over the
scenarios on a new draw of their terrain (texture, bumps and noise; the layout is the scenario's),
until M minutes of driving are recorded — each run in a process of its own, `--jobs N` at once, or as
Ray tasks with `--ray local|HOST:PORT` (lab/cluster/sweep.py; DIR then must be a path every node shares:
each run writes its logs there and returns only its collection.json entry).
`--seed S` starts both sequences at S, so a second collection with another S is a fresh set (e.g. a
validation set on terrain the training set never saw). Every run is an MCAP log under DIR; the
human's hidden weights and decisions are on /ground_truth/human only. DIR/collection.json lists the
runs, rewritten as each one finishes (``"complete": false`` until the last): an interrupted collection
continues with ``--resume`` and the same arguments — its finished runs are kept, the ones it was driving
are driven again from the start (their partial logs deleted), and run k is the same drive either way.
A non-empty DIR is refused unless ``--resume`` continues its collection or ``--force`` starts a new one
in its place (deleting the earlier collection's collection.json and collect_*.mcap logs first; other
files are kept). Every log is a new file, created exclusively; collection.json is written through a
temporary name, so a kill never leaves half an index (foundation/output_file.py).
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

from tqdm import tqdm

from foundation.config import load_config
from foundation.output_file import OutputError, atomic_write_text, check_output_directory
from lab.cluster.sweep import Sweep
from lab.harness.demo_runner import run_demo
from offroad.arg_types import positive_float
from offroad.commands.ray_option import add_ray_option
from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.human_driver import HumanDriver
from sim_bridge.scenario_source import load_scenario
from sim_bridge.sim_config import SimConfig
from sim_bridge.terrain.registry import SCENARIO_NAMES


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenarios", nargs="+", default=["all"],
                   help=f"scenarios to drive in turn: 'all' or names of {', '.join(SCENARIO_NAMES)}")
    p.add_argument("--minutes", type=positive_float, required=True, help="stop once this much driving is recorded")
    p.add_argument("--out", type=Path, required=True, help="directory for the logs and collection.json")
    p.add_argument("--config", type=Path, help="simulator configuration TOML (terrain size, sensors)")
    p.add_argument("--human", type=Path, help="the simulated human's TOML (hidden weights, temperature, ...)")
    p.add_argument("--max-run-time", type=positive_float, default=300.0, help="give up a run after this many seconds")
    p.add_argument("--seed", type=int, default=0,
                   help="first terrain seed (one per pass over the scenarios) and offset of the human's seeds")
    p.add_argument("--jobs", type=int, default=1, help="runs driven at once, each in its own process")
    add_ray_option(p)
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted collection in --out (the same arguments)")
    p.add_argument("--force", action="store_true",
                   help="start a new collection in a non-empty --out: its earlier collection.json and collect_*.mcap "
                        "logs are deleted first")
    p.add_argument("--no-progress", action="store_true")


def run_seeds(k: int, n_scenarios: int, seed: int, sim_seed: int = 0, human_seed: int = 0) -> tuple[int, int]:
    """(terrain seed, human seed) of run ``k``: a new terrain draw per pass over the scenarios, a new human
    seed per run, both from ``seed``."""
    return sim_seed + seed + k // n_scenarios, human_seed + seed + k


def schedule(names: list[str], done: set[int]):
    """(k, scenario) of the runs still to drive, in order: the scenarios in turn, without the ``done`` ones."""
    return ((k, name) for k, name in zip(itertools.count(), itertools.cycle(names)) if k not in done)


def run_number(log: Path) -> int:
    """k of a run's log file, ``collect_{k:03d}_<scenario>_...mcap``."""
    return int(log.name.split("_")[1])


def check_out(out: Path, inputs: list, resume: bool, force: bool) -> None:
    """Refuse an --out that is an input, or that is not empty without --resume or --force (OutputError)."""
    if resume and force:
        raise OutputError("--resume continues the collection in --out, --force replaces it: pass one of them")
    index = out / "collection.json"
    if index.exists() and not (resume or force):
        raise OutputError(f"{index} exists: pass --resume to continue that collection, --force to replace it, "
                          f"or another --out")
    check_output_directory(out, inputs, resume or force, replaced=False)


def earlier_runs(out: Path, identity: dict, resume: bool, force: bool = False) -> list[dict] | None:
    """The finished runs of the collection in ``out`` to continue (None: it is complete), after deleting
    the logs of the runs it was driving when it stopped; [] for a new collection (``force``: after
    deleting the earlier collection's index and logs)."""
    index = out / "collection.json"
    if force and not resume:
        for log in out.glob("collect_*.mcap"):
            log.unlink()
        index.unlink(missing_ok=True)
        return []
    if not index.exists():
        if resume:
            raise ValueError(f"{out}: no collection.json, nothing to resume")
        return []
    earlier = json.loads(index.read_text())
    if not resume:
        raise ValueError(f"{index} exists: pass --resume to continue that collection, --force to replace it, "
                         f"or another --out")
    for key, value in identity.items():
        if earlier.get(key, value) != value:
            raise ValueError(f"{index}: collected with {key} {earlier.get(key)!r}, not {value!r}: "
                             f"resume with the arguments it was started with")
    if earlier.get("complete", True):
        return None
    done = {e["run"] for e in earlier["runs"]}
    for log in out.glob("collect_*.mcap"):
        if run_number(log) not in done:
            log.unlink()  # a run in flight when the collection stopped: driven again
    return earlier["runs"]


def collect_one(k: int, name: str, sim: SimConfig, human_cfg: HumanConfig, out: Path, max_s: float,
                n_scenarios: int, seed: int) -> dict:
    """Drive run ``k`` (scenario ``name``) and return its collection.json entry. Runs in a process of its
    own: pybullet keeps a triangle-mesh terrain's memory after disconnect (0.45 GB for a 200 m terrain,
    ~1.3 GB at 320 m, measured), so a long collection in one process ran out of memory after 9 runs."""
    terrain_seed, human_seed = run_seeds(k, n_scenarios, seed, sim.seed, human_cfg.seed)
    run_sim = sim.model_copy(update={"seed": terrain_seed})
    scenario = load_scenario(name, run_sim.terrain, terrain_seed, None, None, None, None)
    human = HumanDriver(scenario, human_cfg.model_copy(update={"seed": human_seed}))
    # The person drives: the controller records (maps, estimator, CAN) with its fixed-weight planner; the
    # weights are learned from these logs afterwards (offroad replay), so collection stays fast.
    summary = run_demo(scenario, run_sim, out, max_s=max_s, progress=False, human=human, prefix=f"collect_{k:03d}",
                       weight_mode="fixed")
    return {"run": k, "scenario": name, "terrain_seed": terrain_seed, "human_seed": human_seed,
            "files": summary.log_files, "seconds": summary.simulated_s,
            "finished": summary.goal_reached_s is not None, "decisions": len(human.decisions)}


def run(args: argparse.Namespace) -> int:
    names = list(SCENARIO_NAMES) if args.scenarios == ["all"] else args.scenarios
    unknown = sorted(set(names) - set(SCENARIO_NAMES))
    if unknown:
        raise ValueError(f"unknown scenarios {unknown}; built-in: {', '.join(SCENARIO_NAMES)} (or 'all')")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    if not args.minutes > 0:
        raise ValueError(f"--minutes must be > 0, got {args.minutes}")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    check_out(args.out, [args.config, args.human], args.resume, args.force)
    sim = load_config(args.config, SimConfig) if args.config else SimConfig()
    if sim.lidar.azimuth_steps == 1024 and not args.config:
        sim = sim.model_copy(update={"lidar": sim.lidar.model_copy(update={"azimuth_steps": 512})})
    human_cfg = load_config(args.human, HumanConfig) if args.human else HumanConfig()
    args.out.mkdir(parents=True, exist_ok=True)
    command = " ".join(["offroad collect --scenarios", *args.scenarios, f"--minutes {args.minutes:g}", f"--seed {args.seed}"]
                       + ([f"--config {args.config}"] if args.config else []) + ([f"--human {args.human}"] if args.human else []))
    identity = {"command": command, "max_run_time_s": args.max_run_time,
                "sim_config": str(Path(args.config).resolve()) if args.config else None,  # the terrain regenerates
                "human_config": str(Path(args.human).resolve()) if args.human else None}  # from these (evaluation)
    runs = earlier_runs(args.out, identity, args.resume, args.force)
    if runs is None:
        print(f"offroad collect: {args.out / 'collection.json'} is complete; nothing to resume")
        return 0

    def write_index(complete: bool) -> None:
        ordered = sorted(runs, key=lambda e: e["run"])
        atomic_write_text(args.out / "collection.json", json.dumps(
            {"runs": ordered, "seconds": sum(e["seconds"] for e in ordered), **identity, "complete": complete},
            indent=1))

    write_index(complete=False)  # from the start: a collection stopped in its first run resumes too
    target_s = args.minutes * 60
    recorded_s = sum(e["seconds"] for e in runs)
    bar = tqdm(total=round(target_s), initial=min(round(recorded_s), round(target_s)), unit="s", desc="collect",
               disable=args.no_progress)
    to_drive = schedule(names, {e["run"] for e in runs})
    # a Ray worker's directory is not the driver's: it gets the absolute path (the pool: --out as given)
    out = args.out if args.ray is None else args.out.resolve()
    # one process per run, ``jobs`` at a time (on a Ray cluster: as many as its CPUs); a new run starts
    # while the recorded time plus the in-flight runs' expected time (the mean so far) is short of the target
    with Sweep(args.jobs, args.ray) as sweep:
        slots = sweep.slots
        while True:
            mean_s = recorded_s / len(runs) if runs else 0.0
            while sweep.in_flight < slots and recorded_s + mean_s * sweep.in_flight < target_s:
                k, name = next(to_drive)
                sweep.submit(k, collect_one, k, name, sim, human_cfg, out, args.max_run_time, len(names), args.seed)
            if not sweep.in_flight:
                break
            _, entry = sweep.next_completed()
            runs.append(entry)
            recorded_s += entry["seconds"]
            write_index(complete=False)
            bar.update(round(entry["seconds"]))
            print(f"run {entry['run']}: {entry['scenario']}, {entry['seconds']:.0f} s, {entry['decisions']} "
                  f"decisions, {'at the goal' if entry['finished'] else 'NOT at the goal'}", flush=True)
    bar.close()
    write_index(complete=True)
    print(f"offroad collect: {len(runs)} runs, {recorded_s / 60:.1f} min in {args.out}")
    return 0
