"""Builders of Foxglove protobuf messages from numpy data (frames and units as in docs/design.md §4)."""

from __future__ import annotations

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from google.protobuf.duration_pb2 import Duration
from google.protobuf.timestamp_pb2 import Timestamp

F32 = PackedElementField.NumericType.FLOAT32
U8 = PackedElementField.NumericType.UINT8


def timestamp(stamp_ns: int) -> Timestamp:
    return Timestamp(seconds=stamp_ns // 1_000_000_000, nanos=stamp_ns % 1_000_000_000)


def pose(position, quaternion_xyzw) -> Pose:
    p = Pose()
    p.position.x, p.position.y, p.position.z = (float(v) for v in position)
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = (float(v) for v in quaternion_xyzw)
    return p


def point_cloud(points_xyz: np.ndarray, ring: np.ndarray, frame_id: str, stamp_ns: int) -> PointCloud:
    """x, y, z float32 and ring uint8, packed with a 13-byte stride; rows with NaN are not stored."""
    keep = np.isfinite(points_xyz).all(axis=1)
    packed = np.empty(int(keep.sum()), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("ring", "u1")])
    packed["x"], packed["y"], packed["z"] = points_xyz[keep].T
    packed["ring"] = ring[keep]
    fields = [PackedElementField(name=n, offset=o, type=t) for n, o, t in (("x", 0, F32), ("y", 4, F32),
                                                                          ("z", 8, F32), ("ring", 12, U8))]
    return PointCloud(timestamp=timestamp(stamp_ns), frame_id=frame_id, pose=pose((0, 0, 0), (0, 0, 0, 1)),
                      point_stride=packed.dtype.itemsize, fields=fields, data=packed.tobytes())


def location_fix(latitude_deg: float, longitude_deg: float, altitude_m: float, horizontal_std_m: float,
                 vertical_std_m: float, frame_id: str, stamp_ns: int) -> LocationFix:
    h2, v2 = horizontal_std_m ** 2, vertical_std_m ** 2
    return LocationFix(timestamp=timestamp(stamp_ns), frame_id=frame_id, latitude=latitude_deg,
                       longitude=longitude_deg, altitude=altitude_m,
                       position_covariance=[h2, 0, 0, 0, h2, 0, 0, 0, v2],
                       position_covariance_type=LocationFix.PositionCovarianceType.DIAGONAL_KNOWN)


def pose_in_frame(position, quaternion_xyzw, frame_id: str, stamp_ns: int) -> PoseInFrame:
    return PoseInFrame(timestamp=timestamp(stamp_ns), frame_id=frame_id, pose=pose(position, quaternion_xyzw))


def frame_transform(parent: str, child: str, translation, quaternion_xyzw, stamp_ns: int) -> FrameTransform:
    t = FrameTransform(timestamp=timestamp(stamp_ns), parent_frame_id=parent, child_frame_id=child)
    t.translation.x, t.translation.y, t.translation.z = (float(v) for v in translation)
    t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w = (float(v) for v in quaternion_xyzw)
    return t


def grid(layers: dict[str, np.ndarray], cell_m: float, origin_xy_m: tuple[float, float], frame_id: str,
         stamp_ns: int, origin_z_m: float = 0.0, orientation_xyzw=(0.0, 0.0, 0.0, 1.0)) -> Grid:
    """A Grid with one float32 field per layer; ``layers`` are (rows = y, columns = x) arrays.

    The pose places cell (0, 0)'s corner at ``origin`` in ``frame_id``, rotated by ``orientation``."""
    names = list(layers)
    rows, cols = layers[names[0]].shape
    packed = np.empty((rows, cols), dtype=[(n, "<f4") for n in names])
    for n in names:
        if layers[n].shape != (rows, cols):
            raise ValueError(f"grid layer {n!r} has shape {layers[n].shape}, expected {(rows, cols)}")
        packed[n] = layers[n]
    fields = [PackedElementField(name=n, offset=4 * k, type=F32) for k, n in enumerate(names)]
    g = Grid(timestamp=timestamp(stamp_ns), frame_id=frame_id, pose=pose((*origin_xy_m, origin_z_m), orientation_xyzw),
             column_count=cols, row_stride=cols * 4 * len(names), cell_stride=4 * len(names), fields=fields,
             data=packed.tobytes())
    g.cell_size.x = g.cell_size.y = cell_m
    return g


