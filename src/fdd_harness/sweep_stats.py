"""A sweep's statistics from its ``runs.csv``: the rows are turned back into scored runs and
scored by :func:`fdd_harness.scoring.score_sweep` (every rate, delay and false alarm), plus
the paper's noise study (tolerable noise, from the capacity factor against the ramped noise).
Failed runs are counted and listed, and left out of every figure."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fdd_harness.scoring import MODE_SURFACES, SURFACE_MODE, score_sweep

NOISE_KEYS = {"velocity_mps": "sensors.noise_std.velocity_mps",
              "angle_deg": "sensors.noise_std.angle_deg",
              "rate_dps": "sensors.noise_std.rate_dps"}
#: The paper's tolerable noise (section 5.2), for the report beside ours.
PAPER_TOLERABLE_NOISE = {
    "aileron": {"velocity_mps": 0.16, "angle_deg": 0.13, "rate_dps": 0.13},
    "elevator": {"velocity_mps": 0.53, "angle_deg": 0.42, "rate_dps": 0.42},
}
_BOOL = {"True": True, "False": False, "true": True, "false": False}


def _value(x: Any) -> Any:
    """A CSV cell back to None, bool, number or string."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return None
    if isinstance(x, str) and x in _BOOL:
        return _BOOL[x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def read_runs(csv_path: Path) -> pd.DataFrame:
    return pd.read_csv(csv_path, dtype={"reason": str, "status": str}, keep_default_na=True)


def scored_runs(df: pd.DataFrame) -> list[dict[str, Any]]:
    """The rows of runs.csv as the scored runs :func:`score_sweep` takes."""
    n_faults = len(_fault_prefixes(df))
    out = []
    for rec in df.to_dict("records"):
        r = {k: _value(v) for k, v in rec.items()}
        faults = []
        for j in range(n_faults):
            if r.get(f"f{j}_surface") is None:
                continue
            f = {k.removeprefix(f"f{j}_"): v for k, v in r.items() if k.startswith(f"f{j}_")}
            mode = f.pop("first_declaration_mode", None)
            start = f.pop("first_declaration_s", None)
            f["first_declaration"] = None if mode is None else {"mode": mode, "start_s": start}
            if f.get("declared_at_onset") is None:
                f["declared_at_onset"] = "none"
            faults.append(f)
        r["faults"] = faults
        out.append(r)
    return out


def ramped_keys(spec) -> list[str]:
    """The paths a sweep ramps (``linspace``); the first is the x axis of its plots: the
    velocity noise when the noise is ramped (the paper's Fig. 8-9), else the first in the
    file."""
    keys = [k for k, d in spec.vary.items() if d.linspace is not None]
    first = [k for k in NOISE_KEYS.values() if k in keys][:1]
    return first + [k for k in keys if k not in first]


def tolerable_noise(df: pd.DataFrame, surface: str, threshold_db: float) -> dict | None:
    """The ramped noise where the capacity factor of ``surface``'s faults first crosses the
    threshold, linearly interpolated between the two ok runs around the crossing, runs in
    order of the ramped noise."""
    cols = {k: v for k, v in NOISE_KEYS.items() if v in df.columns}
    if not cols:
        return None
    xs, caps = [], []
    ok = df[df["status"] == "ok"].sort_values(list(cols.values())[0], kind="stable")
    prefixes = _fault_prefixes(df)
    for _, r in ok.iterrows():
        vals = [r[f"{c}capacity_db"] for c in prefixes
                if SURFACE_MODE.get(str(r[f"{c}surface"])) == surface]
        vals = [float(v) for v in vals if v is not None and np.isfinite(float(v))]
        if vals:
            xs.append({k: float(r[c]) for k, c in cols.items()})
            caps.append(max(vals))
    for i in range(1, len(caps)):
        a, b = caps[i - 1], caps[i]
        if a < threshold_db <= b:
            w = (threshold_db - a) / (b - a)
            return {k: xs[i - 1][k] + w * (xs[i][k] - xs[i - 1][k]) for k in cols}
    return None


def _fault_prefixes(df: pd.DataFrame) -> list[str]:
    out = []
    while f"f{len(out)}_surface" in df.columns:
        out.append(f"f{len(out)}_")
    return out


def summarise(spec, csv_path: Path, *, wall_s: float, sweep_file: str,
              extra: dict | None = None) -> dict:
    df = read_runs(csv_path)
    scores = score_sweep(scored_runs(df))
    noise = {}
    if any(v in df.columns for v in NOISE_KEYS.values()):
        for surf in MODE_SURFACES:
            if surf in scores["surfaces"]:
                noise[surf] = {"tolerable_noise": tolerable_noise(
                    df, surf, spec.capacity_threshold_db),
                    "paper": PAPER_TOLERABLE_NOISE[surf]}
    return {
        "sweep": spec.name, "sweep_file": sweep_file, "seed": spec.seed,
        "wall_s": round(wall_s, 3), "capacity_threshold_db": spec.capacity_threshold_db,
        "ramped": ramped_keys(spec),
        "presets": sorted({str(p) for p in df["preset"].dropna()}) if "preset" in df else [],
        **(extra or {}),
        **scores,
        "noise_study": noise or None,
    }
