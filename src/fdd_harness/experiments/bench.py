"""The bench: every registered detector (built-in and plug-in, each with its own default
settings or a settings file) scored on frozen standard suites, into one scorecard
(docs/bench.md).

A suite is a list of sweep-like parts over the shipped scenarios (:class:`Part`); each part
is run as a sweep (:func:`fdd_harness.experiments.sweep.run_sweep`: local workers or Dask,
resumable after SIGKILL) whose flights carry every detector applicable to it (the first as
the primary, the others compared on the same flights), and each detector is scored over all
its suite's runs by the referee (:func:`fdd_harness.scoring.score_sweep`), every figure with
the referee's interval. A detector a suite cannot run (the channels it needs, its onboard
model's aircraft or step, the modes it offers) is marked ``not applicable`` with the reason,
never failed. The suites change only with :data:`BENCH_SUITE_VERSION`, so scorecards of one
version stay comparable (:func:`compare_scorecards`).
"""

from __future__ import annotations

import copy
import json
import os
import platform
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from fdd_harness import __version__, rows, versions
from fdd_harness.alfa.benchmark import benchmark
from fdd_harness.alfa.importer import flight_folders
from fdd_harness.config import ConfigError, format_errors, read_yaml
from fdd_harness.detectors import registry
from fdd_harness.detectors.base import needs
from fdd_harness.experiments.batch import MAX_WORKERS
from fdd_harness.experiments.plan import detector_plans
from fdd_harness.experiments.scenario import resolve_files, set_path, validate_mapping
from fdd_harness.experiments.sweep import run_sweep
from fdd_harness.output.record import MARKER, atomic_write, read_marker, write_json, write_marker
from fdd_harness.paths import scenarios_dir
from fdd_harness.rows import scored_runs
from fdd_harness.scoring import Interval, score_sweep

#: The suites' version: a suite's definition changes only with a new version.
BENCH_SUITE_VERSION = "1"
#: The scorecard's schema (docs/bench.md, "The scorecard").
SCORECARD_FORMAT = "fdd-harness/scorecard/1"
SCORED, NOT_APPLICABLE, FAILED = "scored", "not applicable", "failed"
BENCH_KIND = "bench"
#: The both-surfaces hypotheses the dual-fault suite gives a detector that offers them.
DUAL_MODES = ["none", "aileron", "elevator", "aileron+elevator"]
#: The shipped searches' worst flights (scenarios/regression/), each flown once at its seed.
REGRESSION_FLIGHTS = ("aileron_float_moderate", "aileron_lock_still_air",
                      "fault_free_moderate_23mps", "fault_free_moderate_gust",
                      "fault_free_moderate_turn")


@dataclass(frozen=True)
class Part:
    """One sweep of a suite: a shipped sweep file (``sweep``, relative to scenarios/) or a
    base scenario (``base``), with its runs and seed (None: the sweep file's), ``vary``
    merged over the sweep file's, and ``set``: fields of the base replaced (``duration_s``).
    """

    name: str
    sweep: str | None = None
    base: str | None = None
    runs: int | None = None
    seed: int | None = None
    vary: Mapping[str, Any] = field(default_factory=dict)
    set: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Suite:
    """A suite: its parts, and ``fdd``: settings every detector whose settings have the
    field is given (the fixed R of the noise study; ``modes`` only to a detector that offers
    them all)."""

    name: str
    title: str
    parts: tuple[Part, ...]
    fdd: Mapping[str, Any] = field(default_factory=dict)


#: Every detector is scored on the same flights: none flies the aircraft (the envelope's
#: fault sweep reconfigures on its primary's verdict; here it does not).
NO_RECONFIGURATION = {"autopilot.reconfigure": False}
PAPER_NOISE = {"velocity_mps": 0.02, "angle_deg": 0.02, "rate_dps": 0.02}
SEEDS_1_5 = {"seed": {"linspace": [1, 5]}}


