"""The scoring contract on hand-made declared-mode sequences, with exact expected numbers,
and its invariants as property tests."""

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fdd_harness.scoring import (
    MISSED,
    STANDING,
    FaultScore,
    RunScore,
    declaration_spans,
    overlap_windows,
    score_run,
    score_sweep,
    true_modes,
)
from fdd_harness.vocabulary import mode_name, mode_surfaces
from helpers import fault

DT = 0.5
T = np.round(np.arange(0, 100.0 + DT / 2, DT), 6)  # 0 .. 100 s


def declared(*spans, t=T):
    """Modes per sample: each (mode, a, b) sets the samples with a <= t < b."""
    d = np.array(["none"] * len(t), dtype=object)
    for mode, a, b in spans:
        d[(t >= a) & (t < b)] = mode
    return d


def run(d, faults, t=T, skip=10.0, grace=2.0):
    return score_run(t, d, faults, skip_initial_s=skip, clear_grace_s=grace).as_dict()


AIL = fault("aileron", "lock_in_place", 30.0, 40.0, position_rad=0.05)
ELEV = fault("elevator", "floating", 60.0, 70.0, amplitude_rad=0.1)
RUDDER = fault("rudder", "lock_in_place", 30.0, 40.0, position_rad=0.05)


def spans_of(items):
    return [(a["mode"], a["start_s"], a["end_s"]) for a in items]


def test_mode_names():
    assert mode_name([]) == "none" and mode_name(["elevator", "aileron"]) == "aileron+elevator"
    assert mode_surfaces("aileron+elevator") == {"aileron", "elevator"}
    assert mode_surfaces("none") == frozenset() == mode_surfaces("unknown")
    assert mode_surfaces("aileron+rudder+engine") == {"aileron", "rudder", "engine"}
    assert mode_name(["engine", "rudder"]) == "rudder+engine"
    for bad in ("flaps", "aileron+aileron", "aileron+", "rudder+aileron"):  # order matters
        with pytest.raises(ValueError):
            mode_surfaces(bad)
    with pytest.raises(ValueError, match="mode 'flap'"):
        run(declared(("flap", 30, 31)), [AIL])


def test_spans_are_half_open_and_a_mode_change_starts_a_new_one():
    sp = declaration_spans(T, declared(("aileron", 30.5, 35), ("elevator", 35, 36)))
    assert [(s.mode, s.start_s, s.end_s) for s in sp] == [("aileron", 30.5, 35.0),
                                                         ("elevator", 35.0, 36.0)]
    # still standing at the end: ends at the last sample time
    sp = declaration_spans(T, declared(("aileron", 90, 200)))
    assert [(s.start_s, s.end_s) for s in sp] == [(90.0, 100.0)]


def test_clean_detection():
    s = run(declared(("aileron", 30.5, 40.5)), [AIL])
    f = s["faults"][0]
    assert f["reached"] and f["detectable"]
    assert f["first_declaration"] == {"mode": "aileron", "start_s": 30.5, "end_s": 40.5}
    assert (f["isolated_as"], f["delay_s"], f["misisolated"]) == ("aileron", 0.5, False)
    assert (f["detected"], f["detection_delay_s"]) == (True, 0.5)
    assert f["declared_at_onset"] == "none"
    assert f["time_to_clear_s"] == 0.5 and f["coverage"] == 0.95
    assert s["false_alarms"] == [] and s["false_alarm_time_s"] == 0.0
    assert s["flown_s"] == 90.0 and s["supported_time_s"] == 10.0
    assert s["undeclared_time_s"] == 80.0
    # true mode: aileron on [30, 40) = 20 samples of the 181 after 10 s; declared on
    # [30.5, 40.5): 19 of them agree, and [40, 40.5) disagrees once
    assert s["agreement"] == round(1 - 2 / 181, 6)


