"""Simulation against reality on one airframe: the Carbon Z twin (``aircraft/carbonz_t28``)
flown through the healthy windows of the real ALFA flights, and its rates set beside the log's
and beside the identified per-axis ARX model's free run over the same window
(``fdd-harness alfa twin``, docs/aircraft.md "The twin against the real flights").
It lives with the experiments because it flies the plant (the ALFA package never imports
JSBSim).

For every healthy window (``WINDOWS_S`` long, one after another, on the identification's
healthy samples) of every flight:

1. the twin is trimmed at the window's logged airspeed and altitude, then started from the
   logged attitude and rates (JSBSim's initial conditions; the trimmed commands, the
   propeller's speed and the air stay);
2. it is driven at its own step by the log's commands where the log has them: the rebuilt
   aileron and rudder commands, and the logged throttle (``vfr_throttle_out``; a healthy
   window has no engine failure, so the output is the command). No elevator command is
   logged: the twin's own pitch loop (the aircraft's autopilot gains) flies the logged pitch
   demand (``pitch_demand_rad``);
3. its roll, pitch and yaw rates at the log's rows are scored by R^2 against the log's, pooled
   over the windows, and so is the ARX model's free run started at the window's first row
   (:func:`fdd_harness.estimation.identify.predict_axis`), on the same rows.

The twin flies in still air (the autopilot's wind estimate moves the aircraft over the
ground, not the rates).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd

from fdd_harness import versions
from fdd_harness.aircraft import load_aircraft
from fdd_harness.alfa.benchmark import (
    SEQUENTIAL,
    BenchmarkSettings,
    Healthy,
    checked_out,
    failure_type,
    per_axis_arx,
    prepare_flights,
    threshold_protocol,
    thresholds_from,
)
from fdd_harness.alfa.degrade import degrade_to_alfa
from fdd_harness.alfa.importer import import_folder
from fdd_harness.config import ConfigError, read_yaml
from fdd_harness.detectors import registry
from fdd_harness.detectors.base import Record, run_detector
from fdd_harness.detectors.sequential import THRESHOLDS, SequentialSettings
from fdd_harness.estimation.arx import PerAxisArxFile
from fdd_harness.estimation.identify import FitCache, healthy_mask, predict_axis
from fdd_harness.estimation.onboard import OnboardModel, load_onboard_model
from fdd_harness.flight.air import SEVERITY, Air, Turbulence
from fdd_harness.flight.autopilot import PID
from fdd_harness.flight.faults import make_fault
from fdd_harness.flight.fly import FlightPlan, fly
from fdd_harness.flight.plant import TX, Commands, Plant, PlantError
from fdd_harness.flight.sensors import MX, NoiseStd
from fdd_harness.flight.tecs import Waypoint
from fdd_harness.flight_log import log_from_table
from fdd_harness.output.record import replace_dir, write_json
from fdd_harness.scoring import score_run, true_modes
from fdd_harness.vocabulary import surfaces_of_modes

#: the aircraft whose real flights ALFA holds, and so the twin compared with them: the
#: real-log detector's default aircraft
DEFAULT_TWIN = SequentialSettings.DEFAULT_AIRCRAFT
#: each ALFA failure type is flown this many times on the twin, seeded from this
FLIGHTS_PER_TYPE, TWIN_SEED = 5, 20261219
#: the window lengths the twin is judged on (s)
WINDOWS_S = (2.0, 5.0)
#: the rates compared, per axis: (the log's column, the twin's truth column)
AXES = {"roll": ("meas_p_rad_s", "p_rad_s"), "pitch": ("meas_q_rad_s", "q_rad_s"),
        "yaw": ("meas_r_rad_s", "r_rad_s")}
#: the ARX model's axis that predicts each
ARX_AXES = {"roll": "roll", "pitch": "pitch", "yaw": "yaw"}


#: a rate that varies less than this over the windows has no R^2 (the IMU's resolution)
MIN_RATE_STD_RAD_S = 1e-3


@dataclass(frozen=True)
class Window:
    flight: str
    length_s: float
    k0: int  # the first row
    k1: int  # one past the last row


def windows(log_t_s: np.ndarray, mask: np.ndarray, length_s: float,
            dt_s: float) -> list[tuple[int, int]]:
    """Consecutive windows of ``length_s`` inside runs of ``mask``, one after another."""
    n = int(round(length_s / dt_s))
    out: list[tuple[int, int]] = []
    k = 0
    m = np.asarray(mask, dtype=bool)
    while k + n <= len(m):
        if m[k:k + n].all():
            out.append((k, k + n))
            k += n
        else:
            k += 1
    return out


def airspeed_of(log: Mapping[str, np.ndarray]) -> np.ndarray:
    """The airspeed a log shows: the pitot's where the flight has one, else the velocity
    over the ground less the autopilot's wind estimate (both rotated from the body)."""
    a = log.get("meas_airspeed_mps")
    if a is not None and np.isfinite(np.asarray(a, dtype=float)).all():
        return np.asarray(a, dtype=float)
    phi, th, psi = (np.asarray(log[c], dtype=float) for c in
                    ("meas_phi_rad", "meas_theta_rad", "meas_psi_rad"))
    u, v, w = (np.asarray(log[c], dtype=float) for c in ("meas_u_mps", "meas_v_mps",
                                                          "meas_w_mps"))
    cph, sph, cth, sth, cps, sps = (np.cos(phi), np.sin(phi), np.cos(th), np.sin(th),
                                    np.cos(psi), np.sin(psi))
    vn = cth * cps * u + (sph * sth * cps - cph * sps) * v + (cph * sth * cps + sph * sps) * w
    ve = cth * sps * u + (sph * sth * sps + cph * cps) * v + (cph * sth * sps - sph * cps) * w
    vd = -sth * u + sph * cth * v + cph * cth * w
    wn = np.nan_to_num(np.asarray(log["wind_n_mps"], dtype=float))
    we = np.nan_to_num(np.asarray(log["wind_e_mps"], dtype=float))
    return np.sqrt((vn - wn) ** 2 + (ve - we) ** 2 + vd**2)


