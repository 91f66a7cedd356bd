"""One IMU sample as the INS/IMU reports it (docs/design.md §4: body frame x forward, y left, z up)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ImuSample:
    """Angular rate and specific force in the body frame at ``stamp_ns``.

    ``accel_mps2`` is the specific force f = Rᵀ(a − g): a vehicle at rest reads about +9.81 m/s² on z.
    Values are not checked here (a decoder must never crash on a bad frame); the estimator checks them
    and counts a bad sample as a rejected input.
    """

    stamp_ns: int
    gyro_radps: np.ndarray  # (3,)
    accel_mps2: np.ndarray  # (3,)