def _suites(quick: bool) -> tuple[Suite, ...]:
    """The standard suites (version :data:`BENCH_SUITE_VERSION`): ``quick`` the short
    subset (the first runs of each full part, shorter flights), else the full set."""
    q = quick

    def short(s: float) -> dict[str, Any]:
        return {"duration_s": s} if q else {}

    return (
        Suite("paper", "the paper's scenarios, seeds 1-5", (
            Part("paper_floating", base="paper_floating.yaml", runs=2 if q else 5,
                 vary={"seed": {"linspace": [1, 2] if q else [1, 5]}}, set=short(70)),
            Part("paper_lip", base="paper_lip.yaml", runs=1 if q else 5,
                 vary={"seed": {"linspace": [1, 1] if q else [1, 5]}}),
            Part("no_fault", base="no_fault.yaml", runs=1 if q else 5,
                 vary={"seed": {"linspace": [1, 1] if q else [1, 5]}}, set=short(60)),
        )),
        Suite("noise_fixed_r", "the noise study: true noise ramped, R fixed at the paper's", (
            Part("noise_aileron", sweep="sweeps/noise_aileron.yaml", runs=3 if q else None),
            Part("noise_elevator", sweep="sweeps/noise_elevator.yaml", runs=3 if q else None),
        ), fdd={"assumed_noise_std": PAPER_NOISE}),
        Suite("real_air", "real air at 30 m/s and the manoeuvres", (
            Part("turbulence", sweep="sweeps/turbulence.yaml", runs=2 if q else None),
            Part("wind", sweep="sweeps/wind.yaml", runs=2 if q else None),
            Part("manoeuvres", sweep="sweeps/manoeuvres.yaml", runs=2 if q else None),
        )),
        Suite("envelope", "the envelope, fault-free and single faults, on held-out seeds", (
            Part("envelope_fault_free", sweep="sweeps/envelope_fault_free_holdout.yaml",
                 runs=2 if q else None),
            Part("envelope_faults", sweep="sweeps/envelope_faults_holdout.yaml",
                 runs=2 if q else None, set=NO_RECONFIGURATION),
        )),
        Suite("dual", "dual faults", (
            Part("dual_fault", sweep="sweeps/dual_fault.yaml", runs=2 if q else None,
                 set=short(90)),
        ), fdd={"modes": DUAL_MODES}),
        Suite("regression", "the worst flights the shipped searches found", tuple(
            Part(name, base=f"regression/{name}.yaml", runs=1, set=NO_RECONFIGURATION)
            for name in (REGRESSION_FLIGHTS[:1] + REGRESSION_FLIGHTS[3:4] if q
                         else REGRESSION_FLIGHTS))),
    )


#: The suite sets ``--suite`` names: ``quick`` (about 22 flights) and ``full``.
SUITE_SETS: dict[str, Callable[[], tuple[Suite, ...]]] = {
    "quick": lambda: _suites(True), "full": lambda: _suites(False)}
ALFA_SUITE = "alfa_loo"


# -- errors, folders ---------------------------------------------------------------------------

def _check_out(out: Path, resume: bool, suite: str) -> None:
    """A bench folder: new, empty, or a bench's of the same suite set (then with
    ``resume``)."""
    if str(out).strip() == "":
        raise ConfigError(["--out: '': expected a folder name"])
    if out.exists() and not out.is_dir():
        raise ConfigError([f"--out: {out}: is a file; expected a folder"])
    if not out.exists():
        return
    entries = [p.name for p in out.iterdir() if p.name != MARKER]
    marker = read_marker(out)
    if entries and (marker is None or marker.get("kind") != BENCH_KIND):
        what = (f"a {marker.get('kind')}'s output" if marker else
                "files that are not an fdd-harness bench's ("
                + ", ".join(sorted(entries)[:3]) + ")")
        raise ConfigError([f"--out: {out}: holds {what}; expected a new or empty folder, "
                           "or an earlier bench's"])
    if entries and not resume:
        raise ConfigError([f"--out: {out}: holds an earlier bench: use --resume to finish or "
                           "rescore it, or another --out"])
    if entries and (marker.get("suite"), marker.get("suite_version")) != (
            suite, BENCH_SUITE_VERSION):
        raise ConfigError([f"--out: {out}: --resume: it holds a bench of suite "
                           f"{marker.get('suite')} version {marker.get('suite_version')}; "
                           f"this is suite {suite} version {BENCH_SUITE_VERSION}: use another "
                           "--out"])


