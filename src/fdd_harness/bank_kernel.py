"""The compiled hot loop: the three-UKF bank, classifier, moving average and decision over a
whole record in one numba call (``cache=True``, so a second process does not compile).

Same algorithm, step for step, as the plain numpy reference in :mod:`fdd_harness.ukf`,
:mod:`fdd_harness.classifier` and :func:`fdd_harness.bank.run_reference`; the tests hold
the two equal. Fixed-size loops, no allocation inside the time loop.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fdd_harness.model import N_STATES, step_into

M = N_STATES  # measured states
NMAX = N_STATES + 1
JITTER = (1e-12, 1e-9, 1e-6)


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


@numba.njit(cache=True)
def _fx(sig, kind, cmd, other, prm, dt, xdot, out):
    """Model step of one sigma point; kind 0: 8 states; 1: + aileron; 2: + elevator.
    ``cmd = [da, de, dr, throttle, wind_u, wind_v, wind_w, extra velocity variance, extra
    rate variance]``."""
    if kind == 0:
        step_into(sig, cmd[0], cmd[1], cmd[2], cmd[3], prm, dt, xdot, out, cmd[4], cmd[5],
                  cmd[6])
    elif kind == 1:
        step_into(sig, sig[M], other, cmd[2], cmd[3], prm, dt, xdot, out, cmd[4], cmd[5],
                  cmd[6])
        out[M] = sig[M]
    else:
        step_into(sig, other, sig[M], cmd[2], cmd[3], prm, dt, xdot, out, cmd[4], cmd[5],
                  cmd[6])
        out[M] = sig[M]


@numba.njit(cache=True)
def ukf_step(x, P, n, kind, cmd, other, z, prm, dt, Q, R, wm0, wc0, wi, c_sqrt,
             sig, prop, L, work, xdot, res, S, loglik_out):
    """Predict with ``cmd = [da, de, dr, throttle, wind_u, wind_v, wind_w, dq_vel, dq_rate]``
    (the last two: extra process-noise variance of the velocities and rates this step; and
    ``other``, the other fault
    filter's surface estimate), then update with ``z``. Updates x, P in place; writes the
    residual into ``res``, S into ``S`` and (maha, log|S|, repairs) into ``loglik_out``.
    Returns False on a non-finite covariance."""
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
    for s in range(num):
        _fx(sig[s], kind, cmd, other, prm, dt, xdot, prop[s])
    # prior mean and covariance
    for i in range(n):
        acc = wm0 * prop[0, i]
        for s in range(1, num):
            acc += wi * prop[s, i]
        x[i] = acc
    for i in range(n):
        for j in range(i, n):
            acc = wc0 * (prop[0, i] - x[i]) * (prop[0, j] - x[j])
            for s in range(1, num):
                acc += wi * (prop[s, i] - x[i]) * (prop[s, j] - x[j])
            acc += 0.5 * (Q[i, j] + Q[j, i])
            if i == j and i < 6:  # adaptive process noise: extra variance this step
                acc += cmd[7] if i < 3 else cmd[8]
            P[i, j] = acc
            P[j, i] = acc
    # update, z = x[:M] + v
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
def actuator_lag(cmd, gain, step, out):
    """Surface positions (n, k) from commands through a first-order lag (``gain`` = 1 -
    exp(-dt / tau)) and a rate limit of ``step`` per sample, from the first command."""
    n, k = cmd.shape
    for j in range(k):
        pos = cmd[0, j]
        out[0, j] = pos
        for i in range(1, n):
            d = gain * (cmd[i, j] - pos)
            if d > step:
                d = step
            elif d < -step:
                d = -step
            pos = pos + d
            out[i, j] = pos


@numba.njit(cache=True)
def bank_weights(sp_alpha, sp_beta, sp_kappa):
    """Van der Merwe sigma-point weights per filter: (wm0, wc0, wi, sqrt(n + lambda))."""
    dims = np.array([M, NMAX, NMAX])
    wm0 = np.empty(3)
    wc0 = np.empty(3)
    wi = np.empty(3)
    csq = np.empty(3)
    for f in range(3):
        nn = dims[f]
        lam = sp_alpha * sp_alpha * (nn + sp_kappa) - nn
        wm0[f] = lam / (nn + lam)
        wc0[f] = wm0[f] + 1.0 - sp_alpha * sp_alpha + sp_beta
        wi[f] = 0.5 / (nn + lam)
        csq[f] = math.sqrt(nn + lam)
    return wm0, wc0, wi, csq


@numba.njit(cache=True)
def bank_start(x0, floor, window, states, raw, filt, dec, p, hist):
    """Sample 0: the initial states, P0 = 1 with the fault modes at the floor."""
    p[0] = 1.0
    p[1] = 0.0
    p[2] = 0.0
    _floor_normalise(p, floor)
    for f in range(3):
        states[f, 0, :] = x0[f]
    raw[0] = p
    hist[:, :] = 0.0
    hist[0] = p
    filt[0] = p
    dec[0, 0] = 1.0
    dec[0, 1] = 0.0
    dec[0, 2] = 0.0


@numba.njit(cache=True)
def bank_chunk(k0, k1, meas, cmd, prm, dt, x, P, p, hist, run, Q, R, wm0, wc0, wi, csq,
               use_alpha_term, floor, ratio_threshold, confirm_p, confirm_n,
               cross_feed_estimates, states, raw, filt, dec, declared, repairs, maha_out):
    """Steps ``k0 <= k < k1`` of the bank, resumable: the filter means ``x`` (3, 9) and
    covariances ``P`` (3, 9, 9), the probabilities ``p`` (3), the moving-average history
    ``hist`` (window, 3) and the confirmation run ``run`` = [mode, length] carry the state
    from one chunk to the next, and the outputs are written in place. Returns 0, or the step
    where a filter failed numerically. Chunks give the same numbers as one call."""
    window = hist.shape[0]
    dims = np.array([M, NMAX, NMAX])
    sig = np.empty((2 * NMAX + 1, NMAX))
    prop = np.empty((2 * NMAX + 1, NMAX))
    L = np.empty((NMAX, NMAX))
    work = np.empty((NMAX, NMAX))
    xdot = np.empty(NMAX)
    res = np.empty(M)
    S = np.empty((M, M))
    ll = np.empty(3)
    logp = np.empty(3)
    run_mode = run[0]
    run_len = run[1]
    log2pi = math.log(2.0 * math.pi)
    for k in range(k0, k1):
        if cross_feed_estimates:
            other_a = x[1, M]  # latest aileron estimate (UKF1)
            other_e = x[2, M]  # latest elevator estimate (UKF2)
        else:
            other_a = cmd[k, 0]
            other_e = cmd[k, 1]
        for f in range(3):
            other = 0.0
            if f == 1:
                other = other_e
            elif f == 2:
                other = other_a
            ok = ukf_step(x[f], P[f], dims[f], f, cmd[k], other, meas[k], prm, dt, Q[f], R,
                          wm0[f], wc0[f], wi[f], csq[f], sig, prop, L, work, xdot, res, S,
                          ll)
            if not ok:
                run[0] = run_mode
                run[1] = run_len
                return k
            maha_out[k, f] = ll[0]
            repairs[k, f] = int(ll[2])
            loglik = -0.5 * ll[0]
            if use_alpha_term:
                loglik += -0.5 * ll[1] - 0.5 * M * log2pi
            logp[f] = math.log(p[f]) + loglik
            for i in range(dims[f]):
                states[f, k, i] = x[f, i]
        # Bayes recursion in the log domain, then the floor
        mx = max(logp[0], max(logp[1], logp[2]))
        tot = 0.0
        for f in range(3):
            p[f] = math.exp(logp[f] - mx)
            tot += p[f]
        for f in range(3):
            p[f] /= tot
        _floor_normalise(p, floor)
        raw[k] = p
        # moving average over the last `window` samples (fewer at the start)
        hist[k % window] = p
        cnt = min(k + 1, window)
        for f in range(3):
            acc = 0.0
            for j in range(cnt):
                acc += hist[j, f]
            filt[k, f] = acc / cnt
        # decision (ties go to the lowest index: no fault first)
        j = 0
        for f in range(1, 3):
            if filt[k, f] > filt[k, j]:
                j = f
        second = 0.0
        for f in range(3):
            if f != j and filt[k, f] > second:
                second = filt[k, f]
        ratio = filt[k, j] / second if second > 0 else np.inf
        if j != 0 and ratio >= ratio_threshold:
            for f in range(3):
                dec[k, f] = filt[k, f]
        else:
            dec[k, 0] = 1.0
            dec[k, 1] = 0.0
            dec[k, 2] = 0.0
        # confirmation: decided probability above confirm_p for confirm_n samples running
        cur = 0
        for f in range(1, 3):
            if dec[k, f] > confirm_p:
                cur = f
        if cur != 0 and cur == run_mode:
            run_len += 1
        elif cur != 0:
            run_mode = cur
            run_len = 1
        else:
            run_mode = 0
            run_len = 0
        declared[k] = run_mode if run_len >= confirm_n else 0
    run[0] = run_mode
    run[1] = run_len
    return 0
