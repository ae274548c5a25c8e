"""Sweep plots (paper Fig. 8 and 9 against the ramped noise, delays, confusion) from
``runs.jsonl`` and ``summary.json``, in the style of :mod:`fdd_harness.output.style`. Failed
runs are left out of every plot, as out of every rate; the figures say how many."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, NullFormatter  # noqa: E402

from fdd_harness.output import style  # noqa: E402
from fdd_harness.output.search_report import Score, parameter_figure  # noqa: E402
from fdd_harness.output.style import PNG, FigureFile, save_figure  # noqa: E402
from fdd_harness.rows import read_records, scored_runs  # noqa: E402
from fdd_harness.scoring import MISSED, SCORED, STANDING, fault_scores  # noqa: E402
from fdd_harness.vocabulary import MODE_SURFACES, SURFACE_MODE  # noqa: E402


def _title(summary: dict, what: str) -> str:
    presets = ", ".join(p for p in summary.get("presets") or [] if p)
    failed, lost = summary.get("failed", 0), summary.get("lost", 0)
    note = (f"; {lost} lost aircraft scored for what they flew" if lost else "") + \
        (f"; {failed} failed run(s) left out" if failed else "")
    seed = summary.get("seed")
    head = style.title(f"sweep {summary['sweep']}", f"preset {presets}" if presets else None,
                       None if seed is None else f"seed {seed}", what=what)
    ok = summary.get("ok")
    return head + (f"\nn = {ok} ok runs{note}" if ok is not None else "")


def check_sweep_files(out_dir: str | Path) -> None:
    """Raise ValueError unless ``DIR`` holds a readable sweep output."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    if not isinstance(summary, dict) or "sweep" not in summary or "confusion" not in summary:
        raise ValueError("summary.json is not a sweep summary")
    records = read_records(out_dir / "runs.jsonl")  # each record's scores checked there
    if not records:
        raise ValueError("runs.jsonl holds no runs")
    for r in records:
        if not isinstance(r.get("status"), str) or not isinstance(r.get("values", {}), dict):
            raise ValueError(f"runs.jsonl: run {r.get('run')} is not a run record")
    if int(summary.get("runs", -1)) != len(records):
        raise ValueError(f"summary.json counts {summary.get('runs')} runs, runs.jsonl holds "
                         f"{len(records)}")