def load_settings_files(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``NAME=FILE`` pairs: each file a YAML mapping of that detector's settings."""
    out: dict[str, dict[str, Any]] = {}
    errors = []
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            errors.append(f"--settings: {item!r}: expected NAME=FILE (a detector's name and "
                          "a YAML file of its settings)")
            continue
        try:
            data = read_yaml(path, "detector settings")
        except ConfigError as exc:
            errors.extend(exc.errors)
            continue
        if data is None:
            data = {}
        if not isinstance(data, dict):
            errors.append(f"--settings: {path}: expected a mapping of {name}'s settings")
            continue
        data.pop("method", None)
        out[name] = {"file": str(Path(path).resolve()), "base_dir": str(Path(path).parent),
                     "fields": data}
    if errors:
        raise ConfigError(errors)
    return out


def _detectors(names: Sequence[str] | None, settings: Mapping[str, dict]) -> list[str]:
    """The detectors to bench (every registered one by default), each checked now."""
    known = registry.names()
    chosen = list(names) if names else known
    errors = [f"--detector: {n!r}: unknown; expected one of {known}" for n in chosen
              if n not in known]
    errors += [f"--settings: {n!r}: not a benched detector ({chosen})" for n in settings
               if n not in chosen]
    if errors:
        raise ConfigError(errors)
    return list(dict.fromkeys(chosen))


def _settings_for(name: str, suite: Suite, given: Mapping[str, dict]) -> dict[str, Any]:
    """A detector's ``fdd`` section for a suite: the suite's fields it has, then the
    settings file's (validated now: a bad file is bad input, exit 2)."""
    det = registry.get(name)
    fields = det.settings.model_fields
    out: dict[str, Any] = {}
    for k, v in suite.fdd.items():
        if k not in fields:
            continue
        if k == "modes" and not set(v) <= set(det.settings.OFFERED_MODES):
            continue
        out[k] = copy.deepcopy(v)
    g = given.get(name)
    if g:
        out.update(copy.deepcopy(g["fields"]))
        try:
            det.settings.model_validate({**out, "method": name},
                                        context={"base_dir": g["base_dir"]})
        except ValidationError as exc:
            raise ConfigError(format_errors(g["file"], exc)) from None
        if out.get("onboard_model") is not None:  # resolved against the file's folder
            p = Path(out["onboard_model"])
            out["onboard_model"] = str(p if p.is_absolute() else Path(g["base_dir"]) / p)
    return {**out, "method": name, "name": name}


# -- a part as a sweep -------------------------------------------------------------------------

def _part_spec(part: Part) -> tuple[dict[str, Any], dict[str, Any], Path]:
    """A part's sweep mapping (without its base) and its base scenario (file paths made
    absolute), from the shipped files."""
    if part.sweep is not None:
        sweep_path = scenarios_dir() / part.sweep
        spec = read_yaml(sweep_path)
        base_path = (sweep_path.parent / spec["base"]).resolve()
    else:
        spec = {"runs": 1, "seed": 0, "vary": {}}
        base_path = (scenarios_dir() / part.base).resolve()
    spec = {k: v for k, v in spec.items() if k != "base"}
    spec["name"] = part.name
    if part.runs is not None:
        spec["runs"] = part.runs
    if part.seed is not None:
        spec["seed"] = part.seed
    spec["vary"] = {**(spec.get("vary") or {}), **copy.deepcopy(dict(part.vary))}
    base = resolve_files(read_yaml(base_path), base_path.parent)

    for k, v in part.set.items():
        set_path(base, k, copy.deepcopy(v))
    if part.base is not None and "seed" not in spec["vary"]:  # a flight at its own seed
        spec["vary"]["seed"] = {"linspace": [base["seed"], base["seed"]]}
    return spec, base, base_path


def check_part(base: dict[str, Any], where: str) -> None:
    """The part's base scenario flies as it is (a suite whose base does not is a bug in
    the suite, never a detector's refusal)."""
    try:
        validate_mapping({**copy.deepcopy(base), "compare": []}, where,
                         allow_zero_noise=True)
    except ConfigError as exc:
        raise ConfigError([f"{where}: the suite's base scenario does not validate: "
                           + "; ".join(exc.errors)]) from None


def applicability(base: dict[str, Any], fdd: dict[str, Any], where: str
                  ) -> tuple[str, str] | None:
    """Why a detector with settings ``fdd`` cannot run a simulated part (its base
    scenario): (the reason in a few words, the detail), or None when it can. It cannot when
    the scenario refuses it (its onboard model's structure, aircraft or step), when it
    needs log channels a simulated flight does not carry, or when it offers no mode but
    ``none``."""
    data = {**copy.deepcopy(base), "fdd": fdd, "compare": []}
    try:
        scn = validate_mapping(data, where, allow_zero_noise=True)
        plan = detector_plans(scn)[0]
        _, chans = needs(plan.settings, plan.model)
    except (ConfigError, ValueError) as exc:
        errs = getattr(exc, "errors", None) or [str(exc)]
        detail = "; ".join(str(e).replace(f"{where}: ", "").replace("(top level): {...}: ", "")
                           for e in errs)
        return "the suite's flights refuse its settings or onboard model", detail[:400]
    if chans:
        return ("needs log channels a simulated flight does not carry",
                f"needs the log channels {', '.join(chans)}, which a simulated flight's "
                "record does not carry (a real-log detector)")
    if not [m for m in plan.settings.modes if m != "none"]:
        return "declares no fault mode", f"its modes are {plan.settings.modes}"
    return None


def _write_part(out: Path, suite: Suite, part: Part, dets: list[tuple[str, dict]]
                ) -> Path:
    """The part's sweep file (and its base, every applicable detector in it) under
    ``out/sweeps/``; returns the sweep file."""
    spec, base, _ = _part_spec(part)
    fdd0, rest = dets[0][1], dets[1:]
    base["fdd"] = fdd0
    base["compare"] = [{"name": n, "fdd": f} for n, f in rest]
    folder = out / "sweeps"
    folder.mkdir(parents=True, exist_ok=True)
    base_file = folder / f"{suite.name}.{part.name}.base.yaml"
    sweep_file = folder / f"{suite.name}.{part.name}.yaml"
    spec["base"] = base_file.name
    for path, data in ((base_file, base), (sweep_file, spec)):
        text = yaml.safe_dump(data, sort_keys=False)
        if not path.is_file() or path.read_text() != text:
            atomic_write(path, lambda p, t=text: p.write_text(t))
    return sweep_file


# -- scoring -----------------------------------------------------------------------------------

#: The scorecard's figures: key, unit, where it comes from in :func:`score_sweep`'s output.
FIGURES = ("detection_rate", "isolation_rate", "delay_p50_s", "delay_p95_s",
           "false_alarms_per_hour", "lost_rate", "dual_isolation_rate")
FIGURE_LABELS = {"detection_rate": "detection", "isolation_rate": "isolation",
                 "delay_p50_s": "delay p50 (s)", "delay_p95_s": "delay p95 (s)",
                 "false_alarms_per_hour": "false alarms per hour",
                 "lost_rate": "lost aircraft", "dual_isolation_rate": "both surfaces isolated",
                 "us_per_step": "us per step"}
SHARES = ("detection_rate", "isolation_rate", "lost_rate", "dual_isolation_rate")


def _fig(value: Any, ci: Any, n: Any, unit: str) -> dict[str, Any]:
    return {"value": value, "ci95": ci, "n": n, "unit": unit}


def entry_from_scores(scores: Mapping[str, Any], us_per_step: float | None) -> dict[str, Any]:
    """A detector's scorecard entry for a suite from :func:`score_sweep`'s output: each
    figure with the referee's interval (``ci95``) and its ``n`` (faults, delays, flown
    hours, runs, windows)."""
    allf = scores["surfaces"].get("all") or {}
    delay = allf.get("delay_s") or {}
    dual = scores.get("dual") or {}
    faults = allf.get("faults", 0)
    figs = {
        "detection_rate": _fig(allf.get("detection_rate"), allf.get("detection_rate_ci95"),
                               faults, "share of faults"),
        "isolation_rate": _fig(allf.get("isolation_rate"), allf.get("isolation_rate_ci95"),
                               faults, "share of faults"),
        "delay_p50_s": _fig(delay.get("p50"), delay.get("p50_ci95"), delay.get("n"), "s"),
        "delay_p95_s": _fig(delay.get("p95"), delay.get("p95_ci95"), delay.get("n"), "s"),
        "false_alarms_per_hour": _fig(scores.get("false_alarms_per_hour"),
                                      scores.get("false_alarms_per_hour_ci95"),
                                      round(float(scores.get("flown_h") or 0.0), 6),
                                      "per flown hour (n: hours)"),
        "lost_rate": _fig(scores.get("lost_rate"), scores.get("lost_rate_ci95"),
                          scores.get("scored"), "share of runs"),
        "dual_isolation_rate": _fig(dual.get("isolation_rate"),
                                    dual.get("isolation_rate_ci95"), dual.get("windows", 0),
                                    "share of both-surface windows"),
    }
    return {"status": SCORED, "runs": scores["runs"], "scored_runs": scores["scored"],
            "failed_runs": scores["failed"], "lost_runs": scores["lost"], "faults": faults,
            "false_alarm_count": scores["false_alarm_count"],
            "figures": figs, "us_per_step": us_per_step}


def score_detector(parts: Sequence[tuple[list[dict], str]], name: str) -> dict[str, Any]:
    """One detector over a suite's parts (each: its run records and its primary's name),
    scored by the referee as one set of runs."""
    runs: list[dict] = []
    for records, primary in parts:
        runs += scored_runs(records, None if primary == name else name)
    for i, r in enumerate(runs):  # one numbering over the parts
        r["run"] = i
    cost = [float(r["us_per_step"]) for r in runs if r.get("us_per_step") is not None]
    us = round(float(np.median(cost)), 3) if cost else None
    return entry_from_scores(score_sweep(runs), us)


def _alfa_entries(summary: Mapping[str, Any], names: Sequence[str]) -> dict[str, dict]:
    """The ALFA benchmark's detectors as scorecard entries (ICRA recall as detection, the
    isolating recall as isolation, false alarms per healthy hour); the rest not
    applicable."""
    out = {}
    dets = summary.get("detectors") or {}
    for name in names:
        d = dets.get(name)
        if d is None:
            out[name] = {"status": NOT_APPLICABLE, "reason": "not a real-log detector",
                         "detail": "the ALFA benchmark runs the real-log detectors "
                         f"({', '.join(dets)}) with thresholds chosen leave one flight out"}
            continue
        icra, iso = d["icra_counts"], d["isolating"]
        n = icra["tp"] + icra["fn"]
        figs = {k: _fig(None, None, None, "") for k in FIGURES}
        figs["detection_rate"] = _fig(d["recall"], d.get("recall_ci95"), n,
                                      "share of failure flights (ICRA recall)")
        figs["isolation_rate"] = _fig(iso["recall"], iso.get("recall_ci95"),
                                      iso["counts"]["tp"] + iso["counts"]["fn"],
                                      "share of failure flights (isolating recall)")
        figs["false_alarms_per_hour"] = _fig(d["false_alarms_per_hour"],
                                             d.get("false_alarms_per_hour_ci95"),
                                             d["healthy_h"], "per healthy hour (n: hours)")
        out[name] = {"status": SCORED, "runs": summary.get("flights_scored"),
                     "scored_runs": summary.get("flights_scored"), "failed_runs": 0,
                     "lost_runs": None, "faults": n, "false_alarm_count": d["false_alarms"],
                     "figures": figs, "us_per_step": None}
    return out


# -- provenance --------------------------------------------------------------------------------

def _git_commit() -> dict[str, Any] | None:
    """The source tree's commit and whether it has uncommitted changes (None: not a git
    checkout, or no git)."""
    try:
        root = scenarios_dir().parent
    except FileNotFoundError:
        return None
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "src",
                                "aircraft", "scenarios"],
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    if head.returncode != 0:
        return None
    return {"commit": head.stdout.strip(), "dirty": bool(dirty.stdout.strip())}


