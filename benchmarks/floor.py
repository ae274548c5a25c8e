"""Where a whole ``run --no-plots`` of ``scenarios/paper_lip.yaml`` spends its time: the run
as shipped (150 s of flight) against the same scenario flown for 1 s, by paired runs of this
tree (the order alternating). What the 1 s run takes is the fixed cost every run pays
whatever it flies (the interpreter, the imports, loading the compiled kernels, the trim,
writing the folder); the difference is the flight and its estimation. Prints one JSON object
as its last line: the medians, the fixed share of the whole run, and each pair.
Run: ``.venv/bin/python benchmarks/floor.py [--pairs 5]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper_lip.yaml"
#: the short flight: long enough to trim and fly, too short for any fault
SHORT_S = 1.0


def short_scenario() -> dict:
    """The scenario as shipped, flown for :data:`SHORT_S` without its faults."""
    short = yaml.safe_load(SCENARIO.read_text())
    short.update(name="paper_lip_1s", duration_s=SHORT_S, faults=[],
                 report={"skip_initial_s": 0.0, "clear_grace_s": 2.0})
    return short


def _timed(scenario: Path, out: Path) -> float:
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "fdd_harness", "run", str(scenario), "--no-plots",
                    "--out", str(out)], cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env={**os.environ, "PYTHONHASHSEED": "0"})
    return time.perf_counter() - t0


def main() -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=5, help="paired runs")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        short_file = tmp / "short.yaml"
        short_file.write_text(yaml.safe_dump(short_scenario()))
        _timed(SCENARIO, tmp / "warm")  # the compiled kernels' cache filled once
        pairs = []
        for i in range(args.pairs):
            order = [("whole", SCENARIO), ("fixed", short_file)]
            if i % 2:
                order.reverse()
            got = {name: _timed(f, tmp / name) for name, f in order}
            pairs.append({"whole_s": round(got["whole"], 3), "fixed_s": round(got["fixed"], 3),
                          "fixed_share": round(got["fixed"] / got["whole"], 3)})
    out = {"scenario": "scenarios/paper_lip.yaml", "short_flight_s": SHORT_S,
           "pairs": pairs,
           "whole_s_median": round(statistics.median(p["whole_s"] for p in pairs), 3),
           "fixed_s_median": round(statistics.median(p["fixed_s"] for p in pairs), 3),
           "fixed_share_median": round(statistics.median(p["fixed_share"] for p in pairs), 3)}
    print(f"whole run {out['whole_s_median']} s, of which {out['fixed_s_median']} s is paid "
          f"by a {SHORT_S:g} s flight too (fixed share {out['fixed_share_median']}, median of "
          f"{len(pairs)} pairs)")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
