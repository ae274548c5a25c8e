"""The air and the manoeuvres on the real JSBSim plant: seeded turbulence, steady wind,
gusts, scheduled targets; and the scenario contract's refusals."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from fdd_harness.config import ConfigError
from fdd_harness.experiments.scenario import validate_mapping
from fdd_harness.experiments.simulate import run_scenario
from helpers import main_in_process

BASE = {"name": "air", "duration_s": 40, "seed": 5,
        "initial": {"airspeed_mps": 30, "altitude_m": 300}}


def fly(**extra):
    out = run_scenario(validate_mapping({**BASE, **extra}, "t"))
    assert out.ok, out.summary.get("reason")
    return out.frame, out.summary


@pytest.mark.slow
def test_turbulence_is_seeded_from_the_run_seed():
    env = {"turbulence": {"severity": "moderate"}}
    a, _ = fly(environment=env)
    b, _ = fly(environment=env)
    c, _ = fly(environment=env, seed=6)
    for col in ("true_wind_north_mps", "true_wind_down_mps", "true_p_rad_s"):
        np.testing.assert_array_equal(a[col], b[col])
    assert not np.allclose(a["true_wind_down_mps"], c["true_wind_down_mps"])
    # it is turbulence: the air moves by about a metre a second
    assert 0.3 < np.std(a["true_wind_down_mps"]) < 5.0
    # and a severe one moves it more than a light one
    light, _ = fly(environment={"turbulence": {"severity": "light"}})
    severe, _ = fly(environment={"turbulence": {"severity": "severe"}})
    assert np.std(severe["true_wind_north_mps"]) > 1.5 * np.std(light["true_wind_north_mps"])


@pytest.mark.slow
def test_steady_wind_moves_the_ground_speed_not_the_airspeed():
    still, _ = fly()
    windy, s = fly(environment={"wind_ned_mps": [0.0, 8.0, 0.0]})
    assert s["config"]["environment"]["wind_ned_mps"] == [0.0, 8.0, 0.0]
    late = slice(2000, None)  # settled
    # the airspeed is held as in still air ...
    assert abs(np.mean(windy["true_airspeed_mps"][late]) - 30.0) < 0.2
    # ... and the ground velocity is the air's velocity plus the wind
    assert np.allclose(windy["true_wind_east_mps"][late], 8.0, atol=1e-6)
    ground = np.hypot(windy["true_v_north_mps"], windy["true_v_east_mps"])
    still_ground = np.hypot(still["true_v_north_mps"], still["true_v_east_mps"])
    # the ground velocity minus the wind is the air-relative velocity: its size is the
    # airspeed JSBSim reports
    air_n = windy["true_v_north_mps"] - windy["true_wind_north_mps"]
    air_e = windy["true_v_east_mps"] - windy["true_wind_east_mps"]
    air_d = windy["true_v_down_mps"] - windy["true_wind_down_mps"]
    assert np.allclose(np.sqrt(air_n**2 + air_e**2 + air_d**2)[late],
                       windy["true_airspeed_mps"][late], atol=0.05)
    assert abs(np.mean(ground[late]) - np.mean(still_ground[late])) > 0.5


@pytest.mark.slow
def test_gust_raises_alpha_in_the_record():
    from fdd_harness.experiments.plan import flight_plan
    from fdd_harness.flight.fly import fly as fly_record
    from fdd_harness.flight.plant import TX, Plant

    gust = {"start_s": 20, "rise_s": 1.0, "hold_s": 1.0, "fall_s": 1.0, "magnitude_mps": 4,
            "direction_ned": [0, 0, -1]}
    plan = flight_plan(validate_mapping({**BASE, "duration_s": 30}, "t"))
    gusty_plan = flight_plan(validate_mapping({**BASE, "duration_s": 30, "environment": {
        "gusts": [gust]}}, "t"))
    assert plan.air.still and not gusty_plan.air.still
    still = fly_record(Plant(), plan, np.random.SeedSequence(1))
    gusty = fly_record(Plant(), gusty_plan, np.random.SeedSequence(1))
    t = still.t_s
    d_alpha = np.degrees(gusty.truth[:, TX["alpha_rad"]] - still.truth[:, TX["alpha_rad"]])
    assert np.abs(d_alpha[t < 19.99]).max() < 1e-9
    peak = np.argmax(d_alpha)
    # measured: +1.2 deg (a step would give atan(4 / 30) = 7.6 deg; over a 1 s ramp the
    # aircraft follows the air part of the way)
    assert 20.0 < t[peak] < 23.5 and d_alpha[peak] > 0.6
    w_down = gusty.truth[:, TX["wind_down_mps"]]
    assert np.allclose(w_down[t < 19.99], 0.0) and w_down.min() == pytest.approx(-4.0,
                                                                                abs=0.05)


@pytest.mark.slow
def test_a_scheduled_turn_reaches_its_bank_and_holds_altitude():
    sched = [{"at_s": 10, "roll_deg": 25}, {"at_s": 35, "roll_deg": 0}]
    f, s = fly(autopilot={"schedule": sched})
    t = f["t_s"]
    held = (t > 20) & (t < 35)
    assert abs(np.degrees(np.mean(f["true_phi_rad"][held])) - 25.0) < 1.5
    assert np.max(np.abs(f["true_altitude_m"][t > 5] - 300.0)) < 15.0
    assert abs(np.degrees(f["true_phi_rad"][t < 10]).max()) < 1.0
    # a climb and a speed change reach their targets
    f, _ = fly(duration_s=80, autopilot={"schedule": [{"at_s": 10, "altitude_m": 330,
                                                      "airspeed_mps": 35}]})
    late = f["t_s"] > 70
    assert abs(np.mean(f["true_altitude_m"][late]) - 330) < 3.0
    assert abs(np.mean(f["true_airspeed_mps"][late]) - 35) < 1.0


BAD = {
    "unknown severity": ({"environment": {"turbulence": {"severity": "extreme"}}},
                         "environment.turbulence.severity"),
    "negative wind at 6 m": (
        {"environment": {"turbulence": {"severity": "light", "wind_at_6m_mps": -1}}},
        "wind_at_6m_mps"),
    "negative gust magnitude": (
        {"environment": {"gusts": [{"start_s": 5, "rise_s": 1, "fall_s": 1,
                                    "magnitude_mps": -2, "direction_ned": [0, 0, 1]}]}},
        "magnitude_mps"),
    "zero gust direction": (
        {"environment": {"gusts": [{"start_s": 5, "rise_s": 1, "fall_s": 1,
                                    "magnitude_mps": 2, "direction_ned": [0, 0, 0]}]}},
        "direction_ned"),
    "schedule entry after the end": ({"autopilot": {"schedule": [{"at_s": 50,
                                                                  "roll_deg": 10}]}},
                                     "autopilot.schedule.0"),
    "schedule out of order": ({"autopilot": {"schedule": [{"at_s": 20, "roll_deg": 10},
                                                          {"at_s": 10, "roll_deg": 0}]}},
                              "schedule.1"),
    "unknown target": ({"autopilot": {"schedule": [{"at_s": 10, "heading_deg": 90}]}},
                       "heading_deg"),
    "no target": ({"autopilot": {"schedule": [{"at_s": 10}]}}, "at least one"),
    "wind of two components": ({"environment": {"wind_ned_mps": [1.0, 2.0]}},
                               "wind_ned_mps"),
    "unknown environment key": ({"environment": {"rain_mm_h": 3}}, "rain_mm_h"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_environment_and_schedule_values(tmp_path, case):
    change, piece = BAD[case]
    with pytest.raises(ConfigError, match=piece.replace(".", r"\.")):
        validate_mapping({**BASE, **change}, "t")
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({**BASE, **change}))
    r = main_in_process("validate", f)
    assert r.returncode == 2 and piece in r.stderr and "Traceback" not in r.stderr


def test_the_onboard_side_never_loads_the_plant():
    """The detectors' inputs are the measurements and the commands only: importing every
    module of the detectors, the estimation, the flight log, the replay and the ALFA import
    and benchmark (in a fresh interpreter) loads no module of the truth side
    (``fdd_harness.flight``: the plant, the air, the sensors) and not jsbsim."""
    code = """
import importlib, json, pkgutil, sys
import fdd_harness.alfa, fdd_harness.detectors, fdd_harness.estimation
mods = ["fdd_harness.experiments.replay", "fdd_harness.flight_log"]
for pkg in (fdd_harness.alfa, fdd_harness.detectors, fdd_harness.estimation):
    mods += [f"{pkg.__name__}.{m.name}" for m in pkgutil.iter_modules(pkg.__path__)]
for m in mods:
    importlib.import_module(m)
fdd_harness.detectors.names()
def truth():
    return sorted(m for m in sys.modules if m in ("jsbsim", "fdd_harness.flight")
                  or m.startswith("fdd_harness.flight."))
onboard = truth()
import fdd_harness.flight.sensors  # the probe sees the truth side where it is loaded
print(json.dumps([len(mods), onboard, truth()]))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    n_modules, onboard, after_sensors = json.loads(r.stdout)
    assert n_modules >= 20 and onboard == []
    assert set(after_sensors) >= {"jsbsim", "fdd_harness.flight.plant"}
