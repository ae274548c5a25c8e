"""Flights scored as the ALFA dataset's authors count them, by the one referee
(:mod:`fdd_harness.scoring`): detection and isolation with the rudder, the engine and a
detection-only ``unknown``, false alarms in healthy flight, healthy time, the ICRA 2019
per-flight counts (they reproduce the paper's 15/17 and 19/22), aggregates by fault type and
per healthy hour; on hand-built sequences with known answers."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from fdd_harness.scoring import (
    MISSED,
    STANDING,
    FaultScore,
    by_fault_type,
    confusion_column,
    detection_times,
    healthy_false_alarm_rate,
    icra_counts,
    score_run,
)
from fdd_harness.vocabulary import MODE_SURFACES

DT = 0.1


def fault(surface: str, kind: str, start_s: float, end_s: float) -> SimpleNamespace:
    return SimpleNamespace(surface=surface, kind=kind, start_s=start_s, end_s=end_s)


def modes_from(spans: list[tuple[float, float, str]], n: int) -> list[str]:
    """Modes per sample of a 0.1 s grid: ``mode`` over [a, b)."""
    t = np.arange(n) * DT
    m = np.full(n, "none", dtype=object)
    for a, b, mode in spans:
        m[(t >= a - 1e-9) & (t < b - 1e-9)] = mode
    return list(m)


def score(n, modes, faults, surfaces=MODE_SURFACES, grace=2.0):
    t = np.round(np.arange(n) * DT, 9)
    return score_run(t, modes, faults, skip_initial_s=0.0, clear_grace_s=grace,
                     surfaces=surfaces).as_dict()


def test_detection_delay_isolation_and_false_alarms_with_the_rudder():
    n = 600
    s = score(n, modes_from([(10.0, 11.0, "aileron"), (30.4, 31.0, "elevator"),
                             (31.0, 60.0, "rudder")], n),
              [fault("rudder", "hard_over_right", 30.0, 60.0)])
    (f,) = s["faults"]
    assert f["detected"] and f["detection_delay_s"] == pytest.approx(1.0)
    assert f["isolated_as"] == "elevator" and not f["isolated"]  # the first declaration
    assert f["delay_s"] == pytest.approx(0.4)
    assert confusion_column(FaultScore.from_dict(f)) == "elevator"
    # the aileron at 10 s began in healthy flight; the elevator names a wrong surface
    assert s["false_alarm_count"] == 2 and s["healthy_false_alarm_count"] == 1
    assert s["false_alarms"][0] == {"mode": "aileron", "start_s": 10.0, "end_s": 11.0}
    # healthy time: 0 .. 30 s (the window is [30, 62], the log ends at 59.9 s)
    assert s["healthy_s"] == pytest.approx(30.0)


def test_a_declaration_standing_at_onset_never_detects():
    n = 400
    faults = [fault("left_aileron", "stuck_at_neutral", 20.0, 40.0)]
    s = score(n, modes_from([(15.0, 40.0, "aileron")], n), faults)
    (f,) = s["faults"]
    assert not f["detected"] and f["declared_at_onset"] == "aileron"
    assert confusion_column(FaultScore.from_dict(f)) == STANDING
    assert s["healthy_false_alarm_count"] == 1  # 15 .. 20 s
    s = score(n, ["none"] * n, faults)
    assert confusion_column(FaultScore.from_dict(s["faults"][0])) == MISSED


def test_unknown_detects_but_does_not_isolate_and_outside_windows_is_a_false_alarm():
    n = 500
    s = score(n, modes_from([(5.0, 6.0, "unknown"), (22.0, 49.9, "unknown")], n),
              [fault("engine", "engine_off", 20.0, 49.9)], surfaces=("engine",))
    (f,) = s["faults"]
    assert f["detected"] and not f["isolated"]
    assert f["detection_delay_s"] == pytest.approx(2.0)
    assert s["healthy_false_alarm_count"] == 1


def test_a_both_ailerons_fault_belongs_to_the_aileron():
    n = 400
    s = score(n, modes_from([(21.0, 30.0, "aileron")], n),
              [fault("both_ailerons", "stuck_at_neutral", 20.0, 30.0)])
    assert s["faults"][0]["isolated"] and s["faults"][0]["detection_delay_s"] == 1.0


def test_declaration_outliving_the_grace_becomes_a_false_alarm_and_double_faults():
    n = 600
    fails = [fault("left_aileron", "stuck_at_neutral", 20.0, 30.0),
             fault("rudder", "stuck_at_neutral", 20.0, 30.0)]
    s = score(n, modes_from([(21.0, 40.0, "aileron+rudder")], n), fails)
    assert all(f["isolated"] and f["detection_delay_s"] == pytest.approx(1.0)
               for f in s["faults"])
    assert s["false_alarms"] == [{"mode": "aileron+rudder", "start_s": 32.0, "end_s": 40.0}]
    # its unsupported remainder begins after the windows and their grace: in healthy flight
    assert s["healthy_false_alarm_count"] == 1
    # naming only one of two faulty surfaces isolates that one (nothing non-faulty named)
    s = score(n, modes_from([(21.0, 30.0, "aileron")], n), fails)
    assert [f["isolated"] for f in s["faults"]] == [True, False]
    assert [f["detected"] for f in s["faults"]] == [True, False]


def _flight(failure: bool, detected: bool, false_alarm: bool) -> dict:
    n = 300
    fails = [fault("elevator", "stuck_at_neutral", 20.0, 29.9)] if failure else []
    spans = []
    if false_alarm:
        spans.append((5.0, 6.0, "elevator"))
    if failure and detected:
        spans.append((21.0, 29.9, "elevator"))
    return score(n, modes_from(spans, n), fails)


def test_icra_counts_reproduce_the_published_ratios():
    # 17 failure flights, 15 detected, 2 missed (one of them with a false alarm before its
    # onset); 5 without failures, one with a false alarm: precision = recall = 15/17 = 88.23 %,
    # accuracy 19/22 = 86.36 %, the published figures (Keipour et al., ICRA 2019).
    flights = ([_flight(True, True, False)] * 15 + [_flight(True, False, True)]
               + [_flight(True, False, False)] + [_flight(False, False, True)]
               + [_flight(False, False, False)] * 4)
    s = icra_counts(flights)
    assert (s["tp"], s["fn"], s["fp"], s["tn"]) == (15, 2, 2, 4)
    assert s["precision"] == pytest.approx(0.8823, abs=1e-4)
    assert s["recall"] == pytest.approx(0.8823, abs=1e-4)
    assert s["accuracy"] == pytest.approx(0.8636, abs=1e-4)
    iso = icra_counts([_flight(True, True, False), score(300, modes_from(
        [(21.0, 29.9, "aileron")], 300), [fault("elevator", "stuck_at_neutral", 20.0, 29.9)])],
        isolating=True)
    assert (iso["tp"], iso["fn"]) == (1, 1)  # the second declared the wrong surface first
    assert icra_counts([])["precision"] is None


def test_aggregates_by_fault_type_and_per_healthy_hour():
    flights = [_flight(True, True, False), _flight(True, False, False),
               _flight(False, False, True)]
    t = by_fault_type(flights)["elevator stuck_at_neutral"]
    assert (t["n"], t["detected"], t["isolated"], t["detected_any"]) == (2, 1, 1, 1)
    assert t["mean_delay_s"] == pytest.approx(1.0) and t["max_delay_s"] == pytest.approx(1.0)
    assert by_fault_type(flights, lambda f: f.surface)["elevator"]["n"] == 2
    fa = healthy_false_alarm_rate(flights)
    # healthy: 20 + 20 + 29.9 s
    assert fa["false_alarms"] == 1
    assert fa["healthy_h"] == pytest.approx(69.9 / 3600, abs=1e-6)
    assert fa["per_hour"] == pytest.approx(1 / (69.9 / 3600), rel=1e-5)
    assert detection_times(flights) == {"mean_detection_s": 1.0, "max_detection_s": 1.0}
