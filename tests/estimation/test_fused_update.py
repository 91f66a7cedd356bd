"""GatedEkf's fused gated update and lean prediction against filterpy's own ExtendedKalmanFilter, step by step.

The fused update computes filterpy's equations (K = P Hᵀ S⁻¹, x += K y, Joseph-form P) on the filter's arrays
with S⁻¹ in closed form; the reference is filterpy's stock ``update`` on a copy of the same state, followed by
the same symmetrisation ½ (P + Pᵀ). A seeded random walk of states and covariances through every measurement
model the estimator uses (gyro and INS yaw 1 × 1, odometry and GNSS 2 × 2) checks the gate's verdict, the NIS
and the posterior to a relative 1e-12 — rounding of a closed-form against an LU inverse, nothing more.
"""

import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter

from vehicle.estimation.gated_ekf import GatedEkf
from vehicle.estimation.measurements import H_GYRO, H_YAW, gnss_model, odometry_model, yaw_residual
from vehicle.estimation.motion_model import DIM, propagate

TAU_S = 30.0
DENSITY = np.array([0.05, 0.05, 1e-3, 0.2, 0.05, 1e-5, 1e-4]) ** 2


def _reference_update(x, p, z, hx, h, r, residual):
    ref = ExtendedKalmanFilter(dim_x=DIM, dim_z=z.shape[0])
    ref.x, ref.P = x.copy(), p.copy()
    ref.update(z, HJacobian=lambda _s: h, Hx=lambda _s: hx, R=r, residual=residual)
    return ref.x, 0.5 * (ref.P + ref.P.T)


def _measurements(rng, x):
    """(z, hx, H, R, residual) of each model at state ``x``, z drawn around h(x) (some far, for the gate)."""
    scale = 10.0 if rng.random() < 0.2 else 1.0  # a fifth of them far off: the gate rejects those
    hx_odo, h_odo = odometry_model(x)
    hx_gnss, h_gnss = gnss_model(x, np.array([0.3, -0.1, 1.6]))
    r_odo = np.diag([0.05 ** 2, 0.02 ** 2])
    return [
        (H_GYRO @ x + rng.normal(0, 0.01 * scale, (1, 1)), H_GYRO @ x, H_GYRO, np.array([[1e-4]]), np.subtract),
        (np.array([[x[2, 0] + rng.normal(0, 0.02 * scale)]]), np.array([[x[2, 0]]]), H_YAW, np.array([[4e-4]]),
         yaw_residual),
        (hx_odo + rng.normal(0, 0.05 * scale, (2, 1)), hx_odo, h_odo, r_odo, np.subtract),
        (hx_gnss + rng.normal(0, 0.5 * scale, (2, 1)), hx_gnss, h_gnss, np.eye(2) * 0.25, np.subtract),
    ]


def test_fused_update_equals_filterpy_update_to_rounding():
    rng = np.random.default_rng(35)
    ekf = GatedEkf(DENSITY, 0.01, TAU_S)
    a = rng.normal(size=(DIM, DIM))
    ekf.set(rng.normal(size=DIM) * [10, 10, 1, 2, 0.3, 0.01, 0.05], a @ a.T * 0.01 + np.eye(DIM) * 0.01)
    applied_count = rejected_count = 0
    for _ in range(300):
        ekf.predict(0.01)
        for z, hx, h, r, residual in _measurements(rng, ekf.x):
            x0, p0 = ekf.x.copy(), ekf.P.copy()
            s = h @ p0 @ h.T + r
            y = residual(z, hx)
            nis_expected = float((y.T @ np.linalg.solve(s, y))[0, 0])  # yᵀ S⁻¹ y by an LU solve
            applied, nis = ekf.update(z, hx, h, r, 9.21, residual=residual)  # χ²(0.99, 2) = 9.21
            assert nis == pytest.approx(nis_expected, rel=1e-12)
            assert applied == (nis_expected <= 9.21)  # the gate's verdict on the same NIS
            if applied:
                x_ref, p_ref = _reference_update(x0, p0, z, hx, h, r, residual)
                np.testing.assert_allclose(ekf.x, x_ref, rtol=1e-12, atol=1e-12 * float(np.abs(x_ref).max()))
                np.testing.assert_allclose(ekf.P, p_ref, rtol=1e-12, atol=1e-12 * float(np.abs(p_ref).max()))
                assert (ekf.P == ekf.P.T).all()  # exactly symmetric after ½ (P + Pᵀ)
                applied_count += 1
            else:
                assert (ekf.x == x0).all() and (ekf.P == p0).all()  # a gated-out update leaves the state
                rejected_count += 1
    assert applied_count > 600 and rejected_count > 50  # 1200 updates: both branches exercised many times


def test_lean_predict_equals_filterpy_predict():
    rng = np.random.default_rng(7)
    ekf = GatedEkf(DENSITY, 0.01, TAU_S)
    a = rng.normal(size=(DIM, DIM))
    ekf.set(rng.normal(size=DIM), a @ a.T)
    for _ in range(50):
        x0, p0 = ekf.x.copy(), ekf.P.copy()
        ekf.predict(0.01)
        x_ref, f = propagate(x0, 0.01, TAU_S)
        p_ref = f @ p0 @ f.T + np.diag(DENSITY * 0.01)  # P = F P Fᵀ + Q, Q = diag(σ²)·dt
        assert (ekf.x == x_ref).all()  # the same propagate: bit-identical mean
        np.testing.assert_allclose(ekf.P, p_ref, rtol=1e-13, atol=1e-15)


def test_singular_innovation_is_refused_and_leaves_the_state():
    ekf = GatedEkf(DENSITY, 0.01, TAU_S)
    ekf.set(np.zeros(DIM), np.zeros((DIM, DIM)))  # P = 0 and R = 0: S = 0, no inverse
    applied, nis = ekf.update(np.array([[1.0]]), np.array([[0.0]]), H_GYRO, np.array([[0.0]]), math.inf)
    assert not applied and nis == math.inf  # S singular: NIS inf, nothing applied
    assert (ekf.x == 0.0).all() and (ekf.P == 0.0).all()
    s2 = np.zeros((2, 2))
    applied, nis = ekf.update(np.ones((2, 1)), np.zeros((2, 1)), np.zeros((2, DIM)), s2, math.inf)
    assert not applied and nis == math.inf  # det S = 0 for the 2 × 2 as well
