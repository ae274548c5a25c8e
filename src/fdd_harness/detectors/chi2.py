"""The practitioner's first detector: one no-fault UKF and a windowed chi-square test of its
normalised innovations.

Detection: ``D_k = sum over the last W samples of r' S^-1 r``; with the model right and the
innovations white it is chi-square with ``8 W`` degrees of freedom, so the threshold for a
false-alarm probability ``a`` per sample is ``chi2.ppf(1 - a, 8 W)``.

Isolation, from the channels that carry the excess: the innovations of the roll-yaw group
``(v, p, r, phi)`` and of the pitch group ``(u, w, q, theta)``, each channel normalised by its
own variance (``r_i^2 / S_ii``, mean 1 whatever the correlations), summed over the window:
``G_g``, expected ``4 W``. When ``D_k`` is over its threshold, a group whose ``G_g`` is over
``chi2.ppf(1 - a, 4 W)`` names its surface (roll-yaw: aileron, pitch: elevator). Both over it
name ``aileron+elevator`` (when that mode is listed) only if the weaker group's excess
``G_g / (4 W)`` is at least ``chi2_dual_ratio`` of the stronger's: a stuck aileron also
disturbs pitch through the coupled motion (in the own-model test, 0.3 % of the roll-yaw
excess; a 2 deg elevator lock beside it, 4 %). Otherwise (or when neither group is over its
own threshold) the group with the larger excess names the mode. The named mode must then
stand for ``confirm_samples`` samples running (the same confirmation as the bank's).
"""

from __future__ import annotations

import time

import numba
import numpy as np
from scipy.stats import chi2 as chi2_dist

from fdd_harness.detectors.base import DetectorResult, Record, filter_name
from fdd_harness.detectors.inputs import model_inputs
from fdd_harness.detectors.kernels import NMAX, confirm_step, sigma_weights, ukf_step
from fdd_harness.detectors.mmae import CHUNK_STEPS, BankConfig, _check
from fdd_harness.model import N_STATES, SX

M = N_STATES
ROLL_YAW = np.array([SX["v_mps"], SX["p_rad_s"], SX["r_rad_s"], SX["phi_rad"]])
PITCH = np.array([SX["u_mps"], SX["w_mps"], SX["q_rad_s"], SX["theta_rad"]])


def thresholds(false_alarm_probability: float, window: int) -> tuple[float, float]:
    """(total, per group) thresholds of the windowed statistics."""
    a = false_alarm_probability
    return float(chi2_dist.isf(a, M * window)), float(chi2_dist.isf(a, 4 * window))


@numba.njit(cache=True)
def window_sum(hist, k, value):
    """Put ``value`` at slot ``k % W`` of the ring ``hist`` (W) and return the sum of what it
    holds (the last W values; fewer at the start, the empty slots being 0)."""
    hist[k % hist.shape[0]] = value
    acc = 0.0
    for i in range(hist.shape[0]):
        acc += hist[i]
    return acc


