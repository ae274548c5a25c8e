"""Simulation against reality: how much of the real-flight delay is ALFA's logging, and how
much the model (docs/alfa.md, "Simulation against reality").

    PYTHONPATH=src python scripts/sim_vs_real.py [--flights N] [--seed S] [--json OUT.json]

1. Flies JSBSim flights (aircraft/arcaa_uas at 20 m/s, the slowest speed it trims comfortably
   near the Carbon Z's 15-16 m/s, banked turns every few seconds as ALFA's waypoint flights
   make, light turbulence): ``N`` healthy flights, and ``N`` per failure type: aileron loss of
   effectiveness 0.5 and 0.1 (both ailerons: one and both of ALFA's stuck ailerons, roughly),
   elevator locked in place, rudder hard-over.
2. Gives each flight the columns ALFA logs that a simulated run does not write: the pitch
   demand (the autopilot's altitude-to-pitch law, reconstructed here on the true altitude:
   the run does not log its internal demand).
3. Makes the versions of every flight: **10 Hz exact** (every tenth sample: ALFA's rate
   without its logging), **degraded**
   (``fdd_harness.alfa.degrade.degrade_to_alfa``: 10 Hz, rates quantized, attitude at 2.6 Hz
   carried by the gyro, commands at 3 Hz, no air data; the phases from the flight's seed),
   and with ``--full-rate`` the simulation's own 0.01 s, every channel exact.
4. Per version: identifies a ``per_axis_arx`` model (roll, pitch, yaw; no thrust axis: no
   engine failure here and no accelerations in a simulated run) on the healthy flights,
   chooses ``alfa_sequential``'s thresholds on those same healthy flights (1.1 x their largest
   statistic: a disjoint set from the scored flights), and runs it on the failure flights,
   scored by ``fdd_harness.scoring.score_run``.
5. Prints per failure type the detection delays of each version.

Nothing here is tuned on a scored flight. About a minute and a half of one core (about 2
more with ``--full-rate``).
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

import fdd_harness as fh
from fdd_harness.alfa.benchmark import BIG
from fdd_harness.alfa.degrade import degrade_to_alfa
from fdd_harness.alfa.thresholds import choose_thresholds, healthy_maxima
from fdd_harness.detectors import get, run_detector
from fdd_harness.detectors.sequential import THRESHOLDS, SequentialSettings
from fdd_harness.estimation.identify import FitCache, healthy_mask
from fdd_harness.estimation.onboard import OnboardModel
from fdd_harness.flight_log import log_from_table
from fdd_harness.scoring import by_fault_type, fault_scores, score_run

AIRSPEED_MPS = 20.0
DURATION_S = 90.0
ONSET_S, END_S = 55.0, 90.0  # as in ALFA, a failure lasts until the log ends
FAULTS = {
    "aileron_loe_0.5": {"surface": "aileron", "kind": "loss_of_effectiveness",
                        "effectiveness": 0.5},
    "aileron_loe_0.1": {"surface": "aileron", "kind": "loss_of_effectiveness",
                        "effectiveness": 0.1},
    "elevator_stuck": {"surface": "elevator", "kind": "lock_in_place"},
    "rudder_hard_over": {"surface": "rudder", "kind": "hard_over"},
}
def sim_structure(dt_s: float) -> dict:
    """The simulated aircraft's structure at step ``dt_s``: the Carbon Z's (at 10 Hz) without
    the terms a simulated run does not log (lateral and body-x specific force, climb rate)
    and without the thrust axis; its lags are in time what the 10 Hz structure's are (one
    10 Hz lag is ``L = 0.1 s / dt_s`` samples)."""
    L = max(1, int(round(0.1 / dt_s)))
    return {
        "roll": {"output": "meas_p_rad_s", "terms": [
            ("meas_p_rad_s", 0), ("meas_p_rad_s", L), ("aileron_cmd_rad", 0),
            ("aileron_cmd_rad", L), ("aileron_cmd_rad", 2 * L), ("meas_r_rad_s", 0),
            ("meas_phi_rad", 0)]},
        "pitch": {"output": "meas_q_rad_s", "terms": [
            ("meas_q_rad_s", 0), ("meas_theta_rad", 0), ("pitch_demand_rad", 0),
            ("phi_sq_rad2", 0)]},
        # no rudder term: the simulated autopilot's rudder is a yaw damper (its command a
        # multiple of the yaw rate measured a step before), collinear with r's own lags, so
        # least squares would split them into an unstable recursion (measured: roots of 1.2
        # to 2.4); the Carbon Z's rudder follows the aileron instead (a 0.5 mix)
        "yaw": {"output": "meas_r_rad_s", "terms": [
            ("meas_r_rad_s", 0), ("meas_p_rad_s", 0), ("meas_phi_rad", 0)]},
    }


KEEP = ("t_s", "meas_u_mps", "meas_v_mps", "meas_w_mps", "meas_p_rad_s", "meas_q_rad_s",
        "meas_r_rad_s", "meas_phi_rad", "meas_theta_rad", "aileron_cmd_rad", "rudder_cmd_rad",
        "true_mode")


def scenario(seed: int, fault: dict | None) -> dict:
    rng = np.random.default_rng(seed)
    schedule = [{"at_s": float(t), "roll_deg": float(rng.choice([-20, -10, 10, 20]))}
                for t in np.arange(8.0, DURATION_S - 5, 7.0)]
    scn = {"name": f"sim_{seed}", "duration_s": DURATION_S, "seed": seed,
           "initial": {"airspeed_mps": AIRSPEED_MPS, "altitude_m": 300},
           "sensors": {"noise_std": {"velocity_mps": 0.05, "angle_deg": 0.05,
                                     "rate_dps": 0.05}},
           "environment": {"turbulence": {"severity": "light"}},
           "autopilot": {"schedule": schedule},
           "fdd": {"method": "residual_chi2", "preset": "paper"},  # cheap; not used here
           "report": {"skip_initial_s": 10}}
    if fault is not None:
        scn["faults"] = [{**fault, "start_s": ONSET_S, "end_s": END_S}]
    return scn


def pitch_demand(res, scn_effective: dict) -> np.ndarray:
    """The autopilot's pitch demand, reconstructed from its altitude-to-pitch law
    (fdd_harness.flight.autopilot) on the true altitude: theta_trim + kp e + ki int(e), e the
    altitude error after the altitude filter, the integral clamped, the demand limited."""
    g = scn_effective["autopilot"]["gains"]
    a2p = g["altitude_to_pitch"]
    target = scn_effective["autopilot"]["targets"]["altitude_m"]
    theta_trim = math.radians(res.summary["trim"]["theta_deg"])
    frame = res.frame
    h = frame["true_altitude_m"]
    dt = float(frame["t_s"][1] - frame["t_s"][0])
    tau, lim = g["altitude_filter_tau_s"], g["pitch_cmd_limit_rad"]
    h_f, acc = float(h[0]), 0.0
    out = np.empty(len(h))
    bound = a2p["integral_limit"] / abs(a2p["ki"]) if a2p["ki"] else math.inf
    for k in range(len(h)):
        h_f += min(dt / tau, 1.0) * (h[k] - h_f)
        e = target - h_f
        acc = min(max(acc + e * dt, -bound), bound)
        out[k] = min(max(theta_trim + a2p["kp"] * e + a2p["ki"] * acc, -lim), lim)
    return out


def fly(seed: int, fault: dict | None) -> dict[str, np.ndarray]:
    scn = fh.load_scenario(scenario(seed, fault))
    res = fh.run(scn)
    cols = {c: np.asarray(res.frame[c]) for c in KEEP}
    # the pitch demand holds over the step after the one it was computed in
    pd_rad = pitch_demand(res, scn.effective())
    cols["pitch_demand_rad"] = np.r_[pd_rad[0], pd_rad[:-1]]
    return cols


def decimated(cols: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every tenth sample (0.1 s), every channel exact: the rate of ALFA's log without its
    logging (no quantization, attitude and commands at 10 Hz)."""
    out = {c: np.asarray(v)[::10] for c, v in cols.items()}
    out["t_s"] = np.round(np.arange(len(out["t_s"])) * 0.1, 9)
    return out


