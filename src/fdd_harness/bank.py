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
from fdd_harness.bank_kernel import NMAX, actuator_lag, bank_chunk, bank_start, bank_weights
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
    # the model's aerodynamics see the air-relative velocity from the measured air data
    # (airspeed, alpha, beta: the wind the onboard computer infers); False: the measured
    # velocity over the ground, as if the air were still (docs/estimator.md)
    air_relative: bool = False
    air_smooth_s: float = 0.5  # the inferred wind, averaged over this long
    # adaptive process noise: the velocity and rate process-noise std grow by these gains
    # times the turbulence intensity the air data show (:func:`turbulence_intensity`);
    # 0: off. Needs the air data (as air_relative does).
    turbulence_q_velocity_per_mps: float = 0.0
    turbulence_q_rate_per_m: float = 0.0  # rad/s of q_rate std per m/s of intensity
    turbulence_window_s: float = 2.0
    turbulence_smooth_s: float = 0.5
    turbulence_floor_mps: float = 0.2
    # the onboard actuator model: the surfaces the model (and the cross-feed) use follow the
    # command through a first-order lag and a rate limit (the servo's specification; 0:
    # the command is the position, as the paper's model has it)
    actuator_tau_s: float = 0.0
    actuator_rate_limit_rad_s: float = 5.236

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
    wind = (cmd[4], cmd[5], cmd[6]) if len(cmd) > 4 else (0.0, 0.0, 0.0)
    step_into(s, da, de, cmd[2], cmd[3], params, dt_s, np.empty(M), out, *wind)
    return np.r_[out, s[M:]]


def initial_states(meas: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    x0 = np.zeros((3, NMAX))
    x0[:, :M] = meas[0, :M]
    x0[0, M] = np.nan
    x0[1, M] = cmd[0, 0]
    x0[2, M] = cmd[0, 1]
    return x0


def model_inputs(meas: np.ndarray, cmd: np.ndarray, cfg: BankConfig,
                 dt_s: float = 0.01) -> np.ndarray:
    """The model's inputs per step, ``[da, de, dr, throttle, wind_u, wind_v, wind_w,
    dq_vel, dq_rate]``: the commands; with ``cfg.air_relative`` the wind in body axes
    inferred from the previous sample's measurements (what is known when the step is
    predicted); with adaptive process noise the extra velocity and rate variance."""
    from fdd_harness.model import wind_from_air_data
    from fdd_harness.sensors import MX

    out = np.zeros((len(cmd), 9))
    out[:, :4] = cmd
    if cfg.actuator_tau_s > 0:
        out[:, :3] = actuator_positions(out[:, :3], cfg.actuator_tau_s,
                                        cfg.actuator_rate_limit_rad_s, dt_s)
    adaptive = cfg.turbulence_q_velocity_per_mps > 0 or cfg.turbulence_q_rate_per_m > 0
    if cfg.air_relative or adaptive:
        if meas.shape[1] <= MX["beta_rad"]:
            raise ValueError("air_relative and adaptive process noise need the measured "
                             f"airspeed, alpha and beta (meas columns {MX['airspeed_mps']}-"
                             f"{MX['beta_rad']}); got {meas.shape[1]} columns")
        wind = wind_from_air_data(meas[:, :3], meas[:, MX["airspeed_mps"]],
                                  meas[:, MX["alpha_rad"]], meas[:, MX["beta_rad"]])
        prev = np.vstack([wind[:1], wind[:-1]])  # what is known when step k is predicted
        if cfg.air_relative:  # smoothed: sensor noise is white, the wind is not
            out[:, 4:7] = clf.moving_average(prev, max(1, int(round(cfg.air_smooth_s / dt_s))))
        if adaptive:
            sigma = turbulence_intensity(prev, cfg, dt_s)
            for col, q, gain in ((7, cfg.q_velocity_mps, cfg.turbulence_q_velocity_per_mps),
                                 (8, cfg.q_rate_rad_s, cfg.turbulence_q_rate_per_m)):
                out[:, col] = (q + gain * sigma) ** 2 - q**2
    return np.ascontiguousarray(out)


def actuator_positions(cmd_rad: np.ndarray, tau_s: float, rate_limit_rad_s: float,
                       dt_s: float) -> np.ndarray:
    """Surface positions from commands (n, k) through a first-order lag of ``tau_s`` (exact
    discretisation) and a rate limit, starting at the first command (trimmed flight)."""
    c = np.ascontiguousarray(cmd_rad, dtype=np.float64)
    out = np.empty_like(c)
    actuator_lag(c, 1.0 - math.exp(-dt_s / tau_s), rate_limit_rad_s * dt_s, out)
    return out


def turbulence_intensity(wind: np.ndarray, cfg: BankConfig, dt_s: float) -> np.ndarray:
    """Causal turbulence intensity (m/s) from the inferred wind (n, 3): the std over the
    last ``turbulence_window_s`` of the wind smoothed over ``turbulence_smooth_s`` (three
    axes in quadrature), with what white sensor noise leaves in it taken out (its variance
    per sample is half the mean squared step-to-step change, the turbulence barely moving
    in one sample; smoothing over m samples leaves 1/m of it), less
    ``turbulence_floor_mps``, never below 0."""
    m = max(1, int(round(cfg.turbulence_smooth_s / dt_s)))
    w = max(2, int(round(cfg.turbulence_window_s / dt_s)))
    smooth = clf.moving_average(wind, m)
    mean = clf.moving_average(smooth, w)
    var = np.clip(clf.moving_average(smooth**2, w) - mean**2, 0.0, None).sum(axis=1)
    step = np.vstack([np.zeros((1, 3)), np.diff(wind, axis=0)])
    noise_var = 0.5 * clf.moving_average(step**2, w).sum(axis=1)
    turb = np.sqrt(np.clip(var - noise_var / m, 0.0, None))
    return np.clip(turb - cfg.turbulence_floor_mps, 0.0, None)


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
    c = model_inputs(np.asarray(meas, dtype=np.float64), np.asarray(cmd, dtype=np.float64),
                     cfg, float(dt_s))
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
    cmd = model_inputs(np.asarray(meas, dtype=np.float64), np.asarray(cmd, dtype=np.float64),
                       cfg, float(dt_s))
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
        extra = np.r_[[cmd[k, 7]] * 3, [cmd[k, 8]] * 3, np.zeros(NMAX - 6)]  # adaptive Q
        try:
            for f in range(3):
                Qk = Q[f, :dims[f], :dims[f]] + np.diag(extra[:dims[f]])
                prior, rep = ukf.predict(est[f], model(f, cmd[k], others[f]), Qk, sps[f])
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