def sweep_plots(out_dir: str | Path, file: FigureFile = PNG) -> list[Path]:
    """Draw a sweep folder's figures into ``DIR/plots`` (in ``file``'s format); returns the
    paths written."""
    out_dir = Path(out_dir)
    records = read_records(out_dir / "runs.jsonl")
    summary = json.loads((out_dir / "summary.json").read_text())
    runs = [r for r in scored_runs(records) if r["status"] in SCORED]
    ramp = [k for k in summary.get("ramped", []) if any(k in r for r in runs)]
    xkey = ramp[0] if ramp else "run"
    xlabel = style.words(xkey) if ramp else "run number"
    if ramp and len(ramp) > 1:
        xlabel += "\n(ramped with it: " + ", ".join(style.words(k) for k in ramp[1:]) + ")"
    plots = out_dir / "plots"
    written = []

    if ramp:  # values ramped in run order: scores along the ramp, as the paper's Fig. 8-9
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
        for surf in MODE_SURFACES:
            pts = sorted((float(r[xkey]), f.estimate_rms_deg, f.capacity_db)
                         for r in runs for f in fault_scores(r)
                         if SURFACE_MODE[f.surface] == surf and r.get(xkey) is not None)
            if pts:
                x = [p[0] for p in pts]
                a1.plot(x, [np.nan if p[1] is None else p[1] for p in pts], "o-", ms=3,
                        color=style.colour(surf), label=f"{surf} faults (n={len(pts)})")
                a2.plot(x, [np.nan if p[2] is None else p[2] for p in pts], "o-", ms=3,
                        color=style.colour(surf), label=f"{surf} faults (n={len(pts)})")
        a2.axhline(summary["capacity_threshold_db"], color="k", ls="--", lw=1,
                   label=f"capacity threshold {summary['capacity_threshold_db']:g} dB")
        a1.set_ylabel(style.words("estimate_rms_deg"))
        a2.set_ylabel(style.words("capacity_db"))
        a2.set_xlabel(xlabel)
        a1.set_title(_title(summary, "surface estimate accuracy along the ramp"), fontsize=9)
        if not runs:
            a1.text(0.5, 0.5, "no ok runs", transform=a1.transAxes, ha="center")
        for a in (a1, a2):
            a.grid(alpha=0.3)
        style.figure_legend(fig, (a1, a2))
        written.append(save_figure(fig, plots / "rms_capacity", file))
    else:  # values drawn at random: each score against each varied value, as points
        written.append(_parameters(summary, records, runs, plots / "parameters", file))

    fig, ax = plt.subplots(figsize=(8, 4.2))
    delays = {s: [f.detection_delay_s for r in runs for f in fault_scores(r)
                  if SURFACE_MODE[f.surface] == s and f.detected
                  and f.detection_delay_s is not None] for s in MODE_SURFACES}
    top = max([max(d) for d in delays.values() if d] or [1.0])
    bins = np.arange(0.0, top + 0.05, 0.02) if top <= 3 else np.linspace(0.0, top, 60)
    for surf, d in delays.items():
        if d:
            ax.hist(d, bins=bins, alpha=0.6, color=style.colour(surf),
                    label=f"{surf} faults detected (n={len(d)})")
    ax.set_xlabel(f"{style.words('detection_delay_s')}, bins of {bins[1] - bins[0]:.2f} s")
    ax.set_ylabel("faults (count)")
    style.integer_ticks(ax, "y")
    total = sum(len(d) for d in delays.values())
    ax.set_title(_title(summary, f"detection delays of the {total} detected faults"),
                 fontsize=9)
    if not total:
        ax.text(0.5, 0.5, "no fault detected", transform=ax.transAxes, ha="center")
    style.figure_legend(fig, [ax])
    written.append(save_figure(fig, plots / "delays", file))

    conf = summary.get("confusion", {})
    rows = [t for t in (*MODE_SURFACES, "rudder") if t in conf] + \
        sorted(t for t in conf if t not in (*MODE_SURFACES, "rudder"))
    declared = sorted({c for v in conf.values() for c in v} - {MISSED, STANDING},
                      key=lambda c: (c.count("+"), c))
    cols = declared + [STANDING, MISSED]  # always shown, zero or not
    m = np.array([[conf.get(t, {}).get(c, 0) for c in cols] for t in rows]).reshape(
        len(rows), len(cols))
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * max(len(cols), 1), 1.6 + 0.7 * max(len(rows), 1)))
    image = ax.imshow(m if m.size else np.zeros((1, 1)), cmap="Blues", vmin=0)
    for i in range(len(rows)):
        for j in range(len(cols)):
            ax.text(j, i, str(m[i, j]), ha="center", va="center",
                    color=style.text_colour_on(image.cmap(image.norm(m[i, j]))))
    ax.set_xticks(range(len(cols)), [c.replace(" ", "\n") for c in cols], fontsize=8)
    ax.set_yticks(range(len(rows)), [f"{r} (n={int(m[i].sum())})"
                                     for i, r in enumerate(rows)])
    ax.set_xlabel("first declaration in the fault window")
    ax.set_ylabel("true fault")
    free = summary.get("fault_free_runs", 0)
    ax.set_title(_title(summary, "first declaration of each fault") + f"\nfault-free runs: "
                 f"{free}, {summary.get('fault_free_runs_with_false_alarm', 0)} with a false "
                 "alarm", fontsize=8)
    written.append(save_figure(fig, plots / "confusion", file))
    table = summary.get("comparison") or []
    if len(table) > 1:
        written.append(_comparison(summary, table, plots / "comparison", file))
    if summary.get("tradeoff"):
        written.append(_tradeoff(summary, plots / "tradeoff", file))
    return written


def _parameters(summary: dict, records: list[dict], runs: list[dict], path: Path,
                file: FigureFile) -> Path:
    keys = [k for k in (records[0].get("values") or {}) if k != "seed"] if records else []
    values = {rec["run"]: rec.get("values") for rec in records}  # as drawn, not as scored
    points = []
    for r in runs:
        f0 = next(iter(fault_scores(r)), None)
        varied = values.get(r["run"]) or {}
        points.append({**{k: varied.get(k, r.get(k)) for k in keys},
                       "false_alarm_count": r.get("false_alarm_count"),
                       "f0 detection_delay_s": f0.detection_delay_s if f0 else None,
                       "f0 estimate_rms_deg": f0.estimate_rms_deg if f0 else None})
    scores = [Score("false_alarm_count", style.words("false_alarm_count"), integer=True)]
    scores += [Score(s, f"first fault's {style.words(s.split()[1])}")
               for s in ("f0 detection_delay_s", "f0 estimate_rms_deg")
               if any(p[s] is not None for p in points)]
    return parameter_figure(points, keys, scores, path,
                            _title(summary, "each score against each varied value"), file=file)