def machine() -> dict[str, Any]:
    return {"cores": os.cpu_count(), "machine": platform.machine(),
            "system": platform.platform(), "python": platform.python_version()}


# -- the bench ---------------------------------------------------------------------------------

def run_bench(out: str | Path, *, suite: str = "quick", suites: Sequence[Suite] | None = None,
              detectors: Sequence[str] | None = None,
              settings: Mapping[str, dict] | None = None, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False,
              alfa_dir: str | Path | None = None,
              message: Callable[[str], Any] | None = None) -> dict[str, Any]:
    """Run the suite set ``suite`` (``quick`` or ``full``; ``suites`` replaces it with a
    custom list, for tests) for every detector into ``out`` and write ``scorecard.json``,
    ``scorecard.md`` and ``plots/scorecard.png``; returns the scorecard. ``settings``:
    :func:`load_settings_files`' output. Bad input is a :class:`ConfigError` before any
    flight; an interrupt a :class:`~fdd_harness.experiments.sweep.SweepInterrupted`
    (finish with ``resume``)."""
    from fdd_harness.output.bench_report import write_report  # matplotlib: only to draw

    say = message or (lambda m: None)
    if suites is None:
        if suite not in SUITE_SETS:
            raise ConfigError([f"--suite: {suite!r}: expected one of {sorted(SUITE_SETS)}"])
        suites = SUITE_SETS[suite]()
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise ConfigError([f"--workers: {workers}: expected 1 to {MAX_WORKERS} processes"])
    if alfa_dir is not None and not Path(alfa_dir).is_dir():
        raise ConfigError([f"--alfa: {alfa_dir}: no such folder; expected an ALFA data "
                           "folder (docs/alfa.md)"])
    if alfa_dir is not None and not flight_folders(alfa_dir):  # before any flight flies
        raise ConfigError([f"--alfa: {alfa_dir}: no ALFA sequence folders in it; expected "
                           "an ALFA data folder (docs/alfa.md)"])
    out = Path(out)
    _check_out(out, resume, suite)
    settings = dict(settings or {})
    names = _detectors(detectors, settings)
    # every detector's settings and applicability first: bad input before any flight
    plan: list[tuple[Suite, Part, list[tuple[str, dict]]]] = []
    refused: dict[tuple[str, str], dict] = {}  # (detector, suite): its not-applicable entry
    suite_info: dict[str, dict] = {}
    for s in suites:
        fdds = {n: _settings_for(n, s, settings) for n in names}
        reasons: dict[str, tuple[str, str]] = {}
        for part in s.parts:
            _, base, base_path = _part_spec(part)
            check_part(base, f"suite {s.name} part {part.name} ({base_path.name})")
            for n in names:
                if n not in reasons:
                    why = applicability(base, fdds[n], f"suite {s.name} part {part.name} "
                                        f"({base_path.name})")
                    if why:
                        reasons[n] = why
        for n, (why, detail) in reasons.items():
            refused[n, s.name] = {"status": NOT_APPLICABLE, "reason": why, "detail": detail}
        ok = [(n, fdds[n]) for n in names if n not in reasons]
        suite_info[s.name] = {"title": s.title, "fdd": copy.deepcopy(dict(s.fdd)),
                              "parts": [], "detectors": [n for n, _ in ok]}
        for part in s.parts:
            if ok:
                plan.append((s, part, ok))
    out.mkdir(parents=True, exist_ok=True)
    write_marker(out, BENCH_KIND, suite=suite, suite_version=BENCH_SUITE_VERSION)
    t0 = time.perf_counter()
    done: dict[str, list[tuple[list[dict], str]]] = {}
    for i, (s, part, dets) in enumerate(plan, 1):
        sweep_file = _write_part(out, s, part, dets)
        folder = out / "runs" / s.name / part.name
        say(f"bench: {s.name} / {part.name} ({i} of {len(plan)}), "
            f"{len(dets)} detectors")
        summary = run_sweep(sweep_file, folder, workers=workers, scheduler=scheduler,
                            resume=True)
        records = rows.read_records(folder / "runs.jsonl")
        done.setdefault(s.name, []).append((records, dets[0][0]))
        suite_info[s.name]["parts"].append({
            "name": part.name, "source": part.sweep or part.base,
            "sweep_seed": summary["seed"], "runs": len(records),
            "duration_s": (read_yaml(sweep_file.parent / f"{s.name}.{part.name}.base.yaml")
                           .get("duration_s")),
            "seeds": [int(r["seed"]) for r in sorted(records, key=lambda r: r["run"])],
            "folder": str(folder.relative_to(out))})
    results = {n: {s.name: refused.get((n, s.name))
                   or score_detector(done.get(s.name, []), n) for s in suites}
               for n in names}
    if alfa_dir is not None:
        results, suite_info = _bench_alfa(out, Path(alfa_dir), names, results, suite_info,
                                          say)

    card = {
        "format": SCORECARD_FORMAT, "suite": suite,
        "suite_version": BENCH_SUITE_VERSION,
        "tool": {"name": "fdd-harness", "version": __version__},
        "git": _git_commit(), "machine": machine(), "versions": versions(),
        "written_utc": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "wall_s": round(time.perf_counter() - t0, 3),
        "detectors": {n: {"origin": registry.get(n).origin,
                          "settings_file": (settings.get(n) or {}).get("file")}
                      for n in names},
        "suites": suite_info,
        "results": results,
    }
    write_json(out / "scorecard.json", card)
    write_report(out, card)
    return card


