"""The speed the simulated human holds on the path ahead: slower uphill, a little slower downhill, slower
on rough ground — a speed that follows the terrain, as a person's does.

The grade is the signed rise over run along the path (Δz / Δs between its points, z the true surface),
split into its climbing and descending parts, each averaged over the steps of the look-ahead:

    v = max(v_min, v_cruise / (1 + k_up·mean(g⁺) + k_down·mean(g⁻)) / (1 + k_σ·σ_z))

A driver climbs slowly (the tracks' power and grip) and descends at nearly full speed, so how fast it
goes depends on which way the ground rises ahead — something the elevation map M_h shows and the
roughness map M_r (a variance, blind to direction) does not.
"""

from __future__ import annotations

import numpy as np


def path_grades(xy: np.ndarray, z: np.ndarray) -> tuple[float, float]:
    """(mean climbing grade, mean descending grade), both ≥ 0, over the steps of a path of points ``xy``
    (n, 2) with surface heights ``z`` (n,); steps shorter than 1 mm (standing) and heights that are not
    finite (off the map) are left out; (0, 0) where no step is left."""
    step = np.hypot(*np.diff(np.asarray(xy, dtype=np.float64), axis=0).T)
    rise = np.diff(np.asarray(z, dtype=np.float64))
    used = (step > 1e-3) & np.isfinite(rise)
    if not used.any():
        return 0.0, 0.0
    grade = rise[used] / step[used]
    return float(np.maximum(grade, 0.0).mean()), float(np.maximum(-grade, 0.0).mean())


def terrain_speed(cruise_mps: float, min_mps: float, climb: float, descent: float, sigma_m: float,
                  uphill_slowdown: float, downhill_slowdown: float, roughness_slowdown_per_m: float) -> float:
    """The target speed (m/s) for mean climbing and descending grades ``climb``, ``descent`` and
    roughness σ_z ``sigma_m`` ahead (the formula of the module docstring)."""
    grade_factor = 1.0 + uphill_slowdown * climb + downhill_slowdown * descent
    return max(min_mps, cruise_mps / grade_factor / (1.0 + roughness_slowdown_per_m * sigma_m))
