"""The referee: every rate, delay and false alarm, for runs and sweeps, from one contract.

Any detector's output is scored here from two things only: the sample times and the declared
mode at each sample (a mode names the surfaces it blames, joined by ``+``: ``none``,
``aileron``, ``elevator``, ``aileron+elevator``), against the true fault windows.

Time convention: the mode declared at sample ``k`` holds over ``[t_k, t_{k+1})``. A span of
samples ``k0..k1`` is reported as ``[t_k0, t_{k1+1})`` (a span still standing at the end of the
run ends at the run's last sample time). Durations are sums of those intervals, so
false-alarm time + supported declared time + undeclared time = flown time, exactly. The last
sample holds for no time, so a span made of it alone is no span. Sample times and window
edges are compared as they are reported, rounded to 1 us, so a declaration reported at
70.85 s begins inside a window that ends at 70.85 s.

The rules (the scoreboard issue):

- A fault on ``aileron``, ``left_aileron`` or ``right_aileron`` belongs to mode ``aileron``;
  ``elevator`` to ``elevator``; ``rudder`` to no mode (not detectable by this bank).
- A declared mode is *supported* at ``t`` when every surface it names has a fault with
  ``start_s <= t < end_s + clear_grace_s`` (active, or ended less than the grace ago).
- False alarms: the maximal spans after ``skip_initial_s`` in which the declared mode is not
  ``none`` and not supported; a change of declared mode starts a new span.
- Per fault (only if the run reached its start): the first declaration that *begins* in
  ``[start_s, end_s + clear_grace_s]`` gives ``isolated_as`` and ``delay_s``; ``detected`` when
  a declaration naming the fault's surface begins there (``detection_delay_s`` to the first);
  ``overisolated`` when that first declaration also names a surface not faulty then;
  ``declared_at_onset`` is a declaration begun before ``start_s`` and standing at it (it never
  detects the fault); ``time_to_clear_s`` from ``end_s`` until no declaration naming the
  surface stands; ``coverage`` the share of the window in which one stands.
- Per window in which both surfaces are faulty at once (:func:`overlap_windows`): ``isolated``
  when a declaration of ``aileron+elevator`` begins in ``[start_s, end_s + clear_grace_s]``,
  ``delay_s`` from the window's start (the later onset), ``coverage`` as for a fault. Outside
  such a window a declaration of ``aileron+elevator`` is unsupported: a false alarm.

Every rate carries its 95 % interval beside it, computed here and nowhere else: Wilson for
shares, exact Poisson for counts per hour, a seeded bootstrap for delay percentiles (the
section "intervals" below; docs/scoring.md, "Intervals").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, fields
from typing import Any

import numpy as np

from fdd_harness.vocabulary import (
    BANK_SURFACES,
    BOTH_SURFACES,
    MODE_SURFACES,
    SURFACE_MODE,
    UNKNOWN,
    mode_surfaces,
)

DEFAULT_CLEAR_GRACE_S = 2.0
MISSED = "missed"
STANDING = "standing at onset"
_NDIGITS = 6  # times in outputs: sample times are k * dt, rounded to a microsecond


@dataclass(frozen=True)
class Span:
    """Samples ``k0..k1`` (inclusive) with one mode, over ``[start_s, end_s)``."""

    mode: str
    start_s: float
    end_s: float
    k0: int
    k1: int

    def as_dict(self) -> dict[str, Any]:
        return {"mode": self.mode, "start_s": _r(self.start_s), "end_s": _r(self.end_s)}


def _r(x: float | None) -> float | None:
    return None if x is None else round(float(x), _NDIGITS)


def _edge(x: float) -> float:
    """A window edge, rounded as sample times are (22.95 + 0.31 is 23.26 here)."""
    return round(float(x), _NDIGITS)


# -- intervals ---------------------------------------------------------------------------------
#
# Every rate the referee gives carries a 95 % interval beside it, under the rate's key with
# ``_ci95`` appended (``detection_rate`` -> ``detection_rate_ci95``; in a delay's statistics
# ``p50`` -> ``p50_ci95``): an :class:`Interval` as :meth:`Interval.as_dict`, or None where
# there is nothing to bound (no trial, no flown time, fewer than two delays). docs/scoring.md,
# "Intervals".

CONFIDENCE = 0.95
CI_SUFFIX = "_ci95"
#: The delay percentiles' bootstrap: its generator's seed and the number of resamples (both
#: recorded in each interval), so an interval is reproduced exactly from the same delays.
BOOTSTRAP_SEED = 20261219
BOOTSTRAP_RESAMPLES = 2000
WILSON, EXACT_POISSON, BOOTSTRAP = "wilson", "exact_poisson", "bootstrap_percentile"


@dataclass(frozen=True)
class Interval:
    """A two-sided interval ``[low, high]`` at ``confidence``, found by ``method``
    (``wilson``, ``exact_poisson`` or ``bootstrap_percentile``, the last with its ``seed``
    and number of ``resamples``), in the unit of the figure it qualifies."""

    low: float
    high: float
    method: str
    confidence: float = CONFIDENCE
    seed: int | None = None
    resamples: int | None = None

    def as_dict(self) -> dict[str, Any]:
        """The one serialisation (``summary.json``); :meth:`from_dict` reads it back."""
        out: dict[str, Any] = {"low": _r(self.low), "high": _r(self.high),
                               "method": self.method, "confidence": self.confidence}
        if self.seed is not None:
            out.update(seed=self.seed, resamples=self.resamples)
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> Interval | None:
        """An interval read back from :meth:`as_dict` (None stays None)."""
        if d is None:
            return None
        return cls(float(d["low"]), float(d["high"]), str(d["method"]),
                   float(d.get("confidence", CONFIDENCE)), d.get("seed"), d.get("resamples"))

    def text(self, scale: float = 1.0, fmt: str = "{:.2f}", unit: str = "") -> str:
        """``95 % CI 61-100 %`` (``low`` and ``high`` times ``scale``, each by ``fmt``)."""
        return (f"{100 * self.confidence:g} % CI {fmt.format(self.low * scale)}-"
                f"{fmt.format(self.high * scale)}{unit}")


def _ci(iv: Interval | None) -> dict[str, Any] | None:
    return None if iv is None else iv.as_dict()


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> Interval | None:
    """The Wilson score interval of the proportion ``k / n`` (None when ``n`` is 0):
    :func:`scipy.stats.binomtest`'s ``proportion_ci(method="wilson")``."""
    if not 0 <= k <= n:
        raise ValueError(f"k {k}, n {n}: expected 0 <= k <= n")
    if n == 0:
        return None
    # scipy.stats is loaded here, late, on purpose: it costs about 0.9 s at import, and a
    # plain run never needs it (only sweeps, searches and the ALFA benchmark give proportions)
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return Interval(float(ci.low), float(ci.high), WILSON, confidence)