class TwinReplay:
    """The twin, started and driven window by window."""

    def __init__(self, aircraft: str, dt_s: float = 0.01) -> None:
        self.craft = load_aircraft(aircraft)
        self.aircraft = aircraft
        self.plant = Plant(aircraft, dt_s)
        law = self.craft.spec.autopilot
        self.pitch = PID.of(law.pitch)
        self.stops = self.craft.spec.command_stops_rad
        self.dt_s = dt_s
        om = self.craft.onboard_model_file(("rigid_body_6dof",))

        self._prm = load_onboard_model(om).data.parameters

    def _cl_per_g(self, v_mps: float, altitude_m: float) -> float:
        """Angle of attack (rad) per g of load factor at this speed: the level lift
        coefficient over the lift slope (the aircraft's onboard model's mass, wing and
        slope; density of the standard atmosphere)."""
        prm = self._prm
        rho = 1.225 * (1 - 2.25577e-5 * altitude_m) ** 4.2559
        cl = 2 * prm.mass_kg * prm.gravity_mps2 / (rho * v_mps**2 * prm.wing_area_m2)
        return cl / prm.CLalpha_per_rad

    def fly(self, log: Mapping[str, np.ndarray], airspeed: np.ndarray, k0: int, k1: int,
            log_dt_s: float) -> np.ndarray | None:
        """The twin's truth at rows k0..k1-1 of the log (None where it cannot trim there)."""
        if not self.plant.fresh:  # each window from a fresh plant: no window depends on
            self.plant = Plant(self.aircraft, self.dt_s)  # the one flown before it
        p = self.plant
        v0 = float(airspeed[k0])
        h0 = float(log["vfr_altitude_m"][k0])
        try:
            trim = p.trim(v0, h0)
        except PlantError:
            return None
        # the angle of attack of the window's load factor (a turn's 1 / cos(bank)), from the
        # level trim's: the lift coefficient grows with it along the twin's lift slope
        phi0 = float(log["meas_phi_rad"][k0])
        n_load = 1.0 / max(math.cos(phi0), 0.3)
        alpha0 = math.radians(trim.alpha_deg) + (n_load - 1.0) * self._cl_per_g(v0, h0)
        try:
            p.restart(airspeed_mps=v0, altitude_m=h0, alpha_rad=alpha0,
                      **{s: float(log[f"meas_{s}"][k0]) for s in
                         ("phi_rad", "theta_rad", "p_rad_s", "q_rad_s", "r_rad_s")})
        except PlantError:
            return None
        steps = int(round(log_dt_s / self.dt_s))
        out = np.full((k1 - k0, len(TX)), np.nan)
        truth = p.truth()
        out[0] = truth
        ail_lim, elev_lim, rud_lim = self.stops
        # the elevator that balances the window's angle of attack and pitch rate, from the
        # level trim's (the onboard model's pitch derivatives): the pitch loop starts there
        prm = self._prm
        q_hat = float(log["meas_q_rad_s"][k0]) * prm.chord_m / (2 * v0)
        de_trim = math.radians(trim.elevator_deg) - (
            prm.Cmalpha_per_rad * (alpha0 - math.radians(trim.alpha_deg))
            + prm.Cmq * q_hat) / prm.Cmde_per_rad
        g = self.pitch
        integ = 0.0
        bound = g.integral_limit / abs(g.ki) if g.ki else math.inf
        for k in range(k0, k1 - 1):
            da = float(np.clip(log["aileron_cmd_rad"][k], -ail_lim, ail_lim))
            dr = float(np.clip(log["rudder_cmd_rad"][k], -rud_lim, rud_lim))
            thr = float(np.clip(log["vfr_throttle_out"][k], 0.0, 1.0))
            demand = float(log["pitch_demand_rad"][k])
            for _ in range(steps):
                e = demand - truth[TX["theta_rad"]]
                integ = min(max(integ + e * self.dt_s, -bound), bound)
                de = de_trim + g.kp * e + g.ki * integ - g.kd * truth[TX["q_rad_s"]]
                status = p.step_into(Commands(da, min(max(de, -elev_lim), elev_lim), dr, thr),
                                     truth)
                if status != "ok" and not status.startswith("envelope"):
                    return out
            out[k + 1 - k0] = truth
        return out


