"""The weight experiments' common input: every run of a MANNED collection replayed once with the
adaptive planner (planning/replay), kept per run as arrays in OUT/replays/<run>.npz, with the simulated
human's hidden weights at each frame beside (its /ground_truth/human decisions — read here, for
evaluation only; nothing that learns reads them).

One adaptive replay is enough for every planner: in a replay each frame's candidates, filters and the
unweighted part of f (the start-speed continuity cost) are the same for any weights, so a fixed row's
choice is argmin(J @ w/Σw + offset) over the frame's selectable candidates (checked against the
planner's own choice in tests/evaluation/test_weight_experiments.py).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foundation.mcap.log_scan import scan_log
from foundation.output_file import atomic_path
from lab.replay.recorded_run import read_recorded_run
from lab.replay.replay_runner import replay
from planning.weights.weight_config import WeightConfig

HUMAN_TOPIC = "/ground_truth/human"


@dataclass
class ReplayedRun:
    name: str
    scenario: str
    stamp_ns: np.ndarray  # (F,)
    planned: np.ndarray  # (F,) bool
    chosen: np.ndarray  # (F,) index into the frame's candidates (−1: no plan)
    weights_used: np.ndarray  # (F, 4) the weights each plan used (w/Σw)
    solved: np.ndarray  # (F,) bool: a good solution came with this frame
    solve_ms: np.ndarray  # (F,) NaN where none
    predicted: np.ndarray  # (F,) bool: the frame had a prediction (distances)
    hidden: np.ndarray  # (F, 4) the human's hidden weights at the frame (its latest decision), NaN before
    hidden_class: np.ndarray  # (F,) terrain class of that decision, −1 before
    counts: np.ndarray  # (F,) candidates per frame
    costs: np.ndarray  # (Σ, 4) normalised J of every frame's selectable candidates, concatenated
    offsets: np.ndarray  # (Σ,)
    route_offset_m: np.ndarray  # (Σ,)
    distances_m: np.ndarray  # (Σ,) NaN where the frame had no prediction
    learner_counts: np.ndarray  # (F,) candidates of the weight frame each plan gave the learner (0: none)
    learner_costs: np.ndarray  # (Σ', 4) their normalised J (WeightConfig.candidate_set: a superset of the above)
    learner_distances_m: np.ndarray  # (Σ',) their d(Γ_k, Γ̃_pre)
    learner_set: str = "selectable"  # the candidate set they were made with: "selectable", or "drivable:N"
    predictor: str = "network"  # what the learner learned from: the CNN-LSTM, or "recorded" (the driven future)
    cost_source: str = "maps"  # the learner's J_h, J_r: the planner's from its maps, or "terrain" (felt on the truth)

    def frame(self, k: int) -> slice:
        start = int(self.counts[:k].sum())
        return slice(start, start + int(self.counts[k]))

    def learner_frame(self, k: int) -> slice:
        start = int(self.learner_counts[:k].sum())
        return slice(start, start + int(self.learner_counts[k]))

    def save(self, path: Path) -> None:
        """Written through a temporary name: a killed evaluation never leaves half a replay in the cache."""
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, **{k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)},
                                meta=json.dumps({"name": self.name, "scenario": self.scenario,
                                                 "learner_set": self.learner_set, "predictor": self.predictor,
                                                 "cost_source": self.cost_source}))

    @classmethod
    def load(cls, path: Path) -> "ReplayedRun":
        z = np.load(path)
        meta = json.loads(str(z["meta"]))
        fields = {k: z[k] for k in z.files if k != "meta"}
        if "learner_counts" not in fields:  # a cache from before the learner's frames were kept: selectable ones
            fields["learner_counts"] = np.where(fields["predicted"], fields["counts"], 0)
            keep = np.repeat(fields["predicted"], fields["counts"])
            fields["learner_costs"], fields["learner_distances_m"] = fields["costs"][keep], fields["distances_m"][keep]
        return cls(meta["name"], meta["scenario"], **fields, learner_set=meta.get("learner_set", "selectable"),
                   predictor=meta.get("predictor", "network"), cost_source=meta.get("cost_source", "maps"))


def collection_runs(collection: Path) -> list[dict]:
    """The runs of an `offroad collect` directory (collection.json): name, scenario, files."""
    index = Path(collection) / "collection.json"
    if not index.exists():
        raise FileNotFoundError(f"{collection}: no collection.json (an `offroad collect --out` directory)")
    runs = json.loads(index.read_text())["runs"]
    return [{"name": f"run{r['run']:03d}_{r['scenario']}", "scenario": r["scenario"], "files": r["files"],
             **({"terrain_seed": r["terrain_seed"]} if "terrain_seed" in r else {})} for r in runs]


def hidden_weights(files) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(stamps, weights (n, 4), terrain classes) of the human's decisions in ``files``."""
    stamps, weights, classes = [], [], []

    def on_message(channel, message):
        d = json.loads(message.data)
        stamps.append(int(d["stamp_ns"]))
        weights.append(d["weights"])
        classes.append(int(d["terrain_class"]))

    for f in files:
        scan_log(f, on_message, topics=(HUMAN_TOPIC,))
    order = np.argsort(stamps, kind="stable")
    return (np.asarray(stamps, dtype=np.int64)[order], np.asarray(weights, dtype=np.float64).reshape(-1, 4)[order],
            np.asarray(classes, dtype=np.int64)[order])


