"""Interacting multiple models (Zhang and Li 1998, the source of the paper's decision rule)
over the same hypothesis filters as the MMAE bank (UKFs on the onboard model), with a
Markov mode-transition matrix: stay with probability ``1 - (K - 1) s``, switch to each
other mode with ``s`` (``switch_probability`` per step).

Mixing with unequal state sizes: every filter is seen in the full 10-state space (the 8
common states, aileron, elevator); a surface a hypothesis does not carry is the value that
hypothesis assumes for it (the command, or the other filter's estimate when cross-fed) with
zero variance. Each filter's mixed prior is the omega-weighted mean and covariance (spread
of the means included) in that space, restricted to its own states: the common states mix
across every mode, a surface state across the modes that carry or assume it. Where the
sizes agree this is the textbook IMM (tested against filterpy's ``IMMEstimator``).

The mode probabilities ``mu_j ~ L_j c_j`` (``c_j = sum_i T_ij mu_i``) go through the same
floor, moving average, ratio decision and confirmation as the MMAE bank's.
"""

from __future__ import annotations

import math
from typing import Literal

import numba
import numpy as np
from pydantic import Field, model_validator

from fdd_harness.detectors.base import CHUNK_STEPS, Context, Detector
from fdd_harness.detectors.mmae import (
    BankResult,
    BankRunner,
    filter_index,
    fuse_row,
    run_bank,
)
from fdd_harness.detectors.registry import register
from fdd_harness.detectors.settings import BankSettings
from fdd_harness.estimation.inputs import I_AILERON, I_ELEVATOR, I_TURBULENCE
from fdd_harness.estimation.kernels import (
    NMAX,
    chain_step,
    filter_scratch,
    keep_filter,
    offset_gate,
    ukf_step,
)
from fdd_harness.estimation.model import N_STATES

M = N_STATES


class ImmSettings(BankSettings):
    """The IMM: the bank's settings and the mode-switch probability."""

    method: Literal["imm"] = Field("imm", description="interacting multiple models")
    switch_probability: float = Field(1e-5, gt=0, lt=0.5, description="probability per step "
                                      "of switching from a mode to each other one")

    @model_validator(mode="after")
    def _switching(self) -> ImmSettings:
        if self.switch_probability * (len(self.modes) - 1) >= 1:
            raise ValueError(f"switch_probability {self.switch_probability} with "
                             f"{len(self.modes)} modes: expected below "
                             f"1/{len(self.modes) - 1}")
        return self


def transition_matrix(k: int, switch_probability: float) -> np.ndarray:
    """``T[i, j]``: probability of mode j at the next step given mode i now."""
    if not 0 < switch_probability * (k - 1) < 1:
        raise ValueError(f"switch_probability {switch_probability} with {k} modes: expected "
                         f"0 < s < 1/{k - 1}")
    T = np.full((k, k), switch_probability)
    np.fill_diagonal(T, 1.0 - (k - 1) * switch_probability)
    return T


@numba.njit(cache=True)
def mix(mu, T, xf, Pf, x_out, P_out, cbar):
    """IMM mixing in a common space: ``xf`` (K, d), ``Pf`` (K, d, d) each filter's estimate,
    ``mu`` (K) the mode probabilities; writes ``cbar`` (K) the predicted mode probabilities
    and each filter's mixed mean ``x_out`` (K, d) and covariance ``P_out`` (K, d, d)."""
    nk = mu.shape[0]
    d = xf.shape[1]
    for j in range(nk):
        c = 0.0
        for i in range(nk):
            c += T[i, j] * mu[i]
        cbar[j] = c
    for j in range(nk):
        for a in range(d):
            acc = 0.0
            for i in range(nk):
                acc += T[i, j] * mu[i] / cbar[j] * xf[i, a]
            x_out[j, a] = acc
        for a in range(d):
            for b in range(a, d):
                acc = 0.0
                for i in range(nk):
                    w = T[i, j] * mu[i] / cbar[j]
                    acc += w * (Pf[i, a, b] + (xf[i, a] - x_out[j, a])
                                * (xf[i, b] - x_out[j, b]))
                P_out[j, a, b] = acc
                P_out[j, b, a] = acc