def _pooled_r2(y: list[np.ndarray], yhat: list[np.ndarray]) -> float | None:
    if not y:
        return None
    yy, hh = np.concatenate(y), np.concatenate(yhat)
    ok = np.isfinite(yy) & np.isfinite(hh)
    if ok.sum() < 3:
        return None
    yy, hh = yy[ok], hh[ok]
    sst = float(np.sum((yy - yy.mean()) ** 2))
    # a log whose rate does not vary (below the IMU's 0.001 rad/s resolution) has no R^2
    return round(1.0 - float(np.sum((yy - hh) ** 2)) / sst, 4) if (
        sst > len(yy) * MIN_RATE_STD_RAD_S**2) else None


def compare(logs: Mapping[str, Mapping[str, Any]], arx: PerAxisArxFile,
            aircraft: str = DEFAULT_TWIN, windows_s: Sequence[float] = WINDOWS_S,
            log_dt_s: float = 0.1, progress=None,
            groups: Mapping[str, Sequence[str]] | None = None) -> dict[str, Any]:
    """R^2 of the twin and of the ARX model's free run, per axis and window length, pooled
    over every flight's windows (``axes``), per flight (``flights``) and over each of
    ``groups`` (name -> its flights; each window is flown once). ``logs``: flight ->
    {"columns": the log's columns, "onsets_s": its failure onsets}."""
    twin = TwinReplay(aircraft)
    env = twin.craft.spec.envelope  # a window is flown inside the aircraft's envelope
    skipped: dict[str, int] = {}
    per_flight: dict[str, dict] = {}
    for name in sorted(logs):
        cols = {k: np.asarray(v) for k, v in logs[name]["columns"].items()}
        mask = healthy_mask(cols, logs[name]["onsets_s"], log_dt_s)
        v = airspeed_of(cols)
        usable = mask & np.isfinite(v) & (v > env.airspeed_min_mps) & (
            v < env.airspeed_max_mps)
        for col in ("aileron_cmd_rad", "rudder_cmd_rad", "vfr_throttle_out",
                    "pitch_demand_rad"):
            usable &= np.isfinite(np.asarray(cols[col], dtype=float))
        per_flight[name] = {}
        for w_s in windows_s:
            key = f"{w_s:g}"
            for (k0, k1) in windows(cols["t_s"], usable, w_s, log_dt_s):
                sim = twin.fly(cols, v, k0, k1, log_dt_s)
                if sim is None:  # no trim at the window's speed and height
                    skipped[key] = skipped.get(key, 0) + 1
                    continue
                wmask = np.zeros(len(mask), dtype=bool)
                wmask[k0:k1] = True
                for ax, (log_col, truth_col) in AXES.items():
                    pred = predict_axis(cols, arx.axes[ARX_AXES[ax]], wmask)
                    rows = pred.k + 1
                    y = np.asarray(cols[log_col], dtype=float)[rows]
                    yt = sim[rows - k0, TX[truth_col]]
                    b = per_flight[name].setdefault(ax, {}).setdefault(
                        key, {"y": [], "twin": [], "arx": [], "windows": 0})
                    b["y"].append(y)
                    b["twin"].append(yt)
                    b["arx"].append(pred.free_run)
                    b["windows"] += 1
            if progress is not None:
                progress(name, w_s)

    def table(names: Sequence[str]) -> dict:
        """The windows of ``names`` pooled, per axis and window length."""
        out: dict = {}
        for ax in AXES:
            for w_s in windows_s:
                key = f"{w_s:g}"
                parts = [per_flight[n][ax][key] for n in names
                         if key in per_flight[n].get(ax, {})]
                if not parts:
                    continue
                y = [x for p in parts for x in p["y"]]
                out.setdefault(ax, {})[key] = {
                    "twin_r2": _pooled_r2(y, [x for p in parts for x in p["twin"]]),
                    "arx_r2": _pooled_r2(y, [x for p in parts for x in p["arx"]]),
                    "n": int(sum(len(x) for x in y)),
                    "windows": sum(p["windows"] for p in parts)}
        return out

    return {"axes": table(sorted(per_flight)),
            "flights": {n: table([n]) for n in per_flight},
            "groups": {g: table(list(names)) for g, names in (groups or {}).items()},
            "windows_not_trimmed": skipped}


