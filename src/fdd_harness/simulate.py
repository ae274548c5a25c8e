"""One scenario end to end: plant -> sensors -> estimator bank -> classifier -> decision ->
record. Returns the time series and the summary; writing them is the CLI's business.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from importlib.metadata import version as pkg_version

import numpy as np
import pandas as pd

from fdd_harness import __version__
from fdd_harness.autopilot import Targets
from fdd_harness.bank import FILTER_NAMES, BankConfig, BankResult, run_bank
from fdd_harness.classifier import MODES
from fdd_harness.faults import CHANNEL
from fdd_harness.flight import FlightRecord, fly
from fdd_harness.metrics import declaration_intervals, false_alarms, score_fault
from fdd_harness.model import STATE_NAMES, default_params
from fdd_harness.plant import TX, Plant, PlantError, jsbsim_version
from fdd_harness.scenario import Scenario
from fdd_harness.sensors import MX, NoiseStd


@dataclass(frozen=True)
class Outcome:
    summary: dict
    frame: pd.DataFrame | None

    @property
    def ok(self) -> bool:
        return self.summary["status"] == "ok"


@functools.cache
def versions() -> dict[str, str]:
    out = {"fdd_harness": __version__, "jsbsim": jsbsim_version()}
    for pkg in ("numpy", "numba", "scipy", "pandas"):
        out[pkg] = pkg_version(pkg)
    return out


def bank_config(scn: Scenario) -> BankConfig:
    n = scn.sensors.noise_std
    f = scn.fdd
    return BankConfig(r_velocity_mps=n.velocity_mps, r_angle_deg=n.angle_deg,
                      r_rate_dps=n.rate_dps, q_velocity_mps=f.q_velocity_mps,
                      q_rate_rad_s=f.q_rate_rad_s, q_angle_rad=f.q_angle_rad,
                      q_surface_rad=f.q_surface_rad, use_alpha_term=f.use_alpha_term,
                      probability_floor=f.probability_floor, maf_window=f.maf_window,
                      ratio_threshold=f.ratio_threshold,
                      confirm_probability=f.confirm_probability,
                      confirm_samples=f.confirm_samples,
                      cross_feed_estimates=f.cross_feed == "estimate")


def run_scenario(scn: Scenario, *, seed: int | None = None, plant: Plant | None = None,
                 scenario_file: str | None = None) -> Outcome:
    """Fly and estimate one scenario. ``seed`` overrides the scenario's."""
    seed = scn.seed if seed is None else int(seed)
    t_wall = time.perf_counter()
    base = {"scenario": scn.name, "scenario_file": scenario_file, "status": "ok",
            "seed": seed, "duration_s": scn.duration_s, "dt_s": scn.dt_s,
            "aircraft": scn.aircraft, "versions": versions()}
    n = scn.sensors.noise_std
    noise = NoiseStd(n.velocity_mps, n.angle_deg, n.rate_dps, n.airspeed_mps, n.altitude_m)
    tg = scn.autopilot.targets
    targets = Targets(airspeed_mps=tg.airspeed_mps or scn.initial.airspeed_mps,
                      altitude_m=tg.altitude_m or scn.initial.altitude_m,
                      roll_rad=math.radians(tg.roll_deg))
    try:
        if plant is None or plant.aircraft != scn.aircraft or plant.dt_s != scn.dt_s:
            plant = Plant(scn.aircraft, scn.dt_s)
        rec = fly(plant, airspeed_mps=scn.initial.airspeed_mps,
                  altitude_m=scn.initial.altitude_m, duration_s=scn.duration_s,
                  targets=targets, gains=scn.gains(), faults=scn.fault_list(), noise=noise,
                  seed_sequence=np.random.SeedSequence(seed))
    except PlantError as exc:
        return Outcome({**base, "status": "failed", "reason": str(exc),
                        "wall_s": round(time.perf_counter() - t_wall, 3)}, None)
    cfg = bank_config(scn)
    bank = run_bank(rec.meas, rec.cmd, default_params(), scn.dt_s, cfg)
    status, reason = "ok", None
    if rec.status != "ok":
        status, reason = "failed", f"plant: {rec.status}"
    elif bank.failed_at:
        status = "failed"
        reason = f"estimator: non-finite covariance at t = {rec.t_s[bank.failed_at]:.2f} s"
    frame = timeseries(rec, bank)
    summary = {**base, "status": status}
    if reason:
        summary["reason"] = reason
    summary.update(score(scn, rec, bank))
    wall = time.perf_counter() - t_wall
    flown = float(rec.t_s[-1])
    summary.update({
        "trim": rec.trim.as_dict(),
        "filter_repairs": dict(zip(FILTER_NAMES, bank.repair_counts, strict=True)),
        "wall_s": round(wall, 3),
        "realtime_factor": round(flown / wall, 1) if wall > 0 else None,
    })
    return Outcome(summary, frame)


