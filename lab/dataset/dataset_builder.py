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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lab.dataset.cluster_labels import ClusterLabeler
from lab.dataset.dataset_config import DatasetConfig, DatasetError
from lab.dataset.drive_mode import (
    DECODED_STATUS,
    MARGIN_DROP,
    MODE_NAMES,
    RAW_RX,
    UNKNOWN,
    UNKNOWN_DROP,
    UNMANNED_DROP,
    status_hold_ns,
)
from lab.dataset.ego_frame import track_window, world_to_ego
from lab.dataset.run_logs import RunLogs
from lab.dataset.run_reader import MAP_CHANNELS, read_run
from lab.dataset.time_split import TRAIN, VALIDATION, block_split

FORMAT = "offroad-pilot dataset 1"


@dataclass
class _Collected:
    run: list = field(default_factory=list)
    frame: list = field(default_factory=list)
    t0: list = field(default_factory=list)
    future: list = field(default_factory=list)
    label: list = field(default_factory=list)
    fit: list = field(default_factory=list)
    history: list = field(default_factory=list)
    speed: list = field(default_factory=list)
    yaw_rate: list = field(default_factory=list)


def build_dataset(runs: list[RunLogs], out: Path, labeler: ClusterLabeler, config: DatasetConfig = DatasetConfig(),
                  progress: bool = True) -> dict:
    """Write the dataset of ``runs`` to ``out`` and return its manifest."""
    if labeler.horizon != config.horizon_steps:
        raise ValueError(f"labeler horizon {labeler.horizon} != horizon_steps {config.horizon_steps}")
    out = Path(out)
    (out / "frames").mkdir(parents=True, exist_ok=True)
    c = _Collected()
    dropped = {"maps_missing_or_gap": 0, "future_beyond_track": 0, "history_beyond_track": 0, UNMANNED_DROP: 0,
               UNKNOWN_DROP: 0, MARGIN_DROP: 0, "standing": 0, "no_cluster": 0}
    mode_s = dict.fromkeys((*MODE_NAMES, UNKNOWN), 0.0)
    hold_ns = status_hold_ns()
    margin_ns = int(round(config.mode_change_margin_s * 1e9))
    sources, run_start, shape, cell, origin = [], [], None, None, None
    step_ns = int(round(config.step_s * 1e9))
    future_offsets = np.arange(1, config.horizon_steps + 1, dtype=np.int64) * step_ns
    past_offsets = -np.arange(config.ego_history_steps - 1, -1, -1, dtype=np.int64) * step_ns
    for r, run in enumerate(tqdm(runs, desc="dataset", unit="run", disable=not progress)):
        rec = read_run(run.files)
        if rec.mode_source is None:
            raise DatasetError(f"{run.files[0]}: no DRIVE_MODE — neither channel {DECODED_STATUS} nor VEHICLE_STATUS "
                               f"frames on {RAW_RX}; a dataset keeps only MANNED driving and cannot tell who drove "
                               f"this run")
        if shape is None:
            shape, cell, origin = rec.frames.shape[2:], rec.cell_m, rec.origin_m
        elif rec.frames.shape[2:] != shape or rec.cell_m != cell:
            raise DatasetError(f"{run.files[0]}: maps of {rec.frames.shape[2:]} cells of {rec.cell_m} m, the "
                               f"first run's are {shape} of {cell} m — one dataset holds one map size")
        np.save(out / "frames" / f"{run.name}.npy", rec.frames.astype(np.float16))
        run_start.append(int(rec.frame_stamp_ns[0]))
        kept = 0
        gaps = np.diff(rec.frame_stamp_ns) > config.max_map_gap_s * 1e9
        # who drove: each frame's span, from its oldest stack or ego-history point to its last future point
        timeline = rec.mode_timeline(rec.status_hold_ns or hold_ns)  # the run's own protocol's cycle
        oldest = rec.frame_stamp_ns[np.maximum(np.arange(len(rec.frame_stamp_ns)) - config.history_steps + 1, 0)]
        not_manned = timeline.judge(np.minimum(oldest, rec.frame_stamp_ns + past_offsets[0]),
                                    rec.frame_stamp_ns + future_offsets[-1], margin_ns)
        for i in range(len(rec.frame_stamp_ns)):
            lo = i - config.history_steps + 1
            if lo < 0 or gaps[lo:i].any():
                dropped["maps_missing_or_gap"] += 1
                continue
            t0 = int(rec.frame_stamp_ns[i])
            future = track_window(rec.track_stamp_ns, rec.track, t0 + future_offsets)
            if future is None:
                dropped["future_beyond_track"] += 1
                continue
            past = track_window(rec.track_stamp_ns, rec.track, t0 + past_offsets)
            if past is None:
                dropped["history_beyond_track"] += 1
                continue
            if not_manned[i]:
                dropped[str(not_manned[i])] += 1
                continue
            pose = rec.frame_pose[i]
            future_xy = world_to_ego(future[:, :2], pose)
            if np.hypot(future_xy[:, 0], future_xy[:, 1]).max() < config.min_future_distance_m:
                dropped["standing"] += 1
                continue
            now = past[-1]
            label, fit, k = labeler.label(future_xy, now[3], now[4])
            if k < 0:
                dropped["no_cluster"] += 1
                continue
            c.run.append(r)
            c.frame.append(i)
            c.t0.append(t0)
            c.future.append(future_xy)
            c.label.append(label)
            c.fit.append(fit)
            c.history.append(world_to_ego(past[:, :2], pose))
            c.speed.append(now[3])
            c.yaw_rate.append(now[4])
            kept += 1
        seconds = timeline.seconds()
        for k, v in seconds.items():
            mode_s[k] += v
        sources.append({"run": run.name, "scenario": run.scenario, "files": [str(f) for f in run.files],
                        "frames": int(len(rec.frame_stamp_ns)), "samples": kept, "mode_s": seconds,
                        "mode_source": rec.mode_source})
    if not c.run:
        raise DatasetError(f"no sample in {len(runs)} run(s): every frame lacked T = {config.history_steps} "
                           f"consecutive map stacks or {config.horizon_steps * config.step_s:.1f} s of future "
                           f"({dropped})")
    run_index = np.asarray(c.run, dtype=np.int32)
    t0 = np.asarray(c.t0, dtype=np.int64)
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
    arrays = {"run": run_index, "frame": np.asarray(c.frame, dtype=np.int32), "split": split.astype(np.int8),
              "t0_ns": t0, "future_xy": np.asarray(c.future, dtype=np.float32),
              "label_xy": np.asarray(c.label, dtype=np.float32), "label_fit_m": np.asarray(c.fit, dtype=np.float32),
              "history_xy": np.asarray(c.history, dtype=np.float32), "speed_mps": np.asarray(c.speed, np.float32),
              "yaw_rate_radps": np.asarray(c.yaw_rate, np.float32), "block": block.astype(np.int32)}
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
    return manifest
