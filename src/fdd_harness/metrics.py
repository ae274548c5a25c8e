"""Scoring one run: detection, isolation, delay, estimate accuracy and false alarms
(the scenario issue's definitions; capacity factor as method.md section 8 explains)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fdd_harness.classifier import MODES
from fdd_harness.faults import CHANNEL

DETECTION_GRACE_S = 2.0  # a window counts until end_s + 2 s


@dataclass(frozen=True)
class Interval:
    mode: str
    start_s: float
    end_s: float


def declaration_intervals(t_s: np.ndarray, declared: np.ndarray) -> list[Interval]:
    """Runs of one declared fault mode, as [first, last] sample times."""
    out = []
    k, n = 0, len(declared)
    while k < n:
        m = int(declared[k])
        j = k
        while j + 1 < n and declared[j + 1] == m:
            j += 1
        if m != 0:
            out.append(Interval(MODES[m], float(t_s[k]), float(t_s[j])))
        k = j + 1
    return out


def score_fault(fault, t_s, declared, estimate_rad, truth_rad,
                intervals: list[Interval] | None = None) -> dict:
    """One fault's row of summary.json. ``estimate_rad``/``truth_rad`` may be None
    (a surface the bank does not monitor). ``intervals``: the run's
    :func:`declaration_intervals`, if already at hand.

    A confirmed declaration is the moment a declaration interval starts (its confirmation).
    Detection: the first confirmation of this fault's surface in [start_s, end_s + 2 s]
    (or, if there is none, of the other surface); a confirmation of the other surface
    anywhere in that window makes ``isolated_as`` that surface. A
    declaration already standing at onset (confirmed before the fault began) is no
    detection of this fault; ``declared_at_onset`` reports it.
    """
    channel = CHANNEL[fault.surface]
    own = MODES.index(channel) if channel in MODES else -1
    lo, hi = fault.start_s, fault.end_s + DETECTION_GRACE_S
    if intervals is None:
        intervals = declaration_intervals(t_s, declared)
    starts = [iv for iv in intervals if lo <= iv.start_s <= hi]
    own_starts = [iv for iv in starts if MODES.index(iv.mode) == own]
    other = [iv for iv in starts if MODES.index(iv.mode) != own]
    detected = bool(starts)
    isolated = (other[0].mode if other else channel) if detected else None
    first = own_starts[0] if own_starts else (other[0] if other else None)
    t_det = None if first is None else first.start_s
    k0 = int(np.searchsorted(t_s, fault.start_s))
    at_onset = MODES[int(declared[min(k0, len(declared) - 1)])]
    row = {"surface": fault.surface, "kind": fault.kind, "start_s": float(fault.start_s),
           "end_s": float(fault.end_s), "detected": detected, "isolated_as": isolated,
           "detection_time_s": None if t_det is None else round(t_det, 4),
           "delay_s": None if t_det is None else round(t_det - fault.start_s, 4),
           "declared_at_onset": at_onset,
           "estimate_rms_deg": None, "capacity_db": None}
    if estimate_rad is not None:
        w = (t_s >= fault.start_s) & (t_s <= fault.end_s)
        err = estimate_rad[w] - truth_rad[w]
        if len(err) and np.all(np.isfinite(err)):
            rms = float(np.sqrt(np.mean(err**2)))
            peak = float(np.max(np.abs(estimate_rad[w])))
            row["estimate_rms_deg"] = round(math.degrees(rms), 5)
            row["capacity_db"] = (round(20 * math.log10(rms / peak), 3)
                                  if rms > 0 and peak > 0 else None)
    return row


def false_alarms(intervals: list[Interval], faults, skip_initial_s: float) -> list[dict]:
    """Declarations that overlap no true fault window of their own surface (widened by
    2 s at the end); what lies in the first ``skip_initial_s`` does not count."""
    out = []
    for iv in intervals:
        if iv.end_s < skip_initial_s:
            continue
        start = max(iv.start_s, skip_initial_s)
        own = [f for f in faults if CHANNEL[f.surface] == iv.mode]
        if any(start <= f.end_s + DETECTION_GRACE_S and iv.end_s >= f.start_s for f in own):
            continue
        out.append({"surface": iv.mode, "start_s": round(start, 4), "end_s": round(iv.end_s, 4)})
    return out
