"""Scoring rules on hand-made declaration sequences."""

import numpy as np

from fdd_harness.faults import Fault
from fdd_harness.metrics import declaration_intervals, false_alarms, score_fault

T = np.round(np.arange(0, 100.001, 0.5), 3)


def declared(*spans):
    d = np.zeros(len(T), dtype=int)
    for mode, a, b in spans:
        d[(T >= a) & (T <= b)] = mode
    return d


AIL = Fault("aileron", "floating", 30.0, 40.0, amplitude_rad=0.1)


def test_intervals():
    iv = declaration_intervals(T, declared((1, 30.5, 35), (2, 50, 51)))
    assert [(i.mode, i.start_s, i.end_s) for i in iv] == [("aileron", 30.5, 35.0),
                                                        ("elevator", 50.0, 51.0)]


def test_detection_and_delay():
    row = score_fault(AIL, T, declared((1, 30.5, 45)), None, None)
    assert row["detected"] and row["isolated_as"] == "aileron"
    assert row["delay_s"] == 0.5 and row["declared_at_onset"] == "none"


def test_detection_within_the_2_s_grace_only():
    assert score_fault(AIL, T, declared((1, 41.5, 45)), None, None)["detected"]
    row = score_fault(AIL, T, declared((1, 42.5, 45)), None, None)
    assert not row["detected"] and row["delay_s"] is None and row["isolated_as"] is None


def test_other_surface_in_the_window_misisolates():
    row = score_fault(AIL, T, declared((2, 31, 32), (1, 33, 40)), None, None)
    assert row["isolated_as"] == "elevator" and row["delay_s"] == 3.0  # own surface's time
    row = score_fault(AIL, T, declared((1, 30.5, 40), (2, 41, 41.5)), None, None)
    assert row["isolated_as"] == "elevator" and row["delay_s"] == 0.5
    row = score_fault(AIL, T, declared((2, 31, 32)), None, None)
    assert row["isolated_as"] == "elevator" and row["delay_s"] == 1.0


def test_a_declaration_standing_at_onset_is_no_detection():
    row = score_fault(AIL, T, declared((1, 20, 50)), None, None)
    assert not row["detected"] and row["declared_at_onset"] == "aileron"


def test_estimate_rms_and_capacity():
    est = np.full(len(T), 0.1)
    truth = np.zeros(len(T))
    row = score_fault(AIL, T, declared(), est, truth)
    assert abs(row["estimate_rms_deg"] - np.degrees(0.1)) < 1e-4
    assert row["capacity_db"] == 0.0  # RMS equals the largest estimate


def test_false_alarms_rules():
    d = declared((1, 5, 8), (1, 12, 14), (2, 35, 36), (1, 41, 41.5), (1, 43, 44))
    fa = false_alarms(declaration_intervals(T, d), [AIL], skip_initial_s=10.0)
    # 5-8 s is skipped; 12-14 s counts; elevator during an aileron window counts;
    # 41 s is inside the 2 s grace; 43 s is past it
    assert [(a["surface"], a["start_s"]) for a in fa] == [("aileron", 12.0), ("elevator", 35.0),
                                                        ("aileron", 43.0)]


def test_json_outputs_stay_valid_with_non_finite_numbers(tmp_path):
    import json

    from fdd_harness.record import write_json

    write_json(tmp_path / "s.json", {"a": float("nan"), "b": [1.0, float("inf")], "c": 2})
    assert json.loads((tmp_path / "s.json").read_text()) == {"a": None, "b": [1.0, None],
                                                             "c": 2}
    assert not list(tmp_path.glob(".*.tmp"))
