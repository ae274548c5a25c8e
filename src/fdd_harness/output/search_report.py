"""A search's figures: ``convergence.png`` (the worst value found so far against trials, the
optimiser and the random baseline) and ``parameters.png`` (the objective against each
searched value, as points). :func:`parameter_figure` also draws a random-draw sweep's
``parameters.png`` (each score against each varied value)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fdd_harness.output.report import save_figure  # noqa: E402

STREAM_STYLE = {"search": {"color": "tab:red", "label": "optimiser"},
                "random": {"color": "tab:gray", "label": "random (same budget)"}}


def _axis_values(values: list[Any]) -> tuple[np.ndarray, list[str] | None]:
    """Numbers as they are; anything else (names, whole sections) as the index of its
    distinct value, with short tick labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
           if v is not None):
        return np.array([np.nan if v is None else float(v) for v in values]), None
    keys: list[str] = []
    for v in values:
        k = json.dumps(v, sort_keys=True, default=str)
        if k not in keys:
            keys.append(k)
    labels = [k if len(k) <= 18 else k[:16] + ".." for k in keys]
    return np.array([keys.index(json.dumps(v, sort_keys=True, default=str))
                     for v in values], dtype=float), labels


def parameter_figure(points: list[dict[str, Any]], keys: list[str], scores: list[str],
                     path: Path, title: str, group: str | None = None) -> Path:
    """One panel per (score, value): the score of each point (a dict holding the keys, the
    scores and, optionally, the ``group`` it belongs to) against that value."""
    keys = keys or ["(none)"]
    ncol = min(len(keys), 4)
    nrow_k = int(np.ceil(len(keys) / ncol))
    fig, axes = plt.subplots(nrow_k * len(scores), ncol, squeeze=False,
                             figsize=(3.2 * ncol + 0.6, 2.5 * nrow_k * len(scores) + 0.8))
    groups = sorted({p.get(group) for p in points}, key=str) if group else [None]
    for s_i, score in enumerate(scores):
        for k_i, key in enumerate(keys):
            ax = axes[s_i * nrow_k + k_i // ncol][k_i % ncol]
            xs, labels = _axis_values([p.get(key) for p in points])
            ys = np.array([np.nan if p.get(score) is None else float(p[score])
                           for p in points])
            for g in groups:
                sel = np.array([group is None or p.get(group) == g for p in points], bool)
                style = STREAM_STYLE.get(g, {}) if group else {}
                ax.plot(xs[sel], ys[sel], "o", ms=3.5, alpha=0.7,
                        color=style.get("color", "tab:blue"),
                        label=style.get("label", g) if group else None)
            if labels is not None:
                ax.set_xticks(range(len(labels)), labels, fontsize=6, rotation=30)
            ax.set_xlabel(key, fontsize=8)
            if k_i % ncol == 0:
                ax.set_ylabel(score, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        for k_i in range(len(keys), nrow_k * ncol):
            axes[s_i * nrow_k + k_i // ncol][k_i % ncol].axis("off")
    if group and points:
        axes[0][0].legend(fontsize=7)
    if not points:
        axes[0][0].text(0.5, 0.5, "no trials with a value", transform=axes[0][0].transAxes,
                        ha="center")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    return path


def search_plots(out_dir: str | Path) -> list[Path]:
    """Draw a search folder's figures from its ``trials.jsonl`` and ``summary.json``."""
    from fdd_harness.experiments.search import TRIALS_JSONL, _read_records

    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    records = sorted(_read_records(out_dir / TRIALS_JSONL).values(),
                     key=lambda r: (r["sampler"], r["run"]))
    obj = summary["objective"]
    direction = "maximize" if "maximize" in obj else "minimize"
    what = f"{direction} {obj.get(direction)}"
    plots = out_dir / "plots"
    title = (f"{summary['search']} (seed {summary['seed']}, sampler {summary['sampler']}, "
             f"{summary['trials']} trials each): {what}")

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for stream, curve in (summary.get("best_so_far") or {}).items():
        style = STREAM_STYLE[stream]
        y = np.array([np.nan if v is None else v for v in curve], dtype=float)
        ax.step(np.arange(len(y)), y, where="post", lw=2, **style)
        mine = [r for r in records if r["sampler"] == stream]  # by trial number: a folder
        ax.plot([r["run"] for r in mine],  # still running may lack a trial
                [np.nan if r.get("value") is None else r["value"] for r in mine], ".",
                ms=4, alpha=0.4, color=style["color"])
    n = summary.get("passed_baseline_at_trial")
    if n is not None:
        ax.axvline(n, color="k", ls=":", lw=1,
                   label=f"optimiser passes random's final worst (trial {n})")
    ax.set_xlabel("trial (each stream; numbered from 0 as in trials.csv)")
    ax.set_ylabel(f"{obj.get(direction)} (worst so far: line; each trial: dots)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, plots / "convergence.png")

    keys = [k for k in summary.get("space", {}) if k != "seed"]
    points = [{**r.get("values", {}), "value": r.get("value"), "sampler": r["sampler"]}
              for r in records]
    parameter_figure(points, keys, ["value"], plots / "parameters.png",
                     title + "\nthe objective against each searched value", group="sampler")
    return [plots / "convergence.png", plots / "parameters.png"]
