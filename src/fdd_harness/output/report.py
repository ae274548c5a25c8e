"""Plots from a run's CSV and summary (the paper's Fig. 2-7, and a zoom on each onset), and a
replay's declarations. Every figure follows :mod:`fdd_harness.output.style` (colours, words,
legends, file format) and is written atomically.

Each time axis spans the whole flight; fault windows are shaded grey, each onset is a dashed
line, each detection a dash-dot one and each clearing a dotted one; declarations are filled
in their mode's colour, the same colour as the mode's probability line.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from fdd_harness.estimation.model import STATE_NAMES  # noqa: E402
from fdd_harness.output import style  # noqa: E402
from fdd_harness.output.style import PNG, FigureFile, save_figure  # noqa: E402
from fdd_harness.scoring import fault_scores  # noqa: E402
from fdd_harness.vocabulary import (  # noqa: E402
    BANK_MODES,
    NO_FAULT,
    SURFACE_MODE,
    mode_surfaces,
)

ZOOM_S = (-1.0, 3.0)
#: Each state's words on an axis (the symbol in brackets), its unit and its scale from SI.
STATE_AXES = {"u_mps": ("forward speed [u]", "m/s", 1.0),
              "v_mps": ("side speed [v]", "m/s", 1.0),
              "w_mps": ("vertical speed [w]", "m/s", 1.0),
              "p_rad_s": ("roll rate [p]", "deg/s", 180 / np.pi),
              "q_rad_s": ("pitch rate [q]", "deg/s", 180 / np.pi),
              "r_rad_s": ("yaw rate [r]", "deg/s", 180 / np.pi),
              "phi_rad": ("roll angle [phi]", "deg", 180 / np.pi),
              "theta_rad": ("pitch angle [theta]", "deg", 180 / np.pi)}
#: The legend's words for the fault marks (one entry each, whichever fault drew them).
MARKS = {"window": "fault window", "onset": "fault onset",
         "detected": "detection (first declaration naming the surface)",
         "cleared": "declaration cleared after the fault"}
#: A mode name as a record may hold it: lower-case words joined by ``_`` and ``+``.
MODE_NAME = re.compile(r"^[a-z0-9_]+(\+[a-z0-9_]+)*$")


def _mark_faults(ax, faults, surface_mode=None, *, detection=True, clearing=True):
    """Shade each fault window; dashed line at the onset, dash-dot at the detection, dotted
    where the declaration cleared (each labelled once a figure by :func:`_legend`)."""
    for f in faults:
        mode = SURFACE_MODE.get(f.surface, f.surface)
        if (surface_mode is not None and mode != surface_mode) or not f.reached:
            continue
        ax.axvspan(f.start_s, f.end_s, **style.FAULT_SHADE, label=MARKS["window"])
        ax.axvline(f.start_s, color="k", ls="--", lw=0.9, label=MARKS["onset"])
        if detection and f.detected and f.detection_delay_s is not None:
            ax.axvline(f.start_s + f.detection_delay_s, color="k", lw=1.3, ls="-.",
                       label=MARKS["detected"])
            if clearing and f.time_to_clear_s is not None:
                ax.axvline(f.end_s + f.time_to_clear_s, color="k", lw=1.1, ls=":",
                           label=MARKS["cleared"])


def _mark_end(ax, summary, t_end):
    """A failed run's end, where the record stops."""
    if summary.get("status", "ok") != "ok":
        ax.axvline(t_end, color=style.FAILED_END, lw=2.0, label="run ended (failed)")


def _fill_modes(ax, t, modes, lo=0.0, hi=1.0, *, what="declared"):
    """Fill the time each mode other than ``none`` holds, in the mode's colour."""
    for mode in dict.fromkeys(modes):
        if mode == NO_FAULT or mode == "nan":
            continue
        on = modes == mode
        ax.fill_between(t, lo, hi, where=on, color=style.colour(mode), alpha=0.35,
                        step="post", lw=0, label=f"{what} {mode}")


def _whole_flight(axes, t):
    for ax in np.ravel(axes):
        ax.set_xlim(float(t[0]), float(t[-1]))


