"""Sweep plots (paper Fig. 8 and 9, delays, confusion) from ``runs.csv`` and
``summary.json``."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from fdd_harness.faults import CHANNEL  # noqa: E402
from fdd_harness.report import save_figure  # noqa: E402
from fdd_harness.sweep_stats import fault_rows  # noqa: E402


def sweep_plots(out_dir: str | Path) -> list[Path]:
    out_dir = Path(out_dir)
    df = pd.read_csv(out_dir / "runs.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    faults = fault_rows(df)
    plots = out_dir / "plots"
    written = []
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for surf, color in (("aileron", "tab:blue"), ("elevator", "tab:red")):
        sub = faults[faults["surface"].map(CHANNEL) == surf] if not faults.empty else faults
        if len(sub):
            a1.plot(sub["run"], sub["estimate_rms_deg"], "o-", ms=3, color=color, label=surf)
            a2.plot(sub["run"], sub["capacity_db"], "o-", ms=3, color=color, label=surf)
    a2.axhline(summary["capacity_threshold_db"], color="k", ls="--", lw=1, label="threshold")
    a1.set_ylabel("estimate RMS (deg)")
    a2.set_ylabel("capacity factor (dB)")
    a2.set_xlabel("run index (noise rises with it where varied)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    save_figure(fig, plots / "rms_capacity.png")
    written.append(plots / "rms_capacity.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    if not faults.empty:
        det = faults["detected"].astype(str).str.lower() == "true"
        for surf, color in (("aileron", "tab:blue"), ("elevator", "tab:red")):
            d = faults.loc[det & (faults["surface"].map(CHANNEL) == surf), "delay_s"]
            d = d.to_numpy(float)
            if len(d):
                ax.hist(d, bins=20, alpha=0.6, color=color, label=surf)
    ax.set_xlabel("detection delay (s)")
    ax.set_ylabel("faults")
    ax.legend(fontsize=8)
    save_figure(fig, plots / "delays.png")
    written.append(plots / "delays.png")

    conf = summary.get("confusion", {})
    labels = ["none", "aileron", "elevator", "rudder"]
    labels = [lab for lab in labels if lab in conf or any(lab in v for v in conf.values())]
    m = np.array([[conf.get(t, {}).get(d, 0) for d in labels] for t in labels])
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.imshow(m, cmap="Blues")
    for i in range(len(labels)):
        for j in range(len(labels)):
            ax.text(j, i, str(m[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(labels)), labels)
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("declared")
    ax.set_ylabel("true")
    save_figure(fig, plots / "confusion.png")
    written.append(plots / "confusion.png")
    return written
