"""Every detector's steps per second, 3 and 4 modes, against a bank of three filterpy UKFs
on the same model and data, in one process (the ratio is what to compare across machines).
Settings: the robust preset (what scenarios get by default). Prints a table, then one JSON
object as its last line. Run: ``.venv/bin/python benchmarks/detectors.py``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bank import filterpy_bank  # noqa: E402
from fdd_harness.detectors import Record, get, names, run_detector, settings_for  # noqa: E402
from fdd_harness.estimation.onboard import aircraft_model  # noqa: E402
from fdd_harness.flight.faults import make_fault  # noqa: E402
from fdd_harness.flight.fly import FlightPlan, fly  # noqa: E402
from fdd_harness.flight.plant import Plant  # noqa: E402
from fdd_harness.vocabulary import BANK_MODES  # noqa: E402


def lock_record(duration_s: float, start_s: float, end_s: float) -> Record:
    """A JSBSim flight at 30 m/s, the paper's noise, a 3 deg aileron lock over the window:
    the record the detector benchmarks run over."""
    lock = make_fault(surface="aileron", kind="lock_in_place", start_s=start_s, end_s=end_s,
                      position_deg=3.0)
    rec = fly(Plant(), FlightPlan(duration_s=duration_s, faults=(lock,)),
              np.random.SeedSequence(0))
    return Record(rec.t_s, rec.meas, rec.cmd, 0.01)


def main(repeats: int = 3) -> dict:
    record = lock_record(150.0, 30.0, 60.0)
    model = aircraft_model("arcaa_uas")
    params = model.vector
    out: dict = {}
    for modes in (list(BANK_MODES[:3]), list(BANK_MODES)):
        for method in names():
            det = get(method)
            if det.origin != "built-in" or det.settings.DEFAULT_AIRCRAFT is not None:
                continue  # plug-ins, and the real-log detectors of another airframe
            if not set(modes) <= set(det.settings.OFFERED_MODES):
                continue  # a detector that does not declare these modes (the RLS: detection only)
            cfg = settings_for(method, modes=modes)
            best = math.inf
            for _ in range(repeats):
                t0 = time.perf_counter()
                run_detector(det, cfg, record, model)
                best = min(best, time.perf_counter() - t0)
            out[f"{method}/{len(modes)}"] = round((record.n - 1) / best)
    n_ref = 1500
    cfg = settings_for("mmae_ukf", preset="paper")
    t0 = time.perf_counter()
    filterpy_bank(record.meas, record.cmd, params, 0.01, cfg, n_ref)
    ref = (n_ref - 1) / (time.perf_counter() - t0)
    print(f"{'detector/modes':24} {'steps/s':>9} {'us/step':>8} {'x filterpy bank':>16}")
    for k, v in out.items():
        print(f"{k:24} {v:9d} {1e6 / v:8.1f} {v / ref:16.1f}")
    print(f"{'filterpy 3-UKF bank':24} {round(ref):9d} {1e6 / ref:8.1f} {1.0:16.1f}")
    result = {"steps_per_s": out, "filterpy_bank_steps_per_s": round(ref),
              "ratio": {k: round(v / ref, 1) for k, v in out.items()}}
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
