"""Try estimator settings on a sweep in real air and print, per setting, the whole sweep and
one line per value of each varied condition key (environment, schedule, airspeed; not their
combinations), scored by the scoring contract: faults, detection, misisolation, delay p50 /
p95 per surface, false alarms per flown hour, fault-free runs with a false alarm.

Usage: .venv/bin/python scripts/tune_environment.py SWEEP.yaml [KEY=V1,V2 ...]
where KEY is a field of the scenario's ``fdd:`` block (turbulence_q_rate_per_m, ...; a
list value is written in YAML: ``turbulence_rate_axes=[1,0.2,0.2]``; separate values with
``;`` when a value holds commas). Used to choose the robust preset's real-air settings on
the held-out ``scenarios/sweeps/environment_holdout.yaml`` and ``environment_holdout_b.yaml``
(docs/estimator.md); run it on sweeps other than the ones you report on.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml
from tune_bank import sweeps_per_setting  # scripts/: the folder of this script

from fdd_harness.config import ConfigError as ScenarioError
from fdd_harness.experiments.sweep import load_sweep
from fdd_harness.rows import read_records, scored_runs
from fdd_harness.scoring import score_sweep

#: the varied keys that name a condition (not the fault draw, not the estimator)
CONDITION_PREFIXES = ("environment", "autopilot.schedule", "initial.airspeed_mps")


def _values(text: str) -> list:
    sep = ";" if ";" in text else ","
    if text.startswith("[") and ";" not in text:
        return [yaml.safe_load(text)]
    return [yaml.safe_load(v) for v in text.split(sep)]


def _fmt(st: dict | None, surf: str) -> str:
    s = (st or {}).get(surf)
    if not s:
        return f"{surf} -"
    d = s["delay_s"]
    delay = "-" if not d else f"{d['p50']:.2f}/{d['p95']:.2f}"
    return (f"{surf} {s['detected']}/{s['faults']} miso {s['misisolated']} "
            f"delay {delay}")


def report(runs: list[dict], keys: list[str], head: str) -> None:
    groups: dict[str, list] = {"ALL": runs}
    for k in keys:
        for r in runs:
            groups.setdefault(f"{k}={r.get(k)}", []).append(r)
    print(head, flush=True)
    for name, rs in groups.items():
        s = score_sweep(rs)
        fah = s["false_alarms_per_hour"]
        print(f"  {name[:70]:70s} FA/h {'-' if fah is None else f'{fah:6.1f}'} "
              f"free {s['fault_free_runs_with_false_alarm']}/{s['fault_free_runs']} | "
              f"{_fmt(s['surfaces'], 'aileron')} | {_fmt(s['surfaces'], 'elevator')} | "
              f"failed {s['failed']}", flush=True)


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    sweep = Path(argv[0]).resolve()
    if not sweep.is_file():
        print(f"{argv[0]}: no such sweep file", file=sys.stderr)
        return 2
    grid = {}
    for item in argv[1:]:
        key, eq, vals = item.partition("=")
        if not eq or not key or not vals:
            print(f"{item!r}: expected KEY=V1,V2 (a field of fdd:)", file=sys.stderr)
            return 2
        if key in grid:
            print(f"{key}: given twice", file=sys.stderr)
            return 2
        try:
            grid[key] = _values(vals)
        except yaml.YAMLError as exc:
            print(f"{item!r}: not YAML ({exc.problem})", file=sys.stderr)
            return 2
    try:
        load_sweep(sweep)  # the sweep as `fdd-harness sweep` reads it: errors name the file
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    spec = yaml.safe_load(sweep.read_text())
    keys = [k for k in spec.get("vary", {}) if k.startswith(CONDITION_PREFIXES)]
    try:
        for setting, out, _ in sweeps_per_setting(sweep, grid):
            report(scored_runs(read_records(out / "runs.jsonl")), keys, str(setting))
    except ScenarioError as exc:  # a bad setting
        print(exc, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
