"""Independent check of a solved primitive with CVODES (issue #5): re-integrate the stored controls from
the stored start state with SUNDIALS CVODES (adaptive BDF, tolerances 1e-10, restarted at each sample) and require

* every stored sample within ``verify_position_tolerance_m`` (1 cm) of the re-integrated one in x, y and
  within the same figure, read in the state's unit, in θ, v and κ;
* every path bound held on a fine grid (``verify_fine_steps`` points per interval, not only at samples);
* every acceleration's jump at a sample, over the period, within ±j_max (junctions included: the controls
  are zero before and after a primitive).

CVODES is the verifier, not the transcription's integrator — see transcription.py for why.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from lab.primitive_build.vehicle_models import VehicleModel
from planning.primitives.config import PrimitiveConfig


@dataclass(frozen=True)
class Verification:
    """Outcome for one primitive. ``reason``: None when ``ok``, else the first failed check, named."""

    ok: bool
    max_position_error_m: float
    max_state_error: float  # worst of |Δθ| rad, |Δv| m/s, |Δκ| 1/m over the samples
    worst_bound: str  # "name value/bound" of the tightest path bound on the fine grid
    reason: str | None


class CvodesVerifier:
    """Re-integrates library primitives (states [x, y, θ, v, κ] (N, 5), controls (N − 1, n_u)) with CVODES."""

    def __init__(self, model: VehicleModel, config: PrimitiveConfig) -> None:
        self._model = model
        self._cfg = config.solver
        self._n = config.intervals
        self._dt = config.sample_period_s
        self._fine = config.solver.verify_fine_steps
        x = ca.SX.sym("x", model.n_x)
        u = ca.SX.sym("u", model.n_u)
        # One fresh CVODES run per interval (controls as parameters): the control jump at a sample is a
        # restart, not a discontinuity CVODES would have to step through.
        grid = np.arange(1, self._fine + 1) * (self._dt / self._fine)
        self._integrator = ca.integrator(
            "verify", "cvodes", {"x": x, "p": u, "ode": model.ode(x, u)}, 0.0, grid,
            {"abstol": 1e-10, "reltol": 1e-10, "max_num_steps": 100000},
        )
        self._path_map = model.path.map(self._n * self._fine + 1)
        self._accel_map = model.accelerations.map(self._n + 1)

    def integrate(self, start_state: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """Native model states on the fine grid, (n · fine + 1, n_x), starting at the library state ``start_state``."""
        xk = np.asarray(self._model.from_library(np.asarray(start_state, float))).ravel()
        out = [xk[None, :]]
        for u_k in np.asarray(controls, float):
            xf = np.asarray(self._integrator(x0=xk, p=u_k)["xf"]).T
            out.append(xf)
            xk = xf[-1]
        return np.concatenate(out, axis=0)

    def verify(self, states: np.ndarray, controls: np.ndarray) -> Verification:
        """Check one primitive as stored (library states and controls)."""
        m, n, fine = self._model, self._n, self._fine
        states = np.asarray(states, float)
        controls = np.asarray(controls, float)
        if states.shape != (n + 1, 5) or controls.shape != (n, m.n_u):
            return Verification(False, float("inf"), float("inf"), "", f"shapes {states.shape} / {controls.shape} "
                                f"are not ({n + 1}, 5) / ({n}, {m.n_u})")
        try:
            fine_native = self.integrate(states[0], controls)
        except RuntimeError as exc:  # CVODES gave up (CV_ERR_FAILURE, too many steps)
            first_line = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            return Verification(False, float("inf"), float("inf"), "", f"CVODES failed: {first_line}")
        nodes_lib = np.asarray(m.to_library.map(n + 1)(fine_native[::fine].T)).T
        pos_err = float(np.max(np.hypot(*(nodes_lib[:, :2] - states[:, :2]).T)))
        state_err = float(np.max(np.abs(nodes_lib[:, 2:] - states[:, 2:])))
        # the control in force at fine point j is that of interval min(j // fine, n - 1) (left limit at ends)
        u_idx = np.minimum(np.arange(n * fine + 1) // fine, n - 1)
        g = np.asarray(self._path_map(fine_native.T, controls[u_idx].T)).T
        # each sample inside a primitive is the end of one interval too: check the left limits as well
        g_left = np.asarray(m.path.map(n)(fine_native[fine::fine].T, controls.T)).T
        name, value, bound, excess = m.worst_path_excess(np.vstack([g, g_left]))
        worst = f"{name} {value:.4g}/{bound:.4g}"
        tol = self._cfg.verify_position_tolerance_m
        reason: str | None = None
        if not np.all(np.isfinite(fine_native)):
            reason = "CVODES returned non-finite states"
        elif pos_err > tol:
            reason = f"CVODES position differs by {pos_err:.4f} m > {tol} m"
        elif state_err > tol:
            reason = f"CVODES heading/speed/curvature differs by {state_err:.4f} > {tol}"
        elif excess > self._cfg.verify_bound_tolerance:
            reason = f"bound broken: {worst}"
        else:
            padded = np.vstack([np.zeros((1, m.n_u)), controls, np.zeros((1, m.n_u))])
            nodes_native = fine_native[::fine].T
            after = np.asarray(self._accel_map(nodes_native, padded[1:].T))
            before = np.asarray(self._accel_map(nodes_native, padded[:-1].T))
            jerk = np.abs(after - before) / self._dt
            limit = m.max_jerk_mps3 * (1.0 + self._cfg.verify_bound_tolerance)
            if float(np.max(jerk)) > limit:
                row, col = np.unravel_index(int(np.argmax(jerk)), jerk.shape)
                reason = (f"jerk of {m.acceleration_names[row]} {float(jerk[row, col]):.4g} m/s³ at sample {col} "
                          f"beyond {m.max_jerk_mps3} m/s³")
        return Verification(reason is None, pos_err, state_err, worst, reason)
