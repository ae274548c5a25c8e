"""The in-process closed loop, stage by stage: fly (trim, plant + autopilot + faults +
sensors), bank (compiled UKF bank and classifier), score; no files. Then the time of writing
``timeseries.csv``, for the share it takes of a ``run``.

Prints one JSON object as its last line with ``realtime_factor`` (flown seconds per wall
second of trim + fly + bank + score; target 300) and each stage's share. Best of
``--repeats`` runs of a 150 s scenario at 100 Hz, after one warm-up run.
Run: ``.venv/bin/python benchmarks/loop.py [--repeats N]``.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fdd_harness.detectors import Record, run_detector
from fdd_harness.experiments.plan import plan_run
from fdd_harness.experiments.scenario import load_scenario
from fdd_harness.experiments.simulate import exact_columns, score, timeseries
from fdd_harness.flight.fly import fly
from fdd_harness.flight.plant import Plant
from fdd_harness.output.record import write_columns

ROOT = Path(__file__).resolve().parents[1]


def one(plant: Plant, scn) -> dict[str, float]:
    t = {}
    plan = plan_run(scn)
    t0 = time.perf_counter()
    rec = fly(plant, plan.flight, np.random.SeedSequence(1))
    t["fly"] = time.perf_counter() - t0  # the trim included
    assert rec.status == "ok", rec.status
    t0 = time.perf_counter()
    d = plan.primary
    bank = run_detector(d.detector, d.settings, Record(rec.t_s, rec.meas, rec.cmd, scn.dt_s),
                        d.model)
    t["bank"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    score(plan.scoring, rec, bank)
    t["score"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    frame = timeseries(rec, bank, plan.scoring.faults)
    with tempfile.TemporaryDirectory() as tmp:
        write_columns(Path(tmp) / "timeseries.csv", frame, exact_columns())
    t["csv"] = time.perf_counter() - t0
    return t


def main(repeats: int = 3) -> dict:
    scn = load_scenario(ROOT / "scenarios" / "paper_floating_aileron.yaml")
    plant = Plant(scn.aircraft, scn.dt_s)
    one(plant, scn)  # warm-up: numba cache load, first trim
    best: dict[str, float] = {}
    for _ in range(repeats):
        t = one(plant, scn)
        for k, v in t.items():
            best[k] = min(best.get(k, math.inf), v)
    loop = sum(best[k] for k in ("fly", "bank", "score"))
    out = {
        "scenario": scn.name, "flown_s": scn.duration_s,
        "stages_s": {k: round(v, 4) for k, v in best.items()},
        "shares_of_loop": {k: round(best[k] / loop, 3) for k in ("fly", "bank", "score")},
        "csv_s_beside_loop": round(best["csv"], 4),
        "realtime_factor": round(scn.duration_s / loop, 1),
        "target_realtime_factor": 300,
    }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main(int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 3)
