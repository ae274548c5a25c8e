"""The referee's intervals (:mod:`fdd_harness.scoring`): Wilson against its closed form, the
exact Poisson bounds against the closed form at no event and against scipy.stats.chi2, the
bootstrap's reproducibility from its seed and its width, the edge cases (no trial, no time,
one delay), and every summary carrying them beside the figures they qualify."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import chi2, norm

from fdd_harness import cli
from fdd_harness.experiments.search import stream_rates
from fdd_harness.scoring import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    Interval,
    bootstrap_percentile_interval,
    by_fault_type,
    healthy_false_alarm_rate,
    icra_counts,
    poisson_rate_interval,
    score_flights,
    score_run,
    score_sweep,
    wilson_interval,
)
from fdd_harness.vocabulary import MODE_SURFACES

Z = norm.ppf(0.975)


def wilson_closed_form(k: int, n: int) -> tuple[float, float]:
    """Wilson (1927): (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)."""
    p = k / n
    mid = p + Z**2 / (2 * n)
    half = Z * math.sqrt(p * (1 - p) / n + Z**2 / (4 * n**2))
    return (mid - half) / (1 + Z**2 / n), (mid + half) / (1 + Z**2 / n)


# -- the intervals -----------------------------------------------------------------------------

def test_wilson_six_of_six_is_061_to_1():
    iv = wilson_interval(6, 6)
    assert iv.low == pytest.approx(6 / (6 + Z**2), abs=1e-12)  # k = n: n / (n + z^2)
    assert iv.low == pytest.approx(0.610, abs=5e-4) and iv.high == pytest.approx(1.0)
    assert iv.method == "wilson" and iv.confidence == 0.95


@pytest.mark.parametrize("k,n", [(0, 6), (1, 6), (3, 10), (15, 17), (19, 22), (50, 100)])
def test_wilson_matches_its_closed_form(k, n):
    iv = wilson_interval(k, n)
    lo, hi = wilson_closed_form(k, n)
    assert (iv.low, iv.high) == pytest.approx((max(lo, 0.0), min(hi, 1.0)), abs=1e-9)
    assert iv.low <= k / n <= iv.high


def test_wilson_without_trials_is_none_and_bad_counts_are_refused():
    assert wilson_interval(0, 0) is None
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(7, 6)


def test_exact_poisson_no_event_in_one_hour_is_0_to_3689():
    iv = poisson_rate_interval(0, 1.0)
    assert iv.low == 0.0
    assert iv.high == pytest.approx(-math.log(0.025), rel=1e-12)  # P(0; mu) = e^-mu = a/2
    assert iv.high == pytest.approx(3.689, abs=5e-4) and iv.method == "exact_poisson"


def test_exact_poisson_five_in_029_hours_by_chi2():
    iv = poisson_rate_interval(5, 0.29)
    assert iv.low == pytest.approx(chi2.ppf(0.025, 10) / 2 / 0.29, rel=1e-10)
    assert iv.high == pytest.approx(chi2.ppf(0.975, 12) / 2 / 0.29, rel=1e-10)
    assert iv.low == pytest.approx(5.598, abs=1e-3) and iv.high == pytest.approx(40.236,
                                                                                 abs=1e-3)


@pytest.mark.parametrize("k", [1, 2, 3, 7, 20, 60, 400])
def test_exact_poisson_matches_chi2_over_counts(k):
    iv = poisson_rate_interval(k, 2.5)
    assert iv.low * 2.5 == pytest.approx(chi2.ppf(0.025, 2 * k) / 2, rel=1e-10)
    assert iv.high * 2.5 == pytest.approx(chi2.ppf(0.975, 2 * k + 2) / 2, rel=1e-10)


def test_exact_poisson_without_time_is_none_and_bad_input_is_refused():
    assert poisson_rate_interval(3, 0.0) is None
    for count, hours in ((-1, 1.0), (1, -1.0), (1, math.inf)):
        with pytest.raises(ValueError, match="expected count >= 0"):
            poisson_rate_interval(count, hours)


def test_bootstrap_is_reproduced_from_its_seed_and_records_it():
    x = np.random.default_rng(1).exponential(0.5, 40)
    a = bootstrap_percentile_interval(x, 95)
    assert a == bootstrap_percentile_interval(x.copy(), 95)
    assert (a.seed, a.resamples) == (BOOTSTRAP_SEED, BOOTSTRAP_RESAMPLES)
    assert a.as_dict()["seed"] == BOOTSTRAP_SEED
    assert a.as_dict()["resamples"] == BOOTSTRAP_RESAMPLES
    # by hand: the percentile method over the resamples its seed draws
    for seed, q in ((BOOTSTRAP_SEED, 95), (BOOTSTRAP_SEED + 1, 95), (7, 50)):
        idx = np.random.default_rng(seed).integers(0, 40, size=(BOOTSTRAP_RESAMPLES, 40))
        lo, hi = np.percentile(np.percentile(x[idx], q, axis=1), [2.5, 97.5])
        iv = bootstrap_percentile_interval(x, q, seed=seed)
        assert (iv.low, iv.high) == pytest.approx((lo, hi), abs=1e-12) and iv.seed == seed
    assert bootstrap_percentile_interval(x, 50, seed=7) != bootstrap_percentile_interval(
        x, 50, seed=8)
    assert x.min() <= a.low <= np.percentile(x, 95) <= a.high <= x.max()


def test_bootstrap_widens_with_fewer_delays():
    x = np.random.default_rng(2).lognormal(0.0, 0.5, 400)
    wide = bootstrap_percentile_interval(x[:12], 50)
    narrow = bootstrap_percentile_interval(x, 50)
    assert wide.high - wide.low > 3 * (narrow.high - narrow.low)


def test_bootstrap_of_fewer_than_two_delays_is_none():
    assert bootstrap_percentile_interval([], 50) is None
    assert bootstrap_percentile_interval([0.4], 95) is None
    assert bootstrap_percentile_interval([0.4, 0.4], 95).low == 0.4


def test_one_serialisation_read_back_and_printed():
    iv = wilson_interval(6, 6)
    d = iv.as_dict()
    assert set(d) == {"low", "high", "method", "confidence"}
    back = Interval.from_dict(d)
    assert back.low == pytest.approx(iv.low, abs=1e-6) and back.method == "wilson"
    assert Interval.from_dict(None) is None
    assert iv.text(100, "{:.0f}", " %") == "95 % CI 61-100 %"
    assert cli._share(6, 6, d) == "6 of 6 (100 %, 95 % CI 61-100 %)"
    assert cli._share(0, 0, None) == "0 of 0"


# -- in the summaries --------------------------------------------------------------------------

def _fault_row(detected: bool, delay: float | None, surface="aileron") -> dict:
    return {"surface": surface, "kind": "floating", "start_s": 20.0, "end_s": 40.0,
            "detectable": True, "reached": True, "detected": detected,
            "isolated_as": surface if detected else None,
            "detection_delay_s": delay if detected else None, "misisolated": False,
            "overisolated": False, "isolated": detected,
            "first_declaration": {"mode": surface, "start_s": 20.0 + delay} if detected
            else None, "delay_s": delay if detected else None, "declared_at_onset": "none",
            "time_to_clear_s": 1.0, "coverage": 0.9}


def _runs(delays, false_alarms=(0,), flown_s=100.0, lost=()):
    runs = []
    for i, d in enumerate(delays):
        runs.append({"run": i, "seed": i, "status": "lost" if i in lost else "ok",
                     "reason": "", "faults": [_fault_row(d is not None, d)],
                     "flown_s": flown_s,
                     "false_alarm_count": false_alarms[i % len(false_alarms)],
                     "false_alarm_time_s": 0.0,
                     "flight": {"lost": i in lost, "peak_bank_deg": 10.0,
                                "altitude_lost_m": 0.0, "peak_pitch_deg": 5.0}})
    return runs


def test_a_sweep_carries_every_interval_beside_its_figure():
    delays = [0.3, 0.35, 0.4, 0.5, 0.45, 0.6]
    runs = _runs(delays, false_alarms=(0, 1, 0), flown_s=174.0, lost=(2,))
    s = score_sweep(runs)
    allf = s["surfaces"]["all"]
    assert allf["detection_rate"] == 1.0  # the figure itself, as before
    assert allf["detection_rate_ci95"] == wilson_interval(6, 6).as_dict()
    assert allf["misisolation_rate_ci95"] == wilson_interval(0, 6).as_dict()
    flown_h = 6 * 174.0 / 3600.0
    assert s["false_alarm_count"] == 2 and s["flown_h"] == pytest.approx(flown_h)
    assert s["false_alarms_per_hour_ci95"] == poisson_rate_interval(2, flown_h).as_dict()
    d = allf["delay_s"]
    assert d["p50"] == pytest.approx(np.median(delays))
    for q in (50, 95):
        assert d[f"p{q}_ci95"] == bootstrap_percentile_interval(delays, q).as_dict()
        assert d[f"p{q}_ci95"]["seed"] == BOOTSTRAP_SEED
    assert "p50_ci95" not in allf["coverage"]  # only delay percentiles are bootstrapped
    fl = score_flights(runs)
    assert fl["lost_rate"] == pytest.approx(1 / 6)
    assert fl["lost_rate_ci95"] == wilson_interval(1, 6).as_dict()
    lines = cli._sweep_rates({"detectors": {"primary": {"method": "m", **s}}, "flight": fl})
    assert lines[0].startswith("primary (m): detected 6 of 6 (100 %, 95 % CI 61-100 %); "
                               "misisolated 0 of 6 (0 %, 95 % CI 0-39 %); delay p50 0.43 s "
                               "(95 % CI ")
    assert "false alarms 2 in 0.29 h (6.9 per hour, 95 % CI 0.8-24.9)" in lines[0]
    assert lines[1] == "lost 1 of 6 (17 %, 95 % CI 3-56 %) of the flights past an onset"


def test_a_sweep_gives_isolation_and_lost_rates_with_their_intervals():
    runs = _runs([0.3, None, 0.4, 0.5], lost=(3,))
    runs[2]["faults"][0]["isolated"] = False  # detected, but its first declaration not isolating
    s = score_sweep(runs)
    allf = s["surfaces"]["all"]
    assert allf["isolated"] == 2 and allf["isolation_rate"] == 0.5
    assert allf["isolation_rate_ci95"] == wilson_interval(2, 4).as_dict()
    assert s["lost"] == 1 and s["scored"] == 4 and s["lost_rate"] == 0.25
    assert s["lost_rate_ci95"] == wilson_interval(1, 4).as_dict()
    assert score_sweep([])["lost_rate"] is None and score_sweep([])["lost_rate_ci95"] is None


def test_a_sweep_without_faults_time_or_delays_gives_none_not_a_crash():
    s = score_sweep(_runs([None], flown_s=0.0))
    assert s["false_alarms_per_hour"] is None and s["false_alarms_per_hour_ci95"] is None
    allf = s["surfaces"]["all"]
    assert allf["detection_rate_ci95"] == wilson_interval(0, 1).as_dict()
    assert allf["delay_s"] is None
    one = score_sweep(_runs([0.4]))["surfaces"]["all"]["delay_s"]
    assert one["p50"] == 0.4 and one["p50_ci95"] is None and one["p95_ci95"] is None
    empty = score_sweep([])
    assert empty["surfaces"] == {} and empty["false_alarms_per_hour_ci95"] is None
    assert cli._sweep_rates({"detectors": {"p": {"method": "m", **empty}}}) == [
        "p (m): false alarms 0 in 0.00 h"]


def test_a_run_carries_its_false_alarms_per_flown_hour():
    t = np.round(np.arange(0, 3600.0 * 0.29 + 10.5, 0.5), 6)  # 0.29 h after the skip
    modes = np.full(len(t), "none", dtype=object)
    for a in (100.0, 300.0, 500.0, 700.0, 900.0):  # five false alarms of 1 s
        modes[(t >= a) & (t < a + 1.0)] = "aileron"
    r = score_run(t, modes, [], skip_initial_s=10.0).as_dict()
    hours = r["flown_s"] / 3600.0
    assert r["false_alarm_count"] == 5 and hours == pytest.approx(0.29)
    assert r["false_alarms_per_hour"] == pytest.approx(5 / hours)
    assert r["false_alarms_per_hour_ci95"] == poisson_rate_interval(5, hours).as_dict()
    assert cli._fa_rate(r) == "; 17.2 per flown hour, 95 % CI 5.6-40.2"
    none = score_run(np.array([0.0, 0.1]), ["none", "none"], [], skip_initial_s=5.0).as_dict()
    assert none["false_alarms_per_hour"] is None and none["false_alarms_per_hour_ci95"] is None
    assert cli._fa_rate(none) == ""


def _flight(n: int, spans: list[tuple[float, float, str]], faults) -> dict:
    t = np.round(np.arange(n) * 0.1, 9)
    m = np.full(n, "none", dtype=object)
    for a, b, mode in spans:
        m[(t >= a - 1e-9) & (t < b - 1e-9)] = mode
    return score_run(t, list(m), faults, skip_initial_s=0.0, clear_grace_s=2.0,
                     surfaces=MODE_SURFACES).as_dict()


def test_alfa_counts_carry_wilson_and_healthy_hours_poisson():
    ail = [SimpleNamespace(surface="left_aileron", kind="stuck_at_neutral", start_s=20.0,
                           end_s=50.0)]
    runs = [_flight(600, [(21.0, 30.0, "aileron")], ail),       # tp
            _flight(600, [(21.0, 30.0, "elevator")], ail),      # tp (any mode), not isolated
            _flight(600, [], ail),                              # fn
            _flight(600, [(5.0, 6.0, "rudder")], []),           # fp
            _flight(600, [], [])]                               # tn
    c = icra_counts(runs)
    assert (c["tp"], c["fn"], c["fp"], c["tn"]) == (2, 1, 1, 1)
    assert c["precision_ci95"] == wilson_interval(2, 3).as_dict()
    assert c["recall_ci95"] == wilson_interval(2, 3).as_dict()
    assert c["accuracy"] == 0.6 and c["accuracy_ci95"] == wilson_interval(3, 5).as_dict()
    none = icra_counts([_flight(600, [], [])])
    assert none["precision"] is None and none["precision_ci95"] is None
    b = by_fault_type(runs)["left_aileron stuck_at_neutral"]
    assert (b["n"], b["detected"], b["isolated"]) == (3, 1, 1)
    assert b["detection_rate"] == pytest.approx(1 / 3)
    assert b["detection_rate_ci95"] == wilson_interval(1, 3).as_dict()
    assert b["isolation_rate_ci95"] == wilson_interval(1, 3).as_dict()
    fa = healthy_false_alarm_rate(runs)
    assert fa["false_alarms"] == 1
    hours = sum(r["healthy_s"] for r in runs) / 3600.0  # (healthy_h is rounded to 1e-6)
    assert fa["per_hour_ci95"] == poisson_rate_interval(1, hours).as_dict()


def _record(run: int, delay: float | None, false_alarms: int, lost: bool) -> dict:
    det = {"status": "ok", "method": "m", "faults": [_fault_row(delay is not None, delay)],
           "overlaps": [], "flown_s": 360.0, "false_alarm_count": false_alarms,
           "false_alarm_time_s": 0.0}
    return {"run": run, "seed": run, "preset": None, "values": {},
            "status": "lost" if lost else "ok", "reason": "", "primary": "p",
            "detectors": {"p": det},
            "flight": {"lost": lost, "peak_bank_deg": 20.0, "altitude_lost_m": 1.0,
                       "peak_pitch_deg": 4.0}}


def test_a_search_streams_rates_carry_their_intervals():
    recs = [_record(0, 0.4, 0, False), _record(1, None, 2, True), _record(2, 0.6, 1, False),
            {"run": 3, "seed": 3, "preset": None, "values": {}, "status": "failed",
             "reason": "worker", "reason_kind": "worker"}]
    r = stream_rates(recs)
    assert (r["trials"], r["scored"], r["faults"], r["detected"]) == (4, 3, 3, 2)
    assert r["detection_rate_ci95"] == wilson_interval(2, 3).as_dict()
    assert r["flown_h"] == pytest.approx(0.3) and r["false_alarm_count"] == 3
    assert r["false_alarms_per_hour_ci95"] == poisson_rate_interval(3, 0.3).as_dict()
    assert (r["lost"], r["flights_past_onset"]) == (1, 3)
    assert r["lost_rate_ci95"] == wilson_interval(1, 3).as_dict()
    text = cli._rates_text(r)
    assert text.startswith("detected 2 of 3 (67 %, 95 % CI 21-94 %); false alarms 3 in "
                           "0.30 h (10.0 per hour, 95 % CI ")


def test_a_search_trial_without_its_detectors_scores_is_left_out_of_the_rates():
    bare = {"run": 9, "seed": 9, "preset": None, "values": {}, "status": "ok", "reason": ""}
    r = stream_rates([_record(0, 0.4, 1, False), bare])
    assert (r["trials"], r["scored"], r["faults"]) == (2, 1, 1)
    assert r["false_alarms_per_hour_ci95"] == poisson_rate_interval(1, 0.1).as_dict()
