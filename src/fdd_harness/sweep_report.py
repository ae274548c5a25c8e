"""Sweep plots (paper Fig. 8 and 9 against the ramped noise, delays, confusion) from
``runs.csv`` and ``summary.json``. Failed runs are left out of every plot, as out of every
rate; the figures say how many."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from fdd_harness.report import save_figure  # noqa: E402
from fdd_harness.scoring import MISSED, MODE_SURFACES, STANDING, SURFACE_MODE  # noqa: E402
from fdd_harness.sweep_stats import read_runs, scored_runs  # noqa: E402

COLORS = {"aileron": "tab:blue", "elevator": "tab:red"}


def _title(summary: dict, what: str) -> str:
    presets = ", ".join(summary.get("presets") or []) or "?"
    failed = summary.get("failed", 0)
    note = f"; {failed} failed run(s) left out" if failed else ""
    return (f"{summary['sweep']} (preset {presets}, seed {summary['seed']}): {what}"
            f"\n{summary.get('ok', '?')} ok runs{note}")


def check_sweep_files(out_dir: str | Path) -> None:
    """Raise ValueError unless ``DIR`` holds a readable sweep output."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    if not isinstance(summary, dict) or "sweep" not in summary or "confusion" not in summary:
        raise ValueError("summary.json is not a sweep summary")
    df = read_runs(out_dir / "runs.csv")
    for c in ("run", "status", "flown_s"):
        if c not in df.columns:
            raise ValueError(f"runs.csv lacks the column {c}")
    if df.empty:
        raise ValueError("runs.csv holds no runs")
    if pd.to_numeric(df["run"], errors="coerce").isna().any():
        raise ValueError("runs.csv: a run index is not a number")
    for c in df.columns:
        if c.endswith(("_delay_s", "_start_s", "flown_s", "capacity_db", "rms_deg")):
            v = pd.to_numeric(df[c], errors="coerce")
            if (v.isna() & df[c].notna()).any():
                raise ValueError(f"runs.csv: column {c} holds something that is not a number")
    if int(summary.get("runs", -1)) != len(df):
        raise ValueError(f"summary.json counts {summary.get('runs')} runs, runs.csv holds "
                         f"{len(df)}")


def sweep_plots(out_dir: str | Path) -> list[Path]:
    out_dir = Path(out_dir)
    df = read_runs(out_dir / "runs.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    runs = [r for r in scored_runs(df) if r["status"] == "ok"]
    ramp = [k for k in summary.get("ramped", []) if k in df.columns]
    xkey = ramp[0] if ramp else "run"
    xlabel = xkey if ramp else "run index"
    if ramp and len(ramp) > 1:
        xlabel += " (also ramped: " + ", ".join(ramp[1:]) + ")"
    plots = out_dir / "plots"
    written = []

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for surf in MODE_SURFACES:
        pts = sorted((float(r[xkey]), f.get("estimate_rms_deg"), f.get("capacity_db"))
                     for r in runs for f in r["faults"]
                     if SURFACE_MODE[f["surface"]] == surf and r.get(xkey) is not None)
        if pts:
            x = [p[0] for p in pts]
            a1.plot(x, [np.nan if p[1] is None else p[1] for p in pts], "o-", ms=3,
                    color=COLORS[surf], label=surf)
            a2.plot(x, [np.nan if p[2] is None else p[2] for p in pts], "o-", ms=3,
                    color=COLORS[surf], label=surf)
    a2.axhline(summary["capacity_threshold_db"], color="k", ls="--", lw=1,
               label=f"threshold {summary['capacity_threshold_db']:g} dB")
    a1.set_ylabel("estimate RMS (deg)")
    a2.set_ylabel("capacity factor (dB)")
    a2.set_xlabel(xlabel)
    a1.set_title(_title(summary, "surface estimate accuracy"), fontsize=9)
    if not runs:
        a1.text(0.5, 0.5, "no ok runs", transform=a1.transAxes, ha="center")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, plots / "rms_capacity.png")
    written.append(plots / "rms_capacity.png")

    fig, ax = plt.subplots(figsize=(8, 4.2))
    delays = {s: [f["detection_delay_s"] for r in runs for f in r["faults"]
                  if SURFACE_MODE[f["surface"]] == s and f.get("detected")
                  and f.get("detection_delay_s") is not None] for s in MODE_SURFACES}
    top = max([max(d) for d in delays.values() if d] or [1.0])
    bins = np.arange(0.0, top + 0.05, 0.02) if top <= 3 else np.linspace(0.0, top, 60)
    for surf, d in delays.items():
        if d:
            ax.hist(d, bins=bins, alpha=0.6, color=COLORS[surf],
                    label=f"{surf} ({len(d)} detected)")
    ax.set_xlabel("detection delay (s)  [bin width %.2f s]" % (bins[1] - bins[0]))
    ax.set_ylabel("faults")
    ax.set_title(_title(summary, "detection delays"), fontsize=9)
    if any(delays.values()):
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, plots / "delays.png")
    written.append(plots / "delays.png")

    conf = summary.get("confusion", {})
    rows = [t for t in (*MODE_SURFACES, "rudder") if t in conf] + \
        sorted(t for t in conf if t not in (*MODE_SURFACES, "rudder"))
    declared = sorted({c for v in conf.values() for c in v} - {MISSED, STANDING},
                      key=lambda c: (c.count("+"), c))
    cols = declared + [STANDING, MISSED]  # always shown, zero or not
    m = np.array([[conf.get(t, {}).get(c, 0) for c in cols] for t in rows]).reshape(
        len(rows), len(cols))
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * max(len(cols), 1), 1.6 + 0.7 * max(len(rows), 1)))
    ax.imshow(m if m.size else np.zeros((1, 1)), cmap="Blues")
    for i in range(len(rows)):
        for j in range(len(cols)):
            ax.text(j, i, str(m[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(cols)), [c.replace(" ", "\n") for c in cols], fontsize=8)
    ax.set_yticks(range(len(rows)), rows)
    ax.set_xlabel("first declaration in the fault window")
    ax.set_ylabel("true fault")
    free = summary.get("fault_free_runs", 0)
    ax.set_title(_title(summary, "faults") + f"\nfault-free runs: {free}, "
                 f"{summary.get('fault_free_runs_with_false_alarm', 0)} with a false alarm",
                 fontsize=8)
    save_figure(fig, plots / "confusion.png")
    written.append(plots / "confusion.png")
    return written
