"""A search's trials per second against a sweep's runs per second on the same flights and the
same workers (2 local processes), in one call. The search runs with its baseline off and a
batch of 4, so each flight is one optimiser trial; the sweep draws the same kind of flights
(fault-free, 60 s, 22-55 m/s, light turbulence). Prints a table, then one JSON object as its
last line. Run: ``.venv/bin/python benchmarks/search.py [N]`` (N flights, default 24).
Target (the search issue): trials per second within 10 % of the sweep's runs per second.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

from fdd_harness.experiments.search import run_search
from fdd_harness.experiments.sweep import run_sweep

BASE = {"name": "bench", "duration_s": 60, "seed": 1,
        "initial": {"airspeed_mps": 30, "altitude_m": 300},
        "sensors": {"noise_std": {"velocity_mps": 0.02, "angle_deg": 0.02, "rate_dps": 0.02}},
        "environment": {"turbulence": {"severity": "light"}},
        "fdd": {"preset": "robust"}, "report": {"skip_initial_s": 10, "clear_grace_s": 2}}


def main(n: int = 24, workers: int = 2) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "base.yaml").write_text(yaml.safe_dump(BASE))
        (tmp / "sweep.yaml").write_text(yaml.safe_dump({
            "name": "bench_sweep", "base": "base.yaml", "runs": n, "seed": 3,
            "vary": {"initial.airspeed_mps": {"uniform": [22, 55]}}}))
        (tmp / "search.yaml").write_text(yaml.safe_dump({
            "name": "bench_search", "base": "base.yaml", "seed": 3, "trials": n,
            "baseline": False, "batch": 4,
            "space": {"initial.airspeed_mps": {"uniform": [22, 55]}},
            "objective": {"maximize": "false_alarm_time_s", "when_null": 0}}))
        t0 = time.perf_counter()
        run_sweep(tmp / "sweep.yaml", tmp / "sweep_out", workers=workers)
        sweep_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        s = run_search(tmp / "search.yaml", tmp / "search_out", workers=workers)
        search_s = time.perf_counter() - t0
    sweep_rate, search_rate = n / sweep_s, n / search_s
    out = {"flights": n, "workers": workers, "sweep_runs_per_s": round(sweep_rate, 3),
           "search_trials_per_s": round(search_rate, 3),
           "search_trials_per_s_in_loop": s["trials_per_s"],
           "ratio": round(search_rate / sweep_rate, 3)}
    print(f"{'':28} {'per second':>10}")
    print(f"{'sweep runs':28} {sweep_rate:10.3f}")
    print(f"{'search trials (whole call)':28} {search_rate:10.3f}")
    print(f"ratio search / sweep: {out['ratio']:.3f} (target: at least 0.90; the search's "
          "whole call includes the base's probe flight)")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 24)