def grid_layers(g: Grid) -> dict[str, np.ndarray]:
    """The inverse of ``grid``: each float32 field as a (rows, columns) array."""
    if any(f.type != F32 for f in g.fields):
        raise ValueError(f"grid fields must all be FLOAT32, got {[PackedElementField.NumericType.Name(f.type) for f in g.fields]}")
    cols = g.column_count
    rows = len(g.data) // g.row_stride if g.row_stride else 0
    raw = np.frombuffer(g.data, dtype=np.uint8).reshape(rows, g.row_stride)[:, :cols * g.cell_stride]
    cells = raw.reshape(rows, cols, g.cell_stride)
    return {f.name: cells[:, :, f.offset:f.offset + 4].copy().view("<f4")[:, :, 0] for f in g.fields}


def frame_transforms(transforms: list[FrameTransform]) -> FrameTransforms:
    """Several transforms in one message (one /tf record a cycle carries map→odom and odom→base_link)."""
    return FrameTransforms(transforms=transforms)


def color(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=float(r), g=float(g), b=float(b), a=float(a))


def cost_colors(costs: np.ndarray) -> list[tuple[float, float, float]]:
    """Green (the lowest cost) through yellow to red (the highest), linear in the cost's rank among the
    finite ones; a non-finite cost is grey. Rank, not value: the costs f = w·J of one plan often differ in
    the third digit, and a colour per rank keeps the order readable whatever their spread."""
    costs = np.asarray(costs, dtype=np.float64)
    finite = np.isfinite(costs)
    rank = np.zeros(len(costs))
    if finite.sum() > 1:
        order = np.argsort(np.argsort(costs[finite]))
        rank[finite] = order / (finite.sum() - 1)
    out = []
    for k, r in enumerate(rank):
        out.append((min(1.0, 2.0 * r), min(1.0, 2.0 * (1.0 - r)), 0.0) if finite[k] else (0.5, 0.5, 0.5))
    return out


def line_strip_entity(entity_id: str, points_xyz: np.ndarray, rgba, thickness_m: float, frame_id: str,
                      stamp_ns: int, lifetime_ns: int = 0, metadata: dict | None = None) -> SceneEntity:
    """One entity with one line strip through ``points_xyz`` (n, 3); ``lifetime_ns`` 0: until replaced
    (an entity of the same id replaces it)."""
    return line_strips_entity(entity_id, [points_xyz], [rgba], thickness_m, frame_id, stamp_ns, lifetime_ns, metadata)


def line_strips_entity(entity_id: str, strips, rgbas, thickness_m: float, frame_id: str, stamp_ns: int,
                       lifetime_ns: int = 0, metadata: dict | None = None) -> SceneEntity:
    """One entity with a line strip per (n_k, 3) array of ``strips``, each in its colour of ``rgbas``."""
    e = SceneEntity(timestamp=timestamp(stamp_ns), frame_id=frame_id, id=entity_id,
                    lifetime=Duration(seconds=lifetime_ns // 1_000_000_000, nanos=lifetime_ns % 1_000_000_000))
    for k, v in (metadata or {}).items():
        e.metadata.add(key=str(k), value=str(v))
    origin = pose((0, 0, 0), (0, 0, 0, 1))
    for points, rgba in zip(strips, rgbas, strict=True):
        line = e.lines.add(type=LinePrimitive.Type.LINE_STRIP, thickness=float(thickness_m), scale_invariant=False,
                           pose=origin, color=color(*rgba))
        line.points.extend(Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(points, np.float64))
    return e


def scene_update(entities: list[SceneEntity]) -> SceneUpdate:
    """A SceneUpdate adding or replacing ``entities`` (by id)."""
    return SceneUpdate(entities=entities)
