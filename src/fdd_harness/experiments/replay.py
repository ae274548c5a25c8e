"""Replay of recorded logs: the detectors over a flight log (its format and its checks:
:mod:`fdd_harness.flight_log`), scored when the truth is known: fault windows from a
``--scenario`` or the log's ``true_mode`` column."""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from fdd_harness import versions
from fdd_harness.detectors.base import (
    COMMAND_COLUMNS,
    COMMANDS,
    DetectorError,
    Record,
    needs,
    run_detector,
)
from fdd_harness.experiments.detector_entry import detector_entry, failed_entry
from fdd_harness.flight_log import AIR_COLUMNS, DT_TOLERANCE_S, Log, LogError, read_log
from fdd_harness.scoring import declaration_spans, score_run, true_modes
from fdd_harness.vocabulary import (
    MODE_SURFACES,
    mode_surfaces,
    surfaces_of_modes,
)


def _step_in_range(dt: float, where: str) -> None:
    from fdd_harness.experiments.scenario import REPLAY_DT_RANGE_S

    if not REPLAY_DT_RANGE_S[0] <= dt <= REPLAY_DT_RANGE_S[1]:
        raise LogError([f"{where}: column t_s: step {dt:g} s; a replay runs the detectors at "
                        f"{REPLAY_DT_RANGE_S[0]} to {REPLAY_DT_RANGE_S[1]} s (resample the "
                        "log)"])


def default_scenario(log: Log, where: str):
    """The scenario a replay without ``--scenario`` uses: the default detector (the robust
    preset) at the log's step, ``report`` defaults (the first 10 s not scored, or the first
    half of a shorter log)."""
    from fdd_harness.experiments.scenario import MAX_DURATION_S, validate_mapping

    dt = round(log.record.dt_s, 9)
    _step_in_range(dt, where)
    span = float(log.record.t_s[-1] - log.record.t_s[0])
    duration = min(max(1.0, span), MAX_DURATION_S)
    return validate_mapping({"name": "replay", "duration_s": duration, "dt_s": dt,
                             "report": {"skip_initial_s": min(10.0, duration / 2)}}, where,
                            replay=True)


def check_inputs(log: Log, plans, dt_s: float, where: str) -> None:
    """Every detector of ``plans`` can run on this log at ``dt_s``: its model's sample time
    (if it has one) is the step, and the log has every command and channel it needs; else
    one :class:`LogError` line per problem, naming the columns and the detectors."""
    errors = []
    missing_by: dict[str, list[str]] = {}
    for d in plans:
        step = d.model.sample_time_s
        if step is not None and abs(step - dt_s) > DT_TOLERANCE_S:
            errors.append(f"{where}: column t_s: step {dt_s:g} s; detector {d.name} "
                          f"({d.detector.name}) runs an onboard model of {step:g} s steps "
                          f"({d.model.path}); expected the same")
        try:
            cmds, chans = needs(d.settings, d.model)
        except ValueError as exc:  # InputsError: a detector asking for an output
            errors.extend(f"{where}: {e}" for e in getattr(exc, "errors", [str(exc)]))
            continue
        for c in cmds:
            col = COMMAND_COLUMNS[COMMANDS.index(c)]
            if col not in log.command_columns:
                shown = col if c == "throttle" else f"{col} (or {c}_cmd_deg)"
                missing_by.setdefault(shown, []).append(f"{d.name} ({d.detector.name})")
        for c in chans:
            if c in log.unusable:
                errors.append(f"{where}: column {c}, {log.unusable[c]}: detector {d.name} "
                              f"({d.detector.name}) reads it")
            elif c not in log.record.channels:
                missing_by.setdefault(c, []).append(f"{d.name} ({d.detector.name})")
    for col, users in missing_by.items():
        errors.append(f"{where}: missing column {col}: detector(s) {', '.join(users)} read it "
                      "(the log format: docs/replay.md)")
    if errors:
        raise LogError(errors)


def faults_from_true_mode(t_s: np.ndarray, true_mode: np.ndarray) -> list[SimpleNamespace]:
    """Fault windows from a ``true_mode`` column: per surface, each maximal run of samples
    whose true mode names it, ``[t_first, t_after_last)`` (the run's last sample ends a
    window still open)."""
    out = []
    for surf in MODE_SURFACES:
        on = np.array([surf in mode_surfaces(str(m)) for m in true_mode])
        k = 0
        n = len(on)
        while k < n:
            if not on[k]:
                k += 1
                continue
            j = k
            while j + 1 < n and on[j + 1]:
                j += 1
            end = t_s[j + 1] if j + 1 < n else t_s[-1]
            if end > t_s[k]:
                out.append(SimpleNamespace(surface=surf, kind="from true_mode",
                                           start_s=float(t_s[k]), end_s=float(end)))
            k = j + 1
    out.sort(key=lambda f: f.start_s)
    return out


