"""The speed benchmarks call the library as it is: each closed-loop stage of
``benchmarks/loop.py`` runs on a short flight, and ``benchmarks/floor.py``'s short scenario is
a valid one (a changed signature broke loop.py once, found only when docs/results.md was
measured)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import yaml

from fdd_harness.experiments.scenario import load_scenario, validate_mapping
from fdd_harness.flight.plant import Plant

ROOT = Path(__file__).resolve().parents[1]


def _module(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "benchmarks" /
                                                  f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_closed_loop_benchmark_times_every_stage(tmp_path):
    loop = _module("loop")
    data = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    data.update(duration_s=4.0, faults=[{**data["faults"][0], "start_s": 1.0, "end_s": 3.0}],
                report={"skip_initial_s": 0.5, "clear_grace_s": 2.0})
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    scn = load_scenario(tmp_path / "s.yaml")
    t = loop.one(Plant(scn.aircraft, scn.dt_s), scn)
    assert set(t) == {"fly", "bank", "score", "csv"} and all(v > 0 for v in t.values())


def test_the_floor_benchmarks_short_flight_is_a_scenario():
    floor = _module("floor")
    scn = validate_mapping(floor.short_scenario(), "floor")
    assert scn.duration_s == floor.SHORT_S and not scn.faults