def calibration_flights(aircraft: str) -> list[str]:
    """The flights the aircraft's twin was calibrated on (its ``calibration_fit.yaml``;
    empty when it has none)."""

    path = load_aircraft(aircraft).folder / "calibration_fit.yaml"
    if not path.is_file():
        return []
    data = read_yaml(path, "a calibration file")
    return list(((data or {}).get("flights_calibrated_on") or {}).get("names") or [])


COMMANDS_NOTE = ("aileron and rudder: the log's rebuilt commands; throttle: the logged "
                 "throttle output (vfr_hud; healthy windows only, where it is the command); "
                 "elevator: not logged, so the twin's own pitch loop (its autopilot's pitch "
                 "gains) flies the logged pitch demand; still air")


def twin_against_real(alfa_dir, aircraft: str = DEFAULT_TWIN, arx_model=None,
                      windows_s: Sequence[float] = WINDOWS_S, progress=None,
                      flights_per_type: int = FLIGHTS_PER_TYPE,
                      seed: int = TWIN_SEED) -> dict[str, Any]:
    """The whole comparison of :func:`compare` over every ALFA sequence under ``alfa_dir``:
    the ARX model is ``arx_model`` (an :class:`OnboardModel` of structure per_axis_arx) or,
    by default, the one identified on the flights the twin was calibrated on (so neither saw
    the others). Pooled tables over every flight and over the flights the twin was not
    calibrated on; then every failure type on the twin beside the real flights
    (:func:`failure_types`, ``flights_per_type`` flights each from ``seed``; 0: none)."""

    flights = import_folder(alfa_dir)
    logs = {f.name: {"columns": {c: f.log[c].to_numpy() for c in f.log.columns},
                     "onsets_s": [float(x["onset_s"]) for x in f.record.get("failures", [])]}
            for f in flights}
    calibrated = [n for n in calibration_flights(aircraft) if n in logs]
    if arx_model is None:
        cols = {n: v["columns"] for n, v in logs.items()}
        masks = {n: healthy_mask(v["columns"], v["onsets_s"], 0.1) for n, v in logs.items()}
        fit_on = calibrated or sorted(logs)
        arx = FitCache({n: cols[n] for n in fit_on}, {n: masks[n] for n in fit_on}).model()
        model_note = {"identified_on": "the flights the twin was calibrated on" if calibrated
                      else "every flight (the twin names no calibration flights)",
                      "flights": len(fit_on)}
    else:
        arx = arx_model.data
        model_note = {"file": str(arx_model.path), "sha256": arx_model.sha256,
                      "fitted_on": list(arx.fitted_on)}
    held = [n for n in sorted(logs) if n not in set(calibrated)]
    split = calibrated and held
    res = compare(logs, arx, aircraft, windows_s, progress=progress,
                  groups={"not_calibrated_on": held} if split else None)
    types = None
    if flights_per_type > 0:
        types = failure_types(prepare_flights(flights), calibrated or sorted(logs), arx,
                              aircraft, flights_per_type, seed)
    return {"aircraft": aircraft, "seed": int(seed), "versions": versions(),
            "windows_s": list(windows_s),
            "flights_calibrated_on": calibrated, "flights_not_calibrated_on": held,
            "arx_model": model_note, "commands": COMMANDS_NOTE,
            "axes": res["axes"], "windows_not_trimmed": res["windows_not_trimmed"],
            "axes_not_calibrated_on": res["groups"]["not_calibrated_on"] if split else None,
            "flights": res["flights"], "failure_types": types}


