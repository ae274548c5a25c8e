"""Recursive Bayesian classifier, moving-average filter and decision with confirmation
(docs/method.md sections 3-5), in plain numpy: the reference path and the readable statement.

Modes in code order (:data:`fdd_harness.vocabulary.BANK_MODES`): 0 no fault (m0), 1 aileron
fault (ma), 2 elevator fault (me), optionally 3 both.
"""

from __future__ import annotations

import numpy as np


def floor_normalise(p: np.ndarray, floor: float) -> np.ndarray:
    """Normalise to 1 with no entry below ``floor``: entries that would fall below it are
    held at it and the rest share what is left."""
    p = np.asarray(p, dtype=float).copy()
    k = len(p)
    if not 0 <= floor * k < 1:
        raise ValueError(f"floor {floor} with {k} modes: expected 0 <= floor < 1/{k}")
    fixed = np.zeros(k, dtype=bool)
    for _ in range(k):
        budget = 1.0 - fixed.sum() * floor
        free = p[~fixed].sum()
        p[~fixed] = p[~fixed] / free * budget if free > 0 else budget / (~fixed).sum()
        low = (~fixed) & (p < floor)
        if not low.any():
            break
        fixed |= low
    p[fixed] = floor
    return p


def initial_probabilities(floor: float, k: int = 3) -> np.ndarray:
    """P0 = 1, the fault modes at the floor (docs/method.md section 3)."""
    return floor_normalise(np.eye(k)[0], floor)


def log_likelihood(maha_sq: np.ndarray, log_det_S: np.ndarray, m: int,
                   use_alpha_term: bool) -> np.ndarray:
    """``log L_i = log alpha_i - J_i``; the paper drops ``alpha_i`` (use_alpha_term False)."""
    ll = -0.5 * np.asarray(maha_sq, dtype=float)
    if use_alpha_term:
        ll = ll - 0.5 * np.asarray(log_det_S) - 0.5 * m * np.log(2.0 * np.pi)
    return ll


def bayes_step(p_prev: np.ndarray, loglik: np.ndarray, floor: float) -> np.ndarray:
    """``P_i(k) = L_i P_i(k-1) / sum_j L_j P_j(k-1)`` in the log domain, then the floor."""
    with np.errstate(divide="ignore"):  # a zero probability (no floor) is log 0 = -inf
        logp = np.log(p_prev) + loglik
    logp -= logp.max()  # log-sum-exp: no underflow
    p = np.exp(logp)
    return floor_normalise(p / p.sum(), floor)


def moving_average(raw: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` rows; the first ``window - 1`` rows average what there is."""
    if window < 1:
        raise ValueError(f"window = {window}: expected >= 1")
    c = np.cumsum(np.vstack([np.zeros((1, raw.shape[1])), raw]), axis=0)
    k = np.arange(1, len(raw) + 1)
    lo = np.maximum(k - window, 0)
    return (c[k] - c[lo]) / (k - lo)[:, None]


def decide(filtered: np.ndarray, ratio_threshold: float,
           gate: np.ndarray | None = None) -> np.ndarray:
    """Zhang and Li (1998): accept fault j when ``P_j / max_{i != j} P_i >= PT`` (and, with
    ``gate`` (n, K) given, where mode j's gate is open: docs/estimator.md).

    Returns the decided probabilities: the filtered ones where a fault hypothesis is
    accepted, else all mass on no fault. Ties for the largest go to the lowest index.
    """
    j = np.argmax(filtered, axis=1)  # argmax picks the first of ties
    top = filtered[np.arange(len(filtered)), j]
    others = filtered.copy()
    others[np.arange(len(filtered)), j] = -np.inf
    second = others.max(axis=1)
    with np.errstate(divide="ignore"):
        ratio = np.where(second > 0, top / np.where(second > 0, second, 1.0), np.inf)
    accept = (j != 0) & (ratio >= ratio_threshold)
    if gate is not None:
        accept &= gate[np.arange(len(filtered)), j]
    out = np.zeros_like(filtered)
    out[:, 0] = 1.0
    out[accept] = filtered[accept]
    return out


def latched(gate: np.ndarray, samples: int) -> np.ndarray:
    """(n, K): where each mode's ``gate`` (n, K) was open at this step or at one of the
    ``samples`` steps before it (a gate, once open, stays open that many steps more; 0: the
    gate itself)."""
    gate = np.asarray(gate, dtype=bool)
    if samples <= 0:
        return gate.copy()
    c = np.cumsum(np.vstack([np.zeros((1, gate.shape[1]), dtype=np.int64), gate]), axis=0)
    k = np.arange(1, len(gate) + 1)
    lo = np.maximum(k - 1 - samples, 0)
    return (c[k] - c[lo]) > 0


def held_open(filtered: np.ndarray, ratio_threshold: float, probability: float,
              hold: int) -> np.ndarray:
    """(n, K): where the ungated ratio decision (above ``probability``) has named the same
    fault for at least ``hold`` steps in a row (the gate no longer holds it back); all False
    with ``hold`` 0."""
    out = np.zeros(filtered.shape, dtype=bool)
    if hold <= 0:
        return out
    # the ungated decision's own confirmation over hold steps (only the top mode can pass
    # a probability above 1/2)
    held = confirm(decide(filtered, ratio_threshold), probability, hold)
    k = np.flatnonzero(held)
    out[k, held[k]] = True
    return out


def confirm(decided: np.ndarray, probability: float, samples, decrement: int = 0
            ) -> np.ndarray:
    """Declared mode per step: fault j once its decided probability has exceeded
    ``probability`` for ``samples`` consecutive steps (paper's Remark 1), else 0.
    ``samples``: one number, or one per step (the run needed at that step). ``decrement``
    > 0: a step of no fault takes that many steps off the run instead of ending it (a leaky
    count, ending at 0); a step of another fault starts its own run."""
    declared = np.zeros(len(decided), dtype=np.int64)
    need = np.broadcast_to(np.asarray(samples, dtype=np.int64), (len(decided),))
    mode, run = 0, 0
    for k, row in enumerate(decided):
        above = [f for f in range(1, decided.shape[1]) if row[f] > probability]
        cur = above[-1] if above else 0
        if cur != 0 and cur == mode:
            run += 1
        elif cur != 0:
            mode, run = cur, 1
        elif decrement > 0 and run > decrement:
            run -= decrement
        else:
            mode, run = 0, 0
        declared[k] = mode if run >= need[k] else 0
    return declared
