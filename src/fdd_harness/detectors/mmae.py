"""The MMAE bank (docs/method.md section 2) with its classifier: the paper's method
(``mmae_ukf``) and Ducard and Geering's EKF bank (``mmae_ekf``): their settings, the compiled
bank, its runner, and their registration.

One filter per hypothesis: no fault (8 states, commanded surfaces), aileron (+ aileron as a
random-walk state, fed the elevator filter's latest elevator estimate, or the elevator's
command with ``cross_feed: command``), elevator (the same the other way), and optionally
both surfaces (10 states). The bank sees only what an onboard computer has: measured
states, air data and commands. The EKF variant linearises the same model by central
differences (:func:`fdd_harness.estimation.kernels.jacobian`). The plain numpy statement of
the same bank is :func:`reference_bank.run_reference` (in tests/) (tests hold the two
equal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
from pydantic import Field

from fdd_harness.detectors.base import (
    CHUNK_STEPS,
    CompiledRunner,
    Context,
    Detector,
    DetectorResult,
    Record,
    drive,
    prepare,
)
from fdd_harness.detectors.registry import register
from fdd_harness.detectors.settings import BankSettings, FilterSettings
from fdd_harness.estimation.inputs import I_AILERON, I_ELEVATOR, I_TURBULENCE
from fdd_harness.estimation.kernels import (
    KIND_DIMS,
    MODE_KIND,
    NMAX,
    BankOut,
    Chain,
    Filters,
    Model,
    chain_start,
    chain_step,
    ekf_step,
    filter_name,
    filter_scratch,
    gate_ages,
    keep_filter,
    kind_dim,
    offset_gate,
    sigma_weights,
    ukf_step,
)
from fdd_harness.estimation.model import N_STATES
from fdd_harness.estimation.onboard import OnboardModel
from fdd_harness.vocabulary import SINGLE_MODES

M = N_STATES


class MmaeUkfSettings(BankSettings):
    """The paper's bank of unscented Kalman filters and its classifier."""

    method: Literal["mmae_ukf"] = Field("mmae_ukf", description="the paper's bank of UKFs")


class MmaeEkfSettings(BankSettings):
    """The same bank of extended Kalman filters (Ducard and Geering)."""

    method: Literal["mmae_ekf"] = Field("mmae_ekf", description="the bank of EKFs")


