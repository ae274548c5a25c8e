"""Every ALFA flight under a folder through every detector, scored by the one referee
(:mod:`fdd_harness.scoring`) as ALFA's authors count flights (docs/alfa.md, "Benchmark").

**Leave one flight out throughout.** For each scored flight:

- the onboard model is identified on the other flights (:mod:`fdd_harness.estimation.
  identify`), unless a model file is given (``onboard_model``): then that one model serves
  every flight, and a flight it was fitted on (its ``fitted_on``) is marked as such in the
  summary and on its plot;
- each detector's thresholds are chosen on the other flights' healthy normal-cruise samples
  (:mod:`fdd_harness.alfa.thresholds`): by default (``threshold_rule: tail``) for a healthy
  false-alarm rate set by design, ``design_false_alarms_per_hour``, from the tail of their
  statistics' excursion peaks; or (``largest``) the largest value each statistic reaches
  there, times ``threshold_margin`` (``threshold_exceedances``: let that many of the other
  flights exceed it); never below a floor.
  With ``nested`` (the default, without a model file) each other flight's statistics come from
  a model that saw neither it nor the scored flight, so a threshold never rests on in-sample
  residuals.

Nothing of the scored flight (its labels, its data) enters its model or its thresholds; its
failure labels are read only by the scoring. Every detector runs through the detector
contract (:func:`fdd_harness.detectors.base.run_detector`) on the flight's replay log, the
same record ``fdd-harness replay`` of the imported CSV gives.

Outputs (with ``out_dir``): ``summary.json``, ``flights.csv`` (a row per flight and
detector), ``declarations/<flight>.csv``, ``flights.json`` (the import records) and, with
plots, ``plots/<flight>.png`` and ``plots/<failure type>.png`` (:mod:`fdd_harness.output.
alfa_report`).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError

from fdd_harness.alfa.calibration import load_calibration
from fdd_harness.alfa.errors import AlfaError
from fdd_harness.alfa.importer import (
    ImportedFlight,
    import_flight,
    import_folder,
    write_flights_json,
)
from fdd_harness.alfa.thresholds import (
    choose_thresholds,
    healthy_maxima,
    healthy_peaks,
    tail_thresholds,
)
from fdd_harness.config import ConfigError, StrictModel, format_errors, json_ready
from fdd_harness.detectors import registry
from fdd_harness.detectors.base import Record, run_detector
from fdd_harness.detectors.rls import RlsSettings
from fdd_harness.detectors.sequential import THRESHOLDS, SequentialSettings
from fdd_harness.estimation.identify import (
    DEFAULT_STRUCTURE,
    FitCache,
    healthy_mask,
)
from fdd_harness.estimation.onboard import OnboardModel, load_onboard_model
from fdd_harness.flight_log import log_from_table
from fdd_harness.output.record import atomic_write, check_out_dir, replace_dir
from fdd_harness.progress import Progress
from fdd_harness.scoring import (
    FaultScore,
    by_fault_type,
    confusion_column,
    detection_times,
    healthy_false_alarm_rate,
    icra_counts,
    score_run,
    split_false_alarms,
)
from fdd_harness.vocabulary import surfaces_of_modes

SUMMARY_FORMAT = "fdd-harness/alfa-benchmark/2"
SEQUENTIAL, RLS = "alfa_sequential", "icra2019_rls"
PRIMARY = SEQUENTIAL
BIG = 1e12

#: Failure types as the targets name them: (surface, kind) -> type.
FAILURE_TYPES = {
    ("rudder", "hard_over_left"): "rudder_hard_over",
    ("rudder", "hard_over_right"): "rudder_hard_over",
    ("rudder", "stuck_at_neutral"): "rudder_stuck",
    ("elevator", "stuck_at_neutral"): "elevator_stuck",
    ("left_aileron", "stuck_at_neutral"): "one_aileron_stuck",
    ("right_aileron", "stuck_at_neutral"): "one_aileron_stuck",
    ("both_ailerons", "stuck_at_neutral"): "both_ailerons_stuck",
    ("engine", "engine_off"): "engine_off",
}


def failure_type(fault: FaultScore) -> str:
    """A scored fault's type (:data:`FAILURE_TYPES`; else surface and kind)."""
    return FAILURE_TYPES.get((fault.surface, fault.kind), f"{fault.surface}_{fault.kind}")