def _poisson_mean_where(k: int, tail: float) -> float:
    """The Poisson mean at which ``P(X <= k)`` equals ``tail`` (it falls as the mean grows),
    by bisection to 1e-13 relative, the sum taken in the log domain."""
    i = np.arange(k + 1)
    log_fact = np.concatenate([[0.0], np.cumsum(np.log(np.arange(1, k + 1)))])

    def cdf(mean: float) -> float:
        t = i * math.log(mean) - mean - log_fact
        top = float(t.max())
        return math.exp(top + math.log(float(np.sum(np.exp(t - top)))))

    spread = 10.0 * math.sqrt(k + 1.0) + 20.0
    lo, hi = max(0.0, k - spread), k + spread
    if lo > 0.0 and cdf(lo) <= tail:
        lo = 0.0
    while hi - lo > 1e-13 * hi:
        mid = 0.5 * (lo + hi)
        if mid <= 0.0 or cdf(mid) > tail:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def poisson_rate_interval(count: int, exposure: float, confidence: float = CONFIDENCE
                          ) -> Interval | None:
    """The exact (Garwood) interval of the rate of ``count`` events in ``exposure`` (hours
    flown, say: then per hour); None without exposure. Its bounds are
    ``chi2.ppf(a/2, 2 count) / 2`` (0 for no event) and ``chi2.ppf(1 - a/2, 2 count + 2) /
    2`` over ``exposure`` (``a = 1 - confidence``), found here as the Poisson means whose
    tails are ``a/2`` (the same numbers to 1e-12; the tests check them against
    :data:`scipy.stats.chi2`), because every run scores its false alarms and a plain run
    does not load scipy.stats."""
    if count < 0 or not math.isfinite(exposure) or exposure < 0:
        raise ValueError(f"count {count}, exposure {exposure}: expected count >= 0 and a "
                         "finite exposure >= 0")
    if exposure == 0:
        return None
    a = 1.0 - confidence
    k = int(count)
    low = 0.0 if k == 0 else _poisson_mean_where(k - 1, 1.0 - a / 2)
    high = _poisson_mean_where(k, a / 2)
    return Interval(low / exposure, high / exposure, EXACT_POISSON, confidence)


