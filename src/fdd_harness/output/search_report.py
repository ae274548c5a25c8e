"""A search's figures: ``convergence.png`` (the worst value found so far against trials, the
optimiser and the random baseline) and ``parameters.png`` (the objective against each
searched value, as points). :func:`parameter_figure` also draws a random-draw sweep's
``parameters.png`` (each score against each varied value). Style: :mod:`fdd_harness.output.
style`."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fdd_harness.output import style  # noqa: E402
from fdd_harness.output.style import PNG, FigureFile, save_figure  # noqa: E402
from fdd_harness.rows import TRIALS_JSONL, read_trials  # noqa: E402

STREAM_STYLE = {"search": {"color": "tab:red", "label": "optimiser"},
                "random": {"color": "tab:gray", "label": "random sampling (same budget)"}}


class Score(NamedTuple):
    """A score a parameter figure puts on its y axes: its key in the points, its words, and
    whether it is a count (whole-number ticks)."""

    key: str
    label: str
    integer: bool = False


def _axis_values(values: list[Any]) -> tuple[np.ndarray, list[str] | None]:
    """Numbers as they are; anything else (names, whole sections) as the index of its short
    readable name (:func:`style.short_label`: values that read the same, such as one fault
    choice at two onsets, share a place), wrapped to two lines at most."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
           if v is not None):
        return np.array([np.nan if v is None else float(v) for v in values]), None
    names = [style.short_label(v) for v in values]
    labels = list(dict.fromkeys(names))
    return (np.array([labels.index(n) for n in names], dtype=float),
            [textwrap.fill(n, 16, max_lines=3, placeholder="~") for n in labels])


def parameter_figure(points: list[dict[str, Any]], keys: list[str], scores: list[Score],
                     path: Path, title: str, group: str | None = None,
                     file: FigureFile = PNG) -> Path:
    """One panel per (score, value): the score of each point (a dict holding the keys, the
    scores and, optionally, the ``group`` it belongs to) against that value; one legend."""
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
            ys = np.array([np.nan if p.get(score.key) is None else float(p[score.key])
                           for p in points])
            for g in groups:
                sel = np.array([group is None or p.get(group) == g for p in points], bool)
                look = STREAM_STYLE.get(g, {}) if group else {}
                ax.plot(xs[sel], ys[sel], "o", ms=3.5, alpha=0.7,
                        color=look.get("color", "tab:blue"),
                        label=look.get("label", g) if group else None)
            if labels is not None:
                many = len(labels) > 3
                ax.set_xticks(range(len(labels)), [lab.replace("\n", " ") if many else lab
                                                   for lab in labels], fontsize=6,
                              rotation=35 if many else 0, ha="right" if many else "center")
            ax.set_xlabel(style.words(key), fontsize=8)
            if k_i % ncol == 0:
                ax.set_ylabel(score.label, fontsize=8)
            if score.integer:
                style.integer_ticks(ax, "y")
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        for k_i in range(len(keys), nrow_k * ncol):
            axes[s_i * nrow_k + k_i // ncol][k_i % ncol].axis("off")
    if not points:
        axes[0][0].text(0.5, 0.5, "no trials with a value", transform=axes[0][0].transAxes,
                        ha="center")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    if group and points:
        style.figure_legend(fig, axes.ravel())
    return save_figure(fig, path, file)


def search_plots(out_dir: str | Path, file: FigureFile = PNG) -> list[Path]:
    """Draw a search folder's figures from its ``trials.jsonl`` and ``summary.json`` into
    ``DIR/plots`` (in ``file``'s format); returns the paths written."""
    out_dir = Path(out_dir)
    summary = json.loads((out_dir / "summary.json").read_text())
    records = sorted(read_trials(out_dir / TRIALS_JSONL).values(),
                     key=lambda r: (r["sampler"], r["run"]))
    obj = summary["objective"]
    direction = "maximize" if "maximize" in obj else "minimize"
    target = style.words(str(obj.get(direction)))
    what = f"{'largest' if direction == 'maximize' else 'smallest'} {target}"
    plots = out_dir / "plots"
    seed = summary.get("seed")
    title = style.title(f"search {summary['search']}",
                        None if seed is None else f"seed {seed}",
                        f"sampler {summary.get('sampler')}" if summary.get("sampler") else None,
                        f"{summary['trials']} trials a stream", what=f"hunting the {what}")

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for stream, curve in (summary.get("best_so_far") or {}).items():
        look = STREAM_STYLE[stream]
        y = np.array([np.nan if v is None else v for v in curve], dtype=float)
        ax.step(np.arange(len(y)), y, where="post", lw=2, **look)
        mine = [r for r in records if r["sampler"] == stream]  # by trial number: a folder
        ax.plot([r["run"] for r in mine],  # still running may lack a trial
                [np.nan if r.get("value") is None else r["value"] for r in mine], ".",
                ms=4, alpha=0.4, color=look["color"])
    n = summary.get("passed_baseline_at_trial")
    if n is not None:
        ax.axvline(n, color="k", ls=":", lw=1,
                   label=f"optimiser passes random's final worst (trial {n})")
    ax.plot([], [], ".", color="k", alpha=0.4, label="each trial's value")
    ax.set_xlabel("trial number (each stream, from 0, as in the trials table)")
    style.integer_ticks(ax, "x")
    ax.set_ylabel(f"{target}\n(worst so far: line)", fontsize=8)
    ax.set_title(style.wrap(title, 90), fontsize=9)
    ax.grid(alpha=0.3)
    style.figure_legend(fig, [ax])
    written = [save_figure(fig, plots / "convergence", file)]

    keys = [k for k in summary.get("space", {}) if k != "seed"]
    points = [{**r.get("values", {}), "value": r.get("value"), "sampler": r["sampler"]}
              for r in records]
    integer = str(obj.get(direction)).endswith(("_count", "count"))
    written.append(parameter_figure(points, keys, [Score("value", target, integer)],
                                    plots / "parameters",
                                    style.wrap(title, 140) + "\nthe objective against each "
                                    f"searched value (n = {len(points)} trials)",
                                    group="sampler", file=file))
    return written