#: The comparison figure's panels: (table key, axis label, scale, the table key of its n).
PANELS = (("detection_rate", "detection rate (%)", 100.0, "faults"),
          ("misisolation_rate", "misisolation rate (%)", 100.0, "faults"),
          ("delay_p50_s", "detection delay, median (s)", 1.0, "detected"),
          ("delay_p95_s", "detection delay, 95th percentile (s)", 1.0, "detected"),
          ("false_alarms_per_hour", "false alarms per flown hour", 1.0, "ok_runs"),
          ("us_per_step", "cost, median (us per step)", 1.0, "ok_runs"))
#: What each n counts, as the bars' labels say it.
N_WORDS = {"faults": "faults", "detected": "detected", "ok_runs": "runs"}


def _n(row: dict, key: str) -> int | None:
    if key == "detected":
        rate, faults = row.get("detection_rate"), row.get("faults")
        return None if rate is None or faults is None else round(rate * faults)
    v = row.get(key)
    return None if v is None else int(v)


def _comparison(summary: dict, table: list[dict], path: Path, file: FigureFile) -> Path:
    """A bar per detector for each figure of the comparison table, with its n and, where the
    table gives one, its 95 % interval (no bar: no value, such as a delay with nothing
    detected; written as n/a)."""
    names = [f"{r['detector']}\n({r['method']})" for r in table]
    fig, axes = plt.subplots(2, 3, figsize=(4.0 * 3, 2.2 + 0.45 * len(table) * 2))
    y = np.arange(len(table))
    for ax, (key, label, scale, n_key) in zip(axes.ravel(), PANELS, strict=True):
        vals = [r.get(key) for r in table]
        lo, hi = style.interval_errors(table, key, scale)
        ax.barh(y, [0 if v is None else v * scale for v in vals], color="tab:blue",
                xerr=None if lo is None else np.vstack([lo, hi]), ecolor="k", capsize=3)
        for i, (v, r) in enumerate(zip(vals, table, strict=True)):
            n = _n(r, n_key)
            tail = "" if n is None else f" (n={n} {N_WORDS[n_key]})"
            ax.text(0, i, " n/a" + tail if v is None else f" {v * scale:.3g}{tail}",
                    va="center", fontsize=7, color="k")
        top = max([v * scale for v in vals if v is not None] +
                  ([] if hi is None else [v * scale + e for v, e in zip(vals, hi, strict=True)
                                          if v is not None]) or [0.0])
        ax.set_xlim(0, top * 1.3 if top > 0 else 1.0)
        ax.set_yticks(y, names if ax in axes[:, 0] else [""] * len(y), fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(label, fontsize=8)
        ax.grid(alpha=0.3, axis="x")
    fig.suptitle(_title(summary, "detectors side by side (same flights, same scoring)"),
                 fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path, file)


def _tradeoff(summary: dict, path: Path, file: FigureFile) -> Path:
    """Delay p95 against false alarms per flown hour, a line per detector through its
    settings in their order (each point labelled by the first varied setting)."""
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    for name, points in summary["tradeoff"].items():
        pts = [p for p in points if p["delay_p95_s"] is not None
               and p["false_alarms_per_hour"] is not None]
        if not pts:
            continue
        x = [max(p["false_alarms_per_hour"], 0.1) for p in pts]  # 0 drawn at 0.1 (log axis)
        setting = next(iter(pts[0]["settings"]), None)
        line, = ax.plot(x, [p["delay_p95_s"] for p in pts], "o-", ms=4,
                        label=name + (f" (labels: {style.words(setting)})" if setting else ""))
        for xx, p in zip(x, pts, strict=True):
            k, v = next(iter(p["settings"].items()))
            ax.annotate(f"{v:.3g}" if isinstance(v, float) else str(v), (xx, p["delay_p95_s"]),
                        fontsize=6, xytext=(3, 3), textcoords="offset points",
                        color=line.get_color())
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):  # 0.3, not 3 x 10^-1
        axis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())  # decades only on the wide axis
    ax.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
    ax.tick_params(which="minor", labelsize=7)
    ax.set_xlabel("false alarms per flown hour (0 drawn at 0.1)")
    ax.set_ylabel("detection delay, 95th percentile (s)")
    ax.grid(alpha=0.3, which="both")
    style.figure_legend(fig, [ax])
    ax.set_title(_title(summary, "trade-off as each detector's threshold varies"),
                 fontsize=9)
    return save_figure(fig, path, file)