def _finish_over_time(fig, axes, t, summary, what: str, path: Path, file: FigureFile) -> Path:
    """A figure of stacked panels over the flight's time: the whole flight on every axis,
    time under the last, the title (``what``) over the first, one legend, written."""
    _whole_flight(axes, t)
    axes[-1].set_xlabel(style.words("t_s"))
    axes[0].set_title(style.run_title(summary, what), fontsize=10)
    style.figure_legend(fig, axes)
    return save_figure(fig, path, file)


RUN_COLUMNS = ("t_s", "declared_mode", *(
    f"{s}_{w}_deg" for s in ("aileron", "elevator") for w in ("cmd", "true")))


def prob_modes(df: pd.DataFrame) -> list[str]:
    """The modes whose probabilities a run's CSV holds (none for a detector without them)."""
    return [m for m in BANK_MODES if f"p_filtered_{m}" in df.columns]


def check_run_files(out_dir: str | Path) -> None:
    """Raise ValueError unless ``DIR`` holds a readable run output (the columns the plots
    need, numeric and finite times in order, known modes, a summary with its scores)."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    if not isinstance(summary, dict) or "scenario" not in summary or "seed" not in summary:
        raise ValueError("summary.json is not a run summary")
    df = pd.read_csv(out_dir / "timeseries.csv")
    missing = [c for c in RUN_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"timeseries.csv lacks columns {missing[:4]}")
    t = pd.to_numeric(df["t_s"], errors="coerce").to_numpy(float)
    if len(t) < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise ValueError("timeseries.csv: t_s is not an increasing series of times")
    for col in [c for c in df.columns if c in ("declared_mode", "true_mode")
                or c.startswith("declared_mode_")]:
        bad = sorted({v for v in df[col].astype(str) if not MODE_NAME.match(v)})
        if bad:
            raise ValueError(f"timeseries.csv: {col} holds {bad[:3]}, not mode names")
    numeric = [*RUN_COLUMNS[2:], *(f"p_{st}_{m}" for st in ("raw", "filtered", "decided")
                                   for m in prob_modes(df))]
    for c in numeric:
        if pd.to_numeric(df[c], errors="coerce").isna().all():
            raise ValueError(f"timeseries.csv: column {c} holds no numbers")


def run_plots(out_dir: str | Path, file: FigureFile = PNG) -> list[Path]:
    """Draw the run plots from ``DIR/timeseries.csv`` and ``DIR/summary.json`` into
    ``DIR/plots`` (in ``file``'s format); returns the paths written."""
    out_dir = Path(out_dir)
    df = pd.read_csv(out_dir / "timeseries.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    if not isinstance(summary, dict):
        raise ValueError(f"summary.json: {type(summary).__name__}; expected a run's summary")
    faults = fault_scores(summary, "summary.json")
    fdd = (summary.get("config") or {}).get("fdd", {})
    plots = out_dir / "plots"
    written = [_surfaces(df, summary, faults, plots / "surfaces", file)]
    modes = prob_modes(df)
    if modes:
        written.append(_probabilities(df, summary, faults, fdd, modes, plots, file))
    others = [c for c in df.columns if c.startswith("declared_mode_")]
    if others:
        written.append(_detectors(df, summary, faults, others, plots / "detectors", file))
    written.append(_states(df, summary, faults, plots / "states", file))
    zoomed = [f for f in faults if f.reached]
    if zoomed:
        written.append(_onsets(df, summary, zoomed, plots / "onsets", file))
    return written


def _surfaces(df, summary, faults, path: Path, file: FigureFile) -> Path:
    """Each monitored surface: commanded, true and the fault filter's estimate."""
    t = df["t_s"].to_numpy()
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for ax, surf in zip(axes, ("aileron", "elevator"), strict=True):
        _mark_faults(ax, faults, surf)
        ax.plot(t, df[f"{surf}_cmd_deg"], color=style.COMMANDED, lw=0.8, label="commanded")
        ax.plot(t, df[f"{surf}_true_deg"], color=style.TRUE, lw=1.2,
                label="true (effective)")
        ax.plot(t, df[f"{surf}_est_deg"], color=style.colour(surf), lw=1.0, ls="--",
                label=f"{surf} estimate (its fault filter)")
        ax.set_ylabel(f"{surf} deflection (deg)")
        _mark_end(ax, summary, t[-1])
        ax.grid(alpha=0.3)
    return _finish_over_time(fig, axes, t, summary, "control surfaces, commanded, true and "
                             "estimated", path, file)


def _probabilities(df, summary, faults, fdd, modes, plots: Path, file: FigureFile) -> Path:
    t = df["t_s"].to_numpy()
    decl = df["declared_mode"].astype(str).to_numpy()
    fig, axes = plt.subplots(4, 1, figsize=(11, 9), sharex=True)
    stages = (("raw", "raw"), ("filtered", "moving average"), ("decided", "decided"))
    for ax, (stage, words) in zip(axes[:3], stages, strict=True):
        _mark_faults(ax, faults)
        for mode in modes:
            ax.plot(t, df[f"p_{stage}_{mode}"], color=style.colour(mode), lw=1.0,
                    label=f"probability of {mode}")
        ax.set_ylabel(f"probability,\n{words}")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    if "confirm_probability" in fdd:
        axes[2].axhline(fdd["confirm_probability"], color=style.THRESHOLD, ls=":", lw=1.2,
                        label=f"confirmation probability {fdd['confirm_probability']:g} "
                        f"held {fdd.get('confirm_samples', '?')} samples")
    _fill_modes(axes[2], t, decl)
    ax = axes[3]
    if "decision_ratio" in df:
        ratio = df["decision_ratio"].to_numpy(float)
        ax.semilogy(t, np.clip(ratio, 1.0, 1e6), color=style.MEASURED, lw=0.9,
                    label="probability ratio, largest to second (PH)")
    if "ratio_threshold" in fdd:
        ax.axhline(fdd["ratio_threshold"], color=style.THRESHOLD, ls="--", lw=1.2,
                   label=f"ratio threshold {fdd['ratio_threshold']:g} (PT)")
    _mark_faults(ax, faults)
    ax.set_ylabel("probability ratio\n(largest / second)")
    ax.grid(alpha=0.3)
    for a in axes:
        _mark_end(a, summary, t[-1])
    return _finish_over_time(fig, axes, t, summary, "mode probabilities (raw, moving "
                             "average, decided) and the decision ratio",
                             plots / "probabilities", file)


def _detectors(df, summary, faults, columns: list[str], path: Path,
               file: FigureFile = PNG) -> Path:
    """A strip per detector (the primary first): its declared mode over the whole flight,
    against the true mode, fault windows shaded."""
    t = df["t_s"].to_numpy()
    cols = ["declared_mode", *columns]
    names = [(summary.get("config") or {}).get("fdd", {}).get("name") or "primary",
             *(c.removeprefix("declared_mode_") for c in columns)]
    fig, axes = plt.subplots(len(cols) + 1, 1, figsize=(11, 1.0 + 0.75 * (len(cols) + 1)),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    truth = df["true_mode"].astype(str).to_numpy() if "true_mode" in df else None
    bare = [dataclasses.replace(f, detected=False) for f in faults]  # onsets: delays differ
    for ax, col, name in zip(axes[1:], cols, names, strict=True):
        _mark_faults(ax, faults if col == "declared_mode" else bare)
        _fill_modes(ax, t, df[col].astype(str).to_numpy(), what="mode")
        ax.set_yticks([])
        ax.set_ylabel(name, rotation=0, ha="right", va="center", fontsize=8)
    if truth is not None:
        _fill_modes(axes[0], t, truth, what="mode")
    _mark_faults(axes[0], bare)
    axes[0].set_yticks([])
    axes[0].set_ylabel("true mode", rotation=0, ha="right", va="center", fontsize=8)
    return _finish_over_time(fig, axes, t, summary, "declared mode of each detector "
                             "against the true mode", path, file)


def _states(df, summary, faults, path: Path, file: FigureFile) -> Path:
    t = df["t_s"].to_numpy()
    fig, axes = plt.subplots(4, 2, figsize=(13, 9), sharex=True)
    for ax, name in zip(axes.T.ravel(), STATE_NAMES, strict=True):
        words, unit, scale = STATE_AXES[name]
        _mark_faults(ax, faults, detection=False)
        ax.plot(t, df[f"meas_{name}"] * scale, color=style.MEASURED, lw=0.6, label="measured")
        if f"true_{name}" in df:
            ax.plot(t, df[f"true_{name}"] * scale, color=style.TRUE, lw=0.9, label="true")
        ax.plot(t, df[f"est_{name}"] * scale, color=style.FUSED, lw=1.0, ls="--",
                label="fused estimate")
        ax.set_ylabel(f"{words} ({unit})", fontsize=9)
        ax.grid(alpha=0.3)
    _whole_flight(axes, t)
    for ax in axes[-1]:
        ax.set_xlabel(style.words("t_s"))
    fig.suptitle(style.run_title(summary, "true, measured and fused states"))
    style.figure_legend(fig, axes.ravel())
    return save_figure(fig, path, file)


def _onsets(df: pd.DataFrame, summary: dict, faults: list[dict], path: Path,
            file: FigureFile) -> Path:
    """A column per fault: onset - 1 s to + 3 s, surface and filtered probabilities."""
    t = df["t_s"].to_numpy()
    decl = df["declared_mode"].astype(str).to_numpy()
    n = len(faults)
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n + 2.2, 6), squeeze=False)
    for j, f in enumerate(faults):
        lo, hi = f.start_s + ZOOM_S[0], f.start_s + ZOOM_S[1]
        w = (t >= lo) & (t <= hi)
        mode = SURFACE_MODE.get(f.surface)
        a1, a2 = axes[0, j], axes[1, j]
        surf = mode if mode in ("aileron", "elevator") else "aileron"  # a rudder fault:
        a1.plot(t[w], df.loc[w, f"{surf}_cmd_deg"], color=style.COMMANDED, lw=0.8,  # the
                label="commanded")  # aileron, which fights it
        a1.plot(t[w], df.loc[w, f"{surf}_true_deg"], color=style.TRUE, lw=1.2,
                label="true (effective)")
        a1.plot(t[w], df.loc[w, f"{surf}_est_deg"], color=style.colour(surf), ls="--",
                lw=1.0, label=f"{surf} estimate (its fault filter)")
        a1.set_ylabel(f"{surf} deflection (deg)")
        for mname in prob_modes(df):
            a2.plot(t[w], df.loc[w, f"p_filtered_{mname}"], color=style.colour(mname),
                    lw=1.0, label=f"probability of {mname} (moving average)")
        _fill_modes(a2, t[w], decl[w])
        a2.set_ylim(-0.05, 1.05)
        a2.set_xlabel(style.words("t_s"))
        if j == 0:
            a2.set_ylabel("probability,\nmoving average")
        for a in (a1, a2):
            _mark_faults(a, [f], clearing=False)  # the clearing is past the zoom
            a.set_xlim(lo, hi)
            a.grid(alpha=0.3)
        verdict = (f"detected after {f.detection_delay_s:.2f} s" if f.detected else
                   "not detected" if f.detectable else "no mode for this surface")
        names = [m for m in ("aileron", "elevator") if m in mode_surfaces(
            (f.first_declaration or {}).get("mode", "none"))]
        first = f" (first: {'+'.join(names)})" if names and not f.detected else ""
        a1.set_title(f"{f.surface} {f.kind.replace('_', ' ')} at {f.start_s:g} s"
                     f"\n{verdict}{first}", fontsize=9)
    fig.suptitle(style.run_title(summary, f"each fault onset, {ZOOM_S[0]:+g} s to "
                                 f"{ZOOM_S[1]:+g} s"))
    fig.tight_layout()
    style.figure_legend(fig, axes.ravel())
    return save_figure(fig, path, file)


def replay_plots(out_dir: str | Path, file: FigureFile = PNG) -> list[Path]:
    """A replay's plot: every detector's declared mode over the log (against its true mode
    when known)."""
    out_dir = Path(out_dir)
    df = pd.read_csv(out_dir / "declarations.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    if not isinstance(summary, dict):
        raise ValueError(f"summary.json: {type(summary).__name__}; expected a replay's summary")
    if len(df) != summary.get("rows") or "t_since_start_s" not in df:
        raise ValueError(f"declarations.csv holds {len(df)} rows, summary.json says "
                         f"{summary.get('rows')}")
    df["t_s"] = df["t_since_start_s"]  # the time the scores and fault windows are in
    summary = {**summary, "scenario": f"replay of {Path(summary.get('log_file') or 'a log').name}",
               "seed": None}
    others = [c for c in df.columns if c.startswith("declared_mode_")]
    faults = fault_scores(summary, "summary.json")
    return [_detectors(df, summary, faults, others,
                       out_dir / "plots" / "detectors", file)]
