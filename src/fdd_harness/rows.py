"""A sweep's (or search's) run as data: the nested *record* of one run, kept whole in
``runs.jsonl`` (what every statistic is computed from), and its one flattening into a row of
``runs.csv`` (the table for people and spreadsheets; never read back).

A record: ``run``, ``seed``, ``preset``, ``values`` (the varied values), ``status`` (``ok``;
``lost``: the aircraft left its envelope, scored for what it flew; ``failed``: not flown or
not estimated), ``reason_kind`` (which part failed: ``plant``, ``estimator``, ``detector``,
``exception``, ``worker``) and ``reason``, ``config_sha256``, ``flight`` (the flight outcome),
``primary`` (the primary detector's name) and ``detectors`` (per detector its method, status,
cost and the scoring contract's per-run fields, as in a run's ``summary.json``), ``wall_s``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from fdd_harness.config import json_ready
from fdd_harness.errors import InputError
from fdd_harness.scoring import SCORED, fault_scores, overlap_scores

#: Per-fault columns ``f{j}_{field}`` of runs.csv: the scoring contract's per-fault fields
#: (the first declaration flattened to its mode and start).
#: a search's trial records (one JSON line each) and the streams they belong to: the
#: optimiser's trials and the random baseline's (experiments/search.py writes them)
TRIALS_JSONL = "trials.jsonl"
STREAMS = ("search", "random")

FAULT_FIELDS = ("surface", "kind", "start_s", "end_s", "detectable", "reached",
                "first_declaration_mode", "first_declaration_s", "isolated_as", "delay_s",
                "misisolated", "overisolated", "detected", "detection_delay_s",
                "declared_at_onset", "time_to_clear_s", "coverage", "estimate_rms_deg",
                "capacity_db")
#: Per-run score columns, from :func:`fdd_harness.scoring.score_run`.
RUN_FIELDS = ("flown_s", "false_alarm_count", "false_alarm_time_s", "supported_time_s",
              "undeclared_time_s", "agreement")
#: Per-overlap columns ``o{j}_{field}``: windows in which both surfaces are faulty.
OVERLAP_FIELDS = ("start_s", "end_s", "reached", "isolated", "delay_s", "declared_at_onset",
                  "coverage")
#: Per-run flight outcome columns ``flight_{field}`` (:func:`fdd_harness.scoring.flight_outcome`).
FLIGHT_FIELDS = ("lost", "reconfigured_as", "reconfigured_at_s", "altitude_lost_m",
                 "peak_bank_deg", "peak_pitch_deg", "time_to_stable_s")
#: Per-detector columns besides the scores.
DETECTOR_FIELDS = ("method", "detector_status", "us_per_step")
#: What a detector's entry keeps of a run summary's ``detectors.<name>``.
DETECTOR_KEEP = ("method", "origin", "status", "reason", "us_per_step", "faults", "overlaps",
                 "false_alarms", "false_alarm_count", "false_alarm_time_s", *RUN_FIELDS[3:],
                 "flown_s")


def head(run: dict) -> dict[str, Any]:
    """A record before the run: its index, seed, preset and varied values."""
    return {"run": run["run"], "seed": run["seed"], "preset": run["preset"],
            "values": dict(run["values"])}


def failed_record(run: dict, kind: str, reason: str, wall_s: float | None = None) -> dict:
    """The record of a run that produced no summary."""
    return {**head(run), "status": "failed", "reason_kind": kind, "reason": reason,
            "wall_s": wall_s}


def record(run: dict, summary: dict, primary: str, wall_s: float) -> dict:
    """A run's record from its ``summary.json`` data."""
    dets = {}
    for name, d in (summary.get("detectors") or {}).items():
        dets[name] = {k: d.get(k) for k in DETECTOR_KEEP if k in d}
    return {**head(run), "status": summary["status"],
            "reason_kind": summary.get("reason_kind"), "reason": summary.get("reason", ""),
            "config_sha256": summary.get("config_sha256"),
            "flight": summary.get("flight"), "primary": primary, "detectors": dets,
            "wall_s": wall_s}


def detector_names(records: Iterable[dict]) -> list[str]:
    """The compared detectors' names over the records (primary excluded), in order of first
    appearance."""
    names: list[str] = []
    for r in records:
        for n in (r.get("detectors") or {}):
            if n != r.get("primary") and n not in names:
                names.append(n)
    return names


def columns(value_keys: Iterable[str], n_faults: int, n_overlaps: int,
            compared: Iterable[str]) -> list[str]:
    """runs.csv's columns: the run, then the primary detector's scores unprefixed, then each
    compared detector's as ``<name>.<column>``."""
    cols = ["run", "seed", "preset", *value_keys, "status", "reason", "reason_kind",
            "config_sha256", *(f"flight_{k}" for k in FLIGHT_FIELDS)]
    for prefix in ["", *(f"{n}." for n in compared)]:
        cols += [f"{prefix}{k}" for k in DETECTOR_FIELDS]
        for j in range(n_faults):
            cols += [f"{prefix}f{j}_{k}" for k in FAULT_FIELDS]
        for j in range(n_overlaps):
            cols += [f"{prefix}o{j}_{k}" for k in OVERLAP_FIELDS]
        cols += [f"{prefix}{k}" for k in (*RUN_FIELDS, "first_false_alarm",
                                          "first_false_alarm_s")]
    return cols + ["wall_s"]