def test_standing_before_onset_is_a_false_alarm_up_to_onset_and_no_detection():
    s = run(declared(("aileron", 20, 60)), [AIL])
    f = s["faults"][0]
    assert f["declared_at_onset"] == "aileron"
    assert not f["detected"] and f["first_declaration"] is None
    assert f["isolated_as"] is None and f["delay_s"] is None and not f["misisolated"]
    assert f["coverage"] == 1.0 and f["time_to_clear_s"] == 20.0
    # before onset, then again once the 2 s grace after the end has passed
    assert spans_of(s["false_alarms"]) == [("aileron", 20.0, 30.0), ("aileron", 42.0, 60.0)]
    assert s["false_alarm_count"] == 2 and s["false_alarm_time_s"] == 28.0


def test_latched_past_the_grace():
    s = run(declared(("aileron", 30.5, 50)), [AIL])
    f = s["faults"][0]
    assert f["detected"] and f["delay_s"] == 0.5 and f["time_to_clear_s"] == 10.0
    assert spans_of(s["false_alarms"]) == [("aileron", 42.0, 50.0)]
    assert s["false_alarm_time_s"] == 8.0
    assert s["supported_time_s"] == 11.5  # [30.5, 42)


def test_grace_window_edges():
    # a declaration beginning exactly at end + grace still begins inside the window
    f = run(declared(("aileron", 42, 43)), [AIL])["faults"][0]
    assert f["detected"] and f["delay_s"] == 12.0
    f = run(declared(("aileron", 42.5, 43)), [AIL])["faults"][0]
    assert not f["detected"] and f["first_declaration"] is None
    # but support ends at end + grace (half-open): [42, 43) is a false alarm
    s = run(declared(("aileron", 42, 43)), [AIL])
    assert spans_of(s["false_alarms"]) == [("aileron", 42.0, 43.0)]
    # with no grace, a latched declaration is false from end_s on
    s = run(declared(("aileron", 31, 41)), [AIL], grace=0.0)
    assert spans_of(s["false_alarms"]) == [("aileron", 40.0, 41.0)]


def test_split_declaration():
    s = run(declared(("aileron", 31, 33), ("aileron", 34, 38)), [AIL])
    f = s["faults"][0]
    assert f["delay_s"] == 1.0 and f["first_declaration"]["end_s"] == 33.0
    assert f["coverage"] == 0.6 and f["time_to_clear_s"] == 0.0
    assert len(s["declarations"]) == 2 and s["false_alarms"] == []


def test_wrong_declaration_then_the_right_one():
    s = run(declared(("elevator", 31, 32), ("aileron", 33, 41)), [AIL])
    f = s["faults"][0]
    # isolated_as and delay_s come from the same (first) declaration
    assert (f["isolated_as"], f["delay_s"], f["misisolated"]) == ("elevator", 1.0, True)
    assert (f["detected"], f["detection_delay_s"]) == (True, 3.0)
    assert f["time_to_clear_s"] == 1.0 and f["coverage"] == 0.7
    assert spans_of(s["false_alarms"]) == [("elevator", 31.0, 32.0)]


def test_direct_mode_change_splits_false_alarms():
    s = run(declared(("aileron", 12, 14), ("elevator", 14, 15)), [])
    assert spans_of(s["false_alarms"]) == [("aileron", 12.0, 14.0), ("elevator", 14.0, 15.0)]


def test_rudder_fault_is_not_detectable_and_its_declaration_is_a_false_alarm():
    s = run(declared(("aileron", 31, 35)), [RUDDER])
    f = s["faults"][0]
    assert f["detectable"] is False and f["detected"] is False
    assert f["isolated_as"] is None and f["delay_s"] is None and f["misisolated"] is None
    assert f["first_declaration"] == {"mode": "aileron", "start_s": 31.0, "end_s": 35.0}
    assert spans_of(s["false_alarms"]) == [("aileron", 31.0, 35.0)]
    # the true mode during a rudder fault is none
    assert set(true_modes(T, [RUDDER])) == {"none"}


def test_run_ended_before_onset():
    t = T[T <= 25.0]
    s = run(declared(("aileron", 20, 22), t=t), [AIL], t=t)
    assert s["faults"] == [{"surface": "aileron", "kind": "lock_in_place", "start_s": 30.0,
                            "end_s": 40.0, "detectable": True, "reached": False,
                            "ended_in_run": False}]
    assert s["flown_s"] == 15.0 and spans_of(s["false_alarms"]) == [("aileron", 20.0, 22.0)]