def degraded(cols: dict[str, np.ndarray], seed: int) -> dict[str, np.ndarray]:
    out = degrade_to_alfa(cols, 0.01, np.random.default_rng(seed))
    return {c: out[c] for c in (*KEEP, "pitch_demand_rad") if c in out}


def as_log(cols: dict[str, np.ndarray], name: str):
    df = pd.DataFrame(cols)
    return log_from_table(df, name)


def evaluate(flights: dict[str, dict[str, np.ndarray]], healthy: list[str],
             scored: dict[str, str], dt: float) -> dict[str, dict]:
    """Model and thresholds on ``healthy``; ``scored`` (flight -> type) run and scored."""
    logs = {n: as_log(flights[n], n) for n in flights}
    cols = {n: logs[n].columns() for n in logs}
    masks = {n: healthy_mask(cols[n], [], dt) for n in healthy}
    model = OnboardModel.from_data(
        FitCache({n: cols[n] for n in healthy}, masks, sim_structure(dt), dt,
                 "arcaa_uas").model(
            source="scripts/sim_vs_real.py"), "(identified on the healthy simulated flights)")
    det = get("alfa_sequential")
    # the aileron reference's amounts are the Carbon Z's (0.3 (rad/s)^2 is about 8 s of its
    # cruise, the prior 0.05 about 1.5 s): here the same seconds of the healthy flights'
    # own aileron activity (the mean square of the model's aileron term)
    roll = model.data.axes["roll"]
    act = []
    for n in healthy:
        u = sum(t.coefficient_si * np.roll(cols[n]["aileron_cmd_rad"], t.lag_samples)
                for t in roll.terms if t.signal == "aileron_cmd_rad")
        act.append(float(np.mean(u[masks[n]] ** 2)))
    per_s = float(np.mean(act)) / dt
    base = SequentialSettings(modes=["none", "aileron", "elevator", "rudder",
                                     "aileron+elevator", "aileron+rudder", "elevator+rudder",
                                     "aileron+elevator+rudder"],
                              aileron_min_reference_rad2_s2=8.0 * per_s,
                              aileron_prior_rad2_s2=1.5 * per_s)
    big = base.model_copy(update={v: BIG for v in THRESHOLDS.values()})
    maxima = []
    for n in healthy:
        r = run_detector(det, big, logs[n].record, model)
        maxima.append(healthy_maxima(r.signals, masks[n], list(THRESHOLDS)))
    th = choose_thresholds(maxima, 1.1, 5.0)
    st = base.model_copy(update={THRESHOLDS[k]: v for k, v in th.items()})
    runs, false_alarms = [], {}
    for n, typ in scored.items():
        r = run_detector(det, st, logs[n].record, model)
        f = FAULTS[typ]
        fault = SimpleNamespace(surface=f["surface"], kind=typ, start_s=ONSET_S, end_s=END_S)
        runs.append(score_run(logs[n].record.t_s, r.declared_modes, [fault],
                              skip_initial_s=0.0, clear_grace_s=2.0,
                              surfaces=("aileron", "elevator", "rudder")).as_dict())
        false_alarms[n] = [f"{a['mode']} at {a['start_s']:g} s" for a in runs[-1]["false_alarms"]
                           if a["start_s"] < ONSET_S]
    table = by_fault_type(runs, lambda f: f.kind)
    for typ in table:
        table[typ]["delays_s"] = [f.detection_delay_s for r in runs for f in fault_scores(r)
                                  if f.kind == typ]
    return {"by_type": table, "thresholds": {THRESHOLDS[k]: round(v, 3) for k, v in th.items()},
            "false_alarms_before_onset": sum(len(v) for v in false_alarms.values()),
            "false_alarms": {n: v for n, v in false_alarms.items() if v},
            "roll_residual_std": model.data.axes["roll"].residual_std_si,
            "aileron_activity_rad2_s2_per_s": per_s}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=3, help="flights per failure type (and "
                    "healthy flights for the model and thresholds)")
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--json", default=None)
    ap.add_argument("--cache", default=None, help="a pickle of the flown flights: written "
                    "if absent, read (not flown again) if present")
    ap.add_argument("--full-rate", action="store_true", help="also at the simulation's own "
                    "0.01 s (about 2 more minutes: the tests' windows are 10 times longer)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    full, ten, deg, healthy, scored = {}, {}, {}, [], {}
    seed = args.seed
    cache = Path(args.cache) if args.cache else None
    if cache is not None and cache.is_file():
        with cache.open("rb") as fh_:
            full, healthy, scored = pickle.load(fh_)
        for n in full:
            ten[n] = decimated(full[n])
            deg[n] = degraded(full[n], int(n.split("#")[-1]) if "#" in n else 0)
    # one healthy flight more than per type: the model's fit and the thresholds need it
    for i in range(args.flights + 1 if not full else 0):
        name = f"healthy_{i}#{seed}"
        full[name] = fly(seed, None)
        ten[name] = decimated(full[name])
        deg[name] = degraded(full[name], seed)
        healthy.append(name)
        seed += 1
    for typ, fault in FAULTS.items() if not scored else ():
        for i in range(args.flights):
            name = f"{typ}_{i}#{seed}"
            full[name] = fly(seed, fault)
            ten[name] = decimated(full[name])
            deg[name] = degraded(full[name], seed)
            scored[name] = typ
            seed += 1
        print(f"flown: {typ} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    if cache is not None and not cache.is_file():
        with cache.open("wb") as fh_:
            pickle.dump((full, healthy, scored), fh_)
    out = {}
    if args.full_rate:
        out["full_rate_0.01s"] = evaluate(full, healthy, scored, 0.01)
    out["exact_0.1s"] = evaluate(ten, healthy, scored, 0.1)
    out["degraded_alfa_0.1s"] = evaluate(deg, healthy, scored, 0.1)
    print(f"alfa_sequential on simulated flights (arcaa_uas at {AIRSPEED_MPS:g} m/s, light "
          f"turbulence; {args.flights} per type, fault at {ONSET_S:g} s; model and thresholds "
          f"on {len(healthy)} healthy flights)")
    heads = {"full_rate_0.01s": "full rate (0.01 s)", "exact_0.1s": "10 Hz, every channel exact",
             "degraded_alfa_0.1s": "degraded to ALFA's logging (0.1 s)"}
    print(f"{'failure':<18} " + " ".join(f"{heads[k]:<40}" for k in out))
    for typ in FAULTS:
        cells = []
        for v in out.values():
            b = v["by_type"].get(typ, {"n": 0, "detected": 0, "mean_delay_s": None,
                                       "max_delay_s": None})
            m = "-" if b["mean_delay_s"] is None else f"{b['mean_delay_s']:.2f}"
            x = "-" if b["max_delay_s"] is None else f"{b['max_delay_s']:.2f}"
            cells.append(f"{b['detected']}/{b['n']} detected, mean {m} s, max {x} s")
        print(f"{typ:<18} " + " ".join(f"{c:<40}" for c in cells))
    for k, v in out.items():
        print(f"{k}: false alarms before the onsets {v['false_alarms_before_onset']}; roll "
              f"residual std {v['roll_residual_std']:.4f} rad/s")
    print(f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    if args.json:
        with open(args.json, "w") as fh_:
            json.dump(out, fh_, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