def flatten(rec: dict) -> dict[str, Any]:
    """A record as one runs.csv row (the columns of :func:`columns`)."""
    row: dict[str, Any] = {"run": rec["run"], "seed": rec["seed"], "preset": rec["preset"],
                           **rec.get("values", {}), "status": rec["status"],
                           "reason": rec.get("reason") or "",
                           "reason_kind": rec.get("reason_kind") or "",
                           "config_sha256": rec.get("config_sha256"),
                           "wall_s": rec.get("wall_s")}
    for k in FLIGHT_FIELDS:
        row[f"flight_{k}"] = (rec.get("flight") or {}).get(k)
    primary = rec.get("primary")
    for name, det in (rec.get("detectors") or {}).items():
        prefix = "" if name == primary else f"{name}."
        row[f"{prefix}method"] = det.get("method")
        row[f"{prefix}detector_status"] = det.get("status")
        row[f"{prefix}us_per_step"] = det.get("us_per_step")
        for j, f in enumerate(fault_scores(det)):
            first = f.first_declaration or {}
            flat = {"first_declaration_mode": first.get("mode"),
                    "first_declaration_s": first.get("start_s")}
            for k in FAULT_FIELDS:
                row[f"{prefix}f{j}_{k}"] = flat[k] if k in flat else getattr(f, k)
        for j, o in enumerate(overlap_scores(det)):
            for k in OVERLAP_FIELDS:
                row[f"{prefix}o{j}_{k}"] = getattr(o, k)
        for k in RUN_FIELDS:
            row[f"{prefix}{k}"] = det.get(k)
        fa = det.get("false_alarms") or []
        row[f"{prefix}first_false_alarm"] = fa[0]["mode"] if fa else ""
        row[f"{prefix}first_false_alarm_s"] = fa[0]["start_s"] if fa else None
    return row


def iter_records(path: str | Path) -> Iterator[dict]:
    """Each record of a jsonl file of records, in file order (a line cut short by a crash is
    not a record); nothing when there is no file."""
    p = Path(path)
    if not p.is_file():
        return
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            r = json.loads(line)
        except ValueError:
            continue
        if isinstance(r, dict):
            yield r


def read_records(path: str | Path) -> list[dict]:
    """The records of a ``runs.jsonl`` (a line cut short by a crash is not a record), one
    per run, in run order, each one's scores checked (:func:`check_record`: an
    :class:`~fdd_harness.errors.InputError` naming the file, the run, the detector and the
    field of a record edited or written by something else)."""
    out = {r["run"]: r for r in iter_records(path) if isinstance(r.get("run"), int)}
    for k, rec in out.items():
        try:
            check_record(rec, f"{path}: run {k}")
        except ValueError as exc:
            raise InputError([str(exc)], file=str(path)) from None
    return [out[k] for k in sorted(out)]


def check_record(rec: dict, where: str) -> None:
    """A record's detector entries and their scores read back as the referee wrote them
    (:class:`fdd_harness.scoring.FaultScore` and ``OverlapScore``): a ValueError naming
    ``where``, the detector and the field otherwise."""
    dets = rec.get("detectors")
    if dets is None:
        return
    if not isinstance(dets, dict):
        raise ValueError(f"{where}: detectors: {type(dets).__name__}; expected a mapping of "
                         "detector entries")
    for name, det in dets.items():
        at = f"{where}, detector {name}"
        if not isinstance(det, dict):
            raise ValueError(f"{at}: {type(det).__name__}; expected a mapping (its entry)")
        fault_scores(det, at)
        overlap_scores(det, at)


def dumps(rec: dict) -> str:
    """One record as one line of ``runs.jsonl``."""
    return json.dumps(json_ready(rec), allow_nan=False, separators=(",", ":"))


def read_trials(path: Path) -> dict[tuple[str, int], dict]:
    """A search's trial records by (stream, trial), cut lines skipped (the file is not
    touched)."""
    return {(r["sampler"], r["run"]): r for r in iter_records(path)
            if r.get("sampler") in STREAMS and isinstance(r.get("run"), int)}


#: A compared detector keeps its scores when the flight flew and only the primary failed.
PRIMARY_FAILURES = ("estimator", "detector")


def scored_runs(records: list[dict], detector: str | None = None) -> list[dict[str, Any]]:
    """The records as the scored runs :func:`score_sweep` takes, for the primary detector
    (``detector`` None) or a compared one (its name). A run counts as failed when the
    flight or that detector failed."""
    out = []
    for rec in records:
        name = rec.get("primary") if detector is None else detector
        det = (rec.get("detectors") or {}).get(name) or {}
        r: dict[str, Any] = {"run": rec["run"], "seed": rec["seed"], "status": rec["status"],
                             "reason": rec.get("reason") or "",
                             "reason_kind": rec.get("reason_kind"), **rec.get("values", {})}
        r.update({k: v for k, v in det.items() if k not in ("status", "reason")})
        r["detector_status"] = det.get("status")
        if r["status"] in SCORED and det.get("status") not in (None, "ok"):
            r["status"] = "failed"
            r["reason"] = f"detector {detector or name or 'primary'} failed"
        elif (detector is not None and rec.get("status") == "failed"
              and rec.get("reason_kind") in PRIMARY_FAILURES and det.get("status") == "ok"):
            r["status"], r["reason"] = "ok", ""  # the primary failed, not the flight
        faults = []
        for f, typed in zip(det.get("faults") or [], fault_scores(det), strict=True):
            f = dict(f)  # as written, the first declaration cut to what is scored
            first = typed.first_declaration
            f["first_declaration"] = None if not first else {"mode": first["mode"],
                                                             "start_s": first["start_s"]}
            if typed.declared_at_onset is None:
                f["declared_at_onset"] = "none"
            faults.append(f)
        r["faults"] = faults
        r["overlaps"] = [dict(o) for o in det.get("overlaps") or []]
        r["flight"] = rec.get("flight")
        out.append(r)
    return out