def bank_matrices(cfg: FilterSettings, modes: tuple[str, ...] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(kinds, dims, Q, P0, R) of a bank of filters, one per mode of ``modes`` (default: the
    settings' own): per filter its hypothesis kind and its states, the process noise and
    initial covariance ((K, 10, 10), each filter its top-left dims x dims), and R."""
    kinds = np.array([MODE_KIND[m] for m in (modes or cfg.modes)], dtype=np.int64)
    dims = np.array([KIND_DIMS[k] for k in kinds], dtype=np.int64)
    R = cfg.R()
    q8 = cfg.q8()
    r = np.diag(R)
    p0 = math.radians(cfg.p0_surface_deg)
    Q = np.zeros((len(kinds), NMAX, NMAX))
    P0 = np.zeros((len(kinds), NMAX, NMAX))
    for f, d in enumerate(dims):
        Q[f, :d, :d] = np.diag(np.r_[q8, [cfg.q_surface_rad**2] * (d - M)])
        P0[f, :d, :d] = np.diag(np.r_[r, [p0**2] * (d - M)])
    return kinds, dims, Q, P0, R


@dataclass(frozen=True)
class BankResult:
    """Per step: each filter's state, the probabilities, the declared mode (an index into
    ``modes``)."""

    states: np.ndarray  # (K, n, 10): filter f's dims states, NaN beyond them
    raw: np.ndarray  # (n, K)
    filtered: np.ndarray  # (n, K)
    decided: np.ndarray  # (n, K)
    declared: np.ndarray  # (n,) index into modes
    repairs: np.ndarray  # (n, K) covariance repairs per filter
    maha: np.ndarray  # (n, K) r' S^-1 r per filter
    failed_at: int  # 0, or the step where a filter failed numerically
    modes: tuple[str, ...] = SINGLE_MODES
    fused: np.ndarray | None = None  # (n, 8): sum_i P_i x_i, filtered weights

    def __post_init__(self) -> None:
        if self.fused is None:
            object.__setattr__(self, "fused", fuse(self.filtered, self.states))

    def _surface(self, kind: int) -> np.ndarray:
        f = [MODE_KIND[m] for m in self.modes].index(kind)
        return self.states[f, :, M]

    @property
    def aileron_est_rad(self) -> np.ndarray:
        return self._surface(1)

    @property
    def elevator_est_rad(self) -> np.ndarray:
        return self._surface(2)

    @property
    def repair_counts(self) -> list[int]:
        return [int(c) for c in self.repairs.sum(axis=0)]


def initial_states(meas: np.ndarray, cmd: np.ndarray,
                   modes: tuple[str, ...] = SINGLE_MODES) -> np.ndarray:
    """(K, 10): the first measurement, the carried surfaces at their first command, NaN
    beyond each filter's states."""
    x0 = np.full((len(modes), NMAX), np.nan)
    x0[:, :M] = meas[0, :M]
    for f, m in enumerate(modes):
        kind = MODE_KIND[m]
        if kind in (1, 2):
            x0[f, M] = cmd[0, kind - 1]
        elif kind == 3:
            x0[f, M:M + 2] = cmd[0, :2]
    return x0


@numba.njit(cache=True)
def filter_index(kinds, kind):
    for f in range(kinds.shape[0]):
        if kinds[f] == kind:
            return f
    return -1


@numba.njit(cache=True)
def mmae_chunk(k0, k1, base, meas, inputs, model, bank, chain, out, use_ekf,
               cross_feed_estimates):
    """Steps ``k0 <= k < k1`` of the bank, resumable: ``bank`` (:class:`Filters`) and
    ``chain`` (:class:`Chain`) carry the state from one chunk to the next, updated in
    place. Sample k is row ``k - base`` of ``meas``, of the model ``inputs``
    (:data:`fdd_harness.estimation.inputs.INPUT_COLUMNS`) and of ``out``
    (:class:`BankOut`), written in place (the whole record: base 0; online: one row, base
    k). Returns 0, or the step where a filter failed numerically. Chunks give the same
    numbers as one call."""
    x, P, kinds = bank.x, bank.P, bank.kinds
    nf = kinds.shape[0]
    ia = filter_index(kinds, 1)
    ie = filter_index(kinds, 2)
    s = filter_scratch()
    logp = np.empty(nf)
    gate = np.empty(nf)
    for k in range(k0, k1):
        i = k - base
        u = inputs[i]
        other_a = u[I_AILERON]
        other_e = u[I_ELEVATOR]
        if cross_feed_estimates:  # latest estimates of the single-surface filters
            if ia >= 0:
                other_a = x[ia, M]
            if ie >= 0:
                other_e = x[ie, M]
        for f in range(nf):
            n = kind_dim(kinds[f])
            if use_ekf:
                ok = ekf_step(x[f], P[f], n, kinds[f], u, other_a, other_e, meas[i],
                              model.prm, model.dt, bank.Q[f], bank.R, s)
            else:
                ok = ukf_step(x[f], P[f], n, kinds[f], u, other_a, other_e, meas[i],
                              model.prm, model.dt, bank.Q[f], bank.R, bank.wm0[f],
                              bank.wc0[f], bank.wi[f], bank.csq[f], s)
            if not ok:
                return k
            keep_filter(f, i, n, x, s.ll, math.log(chain.p[f]), chain.use_alpha_term, out,
                        logp)
        offset_gate(kinds, x, u, chain.gate_min_rad, chain.gate_per_mps_rad, gate)
        out.declared[i] = chain_step(k, logp, chain, out.filtered[i], out.decided[i], gate,
                                     u[I_TURBULENCE])
        out.raw[i] = chain.p
        fuse_row(out.filtered, out.states, i, out.fused)
    return 0


@numba.njit(cache=True)
def fuse_row(filt, states, i, fused):
    """Row ``i`` of the fused state: ``sum_f P_f x_f`` over the filters, with the filtered
    probabilities (in filter order)."""
    for s in range(M):
        acc = 0.0
        for f in range(filt.shape[1]):
            acc += filt[i, f] * states[f, i, s]
        fused[i, s] = acc


def fuse(filtered: np.ndarray, states: np.ndarray) -> np.ndarray:
    """The fused state per sample, ``sum_f P_f x_f`` with the filtered probabilities: (n, K)
    and (K, n, 10) -> (n, 8) (:func:`fuse_row` per row: what the kernels write)."""
    out = np.full((len(filtered), M), np.nan)
    filt = np.ascontiguousarray(filtered)
    sts = np.ascontiguousarray(states)
    for i in range(len(filt)):
        fuse_row(filt, sts, i, out)
    return out


class BankRunner(CompiledRunner):
    """The bank's resumable state for one configuration: :meth:`start` on the first sample,
    then :meth:`advance` over any further samples (the whole record in chunks, or one
    sample at a time online: the same compiled loop either way)."""

    kernel = staticmethod(mmae_chunk)

    def __init__(self, cfg: BankSettings, context: Context) -> None:
        self.cfg, self.params, self.dt_s = cfg, context.model.vector, float(context.dt_s)
        self.method = cfg.method
        self.use_ekf = cfg.method == "mmae_ekf"
        self.filter_type = "ekf" if self.use_ekf else "ukf"
        self.modes = tuple(cfg.modes)
        self.kinds, self.dims, self.Q, self.P, self.R = bank_matrices(cfg)
        nf = len(self.modes)
        self.x = np.zeros((nf, NMAX))
        self.p = np.empty(nf)
        self.hist = np.zeros((cfg.maf_window, nf))
        self.run = np.zeros(4, dtype=np.int64)
        self.gate_age = gate_ages(nf)
        self.weights = sigma_weights(self.dims, cfg.sigma_alpha, cfg.sigma_beta,
                                     cfg.sigma_kappa)

    def alloc(self, n: int) -> dict[str, np.ndarray]:
        nf = len(self.modes)
        return {"states": np.full((nf, n, NMAX), np.nan), "raw": np.full((n, nf), np.nan),
                "filtered": np.full((n, nf), np.nan), "decided": np.full((n, nf), np.nan),
                "declared": np.zeros(n, dtype=np.int64),
                "repairs": np.zeros((n, nf), dtype=np.int64),
                "maha": np.full((n, nf), np.nan), "fused": np.full((n, M), np.nan)}

    def start(self, z0: np.ndarray, c0: np.ndarray, out: dict) -> None:
        """Sample 0 (row 0 of ``out``): the filters at the first measurement, P = 1 on no
        fault."""
        self.x[:] = np.nan_to_num(initial_states(z0[None, :M], c0[None, :], self.modes),
                                  nan=0.0)
        chain_start(self.cfg.probability_floor, self.p, self.hist, out["filtered"][0],
                    out["decided"][0])
        out["raw"][0] = self.p
        for f, d in enumerate(self.dims):
            out["states"][f, 0, :d] = self.x[f, :d]
        fuse_row(out["filtered"], out["states"], 0, out["fused"])

    def bundles(self, out: dict) -> tuple[Model, Filters, Chain, BankOut]:
        """The kernel's state and outputs as its named bundles (the arrays themselves, so
        what the kernel writes lands in this runner and in ``out``)."""
        cfg = self.cfg
        return (Model(self.params, self.dt_s),
                Filters(self.x, self.P, self.Q, self.R, self.kinds, *self.weights),
                Chain.of(cfg, self.p, self.hist, self.run, self.gate_age),
                BankOut(**out))

    def bind(self, z: np.ndarray, c: np.ndarray, out: dict) -> tuple:
        return (z, c, *self.bundles(out), self.use_ekf, self.cfg.cross_feed == "estimate")

    def bank_result(self, out: dict, failed_at: int) -> BankResult:
        return BankResult(out["states"], out["raw"], out["filtered"], out["decided"],
                          out["declared"], out["repairs"], out["maha"], int(failed_at),
                          self.modes, out["fused"])

    def result(self, out: dict, failed_at: int, wall_s: float) -> DetectorResult:
        bank = self.bank_result(out, failed_at)
        return DetectorResult(
            method=self.method, modes=self.modes, declared=bank.declared, fused=bank.fused,
            surfaces={"aileron": bank.aileron_est_rad, "elevator": bank.elevator_est_rad},
            failed_at=bank.failed_at,
            repair_series={filter_name(self.filter_type, m): bank.repairs[:, j]
                           for j, m in enumerate(self.modes)},
            settings=self.cfg.effective(), wall_s=wall_s,
            probabilities={"raw": bank.raw, "filtered": bank.filtered,
                           "decided": bank.decided})

    def sample(self, out: dict, row: int) -> tuple:
        st = out["states"]
        surf = {s: float(st[f, row, M]) for s, f in self.surface_rows}
        return (self.modes[out["declared"][row]], out["fused"][row].copy(), surf,
                out["raw"][row].copy(), out["filtered"][row].copy(),
                out["decided"][row].copy())

    @property
    def surface_rows(self) -> list[tuple[str, int]]:
        kinds = list(self.kinds)
        return [(s, kinds.index(k)) for s, k in (("aileron", 1), ("elevator", 2)) if k in kinds]


def run_bank(meas: np.ndarray, cmd: np.ndarray, params: np.ndarray, dt_s: float,
             cfg: BankSettings, chunk_steps: int = CHUNK_STEPS,
             runner: type[BankRunner] = BankRunner) -> BankResult:
    """The compiled bank over a whole record (``meas[:, :8]`` the measured states,
    ``cmd[k] = [da, de, dr, throttle]`` applied over (k-1, k]) with the packed onboard
    model ``params``, in chunks of ``chunk_steps`` (the result does not depend on it)."""
    model = OnboardModel.from_vector(params)
    rec = Record(np.arange(len(meas)) * dt_s, np.asarray(meas), np.asarray(cmd), dt_s)
    r = runner(cfg, Context(float(dt_s), model))
    z, c = prepare(rec, cfg)
    out, status = drive(r, z, c, chunk_steps)
    return r.bank_result(out, status)


MMAE_UKF = register(Detector(
    "mmae_ukf", MmaeUkfSettings, BankRunner, estimates_surfaces=True,
    summary="the paper: a UKF per hypothesis, Bayesian classifier, moving average, ratio "
            "decision, confirmation"))
MMAE_EKF = register(Detector(
    "mmae_ekf", MmaeEkfSettings, BankRunner, estimates_surfaces=True,
    summary="the same bank of extended Kalman filters (Ducard and Geering)"))
