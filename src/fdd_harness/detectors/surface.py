"""Surface estimation: one UKF with both surfaces as augmented states (10 states, both
random walks), and a test of each estimate against the surface's modelled position (the
command through the onboard actuator model): surface ``s`` is faulty at a sample when
``|x_s - u_s| > k sigma_s`` and ``|x_s - u_s| >= min_offset`` (``sigma_s`` the filter's own
standard deviation of that state). The faulty surfaces name the mode (both:
``aileron+elevator`` when that mode is listed, else the one more sigmas away), which must
stand for ``confirm_samples`` samples running (the bank's confirmation). The offset floor
keeps the model mismatch of a well-estimated surface (sigma small) from reading as a fault.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numba
import numpy as np

from fdd_harness.detectors.base import DetectorResult, Record, filter_name
from fdd_harness.detectors.inputs import model_inputs
from fdd_harness.detectors.kernels import NMAX, confirm_step, sigma_weights, ukf_step
from fdd_harness.detectors.mmae import CHUNK_STEPS, BankConfig, _check
from fdd_harness.model import N_STATES

M = N_STATES


@numba.njit(cache=True)
def surface_chunk(k0, k1, meas, cmd, prm, dt, x, P, Q, R, wm0, wc0, wi, csq, k_sigma,
                  min_offset, four_modes, confirm_n, run, states, z_score, declared, repairs):
    """Steps ``k0 <= k < k1``, resumable (``x``, ``P``, ``run`` carry the state)."""
    sig = np.empty((2 * NMAX + 1, NMAX))
    prop = np.empty((2 * NMAX + 1, NMAX))
    L = np.empty((NMAX, NMAX))
    work = np.empty((NMAX, NMAX))
    xdot = np.empty(NMAX)
    res = np.empty(M)
    S = np.empty((M, M))
    ll = np.empty(3)
    n = M + 2
    for k in range(k0, k1):
        ok = ukf_step(x, P, n, 3, cmd[k], 0.0, 0.0, meas[k], prm, dt, Q, R, wm0, wc0, wi, csq,
                      sig, prop, L, work, xdot, res, S, ll)
        if not ok:
            return k
        repairs[k] = int(ll[2])
        for i in range(n):
            states[k, i] = x[i]
        faulty_a = False
        faulty_e = False
        for s in range(2):
            dev = x[M + s] - cmd[k, s]
            sd = math.sqrt(max(P[M + s, M + s], 0.0))
            zz = abs(dev) / sd if sd > 0 else np.inf
            z_score[k, s] = zz
            bad = zz > k_sigma and abs(dev) >= min_offset
            if s == 0:
                faulty_a = bad
            else:
                faulty_e = bad
        cur = 0
        if faulty_a and faulty_e:
            if four_modes:
                cur = 3
            else:
                cur = 1 if z_score[k, 0] >= z_score[k, 1] else 2
        elif faulty_a:
            cur = 1
        elif faulty_e:
            cur = 2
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
    dual = ("none", "aileron", "elevator", "aileron+elevator")
    x = np.zeros(NMAX)
    x[:M] = z[0]
    x[M:M + 2] = c[0, :2]
    full = replace(cfg, modes=dual)  # the 10-state filter's Q and P0, as the bank's
    P = full.P0()[3].copy()
    Q = full.Q()[3]
    R = cfg.R()
    wm0, wc0, wi, csq = sigma_weights(np.array([M + 2]), cfg.sigma_alpha, cfg.sigma_beta,
                                      cfg.sigma_kappa)
    four = "aileron+elevator" in cfg.modes
    states = np.full((n, NMAX), np.nan)
    states[0] = x
    z_score = np.zeros((n, 2))
    declared = np.zeros(n, dtype=np.int64)
    repairs = np.zeros(n, dtype=np.int64)
    run = np.zeros(2, dtype=np.int64)
    status = 0
    for k0 in range(1, n, chunk_steps):
        status = surface_chunk(k0, min(n, k0 + chunk_steps), z, c, params,
                               float(record.dt_s), x, P, Q, R, wm0[0], wc0[0], wi[0], csq[0],
                               cfg.surface_k_sigma, math.radians(cfg.surface_min_offset_deg),
                               four, cfg.confirm_samples, run, states, z_score, declared,
                               repairs)
        if status:
            break
    modes = dual if four else dual[:3]
    return DetectorResult(
        method="surface_estimate", modes=modes, declared=declared, fused=states[:, :M],
        surfaces={"aileron": states[:, M], "elevator": states[:, M + 1]},
        failed_at=int(status), repair_series={filter_name("ukf", "aileron+elevator"): repairs},
        settings=cfg.settings(), wall_s=time.perf_counter() - t0,
        signals={"surface_z_aileron": z_score[:, 0], "surface_z_elevator": z_score[:, 1]})
