"""`offroad dataset build`: samples from MANNED driving logs (paper §3.2, §5.2).

A sample at map stack i of a run holds the last T stacks (i − T + 1 … i, each in the ego frame it was
built in, as the vehicle recorded them), the future 6 s (H = 60 points every 0.1 s) of the estimator's
track in the ego frame at stack i (origin at the ego, x along its heading), the past 2 s of the same
track (the LSTM-only baseline's input), the ego's speed and yaw rate, and the label: that future fitted
to the closest trajectory of the behaviour cluster Γ(S_i) (cluster_labels.py). Train / validation by
blocks of time (time_split.py).

Only MANNED driving (drive_mode.py): a sample whose span — its oldest map stack or ego-history point to
its last future point — touches UNMANNED or ESTOP time, time of unknown mode, or comes within
``mode_change_margin_s`` of a mode change is dropped and counted (``unmanned``, ``mode_unknown``,
``mode_change_margin``); each run's seconds per mode go into the manifest. A run that records no
DRIVE_MODE at all is refused by name: who drove it cannot be told.

On disk (DS/): ``frames/<run>.npy`` (N, 4, ny, nx) float16 per run (the four maps, MAP_CHANNELS),
``samples.npz`` (per sample: run, frame index of the newest stack, split, t0, future, label, fit error,
history, speed, yaw rate, block) and ``manifest.json`` (configuration, channels, map size, counts per
split and scenario, what was dropped and why, the label fit error, the source files).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lab.dataset.cluster_labels import ClusterLabeler
from lab.dataset.dataset_config import DatasetConfig, DatasetError
from foundation.output_file import atomic_write_text
from lab.cluster.run_tasks import run_and_store, run_tasks
from lab.dataset.drive_mode import MODE_NAMES, UNKNOWN
from lab.dataset.run_logs import RunLogs
from lab.dataset.run_part import DROP_REASONS, PART_ARRAYS, PARTS, RunPart, build_run_part, part_name
from lab.dataset.run_reader import MAP_CHANNELS
from lab.dataset.time_split import TRAIN, VALIDATION, block_split

FORMAT = "offroad-pilot dataset 1"
BUILT_WITH = "building.json"  # the configuration and runs of a build under way (resume checks them)


def build_dataset(runs: list[RunLogs], out: Path, labeler: ClusterLabeler, config: DatasetConfig = DatasetConfig(),
                  progress: bool = True, jobs: int = 1, ray_address: str | None = None, resume: bool = False) -> dict:
    """Write the dataset of ``runs`` to ``out`` and return its manifest. Each run's part is built by a
    task of its own (run_part.py): here, one after the other, with ``jobs`` 1 and no ``ray_address``;
    else ``jobs`` at a time on the process pool, or as Ray tasks (lab/cluster/run_tasks.py; ``out`` then
    is a path every node shares). ``resume``: the runs whose part is in ``out`` are not read again. The
    parts are merged into the same files, whichever way they were built."""
    if labeler.horizon != config.horizon_steps:
        raise ValueError(f"labeler horizon {labeler.horizon} != horizon_steps {config.horizon_steps}")
    out = Path(out).resolve()  # a Ray worker's directory is not ours
    for d in ("frames", PARTS):
        (out / d).mkdir(parents=True, exist_ok=True)
    built_with = out / BUILT_WITH
    identity = {"config": config.model_dump(mode="json"), "runs": [run.name for run in runs]}
    if resume and built_with.exists() and json.loads(built_with.read_text()) != identity:
        raise DatasetError(f"{out}: its parts were built from other runs or with another configuration than "
                           f"these; resume with the arguments the build was started with, or build anew")
    atomic_write_text(built_with, json.dumps(identity))
    jobs_of = [RunPart(RunLogs(run.name, run.scenario, tuple(Path(f).resolve() for f in run.files)), str(out), config,
                       labeler) for run in runs]
    bar = tqdm(total=len(runs), desc="dataset", unit="run", disable=not progress)
    if jobs == 1 and ray_address is None:
        parts = []
        for job in jobs_of:
            summary = out / PARTS / f"{part_name(job)}.json"
            if not (resume and summary.exists()):
                run_and_store(build_run_part, job, str(summary))
            parts.append(json.loads(summary.read_text()))
            bar.update(1)
    else:
        parts = run_tasks(build_run_part, jobs_of, out / PARTS, part_name, jobs, ray_address, resume,
                          on_done=lambda _: bar.update(1))
    bar.close()
    return merge_parts(runs, parts, out, config)


def merge_parts(runs: list[RunLogs], parts: list[dict], out: Path, config: DatasetConfig) -> dict:
    """The runs' parts (their summaries, in the order of ``runs``; their samples read from
    ``out/parts``) made one dataset: ``samples.npz`` with the split by blocks of time over all runs, and
    ``manifest.json``; the parts' directory is removed. The frames stay where the tasks wrote them."""
    shape, cell = tuple(parts[0]["map_shape"]), parts[0]["cell_m"]
    for run, part in zip(runs, parts):
        if tuple(part["map_shape"]) != shape or part["cell_m"] != cell:
            raise DatasetError(f"{run.files[0]}: maps of {tuple(part['map_shape'])} cells of {part['cell_m']} m, "
                               f"the first run's are {shape} of {cell} m — one dataset holds one map size")
    dropped = dict.fromkeys(DROP_REASONS, 0)
    mode_s = dict.fromkeys((*MODE_NAMES, UNKNOWN), 0.0)
    sources, pieces = [], []
    for r, (run, part) in enumerate(zip(runs, parts)):
        for k, v in part["dropped"].items():
            dropped[k] += v
        for k, v in part["source"]["mode_s"].items():
            mode_s[k] += v
        sources.append({**part["source"], "files": [str(f) for f in run.files]})  # as given, not as resolved
        with np.load(out / PARTS / f"{run.name}.npz") as z:
            pieces.append({"run": np.full(len(z["frame"]), r, np.int32), **{k: z[k] for k in PART_ARRAYS}})
    c = {k: np.concatenate([p[k] for p in pieces]) for k in ("run", *PART_ARRAYS)}
    if not len(c["run"]):
        raise DatasetError(f"no sample in {len(runs)} run(s): every frame lacked T = {config.history_steps} "
                           f"consecutive map stacks or {config.horizon_steps * config.step_s:.1f} s of future "
                           f"({dropped})")
    origin = tuple(parts[0]["map_origin_m"])
    run_start = [p["run_start_ns"] for p in parts]
    step_ns = int(round(config.step_s * 1e9))
    future_offsets = np.arange(1, config.horizon_steps + 1, dtype=np.int64) * step_ns
    run_index, t0 = c["run"], c["t0_ns"]
    past_ns = max(config.history_steps - 1, config.ego_history_steps - 1) * step_ns
    run_group = None
    if config.split_by == "scenario":
        run_group = np.unique([run.scenario or "?" for run in runs], return_inverse=True)[1].astype(np.int64)
    split, block = block_split(t0, run_index, np.asarray(run_start, dtype=np.int64), past_ns,
                               int(future_offsets[-1]), config.block_s, config.validation_fraction, config.seed,
                               run_group=run_group)
    if config.held_out:
        split = np.full(len(split), VALIDATION, dtype=split.dtype)
    keep = split >= 0
    dropped["spanning_into_the_other_split"] = int(np.count_nonzero(~keep))
    arrays = {"run": run_index, "frame": c["frame"], "split": split.astype(np.int8), "t0_ns": t0,
              "future_xy": c["future_xy"], "label_xy": c["label_xy"], "label_fit_m": c["label_fit_m"],
              "history_xy": c["history_xy"], "speed_mps": c["speed_mps"], "yaw_rate_radps": c["yaw_rate_radps"],
              "block": block.astype(np.int32)}
    arrays = {k: v[keep] for k, v in arrays.items()}
    for name, code in (("training", TRAIN), ("validation", VALIDATION)):
        if config.held_out and code == TRAIN:
            continue
        if not np.any(arrays["split"] == code):
            raise DatasetError(f"no {name} sample: {int(np.max(block)) + 1} block(s) of {config.block_s:g} s in "
                               f"{len(runs)} run(s) — record more, or use a shorter --block-s or another "
                               f"--validation-fraction")
    np.savez(out / "samples.npz", **arrays)
    scenarios = [runs[r].scenario or "?" for r in arrays["run"]]
    counts = {"train": int(np.count_nonzero(arrays["split"] == TRAIN)),
              "validation": int(np.count_nonzero(arrays["split"] == VALIDATION))}
    per_scenario: dict[str, dict[str, int]] = {}
    for s, sp in zip(scenarios, arrays["split"]):
        d = per_scenario.setdefault(s, {"train": 0, "validation": 0})
        d["train" if sp == TRAIN else "validation"] += 1
    fit = arrays["label_fit_m"]
    manifest = {"format": FORMAT, "config": config.model_dump(mode="json"), "channels": list(MAP_CHANNELS),
                "map_shape": [int(s) for s in shape], "cell_m": cell,
                "map_origin_m": list(origin), "samples": counts, "per_scenario": per_scenario,
                "dropped": dropped, "mode_s": {k: round(v, 3) for k, v in mode_s.items()},
                "label_fit_m": {"p50": float(np.median(fit)), "p95": float(np.percentile(fit, 95)),
                                                    "max": float(fit.max())},
                "runs": sources}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    shutil.rmtree(out / PARTS)
    (out / BUILT_WITH).unlink(missing_ok=True)
    return manifest
