"""One scenario end to end: plant -> sensors -> estimator bank -> classifier -> decision ->
record. Returns the time series and the summary; writing them is the CLI's business.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from fdd_harness import versions
from fdd_harness.config import file_sha256
from fdd_harness.detectors.base import DetectorError, DetectorResult, OnlineDetector, Record
from fdd_harness.detectors.base import run_detector as run_one_detector
from fdd_harness.estimation.model import STATE_NAMES
from fdd_harness.experiments.detector_entry import detector_entry, failed_entry
from fdd_harness.experiments.plan import RunPlan, ScoringPlan, plan_run
from fdd_harness.experiments.scenario import Scenario
from fdd_harness.flight.fly import FlightRecord, fly
from fdd_harness.flight.plant import TX, Plant, PlantError
from fdd_harness.scoring import OUTCOME_TRUTH, RunScore, flight_outcome, score_run, true_modes
from fdd_harness.signals import MEAS_NAMES, MX
from fdd_harness.vocabulary import surfaces_of_modes

#: A run's status: it flew and was scored (``ok``); the aircraft left its envelope or hit
#: the ground (``lost``: scored for what it flew); or it could not be flown or estimated
#: (``failed``: ``reason_kind`` says which part failed, ``reason`` how).
STATUSES = ("ok", "lost", "failed")
REASON_KINDS = ("plant", "estimator", "detector", "exception", "worker")


@dataclass(frozen=True)
class Outcome:
    """A run's summary and its time series (named columns, a row per step; None when
    nothing was flown)."""

    summary: dict
    frame: dict[str, np.ndarray] | None
    results: dict[str, DetectorResult] | None = None

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "ok"


def run_scenario(scn: Scenario, *, seed: int | None = None, plant: Plant | None = None,
                 scenario_file: str | None = None) -> Outcome:
    """Fly and estimate one scenario. ``seed`` overrides the scenario's. ``plant`` is used
    only if it has never flown (else a fresh one: a run is the same whatever flew before)."""
    return run_plan(plan_run(scn, seed), plant=plant, scenario_file=scenario_file)


def _failed(base: dict, kind: str, reason: str, t_wall: float) -> Outcome:
    return Outcome({**base, "status": "failed", "reason_kind": kind, "reason": reason,
                    "wall_s": round(time.perf_counter() - t_wall, 3)}, None)


def run_plan(plan: RunPlan, *, plant: Plant | None = None,
             scenario_file: str | None = None) -> Outcome:
    """Fly and estimate one planned run (:func:`fdd_harness.experiments.plan.plan_run`)."""
    t_wall = time.perf_counter()
    fp = plan.flight
    primary = plan.primary
    base = {"scenario": plan.scenario, "scenario_file": scenario_file,
            "scenario_sha256": file_sha256(scenario_file) if scenario_file else None,
            "status": "ok", "seed": plan.seed, "preset": plan.preset,
            "duration_s": fp.duration_s, "dt_s": fp.dt_s, "aircraft": fp.aircraft,
            "versions": versions(), "config": plan.config,
            "config_sha256": plan.config_sha256,
            "estimator_settings": primary.settings.effective()}
    try:
        if (plant is None or not plant.fresh or plant.aircraft != fp.aircraft
                or plant.dt_s != fp.dt_s):  # a run never depends on what flew before
            plant = Plant(fp.aircraft, fp.dt_s)
        online = None
        if fp.reconfiguration is not None:  # the primary detector during the flight
            online = OnlineDetector(primary.detector, primary.settings, primary.model,
                                    fp.dt_s, len(MEAS_NAMES))
        rec = fly(plant, fp, np.random.SeedSequence(plan.seed), detector=online)
    except PlantError as exc:
        return _failed(base, "plant", str(exc), t_wall)
    except DetectorError as exc:
        return _failed(base, "detector", str(exc), t_wall)
    record = Record(rec.t_s, rec.meas, rec.cmd, fp.dt_s)
    results: dict[str, DetectorResult] = {}
    problems: dict[str, str] = {}
    for d in plan.detectors:
        try:
            results[d.name] = run_one_detector(d.detector, d.settings, record, d.model)
        except DetectorError as exc:  # a plug-in that could not even start
            if d is primary:
                return _failed(base, "detector", str(exc), t_wall)
            problems[d.name] = str(exc)
    head = results[primary.name]
    status, kind, reason = "ok", None, None
    if rec.status != "ok":
        status, kind, reason = "lost", "plant", f"plant: {rec.status}"
    elif head.failed_at:
        status, kind = "failed", "estimator" if head.failure is None else "detector"
        reason = (f"estimator: {head.reason(rec.t_s)}" if head.failure is None
                  else head.reason(rec.t_s))
    frame = timeseries(rec, head, plan.scoring.faults, results)
    summary = {**base, "status": status}
    if reason:
        summary["reason_kind"] = kind
        summary["reason"] = reason
    scores = {name: score(plan.scoring, rec, res) for name, res in results.items()}
    summary.update(scores[primary.name].as_dict())  # the primary's, scored once
    summary["detectors"] = {
        d.name: (detector_entry(results[d.name], d, rec.t_s, scores[d.name])
                 if d.name in results else failed_entry(d, problems[d.name]))
        for d in plan.detectors}
    summary["flight"] = flight_outcome(rec.t_s, {n: rec.truth[:, TX[n]] for n in OUTCOME_TRUTH},
                                       plan.scoring.faults, rec.status,
                                       rec.reconfiguration, plan.scoring.start_altitude_m)
    wall = time.perf_counter() - t_wall
    flown = float(rec.t_s[-1])
    summary["flown_total_s"] = round(flown, 6)
    summary.update({
        "trim": rec.trim.as_dict(),
        "filter_repairs": head.repairs,
        "wall_s": round(wall, 3),
        "realtime_factor": round(flown / wall, 1) if wall > 0 else None,
    })
    return Outcome(summary, frame, results)


def score(scoring: ScoringPlan, rec: FlightRecord, det: DetectorResult) -> RunScore:
    """The scoring contract's per-run fields (:func:`fdd_harness.scoring.score_run`) of one
    detector against the run's faults."""
    truth = {"aileron": rec.truth[:, TX["aileron_eff_rad"]],
             "elevator": rec.truth[:, TX["elevator_eff_rad"]]}
    est = {s: (det.surfaces[s], truth[s]) for s in truth if s in det.surfaces}
    return score_run(rec.t_s, det.declared_modes, scoring.faults,
                     skip_initial_s=scoring.skip_initial_s,
                     clear_grace_s=scoring.clear_grace_s, estimates=est,
                     surfaces=surfaces_of_modes(det.modes))


