"""Monte-Carlo sweeps: many runs of one base scenario with varied values, on a local process
pool (default: all cores) or a Dask distributed cluster; rows streamed to ``runs.csv``.

Run ``i`` gets child ``i`` of ``numpy.random.SeedSequence(seed)``: its scenario seed and its
``uniform``/``choice`` draws come from that child alone, so a run's result does not depend
on where or in which order it ran.
"""

from __future__ import annotations

import copy
import csv
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from fdd_harness.scenario import ScenarioError, read_yaml, validate_mapping

#: Per-fault columns ``f{j}_{field}`` of runs.csv: the scoring contract's per-fault fields
#: (the first declaration flattened to its mode and start).
FAULT_FIELDS = ("surface", "kind", "start_s", "end_s", "detectable", "reached",
                "first_declaration_mode", "first_declaration_s", "isolated_as", "delay_s",
                "misisolated", "detected", "detection_delay_s", "declared_at_onset",
                "time_to_clear_s", "coverage", "estimate_rms_deg", "capacity_db")
#: Per-run score columns, from :func:`fdd_harness.scoring.score_run`.
RUN_FIELDS = ("flown_s", "false_alarm_count", "false_alarm_time_s", "supported_time_s",
              "undeclared_time_s", "agreement")
POOL_RESTARTS = 2  # a local worker process that dies: its runs go to a fresh pool