@numba.njit(cache=True)
def _slots(kind, slot):
    """Full-space index of a kind's states: 0..7 common, then its surfaces (8 aileron,
    9 elevator); the count into ``slot``."""
    for i in range(M):
        slot[i] = i
    if kind == 0:
        return M
    if kind == 1:
        slot[M] = M
        return M + 1
    if kind == 2:
        slot[M] = M + 1
        return M + 1
    slot[M] = M
    slot[M + 1] = M + 1
    return M + 2


@numba.njit(cache=True)
def imm_chunk(k0, k1, base, meas, inputs, model, bank, chain, out, T, cross_feed_estimates):
    """Steps ``k0 <= k < k1`` of the IMM, resumable as :func:`mmae.mmae_chunk` is, with the
    same bundles plus the transition matrix ``T``. Returns 0 or the failing step."""
    x, P, kinds = bank.x, bank.P, bank.kinds
    p = chain.p
    nf = kinds.shape[0]
    ia = filter_index(kinds, 1)
    ie = filter_index(kinds, 2)
    s = filter_scratch()
    logp = np.empty(nf)
    gate = np.empty(nf)
    cbar = np.empty(nf)
    xf = np.zeros((nf, NMAX))
    Pf = np.zeros((nf, NMAX, NMAX))
    xm = np.empty((nf, NMAX))
    Pm = np.empty((nf, NMAX, NMAX))
    slot = np.empty(NMAX, dtype=np.int64)
    for k in range(k0, k1):
        i = k - base
        u = inputs[i]
        other_a = u[I_AILERON]
        other_e = u[I_ELEVATOR]
        if cross_feed_estimates:
            if ia >= 0:
                other_a = x[ia, M]
            if ie >= 0:
                other_e = x[ie, M]
        # each filter in the full space: what it carries, and what it assumes (no variance)
        for f in range(nf):
            xf[f, :] = 0.0
            Pf[f, :, :] = 0.0
            kind = kinds[f]
            xf[f, M] = u[I_AILERON] if kind == 0 else other_a
            xf[f, M + 1] = u[I_ELEVATOR] if kind == 0 else other_e
            n = _slots(kind, slot)
            for a in range(n):
                xf[f, slot[a]] = x[f, a]
                for b in range(n):
                    Pf[f, slot[a], slot[b]] = P[f, a, b]
        mix(p, T, xf, Pf, xm, Pm, cbar)
        for f in range(nf):
            n = _slots(kinds[f], slot)
            for a in range(n):
                x[f, a] = xm[f, slot[a]]
                for b in range(n):
                    P[f, a, b] = Pm[f, slot[a], slot[b]]
        for f in range(nf):
            n = _slots(kinds[f], slot)
            ok = ukf_step(x[f], P[f], n, kinds[f], u, other_a, other_e, meas[i], model.prm,
                          model.dt, bank.Q[f], bank.R, bank.wm0[f], bank.wc0[f], bank.wi[f],
                          bank.csq[f], s)
            if not ok:
                return k
            keep_filter(f, i, n, x, s.ll, math.log(cbar[f]), chain.use_alpha_term, out, logp)
        offset_gate(kinds, x, u, chain.gate_min_rad, chain.gate_per_mps_rad, gate)
        out.declared[i] = chain_step(k, logp, chain, out.filtered[i], out.decided[i], gate,
                                     u[I_TURBULENCE])
        out.raw[i] = p
        fuse_row(out.filtered, out.states, i, out.fused)
    return 0


class ImmRunner(BankRunner):
    """The IMM's resumable state: the bank's, plus the transition matrix."""

    kernel = staticmethod(imm_chunk)

    def __init__(self, cfg: ImmSettings, context: Context) -> None:
        super().__init__(cfg, context)
        self.T = transition_matrix(len(cfg.modes), cfg.switch_probability)

    def bind(self, z: np.ndarray, c: np.ndarray, out: dict) -> tuple:
        return (z, c, *self.bundles(out), self.T, self.cfg.cross_feed == "estimate")


def run_imm(meas: np.ndarray, cmd: np.ndarray, params: np.ndarray, dt_s: float,
            cfg: ImmSettings, chunk_steps: int = CHUNK_STEPS) -> BankResult:
    """The compiled IMM over a whole record (arguments as :func:`mmae.run_bank`)."""
    return run_bank(meas, cmd, params, dt_s, cfg, chunk_steps, runner=ImmRunner)


IMM = register(Detector(
    "imm", ImmSettings, ImmRunner, estimates_surfaces=True,
    summary="interacting multiple models (Zhang and Li) over the same hypothesis filters, "
            "through the same classifier chain"))