def test_run_ended_inside_the_fault():
    t = T[T <= 35.0]
    f = run(declared(("aileron", 31, 40), t=t), [AIL], t=t)["faults"][0]
    assert f["reached"] and f["detected"] and f["time_to_clear_s"] is None
    assert f["coverage"] == 0.8  # 4 s of the 5 s flown in the window


def test_skip_initial_clips_false_alarms():
    s = run(declared(("elevator", 5, 12)), [])
    assert spans_of(s["false_alarms"]) == [("elevator", 10.0, 12.0)]
    assert run(declared(("elevator", 5, 9)), [])["false_alarms"] == []


def test_dual_mode_needs_both_surfaces():
    both = fault("elevator", "lock_in_place", 35.0, 45.0, position_rad=0.0)
    d = declared(("aileron+elevator", 36, 50))
    s = run(d, [AIL, both])
    # supported while each surface is active or within 2 s of its end: [36, 42)
    assert spans_of(s["false_alarms"]) == [("aileron+elevator", 42.0, 50.0)]
    f_ail, f_elev = s["faults"]
    assert f_ail["detected"] and not f_ail["misisolated"] and f_ail["delay_s"] == 6.0
    assert f_elev["detected"] and f_elev["detection_delay_s"] == 1.0
    tm = true_modes(T, [AIL, both])
    assert tm[T == 32.0][0] == "aileron" and tm[T == 36.0][0] == "aileron+elevator"
    assert tm[T == 40.0][0] == "elevator" and tm[T == 45.0][0] == "none"


def test_fault_started_before_skip_still_scored():
    early = fault("aileron", "lock_in_place", 2.0, 8.0, position_rad=0.05)
    f = run(declared(("aileron", 2.5, 8)), [early])["faults"][0]
    assert f["detected"] and f["delay_s"] == 0.5


def test_bad_arguments():
    with pytest.raises(ValueError, match="one per sample"):
        score_run(T, ["none"] * 3, [], skip_initial_s=0)
    with pytest.raises(ValueError, match="increasing"):
        score_run(T[::-1], declared(), [], skip_initial_s=0)
    with pytest.raises(ValueError, match="expected >= 0"):
        score_run(T, declared(), [], skip_initial_s=-1)


MODES4 = ("none", "aileron", "elevator", "aileron+elevator")


@st.composite
def scenario(draw):
    n = draw(st.integers(2, 300))
    dt = draw(st.sampled_from([0.01, 0.1, 0.5]))
    t = np.arange(n) * dt
    d = np.array(draw(st.lists(st.sampled_from(MODES4), min_size=n, max_size=n)),
                 dtype=object)
    span = n * dt
    faults = []
    for _ in range(draw(st.integers(0, 3))):
        a = draw(st.floats(0, span))
        b = a + draw(st.floats(dt / 10, span))
        surf = draw(st.sampled_from(["aileron", "right_aileron", "elevator", "rudder"]))
        faults.append(fault(surf, "lock_in_place", a, b, position_rad=0.0))
    skip = draw(st.floats(0, span))
    grace = draw(st.sampled_from([0.0, 0.3, 2.0]))
    return t, d, faults, skip, grace


@settings(max_examples=300, deadline=None)
@given(scenario())
def test_false_alarm_supported_and_undeclared_time_add_up_to_the_flown_time(case):
    t, d, faults, skip, grace = case
    s = score_run(t, d, faults, skip_initial_s=skip, clear_grace_s=grace).as_dict()
    total = s["false_alarm_time_s"] + s["supported_time_s"] + s["undeclared_time_s"]
    assert math.isclose(total, s["flown_s"], abs_tol=1e-5)
    # false alarms are disjoint, ordered, after the skip, and each one mode
    prev = -math.inf
    for a in s["false_alarms"]:
        # outputs carry 6 decimals
        assert a["start_s"] >= max(prev, skip - 1e-6) and a["end_s"] >= a["start_s"]
        assert a["mode"] != "none"
        prev = a["end_s"]
    for f in s["faults"]:
        if f["reached"] and f["detected"]:
            assert f["detection_delay_s"] >= 0
            assert f["delay_s"] <= f["detection_delay_s"]
        if f["reached"] and f.get("coverage") is not None:
            assert 0 <= f["coverage"] <= 1