def learner_set_of(config) -> str:
    """The name of a WeightConfig's candidate set as a replay records it ("drivable:128", "selectable", …)."""
    return f"drivable:{config.drivable_sample}" if config.candidate_set == "drivable" else config.candidate_set


def replay_run(run: dict, library, clusters=None, model=None, max_frames: int | None = None,
               predictor: str = "network", frame_costs=None, cost_source: str = "maps") -> ReplayedRun:
    recorded = read_recorded_run(run["files"])
    if max_frames is not None:
        from dataclasses import replace

        recorded = replace(recorded, stacks=recorded.stacks[:max_frames])
    frames = replay(recorded, "adaptive", library, clusters=clusters, model=model, predictor=predictor,
                    frame_costs=frame_costs)
    h_t, h_w, h_c = hidden_weights(run["files"])
    stamp = np.array([f.stamp_ns for f in frames], dtype=np.int64)
    idx = np.searchsorted(h_t, stamp, side="right") - 1  # the human's latest decision at each frame
    hidden, hidden_class = np.full((len(stamp), 4), np.nan), np.full(len(stamp), -1)
    seen = idx >= 0
    hidden[seen], hidden_class[seen] = h_w[idx[seen]], h_c[idx[seen]]
    solved = np.array([f.solution is not None and f.solution.ok and f.solution.stamp_ns == f.stamp_ns
                       for f in frames])
    cat = lambda get, width=None: np.concatenate(  # noqa: E731
        [get(f) for f in frames]) if frames else np.zeros((0,) if width is None else (0, width))
    return ReplayedRun(
        run["name"], run["scenario"], stamp, np.array([f.planned for f in frames]),
        np.array([f.chosen for f in frames]), np.array([f.weights for f in frames]), solved,
        np.array([f.solution.solve_ms if s else np.nan for f, s in zip(frames, solved)]),
        np.array([f.distances_m is not None for f in frames]), hidden, hidden_class,
        np.array([len(f.costs) for f in frames]), cat(lambda f: f.costs, 4),
        cat(lambda f: f.offsets if f.offsets is not None else np.zeros(len(f.costs))),
        cat(lambda f: f.route_offset_m if f.route_offset_m is not None else np.zeros(len(f.costs))),
        cat(lambda f: f.distances_m if f.distances_m is not None else np.full(len(f.costs), np.nan)),
        np.array([len(f.learner_costs) if f.learner_costs is not None else 0 for f in frames], dtype=int),
        cat(lambda f: f.learner_costs if f.learner_costs is not None else np.zeros((0, 4)), 4),
        cat(lambda f: f.learner_distances_m if f.learner_distances_m is not None else np.zeros(0)),
        learner_set_of(WeightConfig()), predictor, cost_source)  # replay()'s learner: the onboard default


def _replay_library():
    """The tracked vehicle's primitive library and its behaviour clusters, warmed up (a replay's planner)."""
    from planning.clusters import BehaviourClusters, ClusterConfig
    from planning.primitives.library import PrimitiveLibrary, default_library_path

    library = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    clusters = BehaviourClusters(library, ClusterConfig(start_step_s=0.1, include_start_point=True))
    clusters.warm_up()
    return library, clusters


def replay_into_cache(collection: str | Path, run: dict, path: str | Path, model, max_frames: int | None,
                      predictor: str, cost_source: str, library=None, clusters=None) -> str:
    """Replay one run of ``collection`` and write it to ``path`` (through a temporary name, so a file in
    the cache is a whole replay); the file's name. A task of its own on the pool or on Ray (lab/cluster),
    where it loads the library itself; in-process the caller's ``library`` and ``clusters`` are reused."""
    if library is None:
        library, clusters = _replay_library()
    frame_costs = None
    if cost_source == "terrain":
        from lab.evaluation.terrain_costs import terrain_costs_of

        frame_costs = terrain_costs_of(collection, run)
    replay_run(run, library, clusters, model, max_frames, predictor, frame_costs, cost_source).save(Path(path))
    return Path(path).name