def _bench_alfa(out: Path, alfa_dir: Path, names: list[str], results: dict,
                suite_info: dict, say) -> tuple[dict, dict]:
    folder = out / "runs" / ALFA_SUITE
    summary_file = folder / "summary.json"
    if summary_file.is_file():
        summary = json.loads(summary_file.read_text())
    else:
        say(f"bench: {ALFA_SUITE} ({alfa_dir})")
        folder.parent.mkdir(parents=True, exist_ok=True)
        summary = benchmark(alfa_dir, folder, plots=False)
    for n, e in _alfa_entries(summary, names).items():
        results[n][ALFA_SUITE] = e
    suite_info[ALFA_SUITE] = {"title": "ALFA real flights, leave one flight out",
                              "data": str(alfa_dir), "flights": summary.get("flights_scored"),
                              "protocol": summary.get("protocol"), "parts": [],
                              "detectors": [n for n in names
                                            if results[n][ALFA_SUITE]["status"] == SCORED]}
    return results, suite_info


# -- reading and comparing ---------------------------------------------------------------------

def load_scorecard(folder: str | Path) -> dict[str, Any]:
    """A bench folder's ``scorecard.json`` (or the file itself), checked for its schema."""
    p = Path(folder)
    path = p / "scorecard.json" if p.is_dir() else p
    if not path.is_file():
        raise ConfigError([f"{folder}: no scorecard.json there; expected a bench's folder "
                           "(fdd-harness bench --out DIR)"])
    try:
        card = json.loads(path.read_text())
    except ValueError as exc:
        raise ConfigError([f"{path}: not JSON ({exc})"]) from None
    fmt = card.get("format") if isinstance(card, dict) else None
    if fmt != SCORECARD_FORMAT:
        raise ConfigError([f"{path}: format {fmt!r}: expected {SCORECARD_FORMAT!r}"])
    if not isinstance(card.get("results"), dict):
        raise ConfigError([f"{path}: results: expected a mapping of detector to suites"])
    return card