def _run(status, faults=(), flown=100.0, n_fa=0, t_fa=0.0, run=0):
    return {"run": run, "seed": run, "status": status, "reason": "" if status == "ok" else
            "plant: left the envelope", "faults": list(faults), "flown_s": flown,
            "false_alarm_count": n_fa, "false_alarm_time_s": t_fa}


def _f(surface, detected, delay=None, first=None, standing="none", detectable=True,
       misisolated=False, clear=0.5):
    return {"surface": surface, "kind": "lock_in_place", "start_s": 30.0, "end_s": 40.0,
            "detectable": detectable, "reached": True, "ended_in_run": True,
            "detected": detected, "detection_delay_s": delay, "isolated_as": first,
            "delay_s": delay,
            "first_declaration": None if first is None else {"mode": first, "start_s": 0},
            "misisolated": misisolated, "declared_at_onset": standing,
            "time_to_clear_s": clear, "coverage": 0.5, "estimate_rms_deg": 0.1,
            "capacity_db": -30.0}


def test_sweep_aggregation_exact():
    runs = [
        _run("ok", [_f("aileron", True, 0.3, "aileron")], run=0),
        _run("ok", [_f("left_aileron", True, 0.5, "elevator", misisolated=True)], run=1),
        _run("ok", [_f("aileron", False, standing="aileron", clear=None)], run=2,
             n_fa=1, t_fa=20.0),
        _run("ok", [_f("elevator", False)], run=3),
        _run("ok", [_f("rudder", False, first="aileron", detectable=False)], run=4,
             n_fa=1, t_fa=4.0),
        _run("ok", [], run=5, n_fa=2, t_fa=6.0),
        _run("failed", [_f("elevator", True, 9.0, "elevator")], run=6),
    ]
    s = score_sweep(runs)
    assert (s["runs"], s["ok"], s["failed"]) == (7, 6, 1)
    assert s["failed_runs"] == [{"run": 6, "seed": 6, "reason": "plant: left the envelope"}]
    a = s["surfaces"]["aileron"]
    assert (a["faults"], a["detected"], a["misisolated"], a["standing_at_onset"]) == (3, 2, 1, 1)
    assert a["detection_rate"] == 2 / 3 and a["misisolation_rate"] == 1 / 3
    assert a["delay_s"]["max"] == 0.5 and a["delay_s"]["p50"] == 0.4
    assert a["never_cleared"] == 1
    e = s["surfaces"]["elevator"]
    assert (e["faults"], e["detected"], e["detection_rate"]) == (1, 0, 0.0)
    assert e["delay_s"] is None  # the failed run's 9 s delay is left out
    assert s["surfaces"]["all"]["faults"] == 4 and s["undetectable_faults"] == 1
    assert s["false_alarm_count"] == 4
    assert s["false_alarms_per_hour"] == pytest.approx(4 / (600 / 3600))
    assert s["false_alarm_time_fraction"] == pytest.approx(30 / 600)
    assert s["confusion"] == {"aileron": {"aileron": 1, "elevator": 1, STANDING: 1},
                              "elevator": {MISSED: 1}, "rudder": {"aileron": 1}}
    assert (s["fault_free_runs"], s["fault_free_runs_with_false_alarm"]) == (1, 1)