def decision_ratio(filtered: np.ndarray) -> np.ndarray:
    """The decision rule's ratio PH = P_j / max_{i != j} P_i of the filtered probabilities
    (docs/method.md section 5), for display beside the threshold."""
    top2 = np.sort(filtered, axis=1)[:, -2:]
    with np.errstate(divide="ignore", invalid="ignore"):
        return top2[:, 1] / top2[:, 0]


#: The measurements a run's CSV carries, to the last bit: what a replay needs
#: (:mod:`fdd_harness.experiments.replay`).
LOG_MEAS_NAMES = (*STATE_NAMES, "airspeed_mps", "alpha_rad", "beta_rad")


def exact_columns() -> frozenset[str]:
    """The CSV columns written to the last bit (the replay log's measurements and
    commands)."""
    return frozenset([*(f"meas_{n}" for n in LOG_MEAS_NAMES), "throttle_cmd",
                      "aileron_cmd_rad", "elevator_cmd_rad", "rudder_cmd_rad"])


def timeseries(rec: FlightRecord, det: DetectorResult, faults,
               results: dict[str, DetectorResult] | None = None) -> dict[str, np.ndarray]:
    """A row per step, units in the column names (columns in file order): truth,
    measurements, the primary detector ``det`` in full, then each other detector of
    ``results`` by its declared mode (``declared_mode_<name>``)."""
    nan = np.full(rec.n, np.nan)
    cols: dict[str, np.ndarray] = {"t_s": rec.t_s}
    for name in STATE_NAMES:
        cols[f"true_{name}"] = rec.truth[:, TX[name]]
    for name in LOG_MEAS_NAMES:
        cols[f"meas_{name}"] = rec.meas[:, MX[name]]
    for i, name in enumerate(STATE_NAMES):
        cols[f"est_{name}"] = det.fused[:, i]
    cols["true_altitude_m"] = rec.truth[:, TX["altitude_m"]]
    cols["true_airspeed_mps"] = rec.truth[:, TX["airspeed_mps"]]
    for axis in ("north", "east", "down"):  # the plant's air and ground velocity (truth only)
        cols[f"true_wind_{axis}_mps"] = rec.truth[:, TX[f"wind_{axis}_mps"]]
    for axis in ("north", "east", "down"):
        cols[f"true_v_{axis}_mps"] = rec.truth[:, TX[f"v_{axis}_mps"]]
    deg = np.degrees
    cols["aileron_cmd_deg"] = deg(rec.cmd[:, 0])
    cols["aileron_true_deg"] = deg(rec.truth[:, TX["aileron_eff_rad"]])
    cols["aileron_actual_deg"] = deg(rec.truth[:, TX["aileron_rad"]])
    cols["aileron_est_deg"] = deg(det.surfaces.get("aileron", nan))
    for side in ("left", "right"):  # each side in the roll sense; one command for both
        cols[f"{side}_aileron_cmd_deg"] = deg(rec.cmd[:, 0])
        cols[f"{side}_aileron_actual_deg"] = deg(rec.truth[:, TX[f"{side}_aileron_rad"]])
    cols["elevator_cmd_deg"] = deg(rec.cmd[:, 1])
    cols["elevator_true_deg"] = deg(rec.truth[:, TX["elevator_eff_rad"]])
    cols["elevator_actual_deg"] = deg(rec.truth[:, TX["elevator_rad"]])
    cols["elevator_est_deg"] = deg(det.surfaces.get("elevator", nan))
    cols["throttle_cmd"] = rec.cmd[:, 3]
    for j, surf in enumerate(("aileron", "elevator", "rudder")):  # the replay log's commands
        cols[f"{surf}_cmd_rad"] = rec.cmd[:, j]
    for stage, arr in det.probabilities.items():
        for j, mode in enumerate(det.modes):
            cols[f"p_{stage}_{mode}"] = arr[:, j]
    if "filtered" in det.probabilities:
        cols["decision_ratio"] = decision_ratio(det.probabilities["filtered"])
    for key, arr in det.signals.items():
        cols[key] = arr
    for key, arr in rec.channels.items():  # a navigating aircraft's log channels
        cols[key] = arr
    cols["declared_mode"] = det.declared_modes
    cols["true_mode"] = true_modes(rec.t_s, faults, surfaces_of_modes(det.modes))
    for name, count in det.repair_series.items():
        cols[f"repairs_{name}"] = count
    for name, other in (results or {}).items():
        if other is not det:
            cols[f"declared_mode_{name}"] = other.declared_modes
    return cols
