"""The MMAE bank (method.md section 2) with its classifier: configuration, the compiled
run, the numpy reference run, and the result.

Three hypotheses, each with its own UKF: UKF0 (8 states, commanded surfaces), UKF1
(+ aileron as a random-walk state, fed UKF2's latest elevator estimate) and UKF2
(+ elevator, fed UKF1's latest aileron estimate). The bank sees only what an onboard
computer has: measured states and the commands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fdd_harness import classifier as clf
from fdd_harness import ukf
from fdd_harness.bank_kernel import NMAX, bank_chunk, bank_start, bank_weights
from fdd_harness.model import N_STATES, step_into

M = N_STATES
FILTER_NAMES = ("ukf0", "ukf1_aileron", "ukf2_elevator")


@dataclass(frozen=True)
class BankConfig:
    """Filter and classifier settings. Defaults and their reasons: docs/estimator.md."""

    # measurement noise the filters assume (per group; floored so R stays positive
    # definite when a sensor is near noise-free)
    r_velocity_mps: float = 0.02
    r_angle_deg: float = 0.02
    r_rate_dps: float = 0.02
    r_floor_scale: float = 1.0  # R std never below this times the r_*_floor values
    r_velocity_floor_mps: float = 0.01
    r_angle_floor_deg: float = 0.01
    r_rate_floor_dps: float = 0.01
    # process noise std per step: model mismatch of our model against the aircraft
    q_velocity_mps: float = 0.005
    q_rate_rad_s: float = 0.005
    q_angle_rad: float = 0.0002
    q_surface_rad: float = 0.004  # random walk of the monitored surface
    # initial uncertainty of the monitored surface
    p0_surface_rad: float = math.radians(2.0)
    # sigma points (Van der Merwe)
    sigma_alpha: float = 0.5
    sigma_beta: float = 2.0
    sigma_kappa: float = 0.0
    # classifier (paper's values)
    use_alpha_term: bool = False
    probability_floor: float = 0.001
    maf_window: int = 20
    ratio_threshold: float = 14.0
    confirm_probability: float = 0.95
    confirm_samples: int = 10
    # each fault filter takes the other's latest surface estimate (the paper); False:
    # the commanded position of the surface it does not monitor
    cross_feed_estimates: bool = True

    def R(self) -> np.ndarray:
        vel = max(self.r_velocity_mps, self.r_floor_scale * self.r_velocity_floor_mps)
        ang = math.radians(max(self.r_angle_deg, self.r_floor_scale * self.r_angle_floor_deg))
        rate = math.radians(max(self.r_rate_dps, self.r_floor_scale * self.r_rate_floor_dps))
        return np.diag(np.array([vel, vel, vel, rate, rate, rate, ang, ang]) ** 2)

    def Q(self) -> np.ndarray:
        """(3, 9, 9); UKF0 uses the top-left 8 x 8."""
        q8 = np.array([self.q_velocity_mps] * 3 + [self.q_rate_rad_s] * 3
                      + [self.q_angle_rad] * 2) ** 2
        out = np.zeros((3, NMAX, NMAX))
        out[0, :M, :M] = np.diag(q8)
        for f in (1, 2):
            out[f] = np.diag(np.r_[q8, self.q_surface_rad**2])
        return out

    def P0(self) -> np.ndarray:
        r = np.diag(self.R())
        out = np.zeros((3, NMAX, NMAX))
        out[0, :M, :M] = np.diag(r)
        for f in (1, 2):
            out[f] = np.diag(np.r_[r, self.p0_surface_rad**2])
        return out


@dataclass(frozen=True)
class BankResult:
    """Per step: each filter's state, the probabilities, the declared mode."""

    states: np.ndarray  # (3, n, 9): UKF0 (8 states, NaN 9th), UKF1 (+da), UKF2 (+de)
    raw: np.ndarray  # (n, 3)
    filtered: np.ndarray  # (n, 3)
    decided: np.ndarray  # (n, 3)
    declared: np.ndarray  # (n,) 0 none, 1 aileron, 2 elevator
    repairs: np.ndarray  # (n, 3) covariance repairs per filter
    maha: np.ndarray  # (n, 3) r' S^-1 r per filter
    failed_at: int  # 0, or the step where a filter failed numerically
    fused: np.ndarray = field(init=False)  # (n, 8): sum_i P_i x_i, filtered weights

    def __post_init__(self) -> None:
        fused = np.einsum("nf,fns->ns", self.filtered, self.states[:, :, :M])
        object.__setattr__(self, "fused", fused)

    @property
    def aileron_est_rad(self) -> np.ndarray:
        return self.states[1, :, M]

    @property
    def elevator_est_rad(self) -> np.ndarray:
        return self.states[2, :, M]

    @property
    def repair_counts(self) -> list[int]:
        return [int(c) for c in self.repairs.sum(axis=0)]