def score(scn: Scenario, rec: FlightRecord, bank: BankResult) -> dict:
    t, d = rec.t_s, bank.declared
    est = {"aileron": (bank.aileron_est_rad, rec.truth[:, TX["aileron_eff_rad"]]),
           "elevator": (bank.elevator_est_rad, rec.truth[:, TX["elevator_eff_rad"]])}
    truth_faults = scn.fault_list()
    intervals = declaration_intervals(t, d)
    faults = []
    for f in truth_faults:
        e, tr = est.get(CHANNEL[f.surface], (None, None))
        faults.append(score_fault(f, t, d, e, tr, intervals))
    return {"faults": faults,
            "false_alarms": false_alarms(intervals, truth_faults,
                                         scn.report.skip_initial_s),
            "declarations": [iv.__dict__ for iv in intervals]}


def timeseries(rec: FlightRecord, bank: BankResult) -> pd.DataFrame:
    """A row per step, units in the column names."""
    cols: dict[str, np.ndarray] = {"t_s": rec.t_s}
    for name in STATE_NAMES:
        cols[f"true_{name}"] = rec.truth[:, TX[name]]
    for name in STATE_NAMES:
        cols[f"meas_{name}"] = rec.meas[:, MX[name]]
    for i, name in enumerate(STATE_NAMES):
        cols[f"est_{name}"] = bank.fused[:, i]
    cols["true_altitude_m"] = rec.truth[:, TX["altitude_m"]]
    cols["true_airspeed_mps"] = rec.truth[:, TX["airspeed_mps"]]
    deg = np.degrees
    cols["aileron_cmd_deg"] = deg(rec.cmd[:, 0])
    cols["aileron_true_deg"] = deg(rec.truth[:, TX["aileron_eff_rad"]])
    cols["aileron_actual_deg"] = deg(rec.truth[:, TX["aileron_rad"]])
    cols["aileron_est_deg"] = deg(bank.aileron_est_rad)
    cols["elevator_cmd_deg"] = deg(rec.cmd[:, 1])
    cols["elevator_true_deg"] = deg(rec.truth[:, TX["elevator_eff_rad"]])
    cols["elevator_actual_deg"] = deg(rec.truth[:, TX["elevator_rad"]])
    cols["elevator_est_deg"] = deg(bank.elevator_est_rad)
    cols["throttle_cmd"] = rec.cmd[:, 3]
    for stage, arr in (("raw", bank.raw), ("filtered", bank.filtered),
                       ("decided", bank.decided)):
        for j, mode in enumerate(MODES):
            cols[f"p_{stage}_{mode}"] = arr[:, j]
    cols["declared_mode"] = np.array(MODES, dtype=object)[bank.declared]
    for j, name in enumerate(FILTER_NAMES):
        cols[f"repairs_{name}"] = bank.repairs[:, j]
    return pd.DataFrame(cols)
