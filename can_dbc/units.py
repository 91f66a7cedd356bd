"""The units a vehicle's DBC writes and their size in the controller's SI units, for the signal map.

The controller's protocol speaks SI (m/s, rad/s, m/s^2, rad, m, deg for latitude and longitude); a
vehicle's DBC may write km/h, deg/s or g. ``factor_between(controller_unit, vehicle_unit)`` is the number
of vehicle units in one controller unit (m/s -> km/h: 3.6), None when the two do not measure the same
quantity (m/s and rpm: a sprocket radius lies between them, so the map must give the factor itself).
Unit spellings are compared after folding case and the usual variants (``m/s²``, ``m/s2``, ``kph``).
"""

from __future__ import annotations

import math

# spelling -> (quantity, size in the quantity's SI unit)
_UNITS: dict[str, tuple[str, float]] = {
    "m/s": ("speed", 1.0), "km/h": ("speed", 1 / 3.6), "kph": ("speed", 1 / 3.6), "mph": ("speed", 0.44704),
    "cm/s": ("speed", 0.01), "mm/s": ("speed", 0.001),
    "rad/s": ("angular_rate", 1.0), "deg/s": ("angular_rate", math.pi / 180), "mrad/s": ("angular_rate", 1e-3),
    "m/s^2": ("acceleration", 1.0), "g": ("acceleration", 9.80665), "mg": ("acceleration", 9.80665e-3),
    "cm/s^2": ("acceleration", 0.01),
    "rad": ("angle", 1.0), "deg": ("angle", math.pi / 180), "mrad": ("angle", 1e-3),
    "m": ("length", 1.0), "cm": ("length", 0.01), "mm": ("length", 0.001), "km": ("length", 1000.0),
}
_ALIASES = {"m/s²": "m/s^2", "m/s2": "m/s^2", "m/s/s": "m/s^2", "mps": "m/s", "kmh": "km/h", "km/hr": "km/h",
            "°": "deg", "degree": "deg", "degrees": "deg", "°/s": "deg/s", "dps": "deg/s", "rads": "rad",
            "meter": "m", "metre": "m", "meters": "m", "metres": "m"}


def normalise(unit: str) -> str:
    """The unit's canonical spelling (lower case, aliases folded); unknown units come back folded only."""
    u = unit.strip().lower().replace(" ", "")
    return _ALIASES.get(u, u)


def is_known(unit: str) -> bool:
    return normalise(unit) in _UNITS


def factor_between(controller_unit: str, vehicle_unit: str) -> float | None:
    """Vehicle units per controller unit; 1.0 for the same spelling (known or not), None when unrelated."""
    a, b = normalise(controller_unit), normalise(vehicle_unit)
    if a == b:
        return 1.0
    if a not in _UNITS or b not in _UNITS:
        return None
    (qa, sa), (qb, sb) = _UNITS[a], _UNITS[b]
    if qa != qb:
        return None
    return sa / sb