def hypothesis_step(s: np.ndarray, kind: int, cmd: np.ndarray, other: float,
                    params: np.ndarray, dt_s: float) -> np.ndarray:
    """One model step of filter ``kind``'s state ``s`` (8 or 9 long): 0 uses the commanded
    surfaces; 1 its own aileron state and ``other`` as elevator; 2 ``other`` as aileron and
    its own elevator state. The surface state is a random walk (carried unchanged)."""
    da, de = (cmd[0], cmd[1]) if kind == 0 else ((s[M], other) if kind == 1 else (other, s[M]))
    out = np.empty(M)
    step_into(s, da, de, cmd[2], cmd[3], params, dt_s, np.empty(M), out)
    return np.r_[out, s[M:]]


def initial_states(meas: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    x0 = np.zeros((3, NMAX))
    x0[:, :M] = meas[0, :M]
    x0[0, M] = np.nan
    x0[1, M] = cmd[0, 0]
    x0[2, M] = cmd[0, 1]
    return x0


def _check(meas: np.ndarray, cmd: np.ndarray) -> None:
    if meas.ndim != 2 or meas.shape[1] < M:
        raise ValueError(f"meas: expected (n, >= {M}), got {meas.shape}")
    if cmd.shape != (len(meas), 4):
        raise ValueError(f"cmd: expected ({len(meas)}, 4), got {cmd.shape}")


#: Steps per compiled call: Python checks for Ctrl-C between chunks (about 30 ms apart), so
#: the compiled loop is never interrupted from inside and a run stops within a chunk.
CHUNK_STEPS = 2000


def run_bank(meas: np.ndarray, cmd: np.ndarray, params: np.ndarray, dt_s: float,
             cfg: BankConfig, chunk_steps: int = CHUNK_STEPS) -> BankResult:
    """The compiled bank over a whole record. ``meas[:, :8]`` are the measured states;
    ``cmd[k] = [da, de, dr, throttle]`` applied over (k-1, k]. Run in chunks of
    ``chunk_steps`` (the result does not depend on it)."""
    _check(meas, cmd)
    if chunk_steps < 1:
        raise ValueError(f"chunk_steps {chunk_steps}: expected >= 1")
    z = np.ascontiguousarray(meas[:, :M], dtype=np.float64)
    c = np.ascontiguousarray(cmd, dtype=np.float64)
    n = len(z)
    x = initial_states(z, c)
    x[0, M] = 0.0
    P = cfg.P0()
    Q, R = cfg.Q(), cfg.R()
    states = np.full((3, n, NMAX), np.nan)
    raw = np.full((n, 3), np.nan)
    filt = np.full((n, 3), np.nan)
    dec = np.full((n, 3), np.nan)
    declared = np.zeros(n, dtype=np.int64)
    repairs = np.zeros((n, 3), dtype=np.int64)
    maha = np.full((n, 3), np.nan)
    p = np.empty(3)
    hist = np.zeros((cfg.maf_window, 3))
    run = np.zeros(2, dtype=np.int64)
    wm0, wc0, wi, csq = bank_weights(cfg.sigma_alpha, cfg.sigma_beta, cfg.sigma_kappa)
    bank_start(x, cfg.probability_floor, cfg.maf_window, states, raw, filt, dec, p, hist)
    status = 0
    for k0 in range(1, n, chunk_steps):
        status = bank_chunk(k0, min(n, k0 + chunk_steps), z, c, params, float(dt_s), x, P,
                            p, hist, run, Q, R, wm0, wc0, wi, csq, cfg.use_alpha_term,
                            cfg.probability_floor, cfg.ratio_threshold,
                            cfg.confirm_probability, cfg.confirm_samples,
                            cfg.cross_feed_estimates, states, raw, filt, dec, declared,
                            repairs, maha)
        if status:
            break
    states[0, :, M] = np.nan
    return BankResult(states, raw, filt, dec, declared, repairs, maha, int(status))


def run_reference(meas: np.ndarray, cmd: np.ndarray, params: np.ndarray, dt_s: float,
                  cfg: BankConfig) -> BankResult:
    """The same bank in plain numpy (ukf.py and classifier.py): slow, for tests."""
    _check(meas, cmd)
    z = np.asarray(meas[:, :M], dtype=np.float64)
    n = len(z)
    x0 = initial_states(z, cmd)
    Q, P0, R = cfg.Q(), cfg.P0(), cfg.R()
    dims = (M, NMAX, NMAX)
    sps = [ukf.SigmaPoints(d, cfg.sigma_alpha, cfg.sigma_beta, cfg.sigma_kappa) for d in dims]
    est = [ukf.Estimate(x0[f, :dims[f]].copy(), P0[f, :dims[f], :dims[f]].copy())
           for f in range(3)]
    states = np.full((3, n, NMAX), np.nan)
    for f in range(3):
        states[f, 0, :dims[f]] = est[f].x
    raw = np.full((n, 3), np.nan)
    repairs = np.zeros((n, 3), dtype=np.int64)
    maha = np.full((n, 3), np.nan)
    p = clf.initial_probabilities(cfg.probability_floor)
    raw[0] = p

    def model(kind: int, c: np.ndarray, other: float):
        return lambda s: hypothesis_step(s, kind, c, other, params, dt_s)

    failed = 0
    for k in range(1, n):
        others = ((0.0, est[2].x[M], est[1].x[M]) if cfg.cross_feed_estimates
                  else (0.0, cmd[k, 1], cmd[k, 0]))
        lls = np.empty(3)
        try:
            for f in range(3):
                prior, rep = ukf.predict(est[f], model(f, cmd[k], others[f]),
                                         Q[f, :dims[f], :dims[f]], sps[f])
                up = ukf.update(prior, z[k], R, M)
                est[f] = up.estimate
                repairs[k, f] = rep + up.repairs
                maha[k, f] = up.mahalanobis_sq
                lls[f] = clf.log_likelihood(up.mahalanobis_sq, up.log_det_S, M,
                                            cfg.use_alpha_term)
                states[f, k, :dims[f]] = est[f].x
        except FloatingPointError:
            failed = k
            break
        p = clf.bayes_step(p, lls, cfg.probability_floor)
        raw[k] = p
    last = failed if failed else n
    filt = np.full((n, 3), np.nan)
    dec = np.full((n, 3), np.nan)
    declared = np.zeros(n, dtype=np.int64)
    filt[:last] = clf.moving_average(raw[:last], cfg.maf_window)
    dec[:last] = clf.decide(filt[:last], cfg.ratio_threshold)
    dec[0] = (1.0, 0.0, 0.0)
    declared[:last] = clf.confirm(dec[:last], cfg.confirm_probability, cfg.confirm_samples)
    return BankResult(states, raw, filt, dec, declared, repairs, maha, failed)
