"""One run's part of a dataset: its map stacks in ``frames/<run>.npy`` and its samples in
``parts/<run>.npz``, written by whichever worker reads the run (a pool process or a Ray task).

The samples and their labels are those of dataset_builder.py's module docstring, for this run alone;
what needs every run — the train / validation split by blocks of time, the check that all runs share
one map size, the manifest's totals — is left to the merge (dataset_builder.merge_parts). The worker
returns only the part's summary (names, counts, the grid's size; a few hundred bytes), never arrays:
the driver reads the part's samples from the shared directory, and never reads the frames.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foundation.output_file import atomic_path
from lab.dataset.cluster_labels import ClusterLabeler
from lab.dataset.dataset_config import DatasetConfig, DatasetError
from lab.dataset.drive_mode import DECODED_STATUS, MARGIN_DROP, RAW_RX, UNKNOWN_DROP, UNMANNED_DROP, status_hold_ns
from lab.dataset.ego_frame import track_window, world_to_ego
from lab.dataset.run_logs import RunLogs
from lab.dataset.run_reader import read_run

PARTS = "parts"  # the directory of the runs' parts inside the dataset being built (removed by the merge)
DROP_REASONS = ("maps_missing_or_gap", "future_beyond_track", "history_beyond_track", UNMANNED_DROP, UNKNOWN_DROP,
                MARGIN_DROP, "standing", "no_cluster")
PART_ARRAYS = ("frame", "t0_ns", "future_xy", "label_xy", "label_fit_m", "history_xy", "speed_mps", "yaw_rate_radps")


@dataclass(frozen=True)
class RunPart:
    """What a worker needs to build one run's part: the run (absolute paths: a Ray worker's directory is
    not the driver's), the dataset directory being built (a path every node shares), how, and the labeler."""

    run: RunLogs
    out: str
    config: DatasetConfig
    labeler: ClusterLabeler


def part_name(job: RunPart) -> str:
    return job.run.name


def build_run_part(job: RunPart) -> dict:
    """Read ``job.run``, write its frames and its samples' part (each through a temporary name), and
    return the part's summary: the run's manifest entry, its drop counts, its grid and its first stamp."""
    run, config, labeler, out = job.run, job.config, job.labeler, Path(job.out)
    rec = read_run(run.files)
    if rec.mode_source is None:
        raise DatasetError(f"{run.files[0]}: no DRIVE_MODE — neither channel {DECODED_STATUS} nor VEHICLE_STATUS "
                           f"frames on {RAW_RX}; a dataset keeps only MANNED driving and cannot tell who drove "
                           f"this run")
    with atomic_path(out / "frames" / f"{run.name}.npy") as tmp, open(tmp, "wb") as f:
        np.save(f, rec.frames.astype(np.float16))
    dropped = dict.fromkeys(DROP_REASONS, 0)
    c = {k: [] for k in PART_ARRAYS}
    step_ns = int(round(config.step_s * 1e9))
    future_offsets = np.arange(1, config.horizon_steps + 1, dtype=np.int64) * step_ns
    past_offsets = -np.arange(config.ego_history_steps - 1, -1, -1, dtype=np.int64) * step_ns
    margin_ns = int(round(config.mode_change_margin_s * 1e9))
    gaps = np.diff(rec.frame_stamp_ns) > config.max_map_gap_s * 1e9
    # who drove: each frame's span, from its oldest stack or ego-history point to its last future point
    timeline = rec.mode_timeline(rec.status_hold_ns or status_hold_ns())  # the run's own protocol's cycle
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
        for key, value in zip(PART_ARRAYS, (i, t0, future_xy, label, fit, world_to_ego(past[:, :2], pose),
                                            now[3], now[4])):
            c[key].append(value)
    h, e = (config.horizon_steps, 2), (config.ego_history_steps, 2)
    arrays = {"frame": np.asarray(c["frame"], np.int32), "t0_ns": np.asarray(c["t0_ns"], np.int64),
              "future_xy": np.asarray(c["future_xy"], np.float32).reshape(-1, *h),
              "label_xy": np.asarray(c["label_xy"], np.float32).reshape(-1, *h),
              "label_fit_m": np.asarray(c["label_fit_m"], np.float32),
              "history_xy": np.asarray(c["history_xy"], np.float32).reshape(-1, *e),
              "speed_mps": np.asarray(c["speed_mps"], np.float32),
              "yaw_rate_radps": np.asarray(c["yaw_rate_radps"], np.float32)}
    with atomic_path(out / PARTS / f"{run.name}.npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)
    seconds = timeline.seconds()
    return {"source": {"run": run.name, "scenario": run.scenario, "files": [str(f) for f in run.files],
                       "frames": int(len(rec.frame_stamp_ns)), "samples": len(arrays["frame"]), "mode_s": seconds,
                       "mode_source": rec.mode_source},
            "dropped": dropped, "map_shape": [int(s) for s in rec.frames.shape[2:]], "cell_m": rec.cell_m,
            "map_origin_m": list(rec.origin_m), "run_start_ns": int(rec.frame_stamp_ns[0])}
