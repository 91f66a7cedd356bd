"""The behaviour-primitive library B(S) of paper §4.3.1 (eq. 22) as arrays, and its file format.

Index order: p = (speed_idx · n_curvature + curvature_idx) · n_behaviour + behaviour_idx, so the primitives
of one start bin are contiguous. Infeasible entries stay in the arrays (NaN states and controls) with
``feasible[p] = False``: the mask, not the array length, says what can be driven.

File: ``np.savez_compressed`` with float32 states/controls, a format version and the vehicle name; no
pickled objects (``allow_pickle=False``), the configuration as JSON.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pydantic

from foundation.output_file import atomic_path
from planning.primitives.config import VEHICLE_NAMES, PrimitiveConfig

FORMAT_VERSION = 1
STATE_NAMES: tuple[str, ...] = ("x_m", "y_m", "yaw_rad", "speed_mps", "curvature_per_m")
_DATA_DIR = Path(__file__).resolve().parent / "data"


class LibraryError(ValueError):
    """A library file is missing, unreadable, of another format version or vehicle, or inconsistent.
    The message names the file and the problem."""


def default_library_path(vehicle: str) -> Path:
    """``planning/primitives/data/<vehicle>.npz``, the library shipped with the package."""
    if vehicle not in VEHICLE_NAMES:
        raise ValueError(f"unknown vehicle {vehicle!r}: expected one of {', '.join(VEHICLE_NAMES)}")
    return _DATA_DIR / f"{vehicle}.npz"


def library_file(path: str | Path) -> Path:
    """The file ``save`` writes for ``path``: ``path`` with ``.npz`` added when it has another suffix."""
    path = Path(path)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PrimitiveLibrary:
    """P primitives of N samples each, every one in its own start frame (x = y = θ = 0 at t = 0).

    states (P, N, 5) [x, y, θ, v, κ] (``STATE_NAMES``); controls (P, N − 1, n_u) in the vehicle model's
    units (``control_names``), piecewise constant over each sample period; start_bin / end_bin (P, 2) =
    (speed index, curvature index), −1 in end_bin where an infeasible entry's target bin does not exist;
    behaviour (P,) index into ``behaviour_names``; feasible (P,) bool (infeasible entries hold NaN states and
    controls). Arrays are read-only.
    """

    vehicle: str
    config: PrimitiveConfig
    speed_bins_mps: np.ndarray
    curvature_bins_per_m: np.ndarray
    behaviour_names: tuple[str, ...]
    control_names: tuple[str, ...]
    duration_s: float
    t_s: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    start_bin: np.ndarray
    end_bin: np.ndarray
    behaviour: np.ndarray
    feasible: np.ndarray

    def __post_init__(self) -> None:
        for name in ("speed_bins_mps", "curvature_bins_per_m", "t_s", "states", "controls", "start_bin",
                     "end_bin", "behaviour", "feasible"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        problem = self._shape_problem()
        if problem is not None:
            raise LibraryError(f"inconsistent library for {self.vehicle!r}: {problem}")

    def _shape_problem(self) -> str | None:
        p = len(self.feasible)
        n = len(self.t_s)
        expected = len(self.speed_bins_mps) * len(self.curvature_bins_per_m) * len(self.behaviour_names)
        if p != expected:
            return f"{p} primitives, expected {expected} (speed × curvature × behaviour bins)"
        if self.states.shape != (p, n, 5):
            return f"states shape {self.states.shape}, expected ({p}, {n}, 5)"
        if self.controls.shape != (p, n - 1, len(self.control_names)):
            return f"controls shape {self.controls.shape}, expected ({p}, {n - 1}, {len(self.control_names)})"
        for name in ("start_bin", "end_bin"):
            if getattr(self, name).shape != (p, 2):
                return f"{name} shape {getattr(self, name).shape}, expected ({p}, 2)"
        if self.behaviour.shape != (p,) or self.feasible.dtype != np.bool_:
            return "behaviour must be (P,) and feasible a (P,) bool mask"
        f = self.feasible
        if not (np.all(np.isfinite(self.states[f])) and np.all(np.isfinite(self.controls[f]))):
            return "a feasible primitive holds non-finite states or controls"
        return None

    @property
    def size(self) -> int:
        """Number of entries P, feasible or not."""
        return len(self.feasible)

    def index(self, speed_idx: int, curvature_idx: int, behaviour_idx: int) -> int:
        """Flat index p of one entry."""
        return (speed_idx * len(self.curvature_bins_per_m) + curvature_idx) * len(self.behaviour_names) + behaviour_idx

    def for_bin(self, speed_idx: int, curvature_idx: int) -> np.ndarray:
        """Indices of the *feasible* primitives that start in bin (speed_idx, curvature_idx), in behaviour
        order; empty when none is feasible. IndexError for a bin outside the library."""
        if not (0 <= speed_idx < len(self.speed_bins_mps) and 0 <= curvature_idx < len(self.curvature_bins_per_m)):
            raise IndexError(f"bin ({speed_idx}, {curvature_idx}) outside {len(self.speed_bins_mps)} speed × "
                             f"{len(self.curvature_bins_per_m)} curvature bins")
        first = self.index(speed_idx, curvature_idx, 0)
        candidates = np.arange(first, first + len(self.behaviour_names))
        return candidates[self.feasible[candidates]]

    def save(self, path: str | Path) -> Path:
        """Write the library to ``path`` (a ``.npz``; the suffix is added when missing) through a temporary
        name, so a reader (a starting controller) never sees half a library. Returns the path."""
        path = library_file(path)
        with atomic_path(path) as tmp:
            self._save_to(tmp)
        return path

    def _save_to(self, path: Path) -> None:
        np.savez_compressed(
            path,
            format_version=np.array(FORMAT_VERSION, np.int32),
            vehicle=np.array(self.vehicle),
            config_json=np.array(self.config.model_dump_json()),
            speed_bins_mps=self.speed_bins_mps.astype(np.float64),
            curvature_bins_per_m=self.curvature_bins_per_m.astype(np.float64),
            behaviour_names=np.array(self.behaviour_names),
            control_names=np.array(self.control_names),
            duration_s=np.array(self.duration_s, np.float64),
            t_s=self.t_s.astype(np.float64),
            states=self.states.astype(np.float32),
            controls=self.controls.astype(np.float32),
            start_bin=self.start_bin.astype(np.int16),
            end_bin=self.end_bin.astype(np.int16),
            behaviour=self.behaviour.astype(np.int16),
            feasible=self.feasible.astype(np.bool_),
        )

    @classmethod
    def load(cls, path: str | Path, vehicle: str | None = None) -> "PrimitiveLibrary":
        """Read a library written by ``save``. ``vehicle``: None accepts any vehicle, else the file must be
        for that vehicle. LibraryError naming the file for a missing or unreadable file, another format
        version, another vehicle or inconsistent arrays."""
        path = Path(path)
        if not path.is_file():
            raise LibraryError(f"primitive library {path}: no such file (build it: offroad primitives build)")
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise LibraryError(f"primitive library {path}: not a readable .npz file ({exc})") from exc
        if "format_version" not in data:
            raise LibraryError(f"primitive library {path}: no format_version (not a primitive library)")
        version = int(data["format_version"])
        if version != FORMAT_VERSION:
            raise LibraryError(f"primitive library {path}: format version {version}, this code reads {FORMAT_VERSION}")
        missing = sorted({"vehicle", "config_json", "speed_bins_mps", "curvature_bins_per_m", "behaviour_names",
                          "control_names", "duration_s", "t_s", "states", "controls", "start_bin", "end_bin",
                          "behaviour", "feasible"} - set(data))
        if missing:
            raise LibraryError(f"primitive library {path}: missing arrays {', '.join(missing)}")
        file_vehicle = str(data["vehicle"])
        if vehicle is not None and file_vehicle != vehicle:
            raise LibraryError(f"primitive library {path}: built for vehicle {file_vehicle!r}, not {vehicle!r}")
        try:
            config = PrimitiveConfig.model_validate(json.loads(str(data["config_json"])))
        except (json.JSONDecodeError, pydantic.ValidationError) as exc:
            raise LibraryError(f"primitive library {path}: invalid stored configuration ({exc})") from exc
        try:
            return cls(
                vehicle=file_vehicle, config=config,
                speed_bins_mps=data["speed_bins_mps"], curvature_bins_per_m=data["curvature_bins_per_m"],
                behaviour_names=tuple(str(b) for b in data["behaviour_names"]),
                control_names=tuple(str(c) for c in data["control_names"]),
                duration_s=float(data["duration_s"]), t_s=data["t_s"],
                states=data["states"], controls=data["controls"],
                start_bin=data["start_bin"], end_bin=data["end_bin"],
                behaviour=data["behaviour"], feasible=data["feasible"],
            )
        except LibraryError as exc:
            raise LibraryError(f"primitive library {path}: {exc}") from exc