def replay(log_path: str | Path | Log, scn=None, *,
           scenario_file: str | None = None,
           degraded: Mapping[str, Any] | None = None,
           where: str | None = None) -> tuple[dict, dict]:
    """Run the scenario's detectors (``scn``: a scenario, its ``fdd`` and ``compare``;
    None: :func:`default_scenario` of the log) over the log (a file, or a :class:`Log`
    already read); returns the summary and the declarations table (named columns). Scored
    against the scenario's faults when it has some, else against the log's ``true_mode``,
    else not scored (declarations only). ``degraded``: what was done to the log before
    (recorded in the summary: ``--degrade``); ``where``: the log's name in messages."""
    from fdd_harness.config import file_sha256
    from fdd_harness.experiments.plan import detector_plans

    t0 = time.perf_counter()
    log = log_path if isinstance(log_path, Log) else read_log(log_path)
    where = where or ("(log)" if isinstance(log_path, Log) else str(log_path))
    if scn is None:
        scn = default_scenario(log, where)
    rec = log.record
    # a scenario that does not give dt_s runs at the log's step
    dt_s = scn.dt_s if "dt_s" in scn.model_fields_set else round(rec.dt_s, 9)
    _step_in_range(dt_s, where)
    if abs(rec.dt_s - dt_s) > DT_TOLERANCE_S:
        raise LogError([f"{where}: column t_s: the log's step is {rec.dt_s:.6g} s, the "
                        f"detectors' (the scenario's dt_s) {dt_s:.6g} s; expected the "
                        "same (resample the log, or give a scenario with its dt_s)"])
    # times since the log's first sample: what the scenario's fault windows and
    # report.skip_initial_s mean (a log on GPS time scores as one starting at 0)
    t_log = rec.t_s
    offset = float(t_log[0])
    t_rel = t_log - offset if offset != 0.0 else t_log
    rec = Record(t_rel, rec.meas, rec.cmd, dt_s, rec.channels)
    dets = detector_plans(scn)
    check_inputs(log, dets, dt_s, where)
    if not log.has_air_data:
        users = [d.name for d in dets if d.settings.uses_air_data]
        if users:
            raise LogError([f"{where}: missing column(s) {', '.join(AIR_COLUMNS)}: "
                            f"detector(s) {', '.join(users)} use the air data (the robust "
                            "preset: air-relative aerodynamics, adaptive process noise, the "
                            "gate's widening); add them, or replay with fdd: {preset: paper}"])
    if scn.faults:
        faults, truth = list(scn.faults), "scenario"
    elif log.true_mode is not None:
        faults, truth = faults_from_true_mode(rec.t_s, log.true_mode), "true_mode"
    else:
        faults, truth = None, None
    table: dict[str, np.ndarray] = {"t_s": t_log, "t_since_start_s": rec.t_s}
    detectors = {}
    primary = None
    for d in dets:
        name = d.name
        key = "declared_mode" if primary is None else f"declared_mode_{name}"
        try:
            res = run_detector(d.detector, d.settings, rec, d.model)
        except DetectorError as exc:  # a plug-in that could not start: it failed, not the log
            table[key] = np.full(rec.n, "none", dtype=object)
            detectors[name] = failed_entry(d, str(exc))
            primary = primary or name
            continue
        table[key] = res.declared_modes
        if faults is not None:
            detectors[name] = detector_entry(
                res, d, rec.t_s, score_run(rec.t_s, res.declared_modes, faults,
                                           skip_initial_s=scn.report.skip_initial_s,
                                           clear_grace_s=scn.report.clear_grace_s,
                                           surfaces=surfaces_of_modes(res.modes)))
        else:  # no truth: the declarations alone
            detectors[name] = detector_entry(
                res, d, rec.t_s, None,
                declarations=[s.as_dict() for s in declaration_spans(rec.t_s, res.declared_modes)
                              if s.mode != "none"])
        primary = primary or name
    if log.true_mode is not None:
        table["true_mode"] = log.true_mode
    elif faults:
        table["true_mode"] = true_modes(rec.t_s, faults)
    head = detectors[primary]
    notes = []
    if faults and all(f.start_s > rec.t_s[-1] for f in faults):
        notes.append(f"every fault window begins after the log ends ({rec.t_s[-1]:g} s from "
                     "its first sample): nothing to detect")
    if truth == "true_mode" and scenario_file:
        notes.append("the scenario has no faults: scored against the log's true_mode")
    summary: dict[str, Any] = {
        "kind": "replay", "log_file": where,
        "log_sha256": None if isinstance(log_path, Log) else file_sha256(log_path),
        "rows": log.rows, "dt_s": dt_s, "t_offset_s": offset,
        "t_end_s": float(rec.t_s[-1]), "air_data": log.has_air_data,
        "scenario": scn.name, "scenario_file": scenario_file,
        "scenario_sha256": file_sha256(scenario_file) if scenario_file else None,
        "preset": getattr(scn.fdd, "preset", None), "scored_against": truth, "notes": notes,
        "versions": versions(),
        "status": head["status"],
    }
    if degraded is not None:
        summary["degraded"] = dict(degraded)
    for k in ("faults", "overlaps", "false_alarms", "false_alarm_count", "false_alarm_time_s",
              "flown_s", "agreement", "declarations"):
        if k in head:
            summary[k] = head[k]
    summary["detectors"] = detectors
    summary["config"] = scn.effective()
    summary["wall_s"] = round(time.perf_counter() - t0, 3)
    return summary, table
