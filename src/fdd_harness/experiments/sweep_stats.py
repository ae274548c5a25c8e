"""A sweep's statistics from its run records (``runs.jsonl``: :mod:`fdd_harness.rows`): each
detector's runs scored by :func:`fdd_harness.scoring.score_sweep` (every rate, delay and false
alarm), the paper's noise study (tolerable noise, from the capacity factor against the ramped
noise), the detectors side by side and the trade-off of varied detector settings. Failed runs are
counted and listed, and left out of every figure."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from fdd_harness import rows
from fdd_harness.rows import scored_runs
from fdd_harness.scoring import SCORED, fault_scores, score_flights, score_sweep
from fdd_harness.vocabulary import MODE_SURFACES, SURFACE_MODE

NOISE_KEYS = {"velocity_mps": "sensors.noise_std.velocity_mps",
              "angle_deg": "sensors.noise_std.angle_deg",
              "rate_dps": "sensors.noise_std.rate_dps"}
#: The paper's tolerable noise (section 5.2), for the report beside ours.
PAPER_TOLERABLE_NOISE = {
    "aileron": {"velocity_mps": 0.16, "angle_deg": 0.13, "rate_dps": 0.13},
    "elevator": {"velocity_mps": 0.53, "angle_deg": 0.42, "rate_dps": 0.42},
}


def values_frame(records: list[dict]) -> pd.DataFrame:
    """A table of the runs' varied values (a column each) with run and status."""
    return pd.DataFrame([{"run": r["run"], "status": r["status"], **r.get("values", {})}
                         for r in records])


def ramped_keys(spec) -> list[str]:
    """The paths a sweep ramps (``linspace``); the first is the x axis of its plots: the
    velocity noise when the noise is ramped (the paper's Fig. 8-9), else the first in the
    file."""
    keys = [k for k, d in spec.vary.items() if d.linspace is not None]
    first = [k for k in NOISE_KEYS.values() if k in keys][:1]
    return first + [k for k in keys if k not in first]


def tolerable_noise(runs: list[dict], surface: str, threshold_db: float) -> dict | None:
    """The ramped noise where the capacity factor of ``surface``'s faults first crosses the
    threshold, linearly interpolated between the two ok runs around the crossing, runs in
    order of the ramped noise (``runs``: :func:`scored_runs`)."""
    keys = {k: v for k, v in NOISE_KEYS.items() if any(v in r for r in runs)}
    if not keys:
        return None
    first = next(iter(keys.values()))
    ok = sorted((r for r in runs if r["status"] in SCORED and r.get(first) is not None),
                key=lambda r: float(r[first]))
    xs, caps = [], []
    for r in ok:
        vals = [f.capacity_db for f in fault_scores(r) if SURFACE_MODE.get(f.surface) == surface]
        vals = [float(v) for v in vals if v is not None and math.isfinite(float(v))]
        if vals:
            xs.append({k: float(r[c]) for k, c in keys.items()})
            caps.append(max(vals))
    for i in range(1, len(caps)):
        a, b = caps[i - 1], caps[i]
        if a < threshold_db <= b:
            w = (threshold_db - a) / (b - a)
            return {k: xs[i - 1][k] + w * (xs[i][k] - xs[i - 1][k]) for k in keys}
    return None


def comparison_row(name: str, method: str, scores: dict, us_per_step: float | None) -> dict:
    """One detector's line of a sweep's comparison table (every figure from ``scores``, the
    referee's :func:`score_sweep`, each rate's and percentile's interval as ``<key>_ci95``)."""
    allf = scores["surfaces"].get("all") or {}
    delay = allf.get("delay_s") or {}
    dual = scores.get("dual") or {}
    return {"detector": name, "method": method,
            "faults": allf.get("faults", 0),
            "detection_rate": allf.get("detection_rate"),
            "misisolation_rate": allf.get("misisolation_rate"),
            "overisolated": allf.get("overisolated"),
            "delay_p50_s": delay.get("p50"), "delay_p95_s": delay.get("p95"),
            "false_alarms_per_hour": scores["false_alarms_per_hour"],
            "false_alarm_time_fraction": scores["false_alarm_time_fraction"],
            "dual_isolation_rate": dual.get("isolation_rate"),
            "dual_delay_p50_s": (dual.get("delay_s") or {}).get("p50"),
            "us_per_step": us_per_step, "ok_runs": scores["ok"], "lost_runs": scores["lost"],
            "detection_rate_ci95": allf.get("detection_rate_ci95"),
            "misisolation_rate_ci95": allf.get("misisolation_rate_ci95"),
            "delay_p50_s_ci95": delay.get("p50_ci95"), "delay_p95_s_ci95": delay.get("p95_ci95"),
            "false_alarms_per_hour_ci95": scores["false_alarms_per_hour_ci95"],
            "dual_isolation_rate_ci95": dual.get("isolation_rate_ci95"),
            "dual_delay_p50_s_ci95": (dual.get("delay_s") or {}).get("p50_ci95")}


