"""The MMAE bank in plain numpy (:mod:`reference_ukf` and
:mod:`fdd_harness.estimation.classifier`): the readable statement of what
:mod:`fdd_harness.detectors.mmae` compiles, slow, for the tests that hold the two equal. It
lives with the tests: no user calls it."""

from __future__ import annotations

import math

import numpy as np

import reference_ukf as ukf
from fdd_harness.detectors.mmae import BankResult, bank_matrices, initial_states
from fdd_harness.detectors.settings import BankSettings
from fdd_harness.estimation import classifier as clf
from fdd_harness.estimation.inputs import I_AILERON, I_ELEVATOR, I_TURBULENCE, model_inputs
from fdd_harness.estimation.kernels import NMAX
from fdd_harness.estimation.model import N_STATES, hypothesis_step

M = N_STATES


def gate_open(states: np.ndarray, kinds: list[int], inputs: np.ndarray,
              cfg: BankSettings) -> np.ndarray:
    """The declaration gate per sample and mode (n, K), the statement in numpy of
    :func:`fdd_harness.estimation.kernels.offset_gate`: a fault filter's surface estimate
    (``states`` (K, n, 10)) at least ``declare_min_offset_deg`` + ``declare_offset_per_mps``
    x the turbulence intensity from the modelled position (the model inputs' aileron and
    elevator columns); no fault always open."""
    base = math.radians(cfg.declare_min_offset_deg)
    per = np.radians(np.asarray(cfg.declare_offset_per_mps, dtype=np.float64))
    out = np.ones((inputs.shape[0], len(kinds)), dtype=bool)
    for f, kind in enumerate(kinds):
        if kind == 0:
            continue
        ok = np.zeros(inputs.shape[0], dtype=bool)
        for s, col in ((0, M), (1, M + 1 if kind == 3 else M)):
            if (s == 0 and kind not in (1, 3)) or (s == 1 and kind not in (2, 3)):
                continue
            limit = base + per[s] * inputs[:, I_TURBULENCE]
            off = np.abs(states[f, :, col] - inputs[:, (I_AILERON, I_ELEVATOR)[s]])
            ok |= (limit <= 0.0) | (off >= limit)
        out[:, f] = ok
    return out


def run_reference(meas: np.ndarray, cmd: np.ndarray, params: np.ndarray, dt_s: float,
                  cfg: BankSettings) -> BankResult:
    """The same UKF bank in plain numpy: slow, for tests."""
    if meas.ndim != 2 or meas.shape[1] < M:
        raise ValueError(f"meas: expected (n, >= {M}), got {meas.shape}")
    if cmd.shape != (len(meas), 4):
        raise ValueError(f"cmd: expected ({len(meas)}, 4), got {cmd.shape}")
    z = np.asarray(meas[:, :M], dtype=np.float64)
    n, nf = len(z), len(cfg.modes)
    kinds_a, dims_a, Q, P0, R = bank_matrices(cfg)
    kinds, dims = [int(k) for k in kinds_a], [int(d) for d in dims_a]
    x0 = initial_states(z, cmd, tuple(cfg.modes))
    cmd = model_inputs(np.asarray(meas, dtype=np.float64), np.asarray(cmd, dtype=np.float64),
                       cfg.input_settings(), float(dt_s))
    sps = [ukf.SigmaPoints(d, cfg.sigma_alpha, cfg.sigma_beta, cfg.sigma_kappa) for d in dims]
    est = [ukf.Estimate(x0[f, :dims[f]].copy(), P0[f, :dims[f], :dims[f]].copy())
           for f in range(nf)]
    states = np.full((nf, n, NMAX), np.nan)
    for f in range(nf):
        states[f, 0, :dims[f]] = est[f].x
    raw = np.full((n, nf), np.nan)
    repairs = np.zeros((n, nf), dtype=np.int64)
    maha = np.full((n, nf), np.nan)
    p = clf.initial_probabilities(cfg.probability_floor, nf)
    raw[0] = p
    ia = kinds.index(1) if 1 in kinds else -1
    ie = kinds.index(2) if 2 in kinds else -1

    def model(kind: int, c: np.ndarray, oa: float, oe: float):
        return lambda s: hypothesis_step(s, kind, c, oa, oe, params, dt_s)

    failed = 0
    for k in range(1, n):
        oa, oe = cmd[k, I_AILERON], cmd[k, I_ELEVATOR]
        if cfg.cross_feed == "estimate":
            oa = est[ia].x[M] if ia >= 0 else oa
            oe = est[ie].x[M] if ie >= 0 else oe
        lls = np.empty(nf)
        extra = np.r_[[cmd[k, 7]] * 3, cmd[k, 8:11], np.zeros(NMAX - 6)]  # adaptive Q
        try:
            for f in range(nf):
                d = dims[f]
                Qk = Q[f, :d, :d] + np.diag(extra[:d])
                prior, rep = ukf.predict(est[f], model(kinds[f], cmd[k], oa, oe), Qk, sps[f])
                up = ukf.update(prior, z[k], R, M)
                est[f] = up.estimate
                repairs[k, f] = rep + up.repairs
                maha[k, f] = up.mahalanobis_sq
                lls[f] = clf.log_likelihood(up.mahalanobis_sq, up.log_det_S, M,
                                            cfg.use_alpha_term)
                states[f, k, :d] = est[f].x
        except FloatingPointError:
            failed = k
            break
        p = clf.bayes_step(p, lls, cfg.probability_floor)
        raw[k] = p
    last = failed if failed else n
    filt = np.full((n, nf), np.nan)
    dec = np.full((n, nf), np.nan)
    declared = np.zeros(n, dtype=np.int64)
    filt[:last] = clf.moving_average(raw[:last], cfg.maf_window)
    gate = (clf.latched(gate_open(states[:, :last], kinds, cmd[:last], cfg),
                        cfg.gate_latch_samples)
            | clf.held_open(filt[:last], cfg.ratio_threshold, cfg.confirm_probability,
                            cfg.gate_hold_samples))
    dec[:last] = clf.decide(filt[:last], cfg.ratio_threshold, gate)
    dec[0] = np.eye(nf)[0]
    need = cfg.confirm_samples + np.floor(cfg.confirm_samples_per_mps
                                          * cmd[:last, I_TURBULENCE]).astype(np.int64)
    declared[:last] = clf.confirm(dec[:last], cfg.confirm_probability, need,
                                  cfg.confirm_decrement)
    return BankResult(states, raw, filt, dec, declared, repairs, maha, failed,
                      tuple(cfg.modes))
