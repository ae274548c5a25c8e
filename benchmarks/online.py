"""The online detector's cost per sample against the whole-record path on the same record,
in one process, for every method (robust preset, three modes). Prints a table, then one JSON
object as its last line. Run: ``.venv/bin/python benchmarks/online.py``.
Targets (the online issue): within 2x of the whole-record path, and under 20 us a sample.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from detectors import lock_record  # noqa: E402
from fdd_harness.detectors import (  # noqa: E402
    OnlineDetector,
    get,
    names,
    run_detector,
    settings_for,
)
from fdd_harness.detectors.base import InputsError  # noqa: E402
from fdd_harness.estimation.onboard import aircraft_model  # noqa: E402


def main(repeats: int = 3) -> dict:
    record = lock_record(60.0, 30.0, 40.0)
    model = aircraft_model("arcaa_uas")
    out = {}
    print(f"{'method':18} {'whole us/step':>14} {'online us/step':>15} {'ratio':>6}")
    for method in names():
        detector = get(method)
        if detector.origin != "built-in" or detector.settings.DEFAULT_AIRCRAFT is not None:
            continue  # plug-ins, and the real-log detectors of another airframe
        cfg = settings_for(method)
        try:  # a detector that needs channels a JSBSim record has not (the real-log RLS)
            run_detector(detector, cfg, record, model)
        except InputsError:
            continue
        whole = math.inf
        online = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            run_detector(detector, cfg, record, model)
            whole = min(whole, time.perf_counter() - t0)
            det = OnlineDetector(detector, cfg, model, 0.01, record.meas.shape[1])
            t0 = time.perf_counter()
            for k in range(record.n):
                det.step(record.meas[k], record.cmd[k])
            online = min(online, time.perf_counter() - t0)
        w, o = 1e6 * whole / record.n, 1e6 * online / record.n
        out[method] = {"whole_us_per_step": round(w, 2), "online_us_per_step": round(o, 2),
                       "ratio": round(o / w, 2)}
        print(f"{method:18} {w:14.1f} {o:15.1f} {o / w:6.2f}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
