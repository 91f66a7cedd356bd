"""The optimal-control problem of paper §4.3.1, transcribed by direct multiple shooting and solved by IPOPT.

    min_u  g(s, u) = Σ_k Σ_i w_i ((u_k,i − u_k−1,i) / Δt)² Δt        (smoothness: jerk and its lateral twin)
    s.t.   s_k+1 = RK4(s_k, u_k, Δt)                                   (differential constraints f_g)
           s_0 = start bin, end speed / curvature (/ pose) per behaviour (behaviour constraints β_e)
           path bounds at every sample and every RK4 sub-step          (U)
           u_−1 = u_N = 0 and |Δq / Δt| ≤ j_max for every acceleration q (smooth transitions T)

Smooth transitions: every primitive starts and ends on a bin in steady state (controls zero outside it), so
at a junction between two primitives speed and curvature are continuous and the acceleration jumps at most
j_max · Δt — the jerk bound holds across the junction as it does inside.

Integrator choice: fixed-step RK4 inside the transcription, CVODES as the independent verifier (verify.py).
RK4 gives IPOPT exact, cheap derivatives of the shooting map; CVODES inside would need forward sensitivities
at every IPOPT iteration (an order of magnitude slower for 450 problems per vehicle) and its adaptive step
makes the NLP slightly non-smooth. Verifying with a different, error-controlled integrator at tight
tolerance checks that the discretisation error of the transcription is below the 1 cm requirement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from lab.primitive_build.problems import PrimitiveProblem
from lab.primitive_build.vehicle_models import VehicleModel
from planning.primitives.config import PrimitiveConfig

SOLVED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class SolveResult:
    """IPOPT's answer for one problem. ``states`` (N, 5) native model states and ``controls`` (N − 1, n_u),
    both None unless ``solved``; ``status`` is IPOPT's return status."""

    solved: bool
    status: str
    iterations: int
    states: np.ndarray | None
    controls: np.ndarray | None


def rk4_step(model: VehicleModel, dt_s: float, substeps: int) -> tuple[ca.Function, ca.Function]:
    """(F, S): F(x, u) -> x after dt_s by ``substeps`` RK4 steps; S(x, u) -> (n_x, substeps) the sub-step ends."""
    x = ca.SX.sym("x", model.n_x)
    u = ca.SX.sym("u", model.n_u)
    h = dt_s / substeps
    xs, xi = [], x
    for _ in range(substeps):
        k1 = model.ode(xi, u)
        k2 = model.ode(xi + h / 2 * k1, u)
        k3 = model.ode(xi + h / 2 * k2, u)
        k4 = model.ode(xi + h * k3, u)
        xi = xi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs.append(xi)
    return ca.Function("rk4", [x, u], [xi]), ca.Function("rk4_substeps", [x, u], [ca.horzcat(*xs)])


