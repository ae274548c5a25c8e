"""The bench's report from its scorecard (:mod:`fdd_harness.experiments.bench`):
``scorecard.md`` (one table, each figure with the referee's interval and its n),
``plots/scorecard.png`` (every detector against every suite) and the text of a comparison
of two scorecards. Every figure and interval is read from the scorecard, none computed."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fdd_harness.output.record import atomic_write

#: The table's and the figure's columns: figure key, heading, kind (share, s, per h).
COLUMNS = (("detection_rate", "detection", "share"), ("isolation_rate", "isolation", "share"),
           ("delay_p50_s", "delay p50 (s)", "s"), ("delay_p95_s", "delay p95 (s)", "s"),
           ("false_alarms_per_hour", "false alarms per hour", "per_h"),
           ("lost_rate", "lost aircraft", "share"),
           ("dual_isolation_rate", "both surfaces isolated", "share"))
#: The figure's panels (the dual isolation and p95 stay in the table).
PANELS = ("detection_rate", "isolation_rate", "delay_p50_s", "false_alarms_per_hour",
          "lost_rate")
NA = "n/a"


def _num(x: float, kind: str) -> str:
    if kind == "share":
        return f"{100 * x:.0f}"
    if kind == "s":
        return f"{x:.2f}"
    return f"{x:.1f}"


def cell(fig: Mapping[str, Any] | None, kind: str) -> str:
    """``100 % [61-100] n 6``: the figure, its 95 % interval in brackets, its n."""
    if not fig or fig.get("value") is None:
        return "-"
    unit = " %" if kind == "share" else ""
    text = f"{_num(fig['value'], kind)}{unit}"
    ci = fig.get("ci95")
    if ci:
        text += f" [{_num(ci['low'], kind)}-{_num(ci['high'], kind)}]"
    n = fig.get("n")
    if n is not None:
        text += f" n {n:.2f} h" if kind == "per_h" else f" n {n}"
    return text


def scorecard_markdown(card: Mapping[str, Any]) -> str:
    """``scorecard.md``: a header (tool, commit, suite version, machine) and one table, a
    row per detector per suite."""
    git = card.get("git") or {}
    commit = git.get("commit", "unknown")[:12] + (" (uncommitted changes)"
                                                  if git.get("dirty") else "")
    m = card.get("machine") or {}
    lines = [f"# Bench scorecard: suite {card.get('suite')}, version "
             f"{card['suite_version']}", "",
             f"- tool: {card['tool']['name']} {card['tool']['version']}, commit {commit}",
             f"- machine: {m.get('cores')} cores ({m.get('machine')}), Python "
             f"{m.get('python')}; written {card.get('written_utc')}, {card.get('wall_s')} s",
             "- each figure: the value, its 95 % interval in brackets (Wilson for shares, "
             "exact Poisson for false alarms per flown hour, bootstrap for delays; "
             "docs/scoring.md) and its n (faults, delays, flown hours, runs or windows)", ""]
    for name, s in (card.get("suites") or {}).items():
        parts = "; ".join(f"{p['name']} ({p['runs']} run{'' if p['runs'] == 1 else 's'}, "
                          f"seed{'' if len(p['seeds']) == 1 else 's'} "
                          f"{_seeds(p['seeds'])})" for p in s.get("parts") or [])
        lines.append(f"- **{name}**: {s['title']}" + (f": {parts}" if parts else ""))
    lines.append("")
    head = ["detector", "suite", "runs", *[h for _, h, _ in COLUMNS], "us per step"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for det, suites in card["results"].items():
        for suite, e in suites.items():
            if e.get("status") != "scored":
                lines.append(f"| {det} | {suite} | {e.get('status')}: "
                             f"{_short(e.get('reason'))} |" + " |" * (len(head) - 3))
                continue
            us = e.get("us_per_step")
            row = [det, suite, str(e.get("runs")),
                   *[cell(e["figures"].get(k), kind) for k, _, kind in COLUMNS],
                   "-" if us is None else f"{us:.1f}"]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def _seeds(seeds: list[int]) -> str:
    if len(seeds) <= 5:
        return ", ".join(map(str, seeds))
    return f"{', '.join(map(str, seeds[:3]))} ... ({len(seeds)})"


def _short(text: str | None, n: int = 90) -> str:
    text = (text or "").replace("|", "/")
    return text if len(text) <= n else text[: n - 3] + "..."


def scorecard_plot(card: Mapping[str, Any], path: Path) -> None:
    """Every detector against every suite: a panel per figure, a bar per detector in each
    suite's group, its interval as an error bar and its n above it; a detector not
    applicable to a suite is marked n/a. One legend."""
    import matplotlib  # only to draw: the scorecard's text is written without it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dets = list(card["results"])
    suites = list(dict.fromkeys(s for d in dets for s in card["results"][d]))
    kinds = {k: (h, kind) for k, h, kind in COLUMNS}
    wide_in = min(16.0, max(8.0, 0.45 * len(suites) * max(1, len(dets))))
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(wide_in, 2.6 * len(PANELS)),
                             squeeze=False)
    width = 0.8 / max(1, len(dets))
    colours = plt.get_cmap("tab10")
    x = np.arange(len(suites))
    for ax, key in zip(axes[:, 0], PANELS, strict=True):
        label, kind = kinds[key]
        scale = 100.0 if kind == "share" else 1.0
        top = 0.0
        for j, d in enumerate(dets):
            xs = x - 0.4 + width * (j + 0.5)
            for i, s in enumerate(suites):
                e = card["results"][d].get(s) or {}
                f = (e.get("figures") or {}).get(key) or {}
                if e.get("status") != "scored" or f.get("value") is None:
                    ax.text(xs[i], 0, NA if e.get("status") != "scored" else "-",
                            ha="center", va="bottom", fontsize=6, rotation=90,
                            color="0.4")
                    continue
                v = f["value"] * scale
                ci = f.get("ci95")
                err = None
                if ci:
                    err = [[max(0.0, v - ci["low"] * scale)], [max(0.0, ci["high"] * scale - v)]]
                    top = max(top, ci["high"] * scale)
                top = max(top, v)
                ax.bar(xs[i], v, width, color=colours(j % 10),
                       yerr=err, capsize=2, ecolor="0.2")
                ax.plot(xs[i], v, marker="_", markersize=8, color=colours(j % 10))  # a 0 too
                n = f.get("n")
                if n is not None:
                    ax.text(xs[i], (ci["high"] * scale if ci else v), f"n {n:g}"
                            if kind != "per_h" else f"{n:.2g} h", ha="center",
                            va="bottom", fontsize=6)
        unit = {"share": " (%)", "s": "", "per_h": ""}[kind]
        ax.set_ylabel(label + unit)
        ax.set_xticks(x, suites)
        ax.set_xlim(-0.5, len(suites) - 0.5)
        ax.set_ylim(0, (top or 1.0) * 1.25)
        ax.grid(axis="y", alpha=0.3)
    from matplotlib.patches import Patch

    handles = [Patch(color=colours(j % 10), label=d + ("" if any(
        e.get("status") == "scored" for e in card["results"][d].values())
        else " (n/a everywhere)")) for j, d in enumerate(dets)]
    fig.suptitle(f"Every detector on every suite (suite {card.get('suite')}, version "
                 f"{card['suite_version']}): the figure, its 95 % interval as the error bar, "
                 "its n above", y=0.995, fontsize=10)
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.975),
               ncol=min(3, max(1, len(handles))), frameon=False, fontsize=8)
    rows_ = -(-len(handles) // 3)
    fig.tight_layout(rect=(0, 0, 1, 0.97 - 0.012 * (rows_ + 1)))
    atomic_write(path, lambda p: fig.savefig(p, dpi=150, format="png"))
    plt.close(fig)


def write_report(out: Path, card: Mapping[str, Any]) -> None:
    """``scorecard.md`` and ``plots/scorecard.png`` in ``out``."""
    text = scorecard_markdown(card)
    atomic_write(out / "scorecard.md", lambda p: p.write_text(text))
    (out / "plots").mkdir(exist_ok=True)
    scorecard_plot(card, out / "plots" / "scorecard.png")


def compare_lines(diff: Mapping[str, Any]) -> list[str]:
    """A comparison of two scorecards (:func:`fdd_harness.experiments.bench.
    compare_scorecards`) as lines: a change per detector, suite and figure, a ``*`` and
    the words where the 95 % intervals do not overlap."""
    kinds = {k: kind for k, _, kind in COLUMNS}
    lines = [f"note: {n}" for n in diff.get("notes") or []]
    for c in diff["changes"]:
        if c.get("figure") is None:
            lines.append(f"  {c['detector']}: {c['change']}")
            continue
        where = f"{c['detector']} / {c['suite']} / {c['figure']}"
        if c["figure"] == "status":
            lines.append(f"  {where}: {c['old']} -> {c['new']}")
            continue
        kind = kinds.get(c["figure"], "s")
        a = cell({"value": c["old"], "ci95": c.get("old_ci95"), "n": c.get("old_n")}, kind)
        b = cell({"value": c["new"], "ci95": c.get("new_ci95"), "n": c.get("new_n")}, kind)
        mark = "*" if c.get("significant") else " "
        tail = "  (intervals do not overlap)" if c.get("significant") else ""
        if c["figure"] == "us_per_step":
            tail = "  (a timing on the machine of each: no interval)"
        lines.append(f"{mark} {where}: {a} -> {b}{tail}")
    lines.append(f"{len(diff['changes'])} changes, {diff['significant']} whose 95 % intervals "
                 "do not overlap (marked *)")
    return lines
