"""Plots from a run's CSV and summary (the paper's Fig. 2-7); the only module that imports
matplotlib. Every figure is written atomically."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from fdd_harness.classifier import MODES  # noqa: E402
from fdd_harness.faults import CHANNEL  # noqa: E402
from fdd_harness.model import STATE_NAMES  # noqa: E402
from fdd_harness.record import atomic_write  # noqa: E402

COLORS = {"none": "tab:green", "aileron": "tab:blue", "elevator": "tab:red"}


def save_figure(fig, path: Path) -> None:
    atomic_write(path, lambda p: fig.savefig(p, dpi=110, bbox_inches="tight", format="png"))
    plt.close(fig)


def _shade(ax, faults, channel=None):
    for f in faults:
        if channel is None or CHANNEL[f["surface"]] == channel:
            ax.axvspan(f["start_s"], f["end_s"], color=COLORS.get(CHANNEL[f["surface"]], "grey"),
                       alpha=0.12, lw=0)


def run_plots(out_dir: str | Path) -> list[Path]:
    """Draw the run plots from ``DIR/timeseries.csv`` and ``DIR/summary.json``."""
    out_dir = Path(out_dir)
    df = pd.read_csv(out_dir / "timeseries.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    faults = summary.get("faults", [])
    t = df["t_s"].to_numpy()
    plots = out_dir / "plots"
    written = []

    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for ax, surf in zip(axes, ("aileron", "elevator"), strict=True):
        _shade(ax, faults, surf)
        ax.plot(t, df[f"{surf}_cmd_deg"], color="grey", lw=0.8, label="commanded")
        ax.plot(t, df[f"{surf}_true_deg"], color="k", lw=1.2, label="true (effective)")
        ax.plot(t, df[f"{surf}_est_deg"], color=COLORS[surf], lw=1.0, ls="--",
                label=f"UKF estimate ({surf} filter)")
        ax.set_ylabel(f"{surf} (deg)")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"{summary['scenario']}: actuator estimates (fault windows shaded)")
    save_figure(fig, plots / "surfaces.png")
    written.append(plots / "surfaces.png")

    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for ax, stage in zip(axes, ("raw", "filtered", "decided"), strict=True):
        _shade(ax, faults)
        for mode in MODES:
            ax.plot(t, df[f"p_{stage}_{mode}"], color=COLORS[mode], lw=1.0, label=mode)
        ax.set_ylabel(f"{stage} P")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    decl = df["declared_mode"].astype(str).to_numpy()
    for mode in ("aileron", "elevator"):
        on = decl == mode
        if on.any():
            axes[2].fill_between(t, 0, 1, where=on, color=COLORS[mode], alpha=0.25,
                                 step="mid", label=f"declared {mode}")
    axes[0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[2].legend(loc="center right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("mode probabilities: raw, moving-average filtered, after the decision")
    save_figure(fig, plots / "probabilities.png")
    written.append(plots / "probabilities.png")

    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for ax, name in zip(axes.T.ravel(), STATE_NAMES, strict=True):
        scale = 1.0 if name.endswith("mps") else 180 / np.pi
        unit = "m/s" if name.endswith("mps") else ("deg/s" if name.endswith("rad_s") else "deg")
        _shade(ax, faults)
        ax.plot(t, df[f"meas_{name}"] * scale, color="0.6", lw=0.6, label="measured")
        ax.plot(t, df[f"est_{name}"] * scale, color="tab:purple", lw=1.0, label="fused estimate")
        ax.set_ylabel(f"{name.split('_')[0]} ({unit})")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("measured and estimated states")
    save_figure(fig, plots / "states.png")
    written.append(plots / "states.png")
    return written