def bootstrap_percentile_interval(x: Sequence[float], q: float, *, seed: int = BOOTSTRAP_SEED,
                                  resamples: int = BOOTSTRAP_RESAMPLES,
                                  confidence: float = CONFIDENCE) -> Interval | None:
    """The percentile-bootstrap interval of the ``q``-th percentile (``np.percentile``, as
    the statistics give it) of ``x``: ``resamples`` resamples with replacement drawn by
    ``numpy.random.default_rng(seed)``; None for fewer than two values. (The method of
    :func:`scipy.stats.bootstrap` with ``method="percentile"``, written out so the seed is
    given the same way on every scipy this project supports.) A high percentile of few values
    cannot exceed their largest: with few delays the interval of a p95 is too narrow."""
    a = np.asarray(x, dtype=float)
    if len(a) < 2:
        return None
    rng = np.random.default_rng(seed)
    chunk = max(1, min(resamples, 2_000_000 // len(a)))  # bounded memory for long sweeps
    stats = []
    for start in range(0, resamples, chunk):
        idx = rng.integers(0, len(a), size=(min(chunk, resamples - start), len(a)))
        stats.append(np.percentile(a[idx], q, axis=1))
    tail = 100.0 * (1.0 - confidence) / 2
    low, high = np.percentile(np.concatenate(stats), [tail, 100.0 - tail])
    return Interval(float(low), float(high), BOOTSTRAP, confidence, seed, resamples)


# -- typed results -----------------------------------------------------------------------------
#
# What the referee gives per run, as typed records. ``as_dict`` is the one serialisation (the
# fields of ``summary.json``, in file order); every reader of a written score reads it back
# with ``from_dict`` (a key it does not know is left to the caller: a run's record holds more
# than its scores).


def _in_order(obj: Any, names: Sequence[str]) -> dict[str, Any]:
    return {n: getattr(obj, n) for n in names}


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: What a written field may hold, by its annotation (a record's field read back is checked).
_KINDS: dict[str, tuple[Any, str]] = {
    "str": (lambda v: isinstance(v, str), "a string"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "float": (_number, "a number"),
    "int": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "Mapping[str, Any]": (lambda v: isinstance(v, Mapping), "a mapping"),
}


def _known(cls: type, d: Mapping[str, Any], where: str = "",
           required_when_reached: Sequence[str] = ()) -> dict[str, Any]:
    """The fields of ``cls`` that ``d`` holds, each checked against its annotation; a
    ValueError naming where (``where``), the field, its value and what it should be, for a
    field of the wrong kind or one it must hold and does not (a record cut or edited by
    hand). ``required_when_reached``: held too when ``d["reached"]`` is true."""
    at = f"{where}: " if where else ""
    if not isinstance(d, Mapping):
        raise ValueError(f"{at}{type(d).__name__}; expected a mapping of {cls.__name__} "
                         "fields")
    need = [f.name for f in fields(cls) if f.default is MISSING]
    if d.get("reached") is True:
        need += list(required_when_reached)
    missing = [n for n in need if n not in d]
    if missing:
        raise ValueError(f"{at}no {', '.join(missing)}; expected every field of a "
                         f"{cls.__name__}{' the run reached' if d.get('reached') else ''}")
    out = {}
    for f in fields(cls):
        if f.name not in d:
            continue
        v = d[f.name]
        kind = str(f.type)
        optional = kind.endswith(" | None")
        check = _KINDS.get(kind.removesuffix(" | None"))
        if check is not None and not (v is None and optional) and not check[0](v):
            raise ValueError(f"{at}{f.name}: {v!r:.60}; expected {check[1]}"
                             + (" or null" if optional else ""))
        out[f.name] = v
    return out


@dataclass(frozen=True)
class FaultScore:
    """One fault's scores (module docstring, "Per fault"). A fault the run never reached
    carries its first seven fields only (``reached`` false, nothing scored)."""

    surface: str
    kind: str
    start_s: float
    end_s: float
    detectable: bool
    reached: bool
    ended_in_run: bool | None = None
    first_declaration: Mapping[str, Any] | None = None
    isolated_as: str | None = None
    delay_s: float | None = None
    misisolated: bool | None = None
    overisolated: bool | None = None
    isolated: bool | None = None
    detected: bool | None = None
    detection_delay_s: float | None = None
    declared_at_onset: str | None = None
    time_to_clear_s: float | None = None
    coverage: float | None = None
    estimate_rms_deg: float | None = None
    capacity_db: float | None = None

    #: the fields of a fault the run never reached
    HEAD = ("surface", "kind", "start_s", "end_s", "detectable", "reached", "ended_in_run")

    @property
    def scored(self) -> bool:
        """Reached, and on a surface its detector can name: what the rates count."""
        return bool(self.reached and self.detectable)

    @property
    def begun(self) -> bool:
        """A declaration (of any mode) began in its window."""
        return self.first_declaration is not None

    def as_dict(self) -> dict[str, Any]:
        if not self.reached:
            return _in_order(self, self.HEAD)
        out = _in_order(self, [f.name for f in fields(self)])
        if self.first_declaration is not None:
            out["first_declaration"] = dict(self.first_declaration)
        return out

    #: what a fault the run reached always holds (older records may lack the others)
    SCORED_FIELDS = ("first_declaration", "isolated_as", "delay_s", "misisolated", "detected",
                     "detection_delay_s", "declared_at_onset", "time_to_clear_s", "coverage")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "") -> FaultScore:
        """A fault's scores read back (``where``: what a ValueError names, e.g.
        ``runs.jsonl: run 3, detector mmae_ukf, faults[0]``)."""
        k = _known(cls, d, where, cls.SCORED_FIELDS)
        at = f"{where}: " if where else ""
        if k["surface"] not in SURFACE_MODE:
            raise ValueError(f"{at}surface: {k['surface']!r:.60}; expected one of "
                             f"{sorted(SURFACE_MODE)}")
        if k.get("detected") and k.get("detection_delay_s") is None:
            raise ValueError(f"{at}detection_delay_s: None; expected a number (the fault is "
                             "detected)")
        first = k.get("first_declaration")
        if first is not None:
            _known(Declared, first, f"{where}, first_declaration" if where
                   else "first_declaration")
        return cls(**k)


@dataclass(frozen=True)
class OverlapScore:
    """A window in which both surfaces are faulty (:func:`score_overlap`). One the run never
    reached carries its first three fields only."""

    start_s: float
    end_s: float
    reached: bool
    isolated: bool | None = None
    delay_s: float | None = None
    declared_at_onset: str | None = None
    coverage: float | None = None

    HEAD = ("start_s", "end_s", "reached")

    def as_dict(self) -> dict[str, Any]:
        return _in_order(self, self.HEAD if not self.reached else [f.name for f in fields(self)])

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "") -> OverlapScore:
        return cls(**_known(cls, d, where, ("isolated", "delay_s", "coverage")))


@dataclass(frozen=True)
class RunScore:
    """One run's scores (:func:`score_run`): the per-run fields of ``summary.json``.
    ``false_alarms`` and ``declarations`` are spans as :meth:`Span.as_dict` writes them."""

    faults: tuple[FaultScore, ...]
    overlaps: tuple[OverlapScore, ...]
    false_alarms: tuple[Mapping[str, Any], ...]
    false_alarm_count: int
    false_alarm_time_s: float
    supported_time_s: float
    undeclared_time_s: float
    flown_s: float
    false_alarms_per_hour: float | None
    false_alarms_per_hour_ci95: Interval | None
    healthy_s: float
    healthy_false_alarm_count: int
    agreement: float | None
    declarations: tuple[Mapping[str, Any], ...]

    def as_dict(self) -> dict[str, Any]:
        out = _in_order(self, [f.name for f in fields(self)])
        out["faults"] = [f.as_dict() for f in self.faults]
        out["overlaps"] = [o.as_dict() for o in self.overlaps]
        out["false_alarms"] = [dict(s) for s in self.false_alarms]
        out["false_alarms_per_hour_ci95"] = _ci(self.false_alarms_per_hour_ci95)
        out["declarations"] = [dict(s) for s in self.declarations]
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "") -> RunScore:
        """A run's scores read back from its summary or its record (other keys ignored)."""
        k = _known(cls, d, where)
        k["faults"] = tuple(fault_scores(d, where))
        k["overlaps"] = tuple(overlap_scores(d, where))
        k["false_alarms"] = tuple(d["false_alarms"])
        k["false_alarms_per_hour_ci95"] = Interval.from_dict(d["false_alarms_per_hour_ci95"])
        k["declarations"] = tuple(d["declarations"])
        return cls(**k)


def _rows(run: Mapping[str, Any], key: str, cls: type, where: str) -> list:
    """The records of ``cls`` under ``run[key]``, read back (none where the key is absent or
    null); ``where`` and ``key[j]`` name a bad one."""
    rows = run.get(key)
    if rows is None:
        return []
    if not isinstance(rows, list):
        raise ValueError(f"{where}: {key}: {type(rows).__name__}; expected a list" if where
                         else f"{key}: {type(rows).__name__}; expected a list")
    sep = ", " if where else ""
    return [cls.from_dict(r, f"{where}{sep}{key}[{j}]") for j, r in enumerate(rows)]


def fault_scores(run: Mapping[str, Any], where: str = "") -> list[FaultScore]:
    """A run's (or a run record's, or a detector entry's) faults, read back: none where it
    holds none (a detector that failed to start, a replay without the truth); ``where``
    prefixes what a ValueError says (``faults[j]`` follows it)."""
    return _rows(run, "faults", FaultScore, where)


def overlap_scores(run: Mapping[str, Any], where: str = "") -> list[OverlapScore]:
    """A run's windows with both surfaces faulty, read back (none in an older record)."""
    return _rows(run, "overlaps", OverlapScore, where)


@dataclass(frozen=True)
class Declared:
    """A declaration as a score names it (``first_declaration``): its mode and start; the
    fields a written one must hold (a run's also writes its end)."""

    mode: str
    start_s: float


class _Timeline:
    """Sample times with their interval ends and weights."""

    def __init__(self, t_s: np.ndarray) -> None:
        t = np.asarray(t_s, dtype=float)
        if t.ndim != 1 or len(t) == 0:
            raise ValueError(f"t_s: expected a non-empty 1-D array, got shape {t.shape}")
        t = np.round(t, _NDIGITS)
        if len(t) > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("t_s: expected strictly increasing sample times (1 us apart at "
                             "least)")
        self.t = t
        self.t_next = np.r_[t[1:], t[-1]]  # the last sample holds for no time
        self.end_s = float(t[-1])

    def weights(self, lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
        """Each sample's time inside ``[lo, hi)``."""
        return np.clip(np.minimum(self.t_next, hi) - np.maximum(self.t, lo), 0.0, None)


def _as_modes(declared: Sequence[str] | np.ndarray, n: int) -> np.ndarray:
    d = np.asarray(declared, dtype=object)
    if d.shape != (n,):
        raise ValueError(f"declared: expected {n} modes (one per sample), got shape {d.shape}")
    for m in set(d.tolist()):
        mode_surfaces(str(m))  # raises on an unknown mode
    return d.astype(str).astype(object)


def declaration_spans(t_s: np.ndarray, declared: Sequence[str] | np.ndarray) -> list[Span]:
    """The runs of one declared mode other than ``none``."""
    tl = _Timeline(t_s)
    d = _as_modes(declared, len(tl.t))
    return _spans(tl, d, np.ones(len(d), dtype=bool))


def _spans(tl: _Timeline, d: np.ndarray, keep: np.ndarray) -> list[Span]:
    """Maximal runs of samples where ``keep`` holds and the mode is constant and not none."""
    on = keep & (d != "none")
    out = []
    n = len(d)
    k = 0
    while k < n:
        if not on[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and on[j + 1] and d[j + 1] == d[k]:
            j += 1
        if tl.t_next[j] > tl.t[k]:  # the last sample alone holds for no time
            out.append(Span(str(d[k]), float(tl.t[k]), float(tl.t_next[j]), k, j))
        k = j + 1
    return out


def _surface_windows(faults: Sequence[Any], grace_s: float) -> dict[str, list[tuple]]:
    """Per mode surface: the (start_s, end_s + grace) windows of its faults."""
    out: dict[str, list[tuple]] = {s: [] for s in MODE_SURFACES}
    for f in faults:
        out[SURFACE_MODE[f.surface]].append((_edge(f.start_s), _edge(float(f.end_s) + grace_s)))
    return out


def _in_windows(t: np.ndarray, windows: list[tuple]) -> np.ndarray:
    inside = np.zeros(len(t), dtype=bool)
    for a, b in windows:
        inside |= (t >= a) & (t < b)
    return inside


def true_modes(t_s: np.ndarray, faults: Sequence[Any],
               surfaces: Sequence[str] = BANK_SURFACES) -> np.ndarray:
    """The true mode at each sample as a detector of ``surfaces`` sees it: those of its
    surfaces with a fault active there (``start_s <= t < end_s``); a fault on another
    surface (a rudder fault, for the paper's bank) is ``none``."""
    t = np.round(np.asarray(t_s, dtype=float), _NDIGITS)
    active = {s: _in_windows(t, w) for s, w in _surface_windows(faults, 0.0).items()}
    names = np.empty(len(t), dtype=object)
    names[:] = "none"
    for s in (x for x in MODE_SURFACES if x in surfaces):  # "aileron", "aileron+elevator"...
        on = active[s]
        names[on] = np.where(names[on] == "none", s, names[on] + "+" + s)
    return names


def supported(t_s: np.ndarray, declared: np.ndarray, faults: Sequence[Any],
              clear_grace_s: float) -> np.ndarray:
    """Whether the declared mode at each sample is supported (module docstring)."""
    t = np.round(np.asarray(t_s, dtype=float), _NDIGITS)
    d = np.asarray(declared, dtype=object)
    ok = {s: _in_windows(t, w) for s, w in _surface_windows(faults, clear_grace_s).items()}
    out = d != "none"
    for mode in set(d.tolist()) - {"none"}:
        at = d == mode
        if mode == UNKNOWN:  # a fault without naming it: supported while any fault is
            out &= ~at | np.logical_or.reduce(list(ok.values()))
            continue
        for s in mode_surfaces(mode):
            out &= ~at | ok[s]
    return out


def fault_windows(t_s: np.ndarray, faults: Sequence[Any], clear_grace_s: float) -> np.ndarray:
    """Samples inside some fault's window ``[start_s, end_s + clear_grace_s)``, whatever
    its surface: the rest is healthy flight."""
    t = np.round(np.asarray(t_s, dtype=float), _NDIGITS)
    inside = np.zeros(len(t), dtype=bool)
    for w in _surface_windows(faults, clear_grace_s).values():
        inside |= _in_windows(t, w)
    return inside


def _names(mode: str, surface: str) -> bool:
    """Whether a declaration of ``mode`` detects a fault of ``surface`` (``unknown`` detects
    any fault, naming none)."""
    return mode == UNKNOWN or surface in mode_surfaces(mode)


def _naming(d: np.ndarray, surface: str) -> np.ndarray:
    """Samples whose declared mode names ``surface`` (or ``unknown``)."""
    out = np.zeros(len(d), dtype=bool)
    for m in set(d.tolist()) - {"none"}:
        if _names(m, surface):
            out |= d == m
    return out


def score_fault(fault: Any, tl: _Timeline, d: np.ndarray, spans: list[Span], *,
                clear_grace_s: float, estimate_rad: np.ndarray | None = None,
                truth_rad: np.ndarray | None = None, sup: np.ndarray | None = None,
                surfaces: Sequence[str] = BANK_SURFACES) -> FaultScore:
    """One fault's scores (module docstring); ``estimate_rad``/``truth_rad``: the monitored
    surface's estimate and true effective position, for the RMS and capacity factor;
    ``surfaces``: what the detector can name (a fault elsewhere is not detectable by it)."""
    a, b = _edge(fault.start_s), _edge(fault.end_s)
    mode = SURFACE_MODE[fault.surface]
    if mode not in surfaces:
        mode = None
    row: dict[str, Any] = {"surface": fault.surface, "kind": fault.kind, "start_s": _r(a),
                           "end_s": _r(b), "detectable": mode is not None,
                           "reached": tl.end_s >= a, "ended_in_run": tl.end_s >= b}
    if not row["reached"]:
        return FaultScore(**row)
    hi = _edge(b + clear_grace_s)
    begun = [sp for sp in spans if a <= sp.start_s <= hi]
    names = [sp for sp in begun if mode is not None and _names(sp.mode, mode)]
    first = begun[0] if begun else None
    k_a = int(np.searchsorted(tl.t, a, side="right")) - 1  # the sample holding at start_s
    standing = "none"
    if k_a >= 0:
        for sp in spans:
            if sp.k0 <= k_a <= sp.k1 and sp.start_s < a:
                standing = sp.mode
    row.update({
        "first_declaration": first.as_dict() if first else None,
        "isolated_as": first.mode if first and mode is not None else None,
        "delay_s": _r(first.start_s - a) if first and mode is not None else None,
        "misisolated": (first is not None and not _names(first.mode, mode))
        if mode is not None else None,
        # names the fault's surface and one more that is not faulty then (a both-surfaces
        # declaration on a single fault): not misisolated, but not supported either
        "overisolated": (first is not None and mode in mode_surfaces(first.mode)
                         and sup is not None and not bool(sup[first.k0]))
        if mode is not None else None,
        # the first declaration names the fault's surface and nothing healthy then (a
        # detection-only ``unknown`` detects, never isolates)
        "isolated": (first is not None and mode in mode_surfaces(first.mode)
                     and sup is not None and bool(sup[first.k0]))
        if mode is not None else None,
        "detected": bool(names),
        "detection_delay_s": _r(names[0].start_s - a) if names else None,
        "declared_at_onset": standing,
        "time_to_clear_s": None, "coverage": None,
        "estimate_rms_deg": None, "capacity_db": None,
    })
    if mode is not None:
        naming = _naming(d, mode)
        if tl.end_s >= b:
            k_b = int(np.searchsorted(tl.t, b, side="left"))
            clear = np.flatnonzero(~naming[k_b:])
            if len(clear):
                row["time_to_clear_s"] = _r(tl.t[k_b + clear[0]] - b)
        w = tl.weights(a, b)
        if w.sum() > 0:
            row["coverage"] = _r(float(np.sum(w * naming) / w.sum()))
    if estimate_rad is not None and truth_rad is not None:
        inside = (tl.t >= a) & (tl.t <= b)
        err = np.asarray(estimate_rad)[inside] - np.asarray(truth_rad)[inside]
        if len(err) and np.all(np.isfinite(err)):
            rms = float(np.sqrt(np.mean(err**2)))
            peak = float(np.max(np.abs(np.asarray(estimate_rad)[inside])))
            row["estimate_rms_deg"] = round(math.degrees(rms), 5)
            row["capacity_db"] = (round(20 * math.log10(rms / peak), 3)
                                  if rms > 0 and peak > 0 else None)
    return FaultScore(**row)


def overlap_windows(faults: Sequence[Any]) -> list[tuple[float, float]]:
    """The windows ``[start, end)`` in which every mode surface has a fault at once (an
    aileron fault and an elevator fault overlapping), merged and in time order."""
    by: dict[str, list[tuple[float, float]]] = {m: [] for m in BANK_SURFACES}
    for f in faults:
        m = SURFACE_MODE[f.surface]
        if m in by:
            by[m].append((_edge(f.start_s), _edge(f.end_s)))
    out: list[tuple[float, float]] = []
    for a0, a1 in sorted(by["aileron"]):
        for e0, e1 in sorted(by["elevator"]):
            lo, hi = max(a0, e0), min(a1, e1)
            if lo < hi:
                out.append((lo, hi))
    out.sort()
    merged: list[tuple[float, float]] = []
    for lo, hi in out:
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged


def score_overlap(a: float, b: float, tl: _Timeline, d: np.ndarray, spans: list[Span], *,
                  clear_grace_s: float) -> OverlapScore:
    """A window in which both surfaces are faulty: ``isolated`` when a declaration of
    ``aileron+elevator`` begins in ``[start_s, end_s + clear_grace_s]`` (``delay_s`` to the
    first, from the window's start: the second fault's onset), ``declared_at_onset`` the mode
    standing at its start, ``coverage`` the share of the window declared
    ``aileron+elevator``."""
    row: dict[str, Any] = {"start_s": _r(a), "end_s": _r(b), "reached": tl.end_s >= a}
    if not row["reached"]:
        return OverlapScore(**row)
    hi = _edge(b + clear_grace_s)
    dual = [sp for sp in spans if a <= sp.start_s <= hi
            and mode_surfaces(sp.mode) == frozenset(BANK_SURFACES)]
    k_a = int(np.searchsorted(tl.t, a, side="right")) - 1
    w = tl.weights(a, b)
    row.update({
        "isolated": bool(dual),
        "delay_s": _r(dual[0].start_s - a) if dual else None,
        "declared_at_onset": str(d[k_a]) if k_a >= 0 else "none",
        "coverage": _r(float(np.sum(w * (d == BOTH_SURFACES)) / w.sum())) if w.sum() > 0 else None,
    })
    return OverlapScore(**row)


def score_run(t_s: np.ndarray, declared: Sequence[str] | np.ndarray, faults: Sequence[Any], *,
              skip_initial_s: float, clear_grace_s: float = DEFAULT_CLEAR_GRACE_S,
              estimates: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
              surfaces: Sequence[str] = BANK_SURFACES) -> RunScore:
    """Score one run's declared modes against its faults (objects with ``surface``,
    ``kind``, ``start_s``, ``end_s``). ``estimates``: per mode surface, (estimate, truth) in
    rad; ``surfaces``: the surfaces the detector's modes can name (its faults elsewhere are
    not detectable by it, and its agreement with the truth is judged on these). Returns the
    per-run fields of ``summary.json`` (``false_alarms_per_hour`` over ``flown_s``, with its
    exact Poisson interval) as a :class:`RunScore`."""
    if not (skip_initial_s >= 0 and clear_grace_s >= 0):
        raise ValueError(f"skip_initial_s {skip_initial_s} and clear_grace_s {clear_grace_s}:"
                         " expected >= 0")
    tl = _Timeline(t_s)
    d = _as_modes(declared, len(tl.t))
    spans = _spans(tl, d, np.ones(len(d), dtype=bool))
    sup = supported(tl.t, d, faults, clear_grace_s)
    windowed = fault_windows(tl.t, faults, clear_grace_s)
    skip = _edge(skip_initial_s)
    in_scope = tl.t_next > skip
    fa = []
    for sp in _spans(tl, d, in_scope & ~sup):
        fa.append(Span(sp.mode, max(sp.start_s, skip), sp.end_s, sp.k0, sp.k1))
    w = tl.weights(skip)
    declared_on = d != "none"
    est = estimates or {}
    rows = []
    for f in faults:
        m = SURFACE_MODE[f.surface]
        e, tr = est.get(m, (None, None)) if m in surfaces else (None, None)
        rows.append(score_fault(f, tl, d, spans, clear_grace_s=clear_grace_s,
                                estimate_rad=e, truth_rad=tr, sup=sup, surfaces=surfaces))
    after = tl.t >= skip
    truth = true_modes(tl.t, faults, surfaces)
    overlaps = [score_overlap(a, b, tl, d, spans, clear_grace_s=clear_grace_s)
                for a, b in overlap_windows(faults)]
    # a false alarm begun in healthy flight (outside every fault's window), or one that
    # names a wrong surface while some fault stands (ALFA counts the two apart)
    healthy_fa = [s for s in fa if not windowed[s.k0]]
    flown_h = max(0.0, tl.end_s - skip) / 3600.0
    return RunScore(
        faults=tuple(rows),
        overlaps=tuple(overlaps),
        false_alarms=tuple(s.as_dict() for s in fa),
        false_alarm_count=len(fa),
        false_alarm_time_s=_r(sum(s.end_s - s.start_s for s in fa)),
        supported_time_s=_r(float(np.sum(w[declared_on & sup]))),
        undeclared_time_s=_r(float(np.sum(w[~declared_on]))),
        flown_s=_r(max(0.0, tl.end_s - skip)),
        false_alarms_per_hour=len(fa) / flown_h if flown_h > 0 else None,
        # as written (rounded), so a record read back equals it
        false_alarms_per_hour_ci95=Interval.from_dict(_ci(poisson_rate_interval(len(fa), flown_h))),
        healthy_s=_r(float(np.sum(w[~windowed]))),
        healthy_false_alarm_count=len(healthy_fa),
        agreement=_r(float(np.mean(d[after] == truth[after]))) if after.any() else None,
        declarations=tuple(s.as_dict() for s in spans),
    )


#: A stable attitude: bank within this and roll and pitch rates within STABLE_RATE_DPS,
#: held for STABLE_HOLD_S.
STABLE_BANK_DEG = 10.0
STABLE_RATE_DPS = 5.0
STABLE_HOLD_S = 2.0


#: The true series :func:`flight_outcome` reads, by their names in the plant's truth vector.
OUTCOME_TRUTH = ("altitude_m", "phi_rad", "theta_rad", "p_rad_s", "q_rad_s")


def flight_outcome(t_s: np.ndarray, truth: Mapping[str, np.ndarray], faults: Sequence[Any],
                   status: str, reconfiguration: Mapping[str, Any] | None,
                   start_altitude_m: float) -> dict[str, Any]:
    """What a fault cost the aircraft (from the true states ``truth``, the series of
    :data:`OUTCOME_TRUTH` by name, after the first fault onset):
    ``lost`` (the plant left its envelope: the run's status says where), the altitude lost
    from the start, peak bank and pitch, and with a reconfiguration the time from it to a
    stable attitude (bank within 10 deg, roll and pitch rates within 5 deg/s, for 2 s;
    None: never)."""
    onsets = [float(f.start_s) for f in faults]
    t0 = min(onsets) if onsets else None
    out: dict[str, Any] = {"lost": status != "ok", "status": status,
                           "reconfigured": reconfiguration is not None,
                           "reconfigured_as": (reconfiguration or {}).get("mode"),
                           "reconfigured_at_s": (reconfiguration or {}).get("engaged_at_s"),
                           "altitude_lost_m": None, "peak_bank_deg": None,
                           "peak_pitch_deg": None, "time_to_stable_s": None}
    t = np.round(np.asarray(t_s, dtype=float), _NDIGITS)
    if t0 is None or t[-1] < t0:
        return out
    after = t >= _edge(t0)
    phi = np.degrees(np.asarray(truth["phi_rad"])[after])
    theta = np.degrees(np.asarray(truth["theta_rad"])[after])
    h = np.asarray(truth["altitude_m"])[after]
    out["altitude_lost_m"] = _r(max(0.0, float(start_altitude_m - h.min())))
    out["peak_bank_deg"] = _r(float(np.abs(phi).max()))
    out["peak_pitch_deg"] = _r(float(np.abs(theta).max()))
    eng = out["reconfigured_at_s"]
    if eng is not None:
        k0 = int(np.searchsorted(t, _edge(eng)))
        calm = ((np.abs(np.degrees(np.asarray(truth["phi_rad"]))) <= STABLE_BANK_DEG)
                & (np.abs(np.degrees(np.asarray(truth["p_rad_s"]))) <= STABLE_RATE_DPS)
                & (np.abs(np.degrees(np.asarray(truth["q_rad_s"]))) <= STABLE_RATE_DPS))
        dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
        hold = max(1, int(round(STABLE_HOLD_S / dt))) if dt > 0 else 1
        run = 0
        for k in range(k0, len(t)):
            run = run + 1 if calm[k] else 0
            if run >= hold:
                out["time_to_stable_s"] = _r(t[k - hold + 1] - eng)
                break
    return out


# -- flights as the ALFA dataset's authors count them ------------------------------------------
#
# Functions over :func:`score_run`'s per-run outputs (one run = one flight log), nothing else:
# the per-fault ``detected``, ``isolated``, ``first_declaration``, ``delay_s`` and
# ``detection_delay_s``, and the per-run ``healthy_s`` and ``healthy_false_alarm_count``.


def split_false_alarms(run: Mapping[str, Any], faults: Sequence[Any],
                       clear_grace_s: float) -> tuple[list[dict], list[dict]]:
    """A run's ``false_alarms`` split by where each begins: in healthy flight (outside every
    fault's window with its grace: those ``healthy_false_alarm_count`` counts) or inside
    one (a declaration naming a surface that is not faulty while another is)."""
    fa = list(run["false_alarms"])
    if not fa:
        return [], []
    inside = fault_windows(np.array([f["start_s"] for f in fa]), faults, clear_grace_s)
    return ([f for f, w in zip(fa, inside, strict=True) if not w],
            [f for f, w in zip(fa, inside, strict=True) if w])


def _scored_faults(run: Mapping[str, Any]) -> list[FaultScore]:
    """A run's faults the run reached and its detector can name, in time order."""
    return sorted((f for f in fault_scores(run) if f.scored), key=lambda f: f.start_s)


def flight_counts(run: Mapping[str, Any], *, isolating: bool = False) -> dict[str, bool]:
    """One flight as the ICRA 2019 paper counts flights (Keipour, Mousaei, Scherer; our
    reading, which reproduces its 15/17 = 88.23 % precision and recall and 19/22 = 86.36 %
    accuracy): a flight with a fault is a true positive when a declaration (of any mode)
    begins in a fault's window, else a false negative; a flight with a false alarm in
    healthy flight (``healthy_false_alarm_count``) is a false positive; a flight without
    faults and without one a true negative; ``correct`` a flight without an error.
    ``isolating``: a fault flight is a true positive only when its first fault is isolated."""
    faults = _scored_faults(run)
    fp = int(run["healthy_false_alarm_count"]) > 0
    if faults:
        hit = bool(faults[0].isolated) if isolating else any(f.begun for f in faults)
        return {"tp": hit, "fn": not hit, "fp": fp, "tn": False, "correct": hit and not fp}
    return {"tp": False, "fn": False, "fp": fp, "tn": not fp, "correct": not fp}


def icra_counts(runs: Sequence[Mapping[str, Any]], *, isolating: bool = False
                ) -> dict[str, Any]:
    """Precision, recall and accuracy over flights as the ICRA 2019 paper counts them
    (:func:`flight_counts`): ``precision = TP / (TP + FP)``, ``recall = TP / (TP + FN)``,
    ``accuracy`` the share of flights without an error; None without a denominator. Each
    with its Wilson interval (``precision_ci95``, ``recall_ci95``, ``accuracy_ci95``)."""
    outs = [flight_counts(r, isolating=isolating) for r in runs]
    tp, fn, fp, tn = (sum(o[k] for o in outs) for k in ("tp", "fn", "fp", "tn"))
    correct = sum(o["correct"] for o in outs)
    n = len(outs)
    return {"flights": n, "tp": tp, "fn": fn, "fp": fp, "tn": tn,
            "precision": tp / (tp + fp) if tp + fp else None,
            "recall": tp / (tp + fn) if tp + fn else None,
            "accuracy": correct / n if n else None,
            "precision_ci95": _ci(wilson_interval(tp, tp + fp)),
            "recall_ci95": _ci(wilson_interval(tp, tp + fn)),
            "accuracy_ci95": _ci(wilson_interval(correct, n))}


def _mean_max(x: Sequence[float]) -> tuple[float | None, float | None]:
    return (_r(float(np.mean(x))), _r(float(np.max(x)))) if len(x) else (None, None)


def by_fault_type(runs: Sequence[Mapping[str, Any]],
                  type_of: Any = lambda f: f"{f.surface} {f.kind}"
                  ) -> dict[str, dict[str, Any]]:
    """Per fault type (``type_of(`` :class:`FaultScore` ``)``; default: surface and kind) over
    the faults the
    runs reached and their detector can name: ``n``, ``detected``, ``isolated``,
    ``detected_any`` (a declaration of any mode begun in the window), ``mean_delay_s`` and
    ``max_delay_s`` of ``detection_delay_s`` over the detected ones, and
    ``mean_delay_any_s`` / ``max_delay_any_s`` of the first declaration's ``delay_s``; and
    ``detection_rate`` (detected / n) and ``isolation_rate`` (isolated / n), each with its
    Wilson interval."""
    groups: dict[str, list[FaultScore]] = {}
    for r in runs:
        for f in _scored_faults(r):
            groups.setdefault(str(type_of(f)), []).append(f)
    out = {}
    for typ, fs in sorted(groups.items()):
        det = [f.detection_delay_s for f in fs if f.detected]
        anyd = [f.delay_s for f in fs if f.begun]
        mean, mx = _mean_max(det)
        mean_a, max_a = _mean_max(anyd)
        iso = sum(bool(f.isolated) for f in fs)
        out[typ] = {"n": len(fs), "detected": len(det),
                    "isolated": iso,
                    "detected_any": len(anyd),
                    "mean_delay_s": mean, "max_delay_s": mx,
                    "mean_delay_any_s": mean_a, "max_delay_any_s": max_a,
                    "detection_rate": _rate(len(det), len(fs)),
                    "detection_rate_ci95": _ci(wilson_interval(len(det), len(fs))),
                    "isolation_rate": _rate(iso, len(fs)),
                    "isolation_rate_ci95": _ci(wilson_interval(iso, len(fs)))}
    return out


def healthy_false_alarm_rate(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """False alarms begun in healthy flight (outside every fault window, with its grace)
    over all healthy time: ``false_alarms``, ``healthy_h``, ``per_hour`` (None without
    healthy time) and ``per_hour_ci95`` (its exact Poisson interval)."""
    n = sum(int(r["healthy_false_alarm_count"]) for r in runs)
    h = sum(float(r["healthy_s"]) for r in runs) / 3600.0
    return {"false_alarms": n, "healthy_h": _r(h), "per_hour": (n / h) if h > 0 else None,
            "per_hour_ci95": _ci(poisson_rate_interval(n, h))}


def detection_times(runs: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """Mean and max of the first declaration's delay over every fault a declaration was
    begun for (the ICRA 2019 paper's detection time: any mode)."""
    d = [f.delay_s for r in runs for f in _scored_faults(r) if f.begun]
    mean, mx = _mean_max(d)
    return {"mean_detection_s": mean, "max_detection_s": mx}


# -- sweeps ------------------------------------------------------------------------------------

def _stats(x: Sequence[float], intervals: bool = False) -> dict[str, Any] | None:
    """n, mean, p50, p95 and max of the finite values (None when none); ``intervals``: with
    ``p50_ci95`` and ``p95_ci95``, their bootstrap intervals (the delays')."""
    a = np.asarray([v for v in x if v is not None and math.isfinite(v)], dtype=float)
    if not len(a):
        return None
    out: dict[str, Any] = {"n": int(len(a)), "mean": float(a.mean()),
                           "p50": float(np.median(a)), "p95": float(np.percentile(a, 95)),
                           "max": float(a.max())}
    if intervals:
        for q in (50, 95):
            out[f"p{q}{CI_SUFFIX}"] = _ci(bootstrap_percentile_interval(a, q))
    return out


def _rate(k: int, n: int) -> float | None:
    return k / n if n else None


def confusion_column(fault: FaultScore) -> str:
    """Where a scored fault goes in the confusion matrix: the first declaration's mode, else
    ``standing at onset`` (a declaration standing when it began), else ``missed``."""
    if fault.first_declaration:
        return str(fault.first_declaration["mode"])
    if fault.declared_at_onset not in ("none", None):
        return STANDING
    return MISSED


#: The run statuses a sweep scores (a lost aircraft for what it flew).
SCORED = ("ok", "lost")


def score_sweep(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Aggregate scored runs. Each run: ``run``, ``seed``, ``status`` (``ok``, ``lost``
    or ``failed``), ``reason``, and for a scored run the :func:`score_run` fields
    ``faults``, ``flown_s``, ``false_alarm_count``, ``false_alarm_time_s``. A run whose
    aircraft was lost counts for what it flew: its false alarms and flown time enter the
    false-alarm rate and the faults it reached the detection figures (a false alarm that
    reconfigures an aircraft into a loss is counted). Failed runs (nothing flown or nothing
    estimated) are counted and listed, and left out of every rate. Every rate carries its
    interval (``detection_rate_ci95``...; the delays' ``p50_ci95`` and ``p95_ci95``).
    ``isolation_rate``: the share of faults whose first declaration names the fault's surface
    and nothing healthy then (the fault's ``isolated``); ``lost_rate``: the share of scored
    runs whose aircraft was lost."""
    ok = [r for r in runs if r["status"] in SCORED]
    lost = [{"run": r["run"], "seed": r.get("seed"), "reason": r.get("reason") or ""}
            for r in runs if r["status"] == "lost"]
    failed = [{"run": r["run"], "seed": r.get("seed"), "reason": r.get("reason") or ""}
              for r in runs if r["status"] not in SCORED]
    faults = [f for r in ok for f in fault_scores(r) if f.reached]
    per: dict[str, Any] = {}
    for group in (*MODE_SURFACES, "all"):
        fs = [f for f in faults if f.detectable
              and (group == "all" or SURFACE_MODE[f.surface] == group)]
        if not fs:
            continue
        det = [f for f in fs if f.detected]
        mis = sum(bool(f.misisolated) for f in fs)
        iso = sum(bool(f.isolated) for f in fs)
        per[group] = {
            "faults": len(fs),
            "detected": len(det),
            "detection_rate": _rate(len(det), len(fs)),
            "detection_rate_ci95": _ci(wilson_interval(len(det), len(fs))),
            "misisolated": mis,
            "misisolation_rate": _rate(mis, len(fs)),
            "misisolation_rate_ci95": _ci(wilson_interval(mis, len(fs))),
            "overisolated": sum(bool(f.overisolated) for f in fs),
            "isolated": iso,
            "isolation_rate": _rate(iso, len(fs)),
            "isolation_rate_ci95": _ci(wilson_interval(iso, len(fs))),
            "standing_at_onset": sum(f.declared_at_onset not in ("none", None) for f in fs),
            "delay_s": _stats([f.detection_delay_s for f in det], intervals=True),
            "time_to_clear_s": _stats([f.time_to_clear_s for f in fs]),
            "never_cleared": sum(f.time_to_clear_s is None for f in fs),
            "coverage": _stats([f.coverage for f in fs]),
            "estimate_rms_deg": _stats([f.estimate_rms_deg for f in fs]),
            "capacity_db": _stats([f.capacity_db for f in fs]),
        }
    flown = sum(float(r["flown_s"]) for r in ok)
    n_fa = sum(int(r["false_alarm_count"]) for r in ok)
    t_fa = sum(float(r["false_alarm_time_s"]) for r in ok)
    confusion: dict[str, dict[str, int]] = {}
    for f in faults:
        truth = SURFACE_MODE[f.surface]
        col = confusion_column(f)
        confusion.setdefault(truth, {}).setdefault(col, 0)
        confusion[truth][col] += 1
    free = [r for r in ok if not r["faults"]]
    both = [o for r in ok for o in overlap_scores(r) if o.reached]
    dual = None
    if both:
        iso = [o for o in both if o.isolated]
        dual = {"windows": len(both), "isolated": len(iso),
                "isolation_rate": _rate(len(iso), len(both)),
                "isolation_rate_ci95": _ci(wilson_interval(len(iso), len(both))),
                "delay_s": _stats([o.delay_s for o in iso], intervals=True),
                "coverage": _stats([o.coverage for o in both])}
    return {
        "runs": len(runs), "ok": len(ok) - len(lost), "lost": len(lost), "scored": len(ok),
        "failed": len(failed), "failed_runs": failed, "lost_runs": lost,
        "lost_rate": _rate(len(lost), len(ok)),
        "lost_rate_ci95": _ci(wilson_interval(len(lost), len(ok))),
        "surfaces": per,
        "undetectable_faults": sum(not f.detectable for f in faults),
        "flown_h": flown / 3600.0,
        "false_alarm_count": n_fa,
        "false_alarms_per_hour": n_fa / (flown / 3600.0) if flown > 0 else None,
        "false_alarms_per_hour_ci95": _ci(poisson_rate_interval(n_fa, flown / 3600.0)),
        "false_alarm_time_fraction": t_fa / flown if flown > 0 else None,
        "confusion": confusion,
        "dual": dual,
        "fault_free_runs": len(free),
        "fault_free_runs_with_false_alarm": sum(int(r["false_alarm_count"]) > 0
                                                for r in free),
    }


def score_flights(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """What faults cost the aircraft over a sweep: every run that flew past a fault onset
    (lost ones included: here they are the point), each a :func:`flight_outcome` (its
    fields as ``flight_<field>`` or a ``flight`` mapping). None when no run reached a
    fault. ``lost_rate`` carries its Wilson interval."""
    rows = []
    for r in runs:
        f = r.get("flight") or {k.removeprefix("flight_"): v for k, v in r.items()
                                if k.startswith("flight_")}
        if f.get("peak_bank_deg") is not None:
            rows.append(f)
    if not rows:
        return None
    lost = [f for f in rows if f.get("lost")]
    reconf = [f for f in rows if f.get("reconfigured_as")]
    return {"runs": len(rows), "lost": len(lost), "lost_rate": _rate(len(lost), len(rows)),
            "lost_rate_ci95": _ci(wilson_interval(len(lost), len(rows))),
            "reconfigured": len(reconf),
            "altitude_lost_m": _stats([f["altitude_lost_m"] for f in rows]),
            "peak_bank_deg": _stats([f["peak_bank_deg"] for f in rows]),
            "peak_pitch_deg": _stats([f["peak_pitch_deg"] for f in rows]),
            "time_to_stable_s": _stats([f.get("time_to_stable_s") for f in reconf]),
            "never_stable": sum(f.get("time_to_stable_s") is None for f in reconf)}