@numba.njit(cache=True)
def chi2_chunk(k0, k1, meas, cmd, prm, dt, x, P, Q, R, wm0, wc0, wi, csq, thr_total,
               thr_group, four_modes, dual_ratio, confirm_n, hist, run, roll_yaw, pitch,
               states, stat, g_lat, g_lon, declared, repairs):
    """Steps ``k0 <= k < k1``, resumable: ``x``, ``P`` the filter, ``hist`` (3, W) the
    windows of the total and the two group statistics, ``run`` the confirmation."""
    sig = np.empty((2 * NMAX + 1, NMAX))
    prop = np.empty((2 * NMAX + 1, NMAX))
    L = np.empty((NMAX, NMAX))
    work = np.empty((NMAX, NMAX))
    xdot = np.empty(NMAX)
    res = np.empty(M)
    S = np.empty((M, M))
    ll = np.empty(3)
    for k in range(k0, k1):
        ok = ukf_step(x, P, M, 0, cmd[k], 0.0, 0.0, meas[k], prm, dt, Q, R, wm0, wc0, wi,
                      csq, sig, prop, L, work, xdot, res, S, ll)
        if not ok:
            return k
        repairs[k] = int(ll[2])
        lat = 0.0
        lon = 0.0
        for i in range(4):
            a = roll_yaw[i]
            b = pitch[i]
            lat += res[a] * res[a] / S[a, a]
            lon += res[b] * res[b] / S[b, b]
        stat[k] = window_sum(hist[0], k, ll[0])
        g_lat[k] = window_sum(hist[1], k, lat)
        g_lon[k] = window_sum(hist[2], k, lon)
        for i in range(M):
            states[k, i] = x[i]
        cur = 0
        if stat[k] > thr_total:
            over_lat = g_lat[k] > thr_group
            over_lon = g_lon[k] > thr_group
            lo = min(g_lat[k], g_lon[k])
            hi = max(g_lat[k], g_lon[k])
            if over_lat and over_lon and four_modes and lo >= dual_ratio * hi:
                cur = 3
            elif over_lat and not over_lon:
                cur = 1
            elif over_lon and not over_lat:
                cur = 2
            else:  # both over (not dual) or neither: the larger excess
                cur = 1 if g_lat[k] >= g_lon[k] else 2
        declared[k] = confirm_step(cur, run, confirm_n)
    return 0


def detect(record: Record, cfg: BankConfig, params: np.ndarray,
           chunk_steps: int = CHUNK_STEPS) -> DetectorResult:
    t0 = time.perf_counter()
    _check(record.meas, record.cmd)
    z = np.ascontiguousarray(record.meas[:, :M], dtype=np.float64)
    c = model_inputs(np.asarray(record.meas, dtype=np.float64),
                     np.asarray(record.cmd, dtype=np.float64), cfg, float(record.dt_s))
    n = len(z)
    x = np.zeros(NMAX)
    x[:M] = z[0]
    P = cfg.P0()[0].copy()
    Q, R = cfg.Q()[0], cfg.R()
    wm0, wc0, wi, csq = sigma_weights(np.array([M]), cfg.sigma_alpha, cfg.sigma_beta,
                                      cfg.sigma_kappa)
    thr_total, thr_group = thresholds(cfg.chi2_false_alarm_probability,
                                      cfg.chi2_window_samples)
    four = "aileron+elevator" in cfg.modes
    hist = np.zeros((3, cfg.chi2_window_samples))
    run = np.zeros(2, dtype=np.int64)
    states = np.full((n, M), np.nan)
    states[0] = z[0]
    stat = np.zeros(n)
    g_lat = np.zeros(n)
    g_lon = np.zeros(n)
    declared = np.zeros(n, dtype=np.int64)
    repairs = np.zeros(n, dtype=np.int64)
    status = 0
    for k0 in range(1, n, chunk_steps):
        status = chi2_chunk(k0, min(n, k0 + chunk_steps), z, c, params, float(record.dt_s), x,
                            P, Q, R, wm0[0], wc0[0], wi[0], csq[0], thr_total, thr_group,
                            four, cfg.chi2_dual_ratio, cfg.confirm_samples, hist, run,
                            ROLL_YAW, PITCH, states, stat, g_lat, g_lon, declared, repairs)
        if status:
            break
    modes = ("none", "aileron", "elevator") + (("aileron+elevator",) if four else ())
    return DetectorResult(
        method="residual_chi2", modes=modes, declared=declared, fused=states, surfaces={},
        failed_at=int(status), repair_series={filter_name("ukf", "none"): repairs},
        settings={**cfg.settings(), "chi2_threshold": thr_total,
                  "chi2_group_threshold": thr_group},
        wall_s=time.perf_counter() - t0,
        signals={"chi2_statistic": stat, "chi2_roll_yaw": g_lat, "chi2_pitch": g_lon})