def replayed_runs(collection: Path, cache: Path, model=None, max_frames: int | None = None,
                  progress: bool = True, predictor: str = "network", cost_source: str = "maps", jobs: int = 1,
                  ray_address: str | None = None) -> list[ReplayedRun]:
    """Every run of ``collection`` replayed (or loaded from ``cache`` where already done); ``predictor``:
    what the learner learns from (replay_runner.PREDICTORS); ``cost_source``: "maps" (the planner's) or
    "terrain" (J_h, J_r felt on the regenerated true terrain: lab/evaluation/terrain_costs.py). A cached
    replay of another kind is a ValueError naming the cache (one cache holds one kind). The runs not yet
    cached are replayed here one after the other (``jobs`` 1, no ``ray_address``: one library for all),
    else each is a task (`replay_into_cache`) on the process pool, ``jobs`` at a time, or on Ray — the
    cache then a path every node shares; each task writes its own file and the driver reads them back."""
    if cost_source not in ("maps", "terrain"):
        raise ValueError(f"the learner's cost source must be 'maps' or 'terrain', got {cost_source!r}")
    from tqdm import tqdm

    cache = Path(cache)
    cache.mkdir(parents=True, exist_ok=True)
    runs = collection_runs(collection)
    paths = [cache / f"{run['name']}{'' if max_frames is None else f'_first{max_frames}'}.npz" for run in runs]
    for path in paths:
        if path.exists():
            cached = ReplayedRun.load(path)
            if (cached.predictor, cached.cost_source) != (predictor, cost_source):
                raise ValueError(f"{path}: replayed with the {cached.predictor!r} predictor and the learner's "
                                 f"{cached.cost_source!r} costs, asked for {predictor!r} and {cost_source!r} — "
                                 f"give another --cache")
    missing = [k for k, path in enumerate(paths) if not path.exists()]
    bar = tqdm(total=len(runs), initial=len(runs) - len(missing), disable=not progress, desc="replay runs",
               unit="run")
    with bar:
        if missing and jobs == 1 and ray_address is None:
            library, clusters = _replay_library()
            for k in missing:
                replay_into_cache(collection, runs[k], paths[k], model, max_frames, predictor, cost_source,
                                  library, clusters)
                bar.update(1)
        elif missing:
            from lab.cluster.run_tasks import run_each

            shared = lambda p: None if p is None else str(Path(p).resolve())  # noqa: E731 (any worker's cwd)
            tasks = [(shared(collection), {**runs[k], "files": [shared(f) for f in runs[k]["files"]]},
                      shared(paths[k]), shared(model), max_frames, predictor, cost_source) for k in missing]
            run_each(replay_into_cache, tasks, jobs, ray_address, on_done=lambda _: bar.update(1))
    return [ReplayedRun.load(path) for path in paths]


def learner_frame_at(run: ReplayedRun, k: int):
    """The WeightFrame the run's plan k gave the learner, None where it gave none (not planned, no candidates,
    fewer than two for the learner)."""
    from planning.weights.weight_frame import WeightFrame

    if not run.planned[k] or run.counts[k] == 0 or run.learner_counts[k] < 2:
        return None
    f = run.learner_frame(k)
    return WeightFrame.build(int(run.stamp_ns[k]), run.learner_costs[f], run.learner_distances_m[f])


def relearn(run: ReplayedRun, config=None) -> ReplayedRun:
    """The run's adaptive planner again with the learner of ``config`` (default WeightConfig), from the
    replay's own frames: the weights each plan uses are the learner's latest good ones after the frames
    before it, the choice argmin(J·ŵ + offset) — so a learner setting is evaluated without replaying
    the maps. With the replay's own configuration it gives the replay's weights and choices. The frames'
    candidates are the replay's: a ``config`` with another candidate set is a ValueError (replay again)."""
    from dataclasses import replace

    from planning.weights.weight_learner import WeightLearner

    config = config or WeightConfig()
    if learner_set_of(config) != run.learner_set:
        raise ValueError(f"{run.name}: replayed with the learner's candidate set {run.learner_set!r}, the learner to "
                         f"evaluate weighs {learner_set_of(config)!r} — replay again (a new --cache) to evaluate it")
    learner = WeightLearner(config.model_copy(update={"threaded": False}), threaded=False)
    first = np.asarray(learner.config.initial_weights, dtype=np.float64)
    used = np.empty_like(run.weights_used)
    chosen = run.chosen.copy()
    solved = np.zeros(len(run.stamp_ns), dtype=bool)
    solve_ms = np.full(len(run.stamp_ns), np.nan)
    for k in range(len(run.stamp_ns)):
        latest = learner.latest()
        w = np.asarray(latest.weights) if latest is not None else first / first.sum()
        used[k] = w
        s = run.frame(k)
        if not run.planned[k] or run.counts[k] == 0:
            continue
        chosen[k] = int(np.argmin(run.costs[s] @ w + run.offsets[s]))
        frame = learner_frame_at(run, k)
        if frame is not None:
            sol = learner.submit(frame)
            if sol is not None and sol.ok:
                solved[k], solve_ms[k] = True, sol.solve_ms
    return replace(run, weights_used=used, chosen=chosen, solved=solved, solve_ms=solve_ms)
