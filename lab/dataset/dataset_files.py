"""A built dataset read back (for training and evaluation): the manifest checked, frames memory-mapped."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lab.dataset.dataset_builder import FORMAT
from lab.dataset.dataset_config import DatasetConfig, DatasetError
from lab.dataset.time_split import TRAIN, VALIDATION

SAMPLE_ARRAYS = ("run", "frame", "split", "t0_ns", "future_xy", "label_xy", "label_fit_m", "history_xy", "speed_mps",
                 "yaw_rate_radps", "block")


class DatasetFiles:
    def __init__(self, root):
        self.root = Path(root)
        manifest = self.root / "manifest.json"
        if not manifest.exists():
            raise DatasetError(f"{self.root}: no manifest.json (build one: offroad dataset build LOGS --out {self.root})")
        try:
            self.manifest = json.loads(manifest.read_text())
        except ValueError as exc:
            raise DatasetError(f"{manifest}: not JSON ({exc})") from exc
        if self.manifest.get("format") != FORMAT:
            raise DatasetError(f"{manifest}: format {self.manifest.get('format')!r}, this reader reads {FORMAT!r}")
        # a manifest written before split_by existed was split over the whole collection
        self.config = DatasetConfig(**{"split_by": "collection", **self.manifest["config"]})
        self.channels: list[str] = list(self.manifest["channels"])
        self.map_shape = tuple(self.manifest["map_shape"])
        self.cell_m = float(self.manifest.get("cell_m") or 0.0)
        origin = self.manifest.get("map_origin_m")
        self.map_origin_m = tuple(origin) if origin else None
        try:
            with np.load(self.root / "samples.npz") as z:
                missing = [k for k in SAMPLE_ARRAYS if k not in z]
                if missing:
                    raise DatasetError(f"{self.root / 'samples.npz'}: no array {', '.join(missing)}")
                self.samples = {k: z[k] for k in SAMPLE_ARRAYS}
        except OSError as exc:
            raise DatasetError(f"{self.root / 'samples.npz'}: unreadable ({exc})") from exc
        self.runs = [r["run"] for r in self.manifest["runs"]]
        self.scenarios = [r["scenario"] or "?" for r in self.manifest["runs"]]
        self.frames = []
        for name in self.runs:
            path = self.root / "frames" / f"{name}.npy"
            if not path.exists():
                raise DatasetError(f"{path}: the frames of run {name} are missing")
            a = np.load(path, mmap_mode="r")
            if a.ndim != 4 or a.shape[1] != len(self.channels) or tuple(a.shape[2:]) != self.map_shape:
                raise DatasetError(f"{path}: frames of shape {a.shape}, the manifest says (N, {len(self.channels)}, "
                                   f"{self.map_shape[0]}, {self.map_shape[1]})")
            self.frames.append(a)

    @property
    def mirror_symmetric(self) -> bool:
        """Whether the grid spans y symmetrically about the ego (so reversing its rows mirrors y)."""
        if self.map_origin_m is None:
            return False
        return abs(self.map_origin_m[1] + self.map_shape[0] * self.cell_m / 2.0) < 1e-6

    def __len__(self) -> int:
        return len(self.samples["run"])

    def indices(self, split: str) -> np.ndarray:
        code = {"train": TRAIN, "validation": VALIDATION}[split]
        return np.flatnonzero(self.samples["split"] == code)

    def stacks(self, idx) -> np.ndarray:
        """(len(idx), T, C, ny, nx) float32: the T map stacks of each sample, oldest first."""
        idx = np.atleast_1d(idx)
        t = self.config.history_steps
        out = np.empty((len(idx), t, len(self.channels), *self.map_shape), dtype=np.float32)
        for n, k in enumerate(idx):
            i = int(self.samples["frame"][k])
            out[n] = self.frames[int(self.samples["run"][k])][i - t + 1:i + 1]
        return out

    def scenario_of(self, idx) -> list[str]:
        return [self.scenarios[int(self.samples["run"][k])] for k in np.atleast_1d(idx)]