def _overlap(a: Mapping | None, b: Mapping | None) -> bool | None:
    ia, ib = Interval.from_dict(a), Interval.from_dict(b)
    if ia is None or ib is None:
        return None
    return ia.low <= ib.high and ib.low <= ia.high


def compare_scorecards(old: Mapping[str, Any], new: Mapping[str, Any]) -> dict[str, Any]:
    """What changed from ``old`` to ``new``, per detector per suite per figure: each change
    with both values, both intervals and whether the intervals overlap (``overlap`` False:
    the difference is significant at 95 %, marked)."""
    changes = []
    notes = []
    if old.get("suite_version") != new.get("suite_version"):
        notes.append(f"suite version {old.get('suite_version')} against "
                     f"{new.get('suite_version')}: the suites differ, figures are not "
                     "comparable")
    if old.get("suite") != new.get("suite"):
        notes.append(f"suite set {old.get('suite')} against {new.get('suite')}")
    dets = list(dict.fromkeys([*old["results"], *new["results"]]))
    for d in dets:
        so, sn = old["results"].get(d), new["results"].get(d)
        if so is None or sn is None:
            changes.append({"detector": d, "suite": None, "figure": None,
                            "change": "added" if so is None else "removed"})
            continue
        for suite in dict.fromkeys([*so, *sn]):
            eo, en = so.get(suite), sn.get(suite)
            if eo is None or en is None or eo.get("status") != en.get("status"):
                changes.append({"detector": d, "suite": suite, "figure": "status",
                                "old": (eo or {}).get("status"),
                                "new": (en or {}).get("status")})
                continue
            if en.get("status") != SCORED:
                continue
            for fig in (*FIGURES, "us_per_step"):
                if fig == "us_per_step":
                    a, b = eo.get(fig), en.get(fig)
                    ca = cb = None
                    na = nb = None
                else:
                    fa, fb = eo["figures"].get(fig) or {}, en["figures"].get(fig) or {}
                    a, b, ca, cb = fa.get("value"), fb.get("value"), fa.get("ci95"), \
                        fb.get("ci95")
                    na, nb = fa.get("n"), fb.get("n")
                if a == b and ca == cb:
                    continue
                ov = _overlap(ca, cb)
                changes.append({"detector": d, "suite": suite, "figure": fig,
                                "old": a, "new": b, "old_ci95": ca, "new_ci95": cb,
                                "old_n": na, "new_n": nb,
                                "delta": (b - a) if isinstance(a, int | float)
                                and isinstance(b, int | float) else None,
                                "overlap": ov, "significant": ov is False})
    return {"format": "fdd-harness/scorecard-compare/1",
            "old": {k: old.get(k) for k in ("suite", "suite_version", "git", "written_utc")},
            "new": {k: new.get(k) for k in ("suite", "suite_version", "git", "written_utc")},
            "notes": notes, "changes": changes,
            "significant": sum(bool(c.get("significant")) for c in changes)}
