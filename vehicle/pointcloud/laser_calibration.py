"""A Velodyne sensor's per-laser calibration, as the vendor ships it (docs/lidar_packets.md "Calibration").

Formats read:
- velodyne-decoder's / ROS velodyne_pointcloud's YAML (``distance_resolution``, ``lasers: [{laser_id,
  vert_correction, rot_correction, dist_correction, dist_correction_x, dist_correction_y,
  vert_offset_correction, horiz_offset_correction, focal_distance, focal_slope, min_intensity,
  max_intensity}]``, angles in radians, lengths in metres), including the files velodyne-decoder
  bundles (``VLP-16.yml``, ``VLP-32C.yml``, ``HDL-64E_S3-VeloView.yml``, …);
- an HDL-64E ``db.xml`` (Velodyne's boost-serialised calibration: ``DB/points_/item/px`` with
  ``id_``, ``rotCorrection_``, ``vertCorrection_`` in degrees, ``distCorrection_``,
  ``distCorrectionX_``, ``distCorrectionY_``, ``vertOffsetCorrection_``, ``horizOffsetCorrection_``,
  ``focalDistance_`` in cm, ``focalSlope_``; ``minIntensity_`` / ``maxIntensity_`` under
  ``DB/minIntensity_`` / ``maxIntensity_``), converted here with the standard library's XML parser
  the way ROS's ``gen_calibration.py`` does (degrees -> radians, cm -> m), velodyne-decoder reads
  only YAML.

The decoder hands the YAML text (``to_yaml``) to velodyne-decoder, which applies every correction;
the same text is what a run log records, so a map rebuilt later decodes with the very same numbers.

Rings. ``ring_of_laser[i]`` is laser i's row in the organised output: lasers sorted by elevation,
**ring 0 = the uppermost**, ties kept in laser-id order. (The VLP-16 interleaves its lasers,
−15°, +1°, −13°, …; the HDL-64E's lasers are in no order at all.)
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

MODELS = ("hdl64e", "vlp16", "vlp32c")
LASERS_OF_MODEL = {"hdl64e": 64, "vlp16": 16, "vlp32c": 32}
DISTANCE_RESOLUTION_M = {"hdl64e": 0.002, "vlp16": 0.002, "vlp32c": 0.004}
BUNDLED_FILE = {"hdl64e": "HDL-64E_S3-VeloView.yml", "vlp16": "VLP-16.yml", "vlp32c": "VLP-32C.yml"}
_RANGE_FIELDS = ("dist_correction", "dist_correction_x", "dist_correction_y",
                 "vert_offset_correction", "horiz_offset_correction")


class CalibrationError(ValueError):
    """A calibration file that cannot be used; names the file and what is wrong."""


@dataclass(frozen=True)
class LaserCalibration:
    """Per-laser angles (laser-id order) and the rest of the file, for one sensor model."""

    model: str
    vert_correction_rad: np.ndarray  # (L,) elevation of laser i, up positive
    rot_correction_rad: np.ndarray  # (L,) azimuth correction of laser i (Velodyne's sign: α_true = α − rot)
    distance_resolution_m: float
    lasers: tuple[dict, ...]  # the file's per-laser records (YAML keys, SI units), laser-id order
    source: str  # where it came from: a path, "bundled:<file>" or "evenly spaced"

    def __post_init__(self) -> None:
        n = LASERS_OF_MODEL.get(self.model)
        if n is None:
            raise CalibrationError(f"unknown LiDAR model {self.model!r}; supported: {', '.join(MODELS)}")
        for name in ("vert_correction_rad", "rot_correction_rad"):
            a = np.asarray(getattr(self, name), dtype=np.float64)
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise CalibrationError(f"{self.source}: {name} must hold {n} finite angles for the {self.model}, "
                                       f"got shape {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if np.any(np.abs(self.vert_correction_rad) >= math.pi / 2):
            raise CalibrationError(f"{self.source}: a vert_correction is outside (−π/2, π/2)")
        if not 0.0 < self.distance_resolution_m <= 0.01:
            raise CalibrationError(f"{self.source}: distance_resolution {self.distance_resolution_m} m "
                                   f"is outside (0, 0.01]")

    @property
    def n_lasers(self) -> int:
        return len(self.vert_correction_rad)

    @property
    def ring_of_laser(self) -> np.ndarray:
        """(L,) uint8: laser i's ring, 0 = uppermost (stable sort by descending elevation)."""
        order = np.argsort(-self.vert_correction_rad, kind="stable")
        ring = np.empty(self.n_lasers, dtype=np.uint8)
        ring[order] = np.arange(self.n_lasers, dtype=np.uint8)
        return ring

    @property
    def laser_of_ring(self) -> np.ndarray:
        """(L,) intp: the laser id of each ring (the inverse of ``ring_of_laser``)."""
        return np.argsort(-self.vert_correction_rad, kind="stable")

    @property
    def has_range_corrections(self) -> bool:
        """True when any distance or offset correction is non-zero (the simulator's encoder cannot invert those)."""
        return any(abs(float(rec.get(k, 0.0) or 0.0)) > 0.0 for rec in self.lasers for k in _RANGE_FIELDS)

    def to_yaml(self) -> str:
        """The calibration in velodyne-decoder's YAML format (what it reads, and what a log records)."""
        return yaml.safe_dump({"distance_resolution": self.distance_resolution_m, "num_lasers": self.n_lasers,
                               "lasers": [dict(r) for r in self.lasers]}, sort_keys=False)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def evenly_spaced(cls, model: str, upper_deg: float, lower_deg: float) -> "LaserCalibration":
        """Lasers evenly from ``upper_deg`` (laser 0) to ``lower_deg`` (the last), no other correction:
        the simulator's idealised sensor (sim_bridge.sim_config.LidarConfig)."""
        n = LASERS_OF_MODEL[model] if model in LASERS_OF_MODEL else 0
        vert = np.deg2rad(np.linspace(upper_deg, lower_deg, n))
        records = tuple({"laser_id": i, "rot_correction": 0.0, "vert_correction": float(v)} for i, v in enumerate(vert))
        return cls(model, vert, np.zeros(n), DISTANCE_RESOLUTION_M.get(model, 0.002), records, "evenly spaced")

    @classmethod
    def bundled(cls, model: str) -> "LaserCalibration":
        """velodyne-decoder's bundled file for ``model`` (``BUNDLED_FILE``)."""
        if model not in BUNDLED_FILE:
            raise CalibrationError(f"unknown LiDAR model {model!r}; supported: {', '.join(MODELS)}")
        import velodyne_decoder

        path = Path(velodyne_decoder.__file__).parent / "calibrations" / BUNDLED_FILE[model]
        return cls.from_yaml_text(model, path.read_text(), f"bundled:{BUNDLED_FILE[model]}")

    @classmethod
    def from_file(cls, model: str, path: str | Path) -> "LaserCalibration":
        """A ``.yml`` / ``.yaml`` (velodyne-decoder / ROS) or ``.xml`` (HDL-64E db.xml) calibration file."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise CalibrationError(f"{path}: cannot read the LiDAR calibration: {exc}") from None
        if path.suffix.lower() == ".xml":
            return cls.from_db_xml_text(model, text, str(path))
        if path.suffix.lower() in (".yml", ".yaml"):
            return cls.from_yaml_text(model, text, str(path))
        raise CalibrationError(f"{path}: a LiDAR calibration must be .yml/.yaml (velodyne-decoder) or .xml (db.xml)")

    @classmethod
    def from_yaml_text(cls, model: str, text: str, source: str = "yaml") -> "LaserCalibration":
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise CalibrationError(f"{source}: not YAML: {exc}") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("lasers"), list):
            raise CalibrationError(f"{source}: no 'lasers' list")
        return cls._from_records(model, doc["lasers"], doc.get("distance_resolution"), source)

    @classmethod
    def from_db_xml_text(cls, model: str, text: str, source: str = "db.xml") -> "LaserCalibration":
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise CalibrationError(f"{source}: not XML: {exc}") from None
        db = root.find("DB") if root.tag != "DB" else root
        if db is None or db.find("points_") is None:
            raise CalibrationError(f"{source}: no DB/points_ element (not a Velodyne db.xml)")
        min_i = [int(e.text) for e in db.findall("minIntensity_/item")]
        max_i = [int(e.text) for e in db.findall("maxIntensity_/item")]
        records = []
        for item in db.findall("points_/item"):
            px = item.find("px")
            if px is None:
                continue

            def num(tag: str, default: float = 0.0) -> float:
                e = px.find(tag)
                return default if e is None or e.text is None else float(e.text)

            i = int(num("id_", len(records)))
            rec = {"laser_id": i,
                   "rot_correction": math.radians(num("rotCorrection_")),
                   "vert_correction": math.radians(num("vertCorrection_")),
                   "dist_correction": num("distCorrection_") / 100.0,
                   "dist_correction_x": num("distCorrectionX_") / 100.0,
                   "dist_correction_y": num("distCorrectionY_") / 100.0,
                   "vert_offset_correction": num("vertOffsetCorrection_") / 100.0,
                   "horiz_offset_correction": num("horizOffsetCorrection_") / 100.0,
                   "focal_distance": num("focalDistance_") / 100.0,
                   "focal_slope": num("focalSlope_")}
            if i < len(min_i) and i < len(max_i):
                rec["min_intensity"], rec["max_intensity"] = min_i[i], max_i[i]
            records.append(rec)
        return cls._from_records(model, records, DISTANCE_RESOLUTION_M.get(model), source)

    @classmethod
    def _from_records(cls, model: str, records: list, resolution, source: str) -> "LaserCalibration":
        n = LASERS_OF_MODEL.get(model)
        if n is None:
            raise CalibrationError(f"unknown LiDAR model {model!r}; supported: {', '.join(MODELS)}")
        by_id: dict[int, dict] = {}
        for k, rec in enumerate(records):
            if not isinstance(rec, dict) or "vert_correction" not in rec:
                raise CalibrationError(f"{source}: laser record {k} has no vert_correction")
            i = int(rec.get("laser_id", k))
            if not 0 <= i < n or i in by_id:
                raise CalibrationError(f"{source}: laser_id {i} is repeated or outside 0–{n - 1} for the {model}")
            by_id[i] = {key: (float(v) if isinstance(v, float) else v) for key, v in rec.items()}
        if len(by_id) != n:
            raise CalibrationError(f"{source}: {len(by_id)} lasers, the {model} has {n}")
        ordered = tuple(by_id[i] for i in range(n))
        vert = np.array([float(r["vert_correction"]) for r in ordered])
        rot = np.array([float(r.get("rot_correction", 0.0) or 0.0) for r in ordered])
        res = float(resolution) if resolution else DISTANCE_RESOLUTION_M[model]
        return cls(model, vert, rot, res, ordered, source)


def load_calibration(model: str, path: str | Path | None) -> LaserCalibration:
    """``path`` None: velodyne-decoder's bundled file for the model; else the file (YAML or db.xml)."""
    return LaserCalibration.bundled(model) if path is None else LaserCalibration.from_file(model, path)
