"""URDF text of the tracked vehicle: a chassis box and, per side, road wheels on sprung sliders.

Each track is modelled by its road wheels (spheres, all driven at the track's speed): that is what
carries the load and what slips. Per wheel: a prismatic suspension joint (z, sprung and damped by
the controller of TrackedVehicle) and a continuous wheel joint (y).
"""

from __future__ import annotations

import numpy as np

from foundation.vehicle_config import VehicleGeometry

WHEEL_MASS_FRACTION = 0.02  # of total mass, per wheel
SLIDER_MASS_KG = 5.0


def _box_inertia(m: float, a: float, b: float, c: float) -> tuple[float, float, float]:
    return m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12


def wheel_positions(geometry: VehicleGeometry) -> list[tuple[str, float, float]]:
    """(side, x, y) of every road wheel in the chassis frame; side is 'left' (+y) or 'right'."""
    n = geometry.road_wheels_per_side
    r = geometry.road_wheel_radius_m
    xs = np.linspace(-geometry.length_m / 2 + r, geometry.length_m / 2 - r, n)
    half = geometry.track_gauge_m / 2
    return [(side, float(x), y) for side, y in (("left", half), ("right", -half)) for x in xs]


def wheel_centre_z(geometry: VehicleGeometry) -> float:
    """Wheel centre height in the chassis frame (chassis origin = box centre)."""
    return -geometry.body_height_m / 2 - geometry.ground_clearance_m + geometry.road_wheel_radius_m


def vehicle_urdf(geometry: VehicleGeometry, suspension_travel_m: float) -> str:
    g = geometry
    n_wheels = 2 * g.road_wheels_per_side
    wheel_mass = WHEEL_MASS_FRACTION * g.mass_kg
    chassis_mass = g.mass_kg - n_wheels * (wheel_mass + SLIDER_MASS_KG)
    if chassis_mass <= 0:
        raise ValueError(f"mass_kg {g.mass_kg} is too small for {n_wheels} road wheels")
    ixx, iyy, izz = _box_inertia(chassis_mass, g.length_m, g.width_m, g.body_height_m)
    r = g.road_wheel_radius_m
    wi = 0.4 * wheel_mass * r * r
    zc = wheel_centre_z(g)
    parts = [
        '<?xml version="1.0"?>\n<robot name="tracked_vehicle">',
        f'<link name="chassis"><inertial><origin xyz="0 0 0"/><mass value="{chassis_mass:.3f}"/>'
        f'<inertia ixx="{ixx:.3f}" iyy="{iyy:.3f}" izz="{izz:.3f}" ixy="0" ixz="0" iyz="0"/></inertial>'
        f'<collision><geometry><box size="{g.length_m} {g.width_m} {g.body_height_m}"/></geometry></collision></link>',
    ]
    for k, (side, x, y) in enumerate(wheel_positions(g)):
        parts.append(
            f'<link name="slider_{k}"><inertial><mass value="{SLIDER_MASS_KG}"/>'
            f'<inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>'
            f'<joint name="suspension_{k}" type="prismatic"><parent link="chassis"/><child link="slider_{k}"/>'
            f'<origin xyz="{x:.4f} {y:.4f} {zc:.4f}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{-suspension_travel_m / 2:.4f}" upper="{suspension_travel_m:.4f}" effort="1e6" velocity="10"/></joint>'
            f'<link name="wheel_{side}_{k}"><inertial><mass value="{wheel_mass:.3f}"/>'
            f'<inertia ixx="{wi:.4f}" iyy="{wi:.4f}" izz="{wi:.4f}" ixy="0" ixz="0" iyz="0"/></inertial>'
            f'<collision><geometry><sphere radius="{r}"/></geometry></collision></link>'
            f'<joint name="wheel_{k}" type="continuous"><parent link="slider_{k}"/><child link="wheel_{side}_{k}"/>'
            f'<origin xyz="0 0 0"/><axis xyz="0 1 0"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts)