#: Keipour, Mousaei, Scherer, ICRA 2019, Table I (22 flights; detection only).
PUBLISHED_RLS = {
    "source": "Keipour, Mousaei, Scherer, 'Automatic Real-time Anomaly Detection for "
              "Autonomous Aerial Vehicles', ICRA 2019, doi:10.1109/ICRA.2019.8794286",
    "flights": 22, "precision": 0.8823, "recall": 0.8823, "accuracy": 0.8636,
    "mean_detection_s": 2.02, "max_detection_s": 5.6,
    "by_failure": {"engine_off": {"n": 7, "mean_delay_s": 2.28, "max_delay_s": 3.37},
                   "rudder": {"n": 3, "mean_delay_s": 0.21, "max_delay_s": 0.25},
                   "elevator_stuck": {"n": 2, "mean_delay_s": 0.36, "max_delay_s": 0.36},
                   "aileron": {"n": 4, "mean_delay_s": 3.31, "max_delay_s": 5.6},
                   "rudder_and_aileron": {"n": 1, "mean_delay_s": 3.48, "max_delay_s": 3.48},
                   "no_failure": {"n": 5}},
    "note": "its flights are not all the flights here (22 of the 47 ALFA sequences); the per "
            "type figures are detection times, without isolation; quoted, not reproduced",
}


class BenchmarkSettings(StrictModel):
    """Settings of :func:`run_benchmark`."""

    detectors: list[str] = Field([SEQUENTIAL, RLS], min_length=1, max_length=8,
                                 description="detectors to run, by name (alfa_sequential, "
                                             "icra2019_rls)")
    clear_grace_s: float = Field(2.0, ge=0.0, le=60.0,
                                 description="a declaration up to this long after a failure's "
                                             "end is still supported")
    skip_initial_s: float = Field(0.0, ge=0.0, le=600.0,
                                  description="false alarms are not counted before this")
    threshold_rule: Literal["tail", "largest"] = Field(
        "tail", description="how each threshold comes from the other flights' healthy "
                            "statistics: tail (for design_false_alarms_per_hour, by peaks over "
                            "a threshold) or largest (their largest value times "
                            "threshold_margin); docs/alfa.md, 'Thresholds'")
    design_false_alarms_per_hour: float = Field(
        0.3, gt=0.0, le=1e3, description="tail rule: the healthy false-alarm rate a detector's "
                                          "thresholds are set for, shared by its statistics")
    tail_peaks: int = Field(20, ge=3, le=10000,
                            description="tail rule: how many of the largest pooled healthy "
                                        "peaks the tail is fitted to")
    threshold_margin: float = Field(1.1, ge=1.0, le=10.0,
                                    description="largest rule: a threshold is this times the "
                                                "largest healthy statistic of the other "
                                                "flights (tail rule: where too few peaks to "
                                                "fit a tail, the largest peak times this)")
    threshold_floor_nats: float = Field(5.0, gt=0.0, le=1e6,
                                        description="no sequential-test threshold below this")
    rls_threshold_floor: float = Field(9.0, gt=0.0, le=1e9,
                                       description="no RLS distance threshold below this")
    threshold_exceedances: int = Field(0, ge=0, le=100,
                                       description="largest rule: how many of the other "
                                                   "flights' healthy maxima may exceed a "
                                                   "threshold (0: the largest sets it)")
    nested: bool = Field(True, description="threshold statistics from models that saw neither "
                                           "the flight nor the scored one")
    sequential: SequentialSettings = Field(default_factory=SequentialSettings)
    rls: RlsSettings = Field(default_factory=RlsSettings)


class BenchmarkError(AlfaError):
    """A benchmark that cannot run (too few flights, an unknown detector, a bad model)."""