# ---------------------------------------------------------------------------------------------
# Every ALFA failure type on the twin, scored as on the real flights

#: ALFA's failure types as faults on the twin: type -> (surface, kind, fields) per variant
#: (the variants alternate over the seeds: left and right aileron, rudder left and right)
TWIN_FAILURES: dict[str, list[tuple[str, str, dict[str, float]]]] = {
    "one_aileron_stuck": [("left_aileron", "lock_in_place", {"position_deg": 0.0}),
                          ("right_aileron", "lock_in_place", {"position_deg": 0.0})],
    "both_ailerons_stuck": [("aileron", "lock_in_place", {"position_deg": 0.0})],
    "elevator_stuck": [("elevator", "lock_in_place", {"position_deg": 0.0})],
    "rudder_hard_over": [("rudder", "hard_over", {"position_deg": -1.0}),
                         ("rudder", "hard_over", {"position_deg": 1.0})],
    "rudder_stuck": [("rudder", "lock_in_place", {"position_deg": 0.0})],
    "engine_off": [("engine", "engine_off", {})],
}
#: the twin's flights: ALFA's AUTO pattern (a 400 x 250 m loop at 15.5 m/s, 100 m above a
#: field at ALFA's ~300 m), light turbulence, the failure at ONSET_S for FAILURE_S
TWIN_FLIGHT_S, ONSET_S, FAILURE_S = 80.0, 50.0, 15.0
TWIN_ALTITUDE_M, TWIN_AIRSPEED_MPS = 400.0, 15.5
PATTERN = ((400.0, 0.0), (400.0, 250.0), (0.0, 250.0), (0.0, 0.0))
def twin_columns(rec) -> dict[str, np.ndarray]:
    """A twin flight's columns as its onboard log has them before ALFA's logging: the noisy
    states, the aileron and rudder commands, and the log's other channels (the attitude
    demands, the IMU's specific force, the climb rate: :func:`fdd_harness.flight.fly.
    log_channels`)."""

    cols = {"t_s": rec.t_s}
    for name in ("u_mps", "v_mps", "w_mps", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad",
                 "theta_rad"):
        cols[f"meas_{name}"] = rec.meas[:, MX[name]]
    cols["aileron_cmd_rad"], cols["rudder_cmd_rad"] = rec.cmd[:, 0], rec.cmd[:, 2]
    cols.update(rec.channels)
    return cols


