"""Reproduce the README's results tables: the shipped scenarios over seeds 1-5 and the
shipped sweeps, each with the paper's classifier and with the variant
``fdd: {use_alpha_term: true, cross_feed: command}``. Prints markdown and JSON lines.

Usage: .venv/bin/python scripts/measure_results.py [--no-sweeps]
"""

from __future__ import annotations

import copy
import json
import sys
import tempfile
from pathlib import Path

import yaml

from fdd_harness.plant import Plant
from fdd_harness.scenario import validate_mapping
from fdd_harness.simulate import run_scenario
from fdd_harness.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"paper": {}, "variant": {"use_alpha_term": True, "cross_feed": "command"}}


def _rng(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-"
    lo, hi = min(xs), max(xs)
    return f"{lo:.3g}" if lo == hi else f"{lo:.3g}-{hi:.3g}"


def scenarios() -> None:
    plant = Plant()
    print("| config | scenario | fault | isolated as (seeds 1-5) | delay (s) | RMS (deg) | "
          "capacity (dB) | false alarms |")
    print("|---|---|---|---|---|---|---|---|")
    for cname, fdd in CONFIGS.items():
        for name in ("paper_floating", "paper_lip", "no_fault"):
            data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
            data.setdefault("fdd", {}).update(fdd)
            scn = validate_mapping(data, name)
            sums = [run_scenario(scn, seed=s, plant=plant).summary for s in range(1, 6)]
            fas = ", ".join(str(len(s["false_alarms"])) for s in sums)
            n_faults = len(sums[0]["faults"]) or 1
            for j in range(n_faults):
                rows = [s["faults"][j] for s in sums] if sums[0]["faults"] else []
                fault = (f"{rows[0]['surface']} {rows[0]['kind']} [{rows[0]['start_s']:g}, "
                         f"{rows[0]['end_s']:g}]") if rows else "none"
                iso = ", ".join(str(r["isolated_as"]) for r in rows) or "-"
                print(f"| {cname} | {name} | {fault} | {iso} | "
                      f"{_rng([r['delay_s'] for r in rows])} | "
                      f"{_rng([r['estimate_rms_deg'] for r in rows])} | "
                      f"{_rng([r['capacity_db'] for r in rows])} | "
                      f"{fas if j == 0 else ''} |", flush=True)


def sweeps() -> None:
    for cname, fdd in CONFIGS.items():
        for name in ("noise_aileron", "noise_elevator", "detection_stats"):
            path = ROOT / "scenarios" / "sweeps" / f"{name}.yaml"
            spec = yaml.safe_load(path.read_text())
            spec["base"] = str((path.parent / spec["base"]).resolve())
            spec["vary"] = dict(spec.get("vary", {}))
            for k, v in fdd.items():
                spec["vary"][f"fdd.{k}"] = {"choice": [v]}
            with tempfile.TemporaryDirectory() as tmp:
                f = Path(tmp) / f"{name}.yaml"
                f.write_text(yaml.safe_dump(copy.deepcopy(spec)))
                s = run_sweep(f, Path(tmp) / "out")
            print(json.dumps({"config": cname, "sweep": name, **{
                k: s[k] for k in ("runs", "failed", "wall_s", "surfaces",
                                  "false_alarms_per_hour", "confusion")}}), flush=True)


if __name__ == "__main__":
    scenarios()
    if "--no-sweeps" not in sys.argv:
        sweeps()
