"""The compiled pieces every detector is built from (numba, ``cache=True``, so a second
process does not compile): the filter steps (unscented and extended Kalman filter over the
onboard model, one measurement update), the hypothesis models (which surfaces a filter
carries as states), and the classifier chain (Bayes step with the floor, moving average,
decision, confirmation) one sample at a time.

Same algorithm, step for step, as the plain numpy reference in
:mod:`fdd_harness.estimation.classifier` and the tests' numpy bank
(``tests/reference_ukf.py``, ``tests/reference_bank.py``); the tests hold the two equal.
Fixed-size loops, no allocation inside the time loop.

Hypothesis kinds (a filter's augmented states after the 8 measured ones): 0 none (the
commanded surfaces), 1 aileron, 2 elevator, 3 aileron and elevator (10 states).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from fdd_harness.estimation.inputs import (
    I_AILERON,
    I_DQ_P,
    I_DQ_VELOCITY,
    I_ELEVATOR,
    I_RUDDER,
    I_THROTTLE,
    I_TURBULENCE,
    I_WIND_U,
    I_WIND_V,
    I_WIND_W,
)
from fdd_harness.estimation.model import N_STATES, step_into

M = N_STATES  # measured states
NMAX = N_STATES + 2  # the largest filter: both surfaces augmented
KIND_DIMS = (N_STATES, N_STATES + 1, N_STATES + 1, N_STATES + 2)
#: The hypothesis kind of each mode (the surfaces its filter carries as states).
MODE_KIND = {"none": 0, "aileron": 1, "elevator": 2, "aileron+elevator": 3}
JITTER = (1e-12, 1e-9, 1e-6)


class Model(NamedTuple):
    """The onboard model a kernel steps: its packed parameters and the sample time."""

    prm: np.ndarray
    dt: float


class Scratch(NamedTuple):
    """The work arrays one filter step needs (any hypothesis): sigma points and their
    images, a factor, a work matrix, a state-sized vector, the residual, S, and the
    (maha, log|S|, repairs) triple the step leaves for the classifier."""

    sig: np.ndarray
    prop: np.ndarray
    L: np.ndarray
    work: np.ndarray
    xdot: np.ndarray
    res: np.ndarray
    S: np.ndarray
    ll: np.ndarray


class Filters(NamedTuple):
    """A bank of hypothesis filters (K of them, each padded to NMAX states): the means ``x``
    (K, 10) and covariances ``P`` (K, 10, 10), updated in place; the process noise ``Q``
    (K, 10, 10) and measurement noise ``R`` (8, 8); each filter's hypothesis ``kinds`` (K);
    the Van der Merwe weights per filter (``wm0``, ``wc0``, ``wi``, ``csq``: K each)."""

    x: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    kinds: np.ndarray
    wm0: np.ndarray
    wc0: np.ndarray
    wi: np.ndarray
    csq: np.ndarray


class OneFilter(NamedTuple):
    """One filter (a detector of a single hypothesis): its mean ``x`` (10) and covariance
    ``P`` (10, 10), updated in place; ``Q`` and ``R``; its Van der Merwe weights."""

    x: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    wm0: float
    wc0: float
    wi: float
    csq: float


class Chain(NamedTuple):
    """The classifier chain's state (the probabilities ``p``, the moving-average window
    ``hist``, the confirmation run and the ungated decision's run ``run`` = [mode, length,
    ungated mode, ungated length], the samples since each mode's gate was last open
    ``gate_age``, all updated in place) and its
    settings (docs/method.md sections 3-5): the bank settings of the same names
    (:data:`CHAIN_SETTINGS`), then the declaration gate in rad (from the settings'
    ``declare_min_offset_deg`` and ``declare_offset_per_mps``). Built by :meth:`of`, never
    field by field."""

    p: np.ndarray
    hist: np.ndarray
    run: np.ndarray
    gate_age: np.ndarray
    use_alpha_term: bool
    probability_floor: float
    ratio_threshold: float
    confirm_probability: float
    confirm_samples: int
    confirm_samples_per_mps: float
    confirm_decrement: int
    gate_hold_samples: int
    gate_latch_samples: int
    gate_min_rad: float
    gate_per_mps_rad: np.ndarray

    @classmethod
    def of(cls, settings, p: np.ndarray, hist: np.ndarray, run: np.ndarray,
           gate_age: np.ndarray) -> Chain:
        """The chain over these state arrays with the classifier fields of ``settings`` (a
        bank's settings: :class:`fdd_harness.detectors.settings.BankSettings`); ``run`` of 4
        integers and ``gate_age`` of one integer per mode (:func:`gate_ages`; the compiled
        step does not check their bounds)."""
        if run.shape != (4,) or run.dtype != np.int64:
            raise ValueError(f"run of shape {run.shape} and {run.dtype}: expected (4,) int64 "
                             "([mode, length, ungated mode, ungated length])")
        if gate_age.shape != p.shape or gate_age.dtype != np.int64:
            raise ValueError(f"gate_age of shape {gate_age.shape} and {gate_age.dtype}: "
                             f"expected {p.shape} int64 (one per mode)")
        return cls(p, hist, run, gate_age,
                   **{name: getattr(settings, name) for name in CHAIN_SETTINGS},
                   gate_min_rad=math.radians(settings.declare_min_offset_deg),
                   gate_per_mps_rad=np.radians(np.asarray(settings.declare_offset_per_mps,
                                                          dtype=np.float64)))


#: A gate that has never been open is this many samples old.
GATE_NEVER = 2**62


def gate_ages(n_modes: int) -> np.ndarray:
    """The ``gate_age`` state of a chain that has not started: no gate ever open."""
    return np.full(n_modes, GATE_NEVER, dtype=np.int64)


#: The fields of :class:`Chain` read by name from a bank's settings.
CHAIN_SETTINGS = Chain._fields[Chain._fields.index("use_alpha_term"):
                               Chain._fields.index("gate_min_rad")]


class BankOut(NamedTuple):
    """What a bank writes per sample row: each filter's states (K, n, 10), the three
    probability stages (n, K), the declared mode (n), covariance repairs and r' S^-1 r per
    filter (n, K), the fused state (n, 8)."""

    states: np.ndarray
    raw: np.ndarray
    filtered: np.ndarray
    decided: np.ndarray
    declared: np.ndarray
    repairs: np.ndarray
    maha: np.ndarray
    fused: np.ndarray


def filter_name(filter_type: str, mode: str) -> str:
    """A filter's name in outputs: ``ukf0`` (no fault), ``ukf1_aileron``, ``ukf2_elevator``,
    ``ukf3_aileron_elevator`` (``ekf...`` for the EKF)."""
    kind = MODE_KIND[mode]
    return f"{filter_type}{kind}" if kind == 0 else f"{filter_type}{kind}_{mode.replace('+', '_')}"


@numba.njit(cache=True)
def _chol(A, n, L):
    """Lower Cholesky factor of A[:n, :n] into L; False if A is not positive definite."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@numba.njit(cache=True)
def _robust_chol(A, n, L, work):
    """Cholesky with repair (jitter, then eigenvalue clipping); returns repairs (0 or 1),
    or -1 for non-finite input."""
    for i in range(n):
        for j in range(n):
            if not math.isfinite(A[i, j]):
                return -1
    if _chol(A, n, L):
        return 0
    scale = 0.0
    for i in range(n):
        scale += abs(A[i, i])
    scale = max(scale / n, 1e-300)
    for rel in JITTER:
        for i in range(n):
            for j in range(n):
                work[i, j] = A[i, j]
            work[i, i] += rel * scale
        if _chol(work, n, L):
            return 1
    sym = 0.5 * (A[:n, :n] + A[:n, :n].T)
    vals, vecs = np.linalg.eigh(sym)
    floor = max(vals.max(), scale) * 1e-12
    for i in range(n):
        if vals[i] < floor:
            vals[i] = floor
    fixed = (vecs * vals) @ vecs.T
    for i in range(n):
        for j in range(n):
            work[i, j] = 0.5 * (fixed[i, j] + fixed[j, i])
        work[i, i] += floor
    _chol(work, n, L)
    return 1


@numba.njit(cache=True, inline="always")
def filter_scratch():
    """A :class:`Scratch`, allocated once per chunk and shared by the filters."""
    return Scratch(np.empty((2 * NMAX + 1, NMAX)), np.empty((2 * NMAX + 1, NMAX)),
                   np.empty((NMAX, NMAX)), np.empty((NMAX, NMAX)), np.empty(NMAX),
                   np.empty(M), np.empty((M, M)), np.empty(3))


@numba.njit(cache=True, inline="always")
def keep_filter(f, i, n, x, ll, log_prior, use_alpha_term, out, logp):
    """After filter ``f``'s step at row ``i``: its state into ``out.states``, its r' S^-1 r
    and repairs, and ``logp[f] = log prior + log likelihood`` (the paper's ``-J``, plus the
    ``alpha`` term when asked) for the classifier chain."""
    out.maha[i, f] = ll[0]
    out.repairs[i, f] = int(ll[2])
    loglik = -0.5 * ll[0]
    if use_alpha_term:
        loglik += -0.5 * ll[1] - 0.5 * M * math.log(2.0 * math.pi)
    logp[f] = log_prior + loglik
    for j in range(n):
        out.states[f, i, j] = x[f, j]


@numba.njit(cache=True)
def kind_dim(kind):
    """States of a filter of hypothesis ``kind``."""
    if kind == 0:
        return M
    if kind == 3:
        return M + 2
    return M + 1


@numba.njit(cache=True, inline="always")
def _fx(sig, kind, u, other_a, other_e, prm, dt, xdot, out):
    """Model step of one sigma point of hypothesis ``kind``: the surfaces it carries are its
    states (random walks, carried unchanged); the others are ``other_a`` / ``other_e``
    (kind 0: the modelled positions in ``u``, a row of the model inputs:
    :data:`fdd_harness.estimation.inputs.INPUT_COLUMNS`)."""
    if kind == 0:
        step_into(sig, u[I_AILERON], u[I_ELEVATOR], u[I_RUDDER], u[I_THROTTLE], prm, dt, xdot,
                  out, u[I_WIND_U], u[I_WIND_V], u[I_WIND_W])
    elif kind == 1:
        step_into(sig, sig[M], other_e, u[I_RUDDER], u[I_THROTTLE], prm, dt, xdot, out,
                  u[I_WIND_U], u[I_WIND_V], u[I_WIND_W])
        out[M] = sig[M]
    elif kind == 2:
        step_into(sig, other_a, sig[M], u[I_RUDDER], u[I_THROTTLE], prm, dt, xdot, out,
                  u[I_WIND_U], u[I_WIND_V], u[I_WIND_W])
        out[M] = sig[M]
    else:
        step_into(sig, sig[M], sig[M + 1], u[I_RUDDER], u[I_THROTTLE], prm, dt, xdot, out,
                  u[I_WIND_U], u[I_WIND_V], u[I_WIND_W])
        out[M] = sig[M]
        out[M + 1] = sig[M + 1]


@numba.njit(cache=True, inline="always")
def _update(x, P, n, z, R, L, work, xdot, res, S, sig, repairs, loglik_out):
    """Measurement update ``z = x[:M] + v`` of the prior (x, P) of ``n`` states, in place;
    writes (r' S^-1 r, log|S|, repairs) into ``loglik_out``. False on a non-finite S."""
    for i in range(M):
        res[i] = z[i] - x[i]
        for j in range(M):
            S[i, j] = 0.5 * (P[i, j] + P[j, i] + R[i, j] + R[j, i])
    rc = _robust_chol(S, M, L, work)
    if rc < 0:
        return False
    repairs += rc
    # y = Ls^-1 r
    y = xdot  # reuse scratch (length >= M)
    for i in range(M):
        t = res[i]
        for k in range(i):
            t -= L[i, k] * y[k]
        y[i] = t / L[i, i]
    maha = 0.0
    logdet = 0.0
    for i in range(M):
        maha += y[i] * y[i]
        logdet += 2.0 * math.log(L[i, i])
    # K = Pxz S^-1: solve S K' = Pxz' column by column of K' (rows of K)
    K = work  # n x M scratch
    for r in range(n):
        # forward: Ls a = Pxz[r, :]
        for i in range(M):
            t = P[r, i]
            for k in range(i):
                t -= L[i, k] * K[r, k]
            K[r, i] = t / L[i, i]
        # backward: Ls' b = a
        for i in range(M - 1, -1, -1):
            t = K[r, i]
            for k in range(i + 1, M):
                t -= L[k, i] * K[r, k]
            K[r, i] = t / L[i, i]
    for i in range(n):
        acc = 0.0
        for j in range(M):
            acc += K[i, j] * res[j]
        sig[0, i] = acc  # scratch: K r
    # P -= K S K'  (K S = Pxz, so K S K' = K Pxz'); T into sig rows 1..n first, as it
    # reads the prior P
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(M):
                acc += K[i, k] * P[j, k]
            sig[1 + i, j] = acc
    for i in range(n):
        x[i] += sig[0, i]
        for j in range(i, n):
            v = P[i, j] - 0.5 * (sig[1 + i, j] + sig[1 + j, i])
            P[i, j] = v
            P[j, i] = v
    loglik_out[0] = maha
    loglik_out[1] = logdet
    loglik_out[2] = repairs
    return True


@numba.njit(cache=True)
def ukf_step(x, P, n, kind, u, other_a, other_e, z, prm, dt, Q, R, wm0, wc0, wi, c_sqrt, s):
    """Unscented predict with ``u`` a row of the model inputs (the modelled surfaces and
    throttle, the inferred wind, and the extra process-noise variance of the velocities and
    of each rate this step: :data:`fdd_harness.estimation.inputs.INPUT_COLUMNS`), the
    surfaces the hypothesis does not carry at ``other_a`` / ``other_e``, then the update
    with ``z``. Updates x, P in place; leaves the residual in ``s.res``, S in ``s.S`` and
    (maha, log|S|, repairs) in ``s.ll`` (``s`` a :class:`Scratch`). Returns False on a
    non-finite covariance."""
    sig, prop, L, work, xdot = s.sig, s.prop, s.L, s.work, s.xdot
    repairs = 0
    rc = _robust_chol(P, n, L, work)
    if rc < 0:
        return False
    repairs += rc
    # sigma points
    for i in range(n):
        sig[0, i] = x[i]
    for k in range(n):
        for i in range(n):
            d = c_sqrt * L[i, k]
            sig[1 + k, i] = x[i] + d
            sig[1 + n + k, i] = x[i] - d
    num = 2 * n + 1
    for j in range(num):
        _fx(sig[j], kind, u, other_a, other_e, prm, dt, xdot, prop[j])
    # prior mean and covariance
    for i in range(n):
        acc = wm0 * prop[0, i]
        for j in range(1, num):
            acc += wi * prop[j, i]
        x[i] = acc
    for i in range(n):
        for j in range(i, n):
            acc = wc0 * (prop[0, i] - x[i]) * (prop[0, j] - x[j])
            for q in range(1, num):
                acc += wi * (prop[q, i] - x[i]) * (prop[q, j] - x[j])
            acc += 0.5 * (Q[i, j] + Q[j, i])
            if i == j and i < 6:  # adaptive process noise: extra variance this step
                acc += u[I_DQ_VELOCITY] if i < 3 else u[I_DQ_P + i - 3]
            P[i, j] = acc
            P[j, i] = acc
    return _update(x, P, n, z, R, L, work, xdot, s.res, s.S, sig, repairs, s.ll)


#: Relative step of the EKF's central-difference Jacobian (``h_i = EKF_STEP * max(1, |x_i|)``:
#: about the cube root of the machine epsilon, where truncation and rounding errors balance).
EKF_STEP = 6e-6


@numba.njit(cache=True)
def jacobian(x, n, kind, u, other_a, other_e, prm, dt, xdot, out, F, xp, xm, fp, fm):
    """``F = d f / d x`` of hypothesis ``kind``'s model step at ``x`` (n states) by central
    differences, column by column; ``out`` gets ``f(x)``. The model is smooth (linear
    aerodynamics in alpha, beta, rates and surfaces over rigid-body equations), so central
    differences are accurate to about 1e-10 relative."""
    _fx(x, kind, u, other_a, other_e, prm, dt, xdot, out)
    for j in range(n):
        h = EKF_STEP * max(1.0, abs(x[j]))
        for i in range(n):
            xp[i] = x[i]
            xm[i] = x[i]
        xp[j] += h
        xm[j] -= h
        _fx(xp, kind, u, other_a, other_e, prm, dt, xdot, fp)
        _fx(xm, kind, u, other_a, other_e, prm, dt, xdot, fm)
        for i in range(n):
            F[i, j] = (fp[i] - fm[i]) / (2.0 * h)


@numba.njit(cache=True)
def ekf_predict(x, P, n, F, fx, Q, u, T):
    """``x = f(x)``, ``P = F P F' + Q`` (plus the adaptive extra variance of the model
    input row ``u``), symmetric; ``T`` scratch (n, n)."""
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += F[i, k] * P[k, j]
            T[i, j] = acc
    for i in range(n):
        x[i] = fx[i]
        for j in range(i, n):
            acc = 0.0
            for k in range(n):
                acc += T[i, k] * F[j, k]
            acc += 0.5 * (Q[i, j] + Q[j, i])
            if i == j and i < 6:
                acc += u[I_DQ_VELOCITY] if i < 3 else u[I_DQ_P + i - 3]
            P[i, j] = acc
            P[j, i] = acc


@numba.njit(cache=True)
def ekf_step(x, P, n, kind, u, other_a, other_e, z, prm, dt, Q, R, s):
    """Extended Kalman filter step of the same hypothesis model: predict through the model
    with its central-difference Jacobian (:func:`jacobian`), then the same update as the
    UKF's (``s`` a :class:`Scratch`, as :func:`ukf_step`'s)."""
    sig = s.sig
    for i in range(n):
        for j in range(n):
            if not math.isfinite(P[i, j]):
                return False
    F = s.prop[:n]
    fx = sig[0]
    jacobian(x, n, kind, u, other_a, other_e, prm, dt, s.xdot, fx, F, sig[1], sig[2],
             sig[3], sig[4])
    ekf_predict(x, P, n, F, fx, Q, u, s.work)
    return _update(x, P, n, z, R, s.L, s.work, s.xdot, s.res, s.S, sig, 0, s.ll)


@numba.njit(cache=True)
def sigma_weights(dims, sp_alpha, sp_beta, sp_kappa):
    """Van der Merwe sigma-point weights per filter of ``dims`` states: (wm0, wc0, wi,
    sqrt(n + lambda))."""
    k = dims.shape[0]
    wm0 = np.empty(k)
    wc0 = np.empty(k)
    wi = np.empty(k)
    csq = np.empty(k)
    for f in range(k):
        nn = dims[f]
        lam = sp_alpha * sp_alpha * (nn + sp_kappa) - nn
        wm0[f] = lam / (nn + lam)
        wc0[f] = wm0[f] + 1.0 - sp_alpha * sp_alpha + sp_beta
        wi[f] = 0.5 / (nn + lam)
        csq[f] = math.sqrt(nn + lam)
    return wm0, wc0, wi, csq


@numba.njit(cache=True)
def _floor_normalise(p, floor):
    """Renormalise to 1 with no entry below ``floor`` (floored entries stay at it)."""
    k = p.shape[0]
    fixed = np.zeros(k, dtype=np.bool_)
    for _ in range(k):
        free = 0.0
        n_fixed = 0
        for i in range(k):
            if fixed[i]:
                n_fixed += 1
            else:
                free += p[i]
        budget = 1.0 - n_fixed * floor
        changed = False
        for i in range(k):
            if not fixed[i]:
                p[i] = p[i] / free * budget if free > 0 else budget / (k - n_fixed)
                if p[i] < floor:
                    fixed[i] = True
                    changed = True
        if not changed:
            break
    for i in range(k):
        if fixed[i]:
            p[i] = floor


@numba.njit(cache=True)
def chain_start(floor, p, hist, filt0, dec0):
    """Sample 0 of the classifier chain (its probabilities ``p`` and window ``hist``): P = 1
    on no fault, the fault modes at the floor."""
    p[:] = 0.0
    p[0] = 1.0
    _floor_normalise(p, floor)
    hist[:, :] = 0.0
    hist[0] = p
    filt0[:] = p
    dec0[:] = 0.0
    dec0[0] = 1.0


@numba.njit(cache=True)
def offset_gate(kinds, x, u, min_offset, per_mps, gate):
    """``gate[f]`` 1 when fault filter ``f``'s surface estimate departs from the modelled
    position (the model input row ``u``'s aileron and elevator) by at least ``min_offset +
    per_mps[s] * turbulence`` rad (``per_mps`` = [aileron, elevator]; the turbulence
    intensity the air data show, m/s, is ``u``'s; kind 3: either surface), else 0; no fault
    (kind 0) always 1. All 0: every mode passes (the paper's decision)."""
    lim_a = min_offset + per_mps[0] * u[I_TURBULENCE]
    lim_e = min_offset + per_mps[1] * u[I_TURBULENCE]
    for f in range(kinds.shape[0]):
        kind = kinds[f]
        if kind == 0:
            gate[f] = 1.0
            continue
        off_a = abs(x[f, M] - u[I_AILERON]) if kind in (1, 3) else 0.0
        if kind == 2:
            off_e = abs(x[f, M] - u[I_ELEVATOR])
        elif kind == 3:
            off_e = abs(x[f, M + 1] - u[I_ELEVATOR])
        else:
            off_e = 0.0
        ok_a = kind in (1, 3) and (lim_a <= 0.0 or off_a >= lim_a)
        ok_e = kind in (2, 3) and (lim_e <= 0.0 or off_e >= lim_e)
        gate[f] = 1.0 if (ok_a or ok_e) else 0.0


@numba.njit(cache=True)
def chain_step(k, logp, chain, filt_k, dec_k, gate, turbulence_mps):
    """One sample of the classifier chain (a :class:`Chain`) over K modes (docs/method.md
    sections 3-5): ``logp`` (log prior + log likelihood per mode) normalised into
    ``chain.p`` with the floor; the moving average over the ``chain.hist`` window (fewer
    samples at the start) into ``filt_k``; Zhang and Li's ratio decision into ``dec_k``
    (ties go to the lowest index: no fault first), a fault mode only while its ``gate``
    (:func:`offset_gate`) is open or, with ``chain.gate_hold_samples``, once the ungated
    decision (``chain.run[2:4]`` = [mode, length]) has named it that many samples in a row;
    the confirmation run ``chain.run[:2] = [mode, length]``,
    which must last ``chain.confirm_samples`` samples plus
    ``chain.confirm_samples_per_mps`` per m/s of the turbulence intensity ``turbulence_mps``
    (whole samples, rounded down). Returns the declared mode."""
    p, hist, floor = chain.p, chain.hist, chain.probability_floor
    nm = p.shape[0]
    window = hist.shape[0]
    mx = logp[0]
    for f in range(1, nm):
        mx = max(mx, logp[f])
    tot = 0.0
    for f in range(nm):
        p[f] = math.exp(logp[f] - mx)
        tot += p[f]
    for f in range(nm):
        p[f] /= tot
    _floor_normalise(p, floor)
    hist[k % window] = p
    cnt = min(k + 1, window)
    for f in range(nm):
        acc = 0.0
        for j in range(cnt):
            acc += hist[j, f]
        filt_k[f] = acc / cnt
    j = 0
    for f in range(1, nm):
        if filt_k[f] > filt_k[j]:
            j = f
    second = 0.0
    for f in range(nm):
        if f != j and filt_k[f] > second:
            second = filt_k[f]
    ratio = filt_k[j] / second if second > 0 else np.inf
    # a gate, once open, stays open gate_latch_samples more samples (0: this sample's alone)
    age = chain.gate_age
    for f in range(nm):
        if gate[f] > 0.0:
            age[f] = 0
        elif age[f] < GATE_NEVER:
            age[f] += 1
    open_j = age[j] <= chain.gate_latch_samples
    # the gate holds back a new declaration and ends a standing one (a fault filter whose
    # surface is back at its command, as after a fault clears, is not declared); with
    # gate_hold_samples, only until the ungated decision has named the same fault that long
    run = chain.run
    hold = chain.gate_hold_samples
    held = 0  # the fault the ungated decision has named ``hold`` samples in a row
    if hold > 0:
        ungated = j if (j != 0 and ratio >= chain.ratio_threshold
                        and filt_k[j] > chain.confirm_probability) else 0
        held = confirm_step(ungated, run[2:], hold)
    if j != 0 and ratio >= chain.ratio_threshold and (open_j or held == j):
        for f in range(nm):
            dec_k[f] = filt_k[f]
    else:
        dec_k[:] = 0.0
        dec_k[0] = 1.0
    cur = 0
    for f in range(1, nm):
        if dec_k[f] > chain.confirm_probability:
            cur = f
    need = chain.confirm_samples + int(math.floor(chain.confirm_samples_per_mps
                                                  * turbulence_mps))
    return confirm_step(cur, chain.run, need, chain.confirm_decrement)


@numba.njit(cache=True)
def confirm_step(cur, run, confirm_n, decrement=0):
    """Confirmation (the paper's Remark 1): mode ``cur`` (0: none) this sample; ``run =
    [mode, length]`` of the current run, updated. Returns the declared mode: the run's mode
    once it has lasted ``confirm_n`` samples, else 0. A sample of no fault ends the run
    (``decrement`` 0, the paper) or takes ``decrement`` samples off it (a leaky count: the
    run ends at 0, and a declared run stays declared only while at least ``confirm_n``); a
    sample of another fault mode starts a run of its own."""
    if cur != 0 and cur == run[0]:
        run[1] += 1
    elif cur != 0:
        run[0] = cur
        run[1] = 1
    elif decrement > 0 and run[1] > decrement:
        run[1] -= decrement
    else:
        run[0] = 0
        run[1] = 0
    return run[0] if run[1] >= confirm_n else 0