def fly_failure(aircraft: str, surface: str, kind: str, fields: Mapping[str, float],
                seed: int):
    """One twin flight of a failure (ALFA's pattern), as ALFA logs it: (the degraded log's
    columns, the fault)."""

    craft = load_aircraft(aircraft)
    ss = np.random.SeedSequence(seed)
    rng_log = np.random.default_rng(ss.spawn(1)[0])
    start = ONSET_S + float(rng_log.uniform(-10.0, 10.0))
    fault = make_fault(craft, surface=surface, kind=kind, start_s=start,
                       end_s=start + FAILURE_S, **fields)
    k = int(rng_log.integers(len(PATTERN)))  # where in the loop the flight starts
    wps = tuple(Waypoint(n, e) for n, e in PATTERN[k:] + PATTERN[:k])
    plan = FlightPlan(aircraft=aircraft, duration_s=TWIN_FLIGHT_S,
                      airspeed_mps=TWIN_AIRSPEED_MPS, altitude_m=TWIN_ALTITUDE_M,
                      faults=(fault,), noise=NoiseStd(0.05, 0.1, 0.1),
                      air=Air(turbulence=Turbulence("light", SEVERITY["light"][0])),
                      waypoints=wps)
    rec = fly(Plant(aircraft), plan, ss)
    cols = twin_columns(rec)
    cols["true_mode"] = true_modes(rec.t_s, [fault])
    return degrade_to_alfa(cols, float(rec.t_s[1] - rec.t_s[0]), rng_log), fault, rec.status


def _with_thresholds(base: SequentialSettings, th: Mapping[str, float]) -> SequentialSettings:
    return base.model_copy(update={THRESHOLDS[k]: float(v) for k, v in th.items()})


