"""A sweep's statistics from its ``runs.csv``: the paper's noise study (RMS, capacity
factor, tolerable noise) and what the paper did not measure (detection, misisolation,
false alarms per hour, delays, confusion)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fdd_harness.faults import CHANNEL

NOISE_KEYS = {"velocity_mps": "sensors.noise_std.velocity_mps",
              "angle_deg": "sensors.noise_std.angle_deg",
              "rate_dps": "sensors.noise_std.rate_dps"}


def _stats(x: np.ndarray) -> dict | None:
    x = x[np.isfinite(x)]
    if not len(x):
        return None
    return {"mean": float(x.mean()), "median": float(np.median(x)),
            "p95": float(np.percentile(x, 95)), "max": float(x.max())}


def fault_rows(df: pd.DataFrame) -> pd.DataFrame:
    parts = []
    j = 0
    while f"f{j}_surface" in df.columns:
        sub = df[["run", "status"] + [c for c in df.columns if c.startswith(f"f{j}_")]].copy()
        sub.columns = [c.removeprefix(f"f{j}_") for c in sub.columns]
        sub["slot"] = j
        parts.append(sub[sub["surface"].notna()])
        j += 1
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def tolerable_noise(df: pd.DataFrame, faults: pd.DataFrame, threshold_db: float) -> dict | None:
    """The varied noise where the capacity factor first crosses the threshold, linearly
    interpolated between the two runs around the crossing (runs in index order)."""
    cols = {k: v for k, v in NOISE_KEYS.items() if v in df.columns}
    if not cols or faults.empty:
        return None
    cap = faults.groupby("run")["capacity_db"].max().reindex(df["run"]).to_numpy(float)
    for i in range(1, len(cap)):
        a, b = cap[i - 1], cap[i]
        if np.isfinite(a) and np.isfinite(b) and a < threshold_db <= b:
            w = (threshold_db - a) / (b - a)
            return {k: float(df[c].iloc[i - 1] + w * (df[c].iloc[i] - df[c].iloc[i - 1]))
                    for k, c in cols.items()}
    return None


def summarise(spec, csv_path: Path, *, wall_s: float, sweep_file: str) -> dict:
    df = pd.read_csv(csv_path, keep_default_na=True)
    faults = fault_rows(df)
    surfaces = {}
    for surf in ("aileron", "elevator"):
        sub = faults[faults["surface"].map(CHANNEL) == surf] if not faults.empty else faults
        if sub.empty:
            continue
        ok = sub[sub["status"] == "ok"]
        det = ok["detected"].astype(str).str.lower() == "true"
        iso = ok["isolated_as"].astype(str)
        rms = ok["estimate_rms_deg"].to_numpy(float)
        capd = ok["capacity_db"].to_numpy(float)
        runs_surf = df[df["run"].isin(sub["run"])].sort_values("run")
        surfaces[surf] = {
            "faults": int(len(sub)),
            "rms_deg_max": float(np.nanmax(rms)) if np.isfinite(rms).any() else None,
            "rms_deg_mean": float(np.nanmean(rms)) if np.isfinite(rms).any() else None,
            "capacity_db_max": float(np.nanmax(capd)) if np.isfinite(capd).any() else None,
            "tolerable_noise": tolerable_noise(runs_surf, ok, spec.capacity_threshold_db),
            "detection_rate": float(det.mean()) if len(ok) else None,
            "misisolation_rate": float((det & (iso != surf)).sum() / det.sum())
            if det.sum() else None,
            "delay_s": _stats(ok.loc[det, "delay_s"].to_numpy(float)),
        }
    ok_runs = df[df["status"] == "ok"]
    hours = ok_runs["flown_s"].astype(float).sum() / 3600.0
    confusion: dict[str, dict[str, int]] = {}
    for _, r in df[df["status"] == "ok"].iterrows():
        first = faults[(faults["run"] == r["run"]) & (faults["slot"] == 0)] \
            if not faults.empty else faults
        if len(first):
            truth = CHANNEL.get(str(first["surface"].iloc[0]), "none")
            d = first["isolated_as"].iloc[0]
            declared = str(d) if isinstance(d, str) and d else "none"
        else:
            truth = "none"
            fa = r.get("first_false_alarm")
            declared = str(fa) if isinstance(fa, str) and fa else "none"
        confusion.setdefault(truth, {}).setdefault(declared, 0)
        confusion[truth][declared] += 1
    return {
        "sweep": spec.name, "sweep_file": sweep_file, "seed": spec.seed, "runs": int(len(df)),
        "failed": int((df["status"] != "ok").sum()), "wall_s": round(wall_s, 3),
        "capacity_threshold_db": spec.capacity_threshold_db,
        "surfaces": surfaces,
        "false_alarms_per_hour": float(ok_runs["false_alarm_count"].sum() / hours)
        if hours > 0 else None,
        "confusion": confusion,
    }