@dataclass(frozen=True)
class Flight:
    """One imported flight as the benchmark holds it: its import, its replay record, its
    named columns, its healthy-sample mask, its failures as the referee takes them."""

    imported: ImportedFlight
    record: Record
    columns: dict[str, np.ndarray]
    mask: np.ndarray
    faults: tuple

    @property
    def name(self) -> str:
        return self.imported.name


def prepare_flights(flights: Sequence[ImportedFlight]) -> list[Flight]:
    """Each imported flight's replay record (:func:`fdd_harness.experiments.replay.
    log_from_table` of its log), columns and healthy mask."""
    out = []
    for fl in flights:
        log = log_from_table(fl.log, fl.name)
        dt = round(float(fl.record["dt_s"]), 9)
        rec = log.record
        rec = Record(rec.t_s, rec.meas, rec.cmd, dt, rec.channels)
        cols = log.columns()
        onsets = [float(f["onset_s"]) for f in fl.record["failures"]]
        faults = tuple(SimpleNamespace(surface=f["surface"], kind=f["kind"],
                                       start_s=float(f["onset_s"]), end_s=float(f["end_s"]))
                       for f in fl.record["failures"])
        out.append(Flight(fl, rec, cols, healthy_mask(cols, onsets, dt), faults))
    return out


@dataclass(frozen=True)
class Healthy:
    """What a threshold rule reads of one flight's statistics: over its healthy normal-cruise
    samples, each statistic's largest value and excursion peaks, and their hours."""

    maxima: dict[str, float]
    peaks: dict[str, list[float]]
    hours: float

    @classmethod
    def of(cls, res, flight: Flight, keys: Sequence[str]) -> Healthy:
        return cls(healthy_maxima(res.signals, flight.mask, keys),
                   healthy_peaks(res.signals, flight.mask, keys),
                   float(flight.mask.sum()) * flight.record.dt_s / 3600.0)


def thresholds_from(others: Sequence[Healthy], cfg: BenchmarkSettings,
                    floor: float) -> dict[str, float]:
    """Each statistic's threshold by ``cfg.threshold_rule`` from the other flights."""
    if cfg.threshold_rule == "tail":
        return tail_thresholds([h.peaks for h in others], [h.hours for h in others],
                               cfg.design_false_alarms_per_hour, floor, cfg.tail_peaks,
                               cfg.threshold_margin)
    return choose_thresholds([h.maxima for h in others], cfg.threshold_margin, floor,
                             cfg.threshold_exceedances)


def _sequential_with(base: SequentialSettings, thresholds: Mapping[str, float]
                     ) -> SequentialSettings:
    return base.model_copy(update={THRESHOLDS[k]: float(v) for k, v in thresholds.items()})


