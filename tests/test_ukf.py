"""The reference UKF against filterpy and against the linear Kalman filter."""

import math

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

import reference_ukf as ukf
from fdd_harness.estimation.model import f
from fdd_harness.estimation.onboard import default_params


def test_sigma_point_weights_match_the_closed_form():
    sp = ukf.SigmaPoints(9, alpha=0.5, beta=2.0, kappa=0.0)
    lam = 0.25 * 9 - 9
    assert sp.Wm[0] == pytest.approx(lam / (9 + lam), abs=1e-15)
    assert sp.Wc[0] == pytest.approx(lam / (9 + lam) + 1 - 0.25 + 2, abs=1e-15)
    np.testing.assert_allclose(sp.Wm[1:], 1 / (2 * (9 + lam)), atol=1e-15)
    assert sp.Wm.sum() == pytest.approx(1.0, abs=1e-12)
    ref = MerweScaledSigmaPoints(9, alpha=0.5, beta=2.0, kappa=0.0)
    np.testing.assert_allclose(sp.Wm, ref.Wm, atol=1e-14)
    np.testing.assert_allclose(sp.Wc, ref.Wc, atol=1e-14)


def test_sigma_points_reproduce_mean_and_covariance():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(5, 5))
    P = A @ A.T + 5 * np.eye(5)
    x = rng.normal(size=5)
    sp = ukf.SigmaPoints(5, alpha=0.3, beta=2.0, kappa=1.0)
    pts = sp.points(x, np.linalg.cholesky(P))
    np.testing.assert_allclose(sp.Wm @ pts, x, atol=1e-12)
    d = pts - x
    np.testing.assert_allclose(d.T @ (sp.Wc[:, None] * d), P, atol=1e-9)


@pytest.mark.parametrize("bad", [0, -1])
def test_sigma_points_reject_bad_sizes(bad):
    with pytest.raises(ValueError, match="expected at least one state"):
        ukf.SigmaPoints(bad)


def test_matches_filterpy_on_the_aircraft_model_for_1000_steps():
    params = default_params()
    dt = 0.01
    rng = np.random.default_rng(42)
    x_true = np.array([29.9, 0.2, 1.1, 0.01, -0.01, 0.005, 0.02, 0.04])
    u = np.array([0.0, 0.03, 0.0, 0.1])
    Q = np.diag([0.004] * 3 + [0.002] * 3 + [0.0002] * 2) ** 2
    R = np.diag([0.05] * 3 + [math.radians(0.1)] * 5) ** 2
    P0 = np.diag(np.diag(R)) * 4
    alpha, beta, kappa = 0.5, 2.0, 0.0

    ref = UnscentedKalmanFilter(8, 8, dt, hx=lambda x: x, fx=lambda x, dt, u: f(x, u, params, dt),
                                points=MerweScaledSigmaPoints(8, alpha, beta, kappa))
    ref.x = x_true + 0.1
    ref.P = P0.copy()
    ref.Q, ref.R = Q, R
    sp = ukf.SigmaPoints(8, alpha, beta, kappa)
    est = ukf.Estimate(ref.x.copy(), P0.copy())
    worst_x = worst_p = 0.0
    for k in range(1000):
        u = np.array([0.02 * math.sin(k / 50), 0.03 + 0.01 * math.cos(k / 70), 0.0, 0.1])
        x_true = f(x_true, u, params, dt) + rng.normal(0, np.sqrt(np.diag(Q)))
        z = x_true + rng.normal(0, np.sqrt(np.diag(R)))
        ref.predict(u=u)
        ref.update(z)
        prior, _ = ukf.predict(est, lambda s, u=u: f(s, u, params, dt), Q, sp)
        up = ukf.update(prior, z, R, 8)
        est = up.estimate
        worst_x = max(worst_x, np.abs(est.x - ref.x).max())
        worst_p = max(worst_p, np.abs(est.P - ref.P).max())
        np.testing.assert_allclose(up.S, ref.S, rtol=0, atol=1e-9)
        np.testing.assert_allclose(up.residual, ref.y, rtol=0, atol=1e-9)
    assert worst_x < 1e-9
    assert worst_p < 1e-9


def test_equals_the_linear_kalman_filter_on_a_linear_model():
    rng = np.random.default_rng(7)
    n, m = 4, 3
    F = np.eye(n) + 0.01 * rng.normal(size=(n, n))
    Q = np.diag(rng.uniform(0.01, 0.1, n))
    R = np.diag(rng.uniform(0.1, 0.5, m))
    x = np.zeros(n)
    P = np.eye(n)
    est = ukf.Estimate(x.copy(), P.copy())
    sp = ukf.SigmaPoints(n, alpha=1.0, beta=2.0, kappa=3.0 - n)
    H = np.eye(m, n)
    for _ in range(200):
        z = rng.normal(size=m)
        # closed-form Kalman filter
        x, P = F @ x, F @ P @ F.T + Q
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        x, P = x + K @ (z - H @ x), (np.eye(n) - K @ H) @ P
        prior, _ = ukf.predict(est, lambda s: F @ s, Q, sp)
        est = ukf.update(prior, z, R, m).estimate
    np.testing.assert_allclose(est.x, x, atol=1e-10)
    np.testing.assert_allclose(est.P, P, atol=1e-10)


def test_robust_cholesky_repairs_and_counts():
    good = np.diag([1.0, 2.0, 3.0])
    L, rep = ukf.robust_cholesky(good)
    assert rep == 0
    bad = np.array([[1.0, 1.0], [1.0, 1.0 - 1e-13]])  # lost positive definiteness
    L, rep = ukf.robust_cholesky(bad)
    assert rep == 1
    assert np.all(np.isfinite(L))
    np.testing.assert_allclose(L @ L.T, bad, atol=1e-5)
    very_bad = np.array([[1.0, 0.0], [0.0, -5.0]])
    L, rep = ukf.robust_cholesky(very_bad)
    assert rep == 1 and np.all(np.isfinite(L)) and np.all(np.diag(L) > 0)
    with pytest.raises(FloatingPointError):
        ukf.robust_cholesky(np.array([[np.nan, 0.0], [0.0, 1.0]]))


def test_shape_errors_name_expected_and_given():
    est = ukf.Estimate(np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match=r"expected x \(4,\)"):
        ukf.predict(est, lambda s: s, np.eye(4), ukf.SigmaPoints(4))