def test_edges_are_compared_as_reported_not_in_raw_floats():
    # sample times k * 0.01 carry float error (7085 * 0.01 = 70.85000000000001); window
    # edges too (22.95 + 0.31 = 23.259999999999998): both are compared rounded to 1 us
    t = np.arange(0, 9001) * 0.01
    ail = fault("aileron", "lock_in_place", 40.0, 60.0, position_rad=0.0)
    d = declared(("aileron", 70.85, 70.93), t=np.round(t, 6))
    f = run(d, [ail], t=t, grace=10.85)["faults"][0]
    assert f["detected"] and f["delay_s"] == 30.85
    elev = fault("elevator", "lock_in_place", 7.0, 22.95, position_rad=0.0)
    d = declared(("elevator", 23.26, 23.91), t=np.round(t, 6))
    f = run(d, [elev], t=t, grace=0.31)["faults"][0]
    assert f["detected"] and f["delay_s"] == 16.26
    # support ends at 44.99 + 0.02 = 45.01: the sample at 45.01 is already unsupported
    late = fault("aileron", "lock_in_place", 30.0, 44.99, position_rad=0.0)
    d = declared(("aileron", 31.0, 48.0), t=np.round(t, 6))
    s = run(d, [late], t=t, grace=0.02)
    assert spans_of(s["false_alarms"]) == [("aileron", 45.01, 48.0)]


def test_the_last_sample_alone_is_no_span():
    s = run(declared(("aileron", 100, 101)), [])
    assert s["false_alarms"] == [] and s["declarations"] == []
    assert s["false_alarm_count"] == 0


def test_both_surfaces_faulty_at_once():
    ail = fault("aileron", "lock_in_place", 30.0, 60.0, position_rad=0.05)
    elev = fault("elevator", "floating", 45.0, 75.0, amplitude_rad=0.1)
    assert overlap_windows([ail, elev]) == [(45.0, 60.0)]
    assert overlap_windows([ail, ELEV]) == []  # [30, 60] and [60, 70] only touch
    d = declared(("aileron", 30.5, 46.0), ("aileron+elevator", 46.0, 61.0),
                 ("elevator", 61.0, 75.5))
    s = run(d, [ail, elev])
    assert s["false_alarm_count"] == 0
    (o,) = s["overlaps"]
    assert o == {"start_s": 45.0, "end_s": 60.0, "reached": True, "isolated": True,
                 "delay_s": 1.0, "declared_at_onset": "aileron", "coverage": 0.933333}
    fa, fe = s["faults"]
    assert fa["isolated_as"] == "aileron" and fa["delay_s"] == 0.5
    assert fe["isolated_as"] == "aileron+elevator" and fe["detection_delay_s"] == 1.0
    assert not fe["misisolated"] and fe["declared_at_onset"] == "aileron"
    # both declared while only the aileron is faulty: a false alarm, and no isolation
    d2 = declared(("aileron+elevator", 31.0, 44.0), ("aileron", 44.0, 61.0))
    s2 = run(d2, [ail, elev])
    assert s2["false_alarm_count"] == 1 and s2["false_alarms"][0]["end_s"] == 44.0
    assert s2["overlaps"][0]["isolated"] is False and s2["overlaps"][0]["coverage"] == 0.0
    sw = score_sweep([{"run": 0, "seed": 0, "status": "ok", **s},
                      {"run": 1, "seed": 1, "status": "ok", **s2}])
    assert sw["dual"]["windows"] == 2 and sw["dual"]["isolation_rate"] == 0.5
    assert sw["dual"]["delay_s"]["p50"] == 1.0
    assert run(declared(), [AIL])["overlaps"] == []
    assert score_sweep([{"run": 0, "seed": 0, "status": "ok", **run(declared(), [AIL])}]
                       )["dual"] is None


def test_a_detector_is_scored_on_the_surfaces_it_can_name():
    """A rudder fault: not detectable by the paper's bank (its modes name the aileron and
    the elevator), detected by a detector whose modes name the rudder; ``unknown`` detects
    any fault without isolating it; false alarms begun outside every fault's window are the
    healthy ones."""
    rud = fault("rudder", "hard_over", 30.0, 40.0)
    bank = run(declared(("aileron", 31, 33)), [rud])
    assert bank["faults"][0]["detectable"] is False and not bank["faults"][0]["detected"]
    assert bank["false_alarm_count"] == 1 and bank["healthy_false_alarm_count"] == 0
    wide = score_run(T, declared(("rudder", 30.5, 41), ("elevator", 60, 62)), [rud],
                     skip_initial_s=10.0, surfaces=("aileron", "elevator", "rudder")).as_dict()
    f = wide["faults"][0]
    assert f["detectable"] and f["detected"] and f["isolated"] and f["delay_s"] == 0.5
    assert wide["false_alarm_count"] == 1 and wide["healthy_false_alarm_count"] == 1
    # healthy time: the run after the skip, less the fault's window and its grace
    assert wide["healthy_s"] == pytest.approx(90.0 - 12.0)
    unk = score_run(T, declared(("unknown", 32, 45)), [rud], skip_initial_s=10.0,
                    surfaces=("aileron", "elevator", "rudder", "engine")).as_dict()
    f = unk["faults"][0]
    assert f["detected"] and f["delay_s"] == 2.0 and not f["isolated"]
    assert not f["misisolated"]  # it named nothing, wrongly or not
    # supported while the fault (and its grace) stands, a false alarm after
    assert [fa["start_s"] for fa in unk["false_alarms"]] == [42.0]