def failure_types(real: Sequence[Any], calibrated: Sequence[str], arx: PerAxisArxFile,
                  aircraft: str = DEFAULT_TWIN, flights_per_type: int = FLIGHTS_PER_TYPE,
                  seed: int = TWIN_SEED) -> dict[str, Any]:
    """Each failure type flown on the twin (``flights_per_type`` seeded flights, degraded to
    ALFA's logging) and scored with alfa_sequential at the thresholds chosen on the real
    calibration flights by the benchmark's default rule (:func:`fdd_harness.alfa.benchmark.
    thresholds_from`), beside the real flights of that type scored with the same model and
    thresholds. ``real``: the real flights (:func:`fdd_harness.alfa.benchmark.
    prepare_flights`)."""
    rule = BenchmarkSettings()
    det = registry.get(SEQUENTIAL)
    model = OnboardModel.from_data(arx, "(identified on the twin's calibration flights)")
    keys = list(THRESHOLDS)
    base = SequentialSettings()
    big = _with_thresholds(base, dict.fromkeys(keys, 1e12))
    by = {f.name: f for f in real}
    healthy = [Healthy.of(run_detector(det, big, by[n].record, model), by[n], keys)
               for n in calibrated if n in by]
    th = thresholds_from(healthy, rule, rule.threshold_floor_nats)
    settings = _with_thresholds(base, th)

    def score(record, faults):
        res = run_detector(det, settings, record, model)
        run = score_run(record.t_s, res.declared_modes, faults, skip_initial_s=0.0,
                        clear_grace_s=2.0, surfaces=surfaces_of_modes(res.modes))
        return run

    def tally(rows):
        delays = [r["delay_s"] for r in rows if r["delay_s"] is not None]
        return {"n": len(rows), "detected": sum(r["detected"] for r in rows),
                "isolated": sum(r["isolated"] for r in rows),
                "mean_delay_s": round(float(np.mean(delays)), 3) if delays else None,
                "max_delay_s": round(float(np.max(delays)), 3) if delays else None,
                "flights": rows}

    real_rows: dict[str, list] = {}
    for f in real:
        if not f.faults:
            continue
        run = score(f.record, f.faults)
        for row in run.faults:
            t = failure_type(row)
            real_rows.setdefault(t, []).append({
                "flight": f.name, "calibrated_on": f.name in calibrated,
                "detected": bool(row.detected), "isolated": bool(row.isolated),
                "delay_s": row.detection_delay_s})
    twin_rows: dict[str, list] = {}
    for i, (t, variants) in enumerate(TWIN_FAILURES.items()):
        for j in range(flights_per_type):
            surface, kind, fields = variants[j % len(variants)]
            s = seed + 1000 * i + j
            cols, fault, status = fly_failure(aircraft, surface, kind, fields, s)
            log = log_from_table(pd.DataFrame(cols), f"twin {t} seed {s}")
            rec = log.record
            rec = Record(rec.t_s, rec.meas, rec.cmd, 0.1, rec.channels)
            ns = SimpleNamespace(surface=surface, kind=kind, start_s=fault.start_s,
                                 end_s=min(fault.end_s, float(rec.t_s[-1])))
            row = score(rec, (ns,)).faults[0]
            twin_rows.setdefault(t, []).append({
                "seed": s, "surface": surface, "kind": kind, "status": status,
                "onset_s": round(fault.start_s, 3), "detected": bool(row.detected),
                "isolated": bool(row.isolated), "delay_s": row.detection_delay_s})
    out = {}
    for t in TWIN_FAILURES:
        tw, rl = tally(twin_rows.get(t, [])), tally(real_rows.get(t, []))
        ratio = (round(tw["mean_delay_s"] / rl["mean_delay_s"], 3)
                 if tw["mean_delay_s"] and rl["mean_delay_s"] else None)
        out[t] = {"twin": tw, "real": rl, "delay_ratio_twin_to_real": ratio}
    return {"detector": SEQUENTIAL, "thresholds": {THRESHOLDS[k]: round(v, 4)
                                                   for k, v in th.items()},
            "thresholds_from": f"the healthy samples of the {len(healthy)} calibration "
                               f"flights ({threshold_protocol(rule, 'these flights')}, "
                               "at least "
                               f"{rule.threshold_floor_nats:g} nats)",
            "twin_flights": {"per_type": flights_per_type, "seed": seed,
                             "duration_s": TWIN_FLIGHT_S, "onset_s": f"{ONSET_S} +- 10",
                             "failure_s": FAILURE_S, "air": "light turbulence",
                             "pattern_m": [list(p) for p in PATTERN],
                             "airspeed_mps": TWIN_AIRSPEED_MPS,
                             "altitude_m": TWIN_ALTITUDE_M,
                             "logging": "degraded to ALFA's (fdd_harness.alfa.degrade)"},
            "types": out}


def twin_to(alfa_dir: str | Path, out: str | Path | None = None, *,
            aircraft: str | None = None, onboard_model: str | Path | None = None,
            flights_per_type: int | None = None, seed: int | None = None,
            progress=None) -> dict[str, Any]:
    """The comparison as the API and the command line run it (:func:`fdd_harness.api.
    alfa_twin`): the aircraft checked to be a real-log aircraft's twin, the model file a
    per-axis ARX model's, ``out`` checked and replaced whole at the end (or None for the
    summary alone)."""
    aircraft = DEFAULT_TWIN if aircraft is None else aircraft
    craft = load_aircraft(aircraft)  # ConfigError naming the aircraft file
    if not craft.spec.engine.fault_hook or "per_axis_arx" not in craft.spec.onboard_models:
        raise ConfigError([f"aircraft {aircraft}: expected the twin of a real-log aircraft "
                           "(an engine hook and a per_axis_arx onboard model in its "
                           "aircraft.yaml), as carbonz_t28"])
    model = per_axis_arx(onboard_model, "the twin is compared with a per_axis_arx model")
    target = checked_out(out, "alfa_twin")
    summary = twin_against_real(
        alfa_dir, aircraft, model, progress=progress,
        flights_per_type=FLIGHTS_PER_TYPE if flights_per_type is None
        else flights_per_type, seed=TWIN_SEED if seed is None else seed)
    if target is not None:
        from fdd_harness.output.twin_report import plot_twin  # matplotlib late, on purpose

        with replace_dir(target, "alfa_twin") as stage:
            write_json(stage / "summary.json", summary)
            plot_twin(summary, stage / "plots")
    return summary