class Dist(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    linspace: tuple[float, float] | None = None
    uniform: tuple[float, float] | None = None
    choice: list[Any] | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _one(self) -> Dist:
        given = [k for k in ("linspace", "uniform", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("expected exactly one of linspace: [a, b], uniform: [a, b], "
                             f"choice: [...]; got {given or 'none'}")
        if self.uniform is not None and not self.uniform[1] >= self.uniform[0]:
            raise ValueError(f"uniform: [{self.uniform[0]}, {self.uniform[1]}]: expected a <= b")
        return self


class SweepSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    name: str = Field(pattern=r"^[A-Za-z0-9_-]+$")
    base: str
    runs: int = Field(gt=0)
    seed: int = Field(0, ge=0)
    vary: dict[str, Dist] = {}
    capacity_threshold_db: float = -13.97


def _set_path(data: dict, path: str, value: Any) -> None:
    keys = path.split(".")
    node: Any = data
    for i, key in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise KeyError(f"{'.'.join(keys[:i]) or '(top)'} has {len(node)} entries; "
                               f"{key!r} is not one of them")
            key = int(key)
        elif not isinstance(node, dict):
            raise KeyError(f"{'.'.join(keys[:i])} is not a mapping or list")
        if last:
            node[key] = value
        else:
            if isinstance(node, dict) and key not in node:
                node[key] = {}
            node = node[key]


def load_sweep(path: str | Path) -> tuple[SweepSpec, list[dict]]:
    """Validate a sweep file and expand it into one run description per run."""
    path = Path(path)
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise ScenarioError([f"{path}: expected a YAML mapping at the top level"])
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError([f"{path}: {'.'.join(map(str, e['loc']))}: {e.get('input')!r}: "
                             f"{e['msg'].removeprefix('Value error, ')}"
                             for e in exc.errors()]) from None
    base_path = (path.parent / spec.base).resolve()
    if not base_path.is_file():
        raise ScenarioError([f"{path}: base: {spec.base!r}: no such scenario file "
                             f"({base_path})"])
    base = read_yaml(base_path)
    validate_mapping(base, str(base_path))
    errors: list[str] = []
    for key in spec.vary:  # every varied path must exist in the base (or be a field to set)
        try:
            _set_path(copy.deepcopy(base), key, None)
        except KeyError as exc:
            errors.append(f"{path}: vary.{key}: no such field in the base scenario "
                          f"({exc.args[0]})")
    if errors:
        raise ScenarioError(errors)
    children = np.random.SeedSequence(spec.seed).spawn(spec.runs)
    runs = []
    for i, child in enumerate(children):
        seed = int(child.generate_state(1)[0])
        draw = np.random.default_rng(child.spawn(1)[0])
        data = copy.deepcopy(base)
        values: dict[str, Any] = {}
        for key, dist in spec.vary.items():
            if dist.linspace is not None:
                a, b = dist.linspace
                v: Any = a if spec.runs == 1 else a + (b - a) * i / (spec.runs - 1)
            elif dist.uniform is not None:
                v = float(draw.uniform(*dist.uniform))
            else:
                # a copy: later paths (faults.0.start_s) must not edit the shared choice
                v = copy.deepcopy(dist.choice[int(draw.integers(len(dist.choice)))])
            try:
                _set_path(data, key, v)
            except KeyError:  # an earlier choice removed it (a fault-free run, say)
                v = None
            values[key] = v
        if "seed" in values:  # a varied seed is the run's seed (validated as the scenario's)
            seed = values.pop("seed")
        data["seed"] = seed
        preset = None
        try:
            preset = validate_mapping(data, f"{path} run {i}", allow_zero_noise=True).fdd.preset
        except ScenarioError as exc:
            errors.extend(exc.errors)
        runs.append({"run": i, "seed": seed, "preset": preset, "values": values,
                     "scenario": data})
        if errors:
            break
    if errors:
        raise ScenarioError(sorted(set(errors)))
    return spec, runs


_PLANT = None


def _row_head(run: dict) -> dict[str, Any]:
    """The columns a row has before the run: index, seed and the varied values."""
    return {"run": run["run"], "seed": run["seed"], "preset": run["preset"], **run["values"]}


def run_one(run: dict) -> dict:
    """One run to one ``runs.csv`` row (top level: picklable for processes and Dask)."""
    global _PLANT
    from fdd_harness.plant import Plant
    from fdd_harness.simulate import run_scenario

    t0 = time.perf_counter()
    row = _row_head(run)
    try:
        scn = validate_mapping(run["scenario"], f"run {run['run']}", allow_zero_noise=True)
        if _PLANT is None or _PLANT.aircraft != scn.aircraft or _PLANT.dt_s != scn.dt_s:
            _PLANT = Plant(scn.aircraft, scn.dt_s)
        s = run_scenario(scn, plant=_PLANT).summary
    except Exception as exc:  # a row with the reason; the sweep goes on
        row.update({"status": "failed", "reason": f"{type(exc).__name__}: {exc}"})
        row["wall_s"] = round(time.perf_counter() - t0, 3)
        return row
    row["status"] = s["status"]
    row["reason"] = s.get("reason", "")
    row["config_sha256"] = s["config_sha256"]
    for j, f in enumerate(s.get("faults", [])):
        first = f.get("first_declaration") or {}
        flat = {**f, "first_declaration_mode": first.get("mode"),
                "first_declaration_s": first.get("start_s")}
        for k in FAULT_FIELDS:
            row[f"f{j}_{k}"] = flat.get(k)
    for k in RUN_FIELDS:
        row[k] = s.get(k)
    fa = s.get("false_alarms", [])
    row["first_false_alarm"] = fa[0]["mode"] if fa else ""
    row["first_false_alarm_s"] = fa[0]["start_s"] if fa else None
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


def columns(spec: SweepSpec, runs: list[dict]) -> list[str]:
    n_faults = max(len(r["scenario"].get("faults") or []) for r in runs)
    cols = ["run", "seed", "preset", *(k for k in spec.vary if k != "seed"),
            "status", "reason", "config_sha256"]
    for j in range(n_faults):
        cols += [f"f{j}_{k}" for k in FAULT_FIELDS]
    return cols + [*RUN_FIELDS, "first_false_alarm", "first_false_alarm_s", "wall_s"]


def done_runs(csv_path: Path) -> set[int]:
    if not csv_path.is_file():
        return set()
    with csv_path.open(newline="") as fh:
        return {int(r["run"]) for r in csv.DictReader(fh) if r.get("run", "").isdigit()}


def _executor_local(todo: list[dict], workers: int) -> Iterable[dict]:
    """Runs on a local process pool. If a worker process dies (the pool breaks), the runs
    it took down are given to a fresh pool, so none is lost and none written twice."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool
    from multiprocessing import get_context

    pending = list(todo)
    for attempt in range(POOL_RESTARTS + 1):
        lost: list[dict] = []
        with ProcessPoolExecutor(max_workers=workers,
                                 mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(run_one, r): r for r in pending}
            for fut in as_completed(futures):
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    lost.append(futures[fut])
        if not lost:
            return
        pending = lost
        if attempt == POOL_RESTARTS:
            for r in lost:
                yield {**_row_head(r), "status": "failed", "reason": "worker process died "
                       f"{POOL_RESTARTS + 1} times on this run"}


def _executor_dask(todo: list[dict], scheduler: str) -> Iterable[dict]:
    from distributed import Client, as_completed

    with Client(scheduler, timeout="20s") as client:
        futures = client.map(run_one, todo, pure=False, retries=2)
        for fut in as_completed(futures):
            yield fut.result()


def run_sweep(sweep_file: str | Path, out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int, int], Any] | None = None) -> dict:
    """Run (or finish, with ``resume``) a sweep; returns the summary. Rows are appended and
    flushed to ``runs.csv`` as runs finish; at the end it is rewritten in run order."""
    from fdd_harness.record import write_json
    from fdd_harness.sweep_stats import summarise

    spec, runs = load_sweep(sweep_file)
    out = Path(out_dir)
    csv_path = out / "runs.csv"
    cols = columns(spec, runs)
    if csv_path.exists() and not resume:
        raise ScenarioError([f"{csv_path} exists: use --resume to finish that sweep, or "
                             "another --out"])
    out.mkdir(parents=True, exist_ok=True)
    if csv_path.exists():  # a row cut short by a crash is not a done run
        _drop_partial_last_line(csv_path)
        with csv_path.open(newline="") as fh:
            header = next(csv.reader(fh), [])
        if header != cols:
            raise ScenarioError([f"{csv_path}: its columns are not this sweep's "
                                 f"({sweep_file}); expected {cols}, found {header}"])
    done = done_runs(csv_path) if resume else set()
    todo = [r for r in runs if r["run"] not in done]
    t0 = time.perf_counter()
    new_file = not csv_path.exists()
    with csv_path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        if new_file:
            w.writeheader()
        if todo:
            source = (_executor_dask(todo, scheduler) if scheduler else
                      _executor_local(todo, workers or os.cpu_count() or 1))
            bar = _bar(len(todo))
            for row in source:
                w.writerow(row)
                fh.flush()
                os.fsync(fh.fileno())
                bar.update(1)
                if progress:
                    progress(bar.n, len(todo))
            bar.close()
    _rewrite_sorted(csv_path, cols)
    summary = summarise(spec, csv_path, wall_s=time.perf_counter() - t0,
                        sweep_file=str(sweep_file), extra=_provenance(spec, sweep_file))
    write_json(out / "summary.json", summary)
    from fdd_harness.sweep_report import sweep_plots

    sweep_plots(out)
    return summary


def _provenance(spec: SweepSpec, sweep_file: str | Path) -> dict[str, Any]:
    """What a sweep summary records of its configuration: the sweep file's hash and
    settings, the base scenario's effective configuration and hash, the versions."""
    from fdd_harness.scenario import file_sha256
    from fdd_harness.simulate import versions

    base_path = (Path(sweep_file).parent / spec.base).resolve()
    base = validate_mapping(read_yaml(base_path), str(base_path))
    return {"sweep_sha256": file_sha256(sweep_file), "runs_requested": spec.runs,
            "vary": {k: d.model_dump(exclude_none=True) for k, d in spec.vary.items()},
            "base_file": str(base_path), "base_sha256": file_sha256(base_path),
            "base_config": base.effective(), "versions": versions()}


def _bar(total: int):
    from tqdm import tqdm

    return tqdm(total=total, unit="run", disable=not sys.stderr.isatty(), file=sys.stderr)


def _drop_partial_last_line(csv_path: Path) -> None:
    data = csv_path.read_bytes()
    if data and not data.endswith(b"\n"):
        csv_path.write_bytes(data[: data.rfind(b"\n") + 1])


def _rewrite_sorted(csv_path: Path, cols: list[str]) -> None:
    from fdd_harness.record import atomic_write

    with csv_path.open(newline="") as fh:
        rows = {int(r["run"]): r for r in csv.DictReader(fh)}  # one row per run

    def write(p: Path) -> None:
        with p.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            for k in sorted(rows):
                w.writerow(rows[k])

    atomic_write(csv_path, write)