def test_typed_scores_read_back_what_they_write():
    """A run's scores are typed records with one serialisation: ``as_dict`` writes them (the
    fields of summary.json, in that order), ``from_dict`` reads them back to equal records;
    a fault the run never reached writes its first seven fields only."""
    both = fault("elevator", "lock_in_place", 34.0, 38.0)
    late = fault("elevator", "lock_in_place", 150.0, 160.0)  # after the run's end
    sc = score_run(T, declared(("aileron", 30.5, 40.5), ("aileron+elevator", 50, 52)),
                   [AIL, both, late], skip_initial_s=10.0)
    assert isinstance(sc, RunScore) and isinstance(sc.faults[0], FaultScore)
    written = sc.as_dict()
    assert list(written) == [f.name for f in dataclasses.fields(RunScore)]
    reached, _, unreached = written["faults"]
    assert list(reached) == [f.name for f in dataclasses.fields(FaultScore)]
    assert list(unreached) == list(FaultScore.HEAD) and unreached["reached"] is False
    assert written["overlaps"] and written["false_alarms_per_hour_ci95"]["method"]
    back = RunScore.from_dict(json.loads(json.dumps(written)))
    assert back == sc and back.as_dict() == written
    # a run's record holds more than its scores: the rest is left to its reader
    assert RunScore.from_dict({**written, "status": "ok", "seed": 3}) == sc
    assert FaultScore.from_dict(reached).delay_s == 0.5 and FaultScore.from_dict(reached).scored
    # a record cut or edited by hand: where, the field, its value and what it should be
    at = "runs.jsonl: run 3, detector mmae_ukf"
    cases = [({k: v for k, v in reached.items() if k not in ("surface", "kind")},
              f"{at}, faults[0]: no surface, kind; expected every field of a FaultScore"),
             ({k: v for k, v in reached.items() if k != "detected"},
              f"{at}, faults[0]: no detected; expected every field of a FaultScore the run "
              "reached"),
             ({**reached, "kind": 5}, f"{at}, faults[0]: kind: 5; expected a string"),
             ({**reached, "reached": "false"},
              f"{at}, faults[0]: reached: 'false'; expected true or false"),
             ({**reached, "delay_s": "abc"},
              f"{at}, faults[0]: delay_s: 'abc'; expected a number or null"),
             ({**reached, "first_declaration": "x"},
              f"{at}, faults[0]: first_declaration: 'x'; expected a mapping or null"),
             ({**reached, "first_declaration": {"mode": "aileron"}},
              f"{at}, faults[0], first_declaration: no start_s"),
             ({**reached, "surface": "wing"}, f"{at}, faults[0]: surface: 'wing'; expected one"),
             ({**reached, "detection_delay_s": None},
              f"{at}, faults[0]: detection_delay_s: None; expected a number (the fault is "
              "detected)")]
    for bad, says in cases:
        with pytest.raises(ValueError) as err:
            RunScore.from_dict({**written, "faults": [bad]}, at)
        assert str(err.value).startswith(says), (str(err.value), says)
    with pytest.raises(ValueError, match=f"^{at}, faults\\[0\\]: int; expected a mapping"):
        RunScore.from_dict({**written, "faults": [3]}, at)
    with pytest.raises(ValueError, match=f"^{at}: faults: dict; expected a list"):
        RunScore.from_dict({**written, "faults": {"a": 1}}, at)