def run_benchmark(data_root: str | Path | None, out_dir: str | Path | None = None,
                  settings: BenchmarkSettings | None = None, *, plots: bool = True,
                  flights: Sequence[ImportedFlight] | None = None,
                  onboard_model: OnboardModel | None = None,
                  calibration_path: str | Path | None = None,
                  progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Import every flight under ``data_root`` (or take ``flights``), run every detector
    leave one flight out (module docstring), score, and (with ``out_dir``, a folder already
    checked: :func:`fdd_harness.api.alfa_benchmark` stages it) write the outputs; returns
    the summary."""
    cfg = settings or BenchmarkSettings()
    known = registry.names()
    unknown = [d for d in cfg.detectors if d not in (SEQUENTIAL, RLS)]
    if unknown:
        raise BenchmarkError([f"detectors: {unknown}: the benchmark runs {[SEQUENTIAL, RLS]} "
                              f"(registered: {known})"])
    say = progress or (lambda _msg: None)
    imported = list(flights) if flights is not None else import_folder(
        data_root, calibration_path=calibration_path)
    if len(imported) < 3:
        raise BenchmarkError([f"{data_root}: {len(imported)} flight(s); leave one flight out "
                              "needs at least 3"])
    fl = prepare_flights(imported)
    names = [f.name for f in fl]
    by = {f.name: f for f in fl}
    dt = fl[0].record.dt_s
    if onboard_model is not None:
        step = onboard_model.sample_time_s
        if step is None or abs(step - dt) > 1e-9:
            raise BenchmarkError([f"{onboard_model.path}: a model of {step} s steps; the "
                                  f"flights' step is {dt:g} s (expected a per_axis_arx model "
                                  "of that step)"])
    cache = None
    if onboard_model is None:
        cache = FitCache({n: by[n].columns for n in names}, {n: by[n].mask for n in names},
                         DEFAULT_STRUCTURE, dt)

    def model_without(excluded: Sequence[str]) -> OnboardModel:
        if onboard_model is not None:
            return onboard_model
        data = cache.model(excluded, source="fdd_harness.alfa.benchmark (leave one flight "
                                             "out)")
        return OnboardModel.from_data(data, f"(identified without {', '.join(excluded)})")

    runs: dict[str, dict[str, dict[str, Any]]] = {d: {} for d in cfg.detectors}
    seq_det, rls_det = registry.get(SEQUENTIAL), registry.get(RLS)
    bar = Progress(len(cfg.detectors) * len(names), "run",
                   f"alfa benchmark ({len(names)} flights x {len(cfg.detectors)} detectors)")

    if SEQUENTIAL in cfg.detectors:
        keys = list(THRESHOLDS)
        big = _sequential_with(cfg.sequential, dict.fromkeys(keys, BIG))
        flat: dict[str, Healthy] = {}
        if not (cfg.nested and onboard_model is None):
            for g in names:
                m = model_without([g]) if onboard_model is None else onboard_model
                flat[g] = Healthy.of(run_detector(seq_det, big, by[g].record, m), by[g], keys)
        for f in names:
            say(f"{SEQUENTIAL}: {f}")
            others = []
            for g in names:
                if g == f:
                    continue
                if cfg.nested and onboard_model is None:
                    res = run_detector(seq_det, big, by[g].record, model_without([f, g]))
                    others.append(Healthy.of(res, by[g], keys))
                else:
                    others.append(flat[g])
            th = thresholds_from(others, cfg, cfg.threshold_floor_nats)
            model = model_without([f])
            res = run_detector(seq_det, _sequential_with(cfg.sequential, th), by[f].record,
                               model)
            runs[SEQUENTIAL][f] = {
                "result": res,
                "thresholds": {THRESHOLDS[k]: round(v, 4) for k, v in th.items()},
                "model": _model_note(model, f, onboard_model is None)}
            bar.update()

    if RLS in cfg.detectors:
        big = cfg.rls.model_copy(update={"threshold": BIG})
        none_model = OnboardModel.from_vector(np.zeros(0))  # it reads no model
        healthy = {g: Healthy.of(run_detector(rls_det, big, by[g].record, none_model), by[g],
                                 ["confirmed"]) for g in names}
        for f in names:
            say(f"{RLS}: {f}")
            th = thresholds_from([healthy[g] for g in names if g != f], cfg,
                                 cfg.rls_threshold_floor)["confirmed"]
            res = run_detector(rls_det, cfg.rls.model_copy(update={"threshold": th}),
                               by[f].record, none_model)
            runs[RLS][f] = {"result": res, "thresholds": {"threshold": round(th, 4)},
                            "model": {"kind": "none (online RLS: reads no onboard model)",
                                      "saw_this_flight": False}}
            bar.update()

    bar.close()
    summary = summarize(cfg, fl, runs, data_root, onboard_model)
    if out_dir is not None:
        write_outputs(Path(out_dir), summary, fl, runs, plots, calibration_path)
    return summary


def _model_note(model: OnboardModel, flight: str, identified: bool) -> dict[str, Any]:
    fitted_on = list(getattr(model.data, "fitted_on", []))
    if identified:
        return {"kind": f"identified on the other {len(fitted_on)} flights",
                "fitted_on": len(fitted_on), "saw_this_flight": flight in fitted_on}
    return {"kind": f"the model file {model.path}", "sha256": model.sha256,
            "fitted_on": len(fitted_on), "saw_this_flight": flight in fitted_on}


def score_flight(f: Flight, res, cfg: BenchmarkSettings) -> dict[str, Any]:
    """One flight's scores by the referee (:func:`fdd_harness.scoring.score_run`), with the
    ALFA view of each failure."""
    run = score_run(f.record.t_s, res.declared_modes, f.faults,
                    skip_initial_s=cfg.skip_initial_s, clear_grace_s=cfg.clear_grace_s,
                    surfaces=surfaces_of_modes(res.modes))
    written = run.as_dict()  # the aggregates read a run as it is written
    healthy, wrong = split_false_alarms(written, f.faults, cfg.clear_grace_s)
    failures = []
    for row in run.faults:
        failures.append({
            "surface": row.surface, "kind": row.kind, "type": failure_type(row),
            "onset_s": row.start_s, "end_s": row.end_s,
            "detected": bool(row.detected), "isolated": bool(row.isolated),
            "isolated_as": confusion_column(row),
            "delay_s": row.detection_delay_s, "delay_any_s": row.delay_s,
            "declared_at_onset": row.declared_at_onset})
    return {"flight": f.name, "sequence": f.imported.record["sequence"],
            "failures": failures, "false_alarms": run.healthy_false_alarm_count,
            "false_alarm_spans": healthy, "wrong_surface_declarations": wrong,
            "healthy_s": run.healthy_s, "declarations": written["declarations"],
            "_run": written}


#: The intervals (the referee's) a detector's summary carries beside its figures.
INTERVAL_KEYS = ("false_alarms_per_hour_ci95", "precision_ci95", "recall_ci95",
                 "accuracy_ci95")


def _detector_summary(scored: list[dict[str, Any]]) -> dict[str, Any]:
    runs = [s["_run"] for s in scored]
    fa = healthy_false_alarm_rate(runs)
    icra = icra_counts(runs)
    iso = icra_counts(runs, isolating=True)
    return {"by_failure": by_fault_type(runs, failure_type),
            "false_alarms_per_hour": fa["per_hour"], "false_alarms": fa["false_alarms"],
            "healthy_h": fa["healthy_h"],
            "precision": icra["precision"], "recall": icra["recall"],
            "accuracy": icra["accuracy"], "icra_counts": icra,
            "isolating": {"precision": iso["precision"], "recall": iso["recall"],
                          "accuracy": iso["accuracy"], "counts": iso,
                          **{k: iso[k] for k in INTERVAL_KEYS[1:]}},
            **detection_times(runs),
            "false_alarms_per_hour_ci95": fa["per_hour_ci95"],
            **{k: icra[k] for k in INTERVAL_KEYS[1:]}}


def summarize(cfg: BenchmarkSettings, fl: Sequence[Flight],
              runs: Mapping[str, Mapping[str, Mapping[str, Any]]], data_root,
              onboard_model: OnboardModel | None) -> dict[str, Any]:
    """The summary (``summary.json``; docs/alfa.md lists its fields)."""
    detectors = {}
    for d, per in runs.items():
        scored = []
        for f in fl:
            r = per[f.name]
            s = score_flight(f, r["result"], cfg)
            s["thresholds"] = r["thresholds"]
            s["model"] = r["model"]
            scored.append(s)
        detectors[d] = {**_detector_summary(scored), "flights": scored}
    primary = PRIMARY if PRIMARY in detectors else next(iter(detectors))
    p = detectors[primary]
    for d in detectors.values():
        for s in d["flights"]:
            s.pop("_run")
    model_desc = ({"kind": "identified leave one flight out (each flight's model fitted on "
                           "the other flights)", "structure": "per_axis_arx"}
                  if onboard_model is None else
                  {"kind": "given", **onboard_model.describe(),
                   "fitted_on": list(getattr(onboard_model.data, "fitted_on", []))})
    saw = [s["flight"] for s in p["flights"] if s["model"].get("saw_this_flight")]
    return {
        "format": SUMMARY_FORMAT,
        "data": None if data_root is None else str(data_root),
        "flights_scored": len(fl),
        "primary_detector": primary,
        "flights": p["flights"],
        "by_failure": p["by_failure"],
        "false_alarms_per_hour": p["false_alarms_per_hour"],
        "false_alarms": p["false_alarms"], "healthy_h": p["healthy_h"],
        "precision": p["precision"], "recall": p["recall"], "accuracy": p["accuracy"],
        "detectors": detectors,
        "onboard_model": model_desc,
        "flights_the_model_saw": saw,
        "published_rls": PUBLISHED_RLS,
        **{k: p[k] for k in INTERVAL_KEYS},
        "settings": cfg.model_dump(mode="json"),
        "protocol": ("leave one flight out: for each scored flight the onboard model is "
                     + ("identified on the other flights" if onboard_model is None
                        else f"the given file {onboard_model.path}"
                        + (f" (fitted on {len(saw)} of the scored flights: marked)"
                           if saw else " (fitted on none of the scored flights)"))
                     + "; " + threshold_protocol(cfg)
                     + (" (nested: from models that saw neither flight)"
                        if cfg.nested and onboard_model is None else "")
                     + "; scored by fdd_harness.scoring (score_run, icra_counts, "
                     "by_fault_type, healthy_false_alarm_rate)"),
    }


def threshold_protocol(cfg: BenchmarkSettings, flights: str = "the other flights") -> str:
    """How the thresholds were chosen, in words (from ``flights``)."""
    if cfg.threshold_rule == "tail":
        return (f"each detector's thresholds are set for {cfg.design_false_alarms_per_hour:g} "
                "false alarms per hour of normal cruise (shared by its statistics) by the "
                f"exponential tail of the {cfg.tail_peaks} largest excursion peaks its "
                f"statistics reach in the healthy normal-cruise samples of {flights} (peaks "
                "over a threshold)")
    nth = cfg.threshold_exceedances + 1
    return ("each threshold is the largest value its statistic reaches in the healthy "
            f"normal-cruise samples of {flights}, times {cfg.threshold_margin}"
            + (f" (the value of rank {nth} of the flights' largest)"
               if cfg.threshold_exceedances else ""))


CSV_FIELDS = ("detector", "flight", "failures", "types", "detected", "isolated_as", "isolated",
              "delay_s", "delay_any_s", "false_alarms", "wrong_surface_declarations",
              "healthy_s", "model_saw_flight")


def flights_csv(summary: Mapping[str, Any]) -> str:
    """A row per flight and detector (failures of a flight joined by ``;``)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for d, s in summary["detectors"].items():
        for f in s["flights"]:
            fs = f["failures"]

            def col(key: str, fs=fs) -> str:
                return ";".join("" if x[key] is None else str(x[key]) for x in fs)

            w.writerow([d, f["flight"], len(fs), col("type"), col("detected"),
                        col("isolated_as"), col("isolated"), col("delay_s"),
                        col("delay_any_s"), f["false_alarms"],
                        len(f["wrong_surface_declarations"]), f["healthy_s"],
                        bool(f["model"].get("saw_this_flight"))])
    return buf.getvalue()


DECLARATION_SIGNALS = {SEQUENTIAL: ("aileron_nats", "aileron_both_nats", "rudder_nats",
                                    "rudder_stuck_nats", "elevator_nats", "engine_nats",
                                    "aileron_effectiveness"),
                       RLS: ("distance2", "confirmed")}


def declarations_csv(f: Flight, runs: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """Per sample: ``t_s``, ``true_mode``, each detector's declared mode and main statistics."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = ["t_s", "true_mode"]
    for d in runs:
        cols.append(f"declared_mode_{d}")
        cols += [f"{d}.{k}" for k in DECLARATION_SIGNALS.get(d, ())]
    w.writerow(cols)
    t = f.record.t_s
    tm = f.imported.log["true_mode"].to_numpy()
    modes = {d: per[f.name]["result"].declared_modes for d, per in runs.items()}
    for k in range(len(t)):
        row: list[Any] = [repr(float(t[k])), tm[k]]
        for d, per in runs.items():
            res = per[f.name]["result"]
            row.append(modes[d][k])
            for s in DECLARATION_SIGNALS.get(d, ()):
                v = res.signals.get(s)
                row.append("" if v is None or not np.isfinite(v[k]) else f"{v[k]:.6g}")
        w.writerow(row)
    return buf.getvalue()


def write_outputs(out: Path, summary: Mapping[str, Any], fl: Sequence[Flight], runs,
                  plots: bool, calibration_path) -> None:
    """The benchmark's files into the folder ``out`` (module docstring)."""
    def text(path: Path, body: str) -> None:
        atomic_write(path, lambda p: p.write_text(body, encoding="utf-8"))

    out.mkdir(parents=True, exist_ok=True)
    text(out / "summary.json", json.dumps(json_ready(summary), indent=1, allow_nan=False)
         + "\n")
    text(out / "flights.csv", flights_csv(summary))
    for f in fl:
        text(out / "declarations" / f"{f.name}.csv", declarations_csv(f, runs))
    write_flights_json(out, [f.imported for f in fl], calibration_path)
    if plots:
        from fdd_harness.output import alfa_report  # matplotlib: only to draw

        primary = summary["primary_detector"]
        saw = {s["flight"]: bool(s["model"].get("saw_this_flight"))
               for s in summary["detectors"][primary]["flights"]}
        for f in fl:
            alfa_report.flight_figure(
                out / "plots" / f"{f.name}.png", f.imported,
                {d: per[f.name]["result"].declared_modes for d, per in runs.items()},
                model_saw_flight=saw[f.name])
        alfa_report.failure_type_figures(out / "plots", summary)


def reimported_log(data: str | None, record: Mapping[str, Any], rows: int,
                   calibration: str | None):
    """A benchmark flight's log (a table) imported again, with the benchmark's calibration
    file, from the summary's data folder, when that folder still holds the flight and it
    imports to the same rows; else None. A redraw of the figures draws the measured states
    from it (:func:`fdd_harness.output.alfa_report.alfa_plots`)."""
    if not data:
        return None
    folder = Path(data) / str(record.get("sequence", record["flight"]))
    if not folder.is_dir():
        return None
    try:
        cal = load_calibration(calibration if calibration and Path(calibration).is_file()
                               else None)
        log = import_flight(folder, cal).log
    except (AlfaError, OSError, ValueError):
        return None
    return log if len(log) == rows else None


def benchmark(alfa_dir: str | Path, out: str | Path | None = None, *,
              onboard_model: str | Path | None = None,
              settings: Mapping[str, Any] | None = None, plots: bool = True,
              progress=None, settings_source: str | None = None) -> dict[str, Any]:
    """The benchmark as the API and the command line run it (:func:`fdd_harness.api.
    alfa_benchmark`): ``settings`` validated (errors name ``settings_source``, the file they
    came from, where given), ``onboard_model`` a per-axis ARX model file or
    None (identified leave one flight out), ``out`` checked and replaced whole at the end
    (nothing half-written), or None for the summary alone."""
    try:
        cfg = BenchmarkSettings.model_validate(dict(settings or {}))
    except ValidationError as exc:
        raise ConfigError(format_errors(settings_source or "benchmark settings", exc,
                                        model=BenchmarkSettings)) from None
    model = per_axis_arx(onboard_model, "the ALFA detectors run on per_axis_arx")
    target = checked_out(out, "alfa_benchmark")
    if target is None:
        return run_benchmark(alfa_dir, None, cfg, plots=False, onboard_model=model,
                             progress=progress)
    with replace_dir(target, "alfa_benchmark") as stage:
        summary = run_benchmark(alfa_dir, stage, cfg, plots=plots, onboard_model=model,
                                progress=progress)
    return summary


def per_axis_arx(path: str | Path | None, expected: str):
    """The per_axis_arx onboard model a file holds (None without a file); ConfigError naming
    the file and its key, or its structure against ``expected``."""
    if path is None:
        return None
    model = load_onboard_model(path)
    if model.structure != "per_axis_arx":
        raise ConfigError([f"{path}: structure {model.structure}: {expected}"])
    return model


def checked_out(out: str | Path | None, kind: str) -> Path | None:
    """``out`` checked for an output of ``kind`` (None: no output; an
    :class:`~fdd_harness.output.record.OutputError` for a folder that cannot be used)."""
    return None if out is None else check_out_dir(out, kind)