def detector_comparison(records: list[dict], primary: str = "primary") -> dict[str, Any]:
    """Every detector of a sweep scored by :func:`score_sweep`: ``{name: scores}`` and the
    comparison table (a row each, the primary first, under its name)."""
    names = [(primary, None)] + [(n, n) for n in rows.detector_names(records)]
    out, table = {}, []
    for name, key in names:
        runs = scored_runs(records, key)
        scores = score_sweep(runs)
        method = next((str(r["method"]) for r in runs if r.get("method")), "?")
        cost = [float(r["us_per_step"]) for r in runs if r.get("us_per_step") is not None]
        us = float(np.median(cost)) if cost else None
        out[name] = {"method": method, "us_per_step_median": us, **scores}
        table.append(comparison_row(name, method, scores, us))
    return {"detectors": out, "comparison": table}


def _groups(records: list[dict], keys: list[str], max_groups: int = 8
            ) -> list[tuple[dict, list[dict]]]:
    """The records grouped by their values of ``keys`` (a key with more than ``max_groups``
    values, a ramp or a uniform draw, is cut into ``max_groups`` bins of equal count, each
    named by its median)."""
    df = values_frame(records)
    cols, binned = {}, set()
    for k in keys:
        v = df[k]
        if v.nunique(dropna=True) > max_groups:
            cols[k] = pd.qcut(v.rank(method="first"), max_groups, labels=False)
            binned.add(k)
        else:
            cols[k] = v
    frame = pd.DataFrame(cols)
    out = []
    for _, part in frame.groupby(list(cols), dropna=False, sort=True):
        sub = df.loc[part.index]
        vals = {}
        for k in keys:
            x = sub[k].median() if k in binned else sub[k].iloc[0]
            vals[k] = x.item() if isinstance(x, np.generic) else x
        out.append((vals, [records[i] for i in part.index]))
    return out


#: A trade-off point's scores (:func:`comparison_row`'s), each figure with its interval.
TRADEOFF_KEYS = ("detection_rate", "misisolation_rate", "delay_p50_s", "delay_p95_s",
                 "false_alarms_per_hour", "detection_rate_ci95", "misisolation_rate_ci95",
                 "delay_p50_s_ci95", "delay_p95_s_ci95", "false_alarms_per_hour_ci95")


def tradeoff(records: list[dict], spec, base_config: dict | None
             ) -> dict[str, list[dict]] | None:
    """Per detector whose settings the sweep varies (``fdd.*`` the primary's,
    ``compare.<i>.fdd.*`` a compared one's): its scores per value of those settings, the
    points of a delay-against-false-alarm trade-off. None when no detector setting varies."""
    base_config = base_config or {}
    compare = base_config.get("compare") or []
    owners = {"fdd.": ((base_config.get("fdd") or {}).get("name") or "primary", None)}
    for i, c in enumerate(compare):
        owners[f"compare.{i}.fdd."] = (c.get("name"), c.get("name"))
    present = set(values_frame(records).columns)
    out: dict[str, list[dict]] = {}
    for lead, (name, key) in owners.items():
        keys = [k for k in spec.vary if k.startswith(lead) and k in present]
        if not keys:
            continue
        points = []
        for values, sub in _groups(records, keys):
            sc = score_sweep(scored_runs(sub, key))
            row = comparison_row(name, "", sc, None)
            points.append({"settings": {k.removeprefix(lead): v for k, v in values.items()},
                           "runs": len(sub),
                           **{k: row[k] for k in TRADEOFF_KEYS}})
        out[name] = points
    return out or None


def summarise(spec, records: list[dict], *, wall_s: float, sweep_file: str,
              extra: dict | None = None) -> dict:
    """A sweep's ``summary.json`` from its records."""
    runs = scored_runs(records)
    scores = score_sweep(runs)
    base_fdd = ((extra or {}).get("base_config") or {}).get("fdd") or {}
    compared = detector_comparison(records, base_fdd.get("name") or "primary")
    noise = {}
    if any(v in r.get("values", {}) for r in records for v in NOISE_KEYS.values()):
        for surf in MODE_SURFACES:
            if surf in scores["surfaces"]:
                noise[surf] = {"tolerable_noise": tolerable_noise(
                    runs, surf, spec.capacity_threshold_db),
                    "paper": PAPER_TOLERABLE_NOISE[surf]}
    presets = sorted({str(r["preset"]) for r in records if r.get("preset") is not None})
    flights = [r.get("flight") or {} for r in records]
    return {
        "sweep": spec.name, "sweep_file": sweep_file, "seed": spec.seed,
        "wall_s": round(wall_s, 3), "capacity_threshold_db": spec.capacity_threshold_db,
        "ramped": ramped_keys(spec),
        "presets": presets,
        **(extra or {}),
        **scores,
        "noise_study": noise or None,
        **compared,
        "tradeoff": tradeoff(records, spec, (extra or {}).get("base_config")),
        "flight": score_flights([{"flight": {k: f.get(k) for k in rows.FLIGHT_FIELDS}}
                                 for f in flights]),
    }