class PrimitiveSolver:
    """Two IPOPT solvers for one model (built once, reused for every problem): end on a bin, and end on a
    bin with a lateral-shift pose. Not thread-safe; one per process."""

    def __init__(self, model: VehicleModel, config: PrimitiveConfig) -> None:
        self._model = model
        self._n = config.intervals
        self._dt = config.sample_period_s
        self._duration = config.duration_s
        self._cfg = config.solver
        self._step, self._substeps = rk4_step(model, self._dt, config.solver.rk4_substeps)
        self._bins = self._build(shift=False)
        self._shift = self._build(shift=True)

    def _build(self, shift: bool) -> dict:
        m, n, dt = self._model, self._n, self._dt
        nx, nu = m.n_x, m.n_u
        xs = ca.SX.sym("X", nx, n + 1)
        us = ca.SX.sym("U", nu, n)
        # p = [x0 (nx), v_end, c_end, target x, y, θ, n_x, n_y]
        p = ca.SX.sym("p", nx + 2 + 5)
        zero_u = ca.SX.zeros(nu, 1)
        g, lbg, ubg = [], [], []

        def add(expr, lo, hi):
            g.append(expr)
            size = expr.shape[0]
            lbg.extend(np.broadcast_to(lo, (size,)).tolist())
            ubg.extend(np.broadcast_to(hi, (size,)).tolist())

        add(xs[:, 0] - p[:nx], 0.0, 0.0)
        cost = 0
        w = ca.DM(m.control_rate_weights)
        jerk = m.max_jerk_mps3
        for k in range(n + 1):
            u_k = us[:, k] if k < n else zero_u
            u_prev = us[:, k - 1] if k > 0 else zero_u
            du = (u_k - u_prev) / dt
            cost += ca.sum1(w * du ** 2) * dt
            add((m.accelerations(xs[:, k], u_k) - m.accelerations(xs[:, k], u_prev)) / dt, -jerk, jerk)
            if k < n:
                add(xs[:, k + 1] - self._step(xs[:, k], u_k), 0.0, 0.0)
                add(m.path(xs[:, k], u_k), m.path_lb, m.path_ub)
                sub = self._substeps(xs[:, k], u_k)
                for j in range(sub.shape[1]):
                    add(m.path(sub[:, j], u_k), m.path_lb, m.path_ub)
        add(m.path(xs[:, n], zero_u), m.path_lb, m.path_ub)
        add(xs[3, n] - p[nx], 0.0, 0.0)
        add(xs[4, n] - p[nx + 1], 0.0, 0.0)
        if shift:
            tx, ty, th, nxx, nyy = (p[nx + 2 + i] for i in range(5))
            add((xs[0, n] - tx) * nxx + (xs[1, n] - ty) * nyy, 0.0, 0.0)
            add(xs[2, n] - th, 0.0, 0.0)
        nlp = {"x": ca.vertcat(ca.vec(xs), ca.vec(us)), "p": p, "f": cost, "g": ca.vertcat(*g)}
        opts = {
            "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.max_iter": self._cfg.ipopt_max_iter, "ipopt.tol": self._cfg.ipopt_tol,
            "ipopt.constr_viol_tol": 1e-9, "ipopt.acceptable_tol": 1e-7, "ipopt.acceptable_constr_viol_tol": 1e-8,
        }
        return {"solver": ca.nlpsol("primitive_shift" if shift else "primitive", "ipopt", nlp, opts),
                "lbg": np.array(lbg), "ubg": np.array(ubg)}

    def _initial_guess(self, x0: np.ndarray, c_end: float, problem: PrimitiveProblem) -> np.ndarray:
        """Linear speed and curvature-state ramps integrated with the transcription's own step."""
        n, nx = self._n, self._model.n_x
        us = np.zeros((self._model.n_u, n))
        us[0, :] = (problem.end_speed_mps - problem.start_speed_mps) / self._duration
        us[1, :] = (c_end - x0[4]) / self._duration
        xs = np.zeros((nx, n + 1))
        xs[:, 0] = x0
        for k in range(n):
            xs[:, k + 1] = np.asarray(self._step(xs[:, k], us[:, k])).ravel()
        xs[3, :] = np.maximum(xs[3, :], 0.0)
        return np.concatenate([xs.ravel(order="F"), us.ravel(order="F")])

    def solve(self, problem: PrimitiveProblem) -> SolveResult:
        """Solve one posable problem (``problem.reason is None``)."""
        m, n = self._model, self._n
        x0 = np.asarray(m.from_library([0.0, 0.0, 0.0, problem.start_speed_mps, problem.start_curvature_per_m])).ravel()
        x_end = np.asarray(m.from_library([0.0, 0.0, 0.0, problem.end_speed_mps, problem.end_curvature_per_m])).ravel()
        target = problem.shift_target if problem.shift_target is not None else (0.0, 0.0, 0.0, 0.0, 0.0)
        p = np.concatenate([x0, [x_end[3], x_end[4]], target])
        s = self._shift if problem.shift_target is not None else self._bins
        sol = s["solver"](x0=self._initial_guess(x0, float(x_end[4]), problem), p=p, lbg=s["lbg"], ubg=s["ubg"])
        stats = s["solver"].stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        if status not in SOLVED_STATUSES:
            return SolveResult(False, status, iterations, None, None)
        w = np.asarray(sol["x"]).ravel()
        nx, nu = m.n_x, m.n_u
        xs = w[: nx * (n + 1)].reshape((n + 1, nx))
        xs[0] = x0  # the start is an equality constraint; IPOPT leaves ~1e-17 residuals, the bin is exact
        us = w[nx * (n + 1):].reshape((n, nu))
        if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(us))) or math.isnan(float(sol["f"])):
            return SolveResult(False, f"{status} with non-finite values", iterations, None, None)
        return SolveResult(True, status, iterations, xs, us)
