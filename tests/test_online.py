"""The estimator online: fed one sample at a time it gives the whole-record path's results,
bit for bit, for every detector."""

import math

import numpy as np
import pytest

from fdd_harness.detectors import (
    OnlineDetector,
    Record,
    get,
    names,
    run_detector,
    run_online,
    settings_for,
)
from fdd_harness.estimation.inputs import (
    MIN_SCALED_AIRSPEED_MPS,
    level_wind,
    model_inputs,
    turbulence_intensity,
)
from fdd_harness.estimation.model import wind_from_air_data
from fdd_harness.estimation.onboard import aircraft_model
from fdd_harness.flight.fly import FlightPlan, fly
from fdd_harness.signals import MX
from helpers import fault

FOUR = ["none", "aileron", "elevator", "aileron+elevator"]
#: the detectors that fly the rigid-body model (the real-log detectors run on their own
#: models at a log's step: tests/test_log_detectors.py)
METHODS = tuple(n for n in names() if "rigid_body_6dof" in get(n).settings.MODEL_STRUCTURES)
MODEL = aircraft_model("arcaa_uas")


def _flight(turbulence: bool) -> Record:
    from fdd_harness.flight.air import Air, Turbulence
    from fdd_harness.flight.plant import Plant

    air = Air(wind_ned_mps=(3.0, -2.0, 0.0),
              turbulence=Turbulence("light", 7.7) if turbulence else None)
    lock = fault("aileron", "lock_in_place", 10.0, 16.0, position_rad=math.radians(3.0))
    rec = fly(Plant(), FlightPlan(duration_s=20.0, faults=(lock,), air=air),
              np.random.SeedSequence(3))
    return Record(rec.t_s, rec.meas, rec.cmd, 0.01)


@pytest.fixture(scope="module")
def record():
    """Steady wind (risen by 5 s), a 3 deg aileron lock over [10, 16] s."""
    return _flight(False)


@pytest.fixture(scope="module")
def rough():
    """The same in light turbulence (the adaptive process noise at work)."""
    return _flight(True)


@pytest.mark.parametrize("air", ["record", "rough"])
@pytest.mark.parametrize("modes", [FOUR[:3], FOUR])
@pytest.mark.parametrize("method", METHODS)
def test_online_equals_the_whole_record_bit_for_bit(request, air, method, modes):
    record = request.getfixturevalue(air)
    cfg = settings_for(method, modes=modes)
    assert cfg.air_relative and cfg.turbulence_q_velocity_per_mps > 0  # the robust inputs
    whole = run_detector(get(method), cfg, record, MODEL)
    online = run_online(get(method), cfg, record, MODEL)
    assert len(online) == record.n
    np.testing.assert_array_equal([s.declared for s in online], whole.declared_modes)
    np.testing.assert_array_equal(np.array([s.fused for s in online]), whole.fused)
    for surf, est in whole.surfaces.items():
        np.testing.assert_array_equal([s.surfaces[surf] for s in online], est)
    for stage, arr in whole.probabilities.items():
        np.testing.assert_array_equal(np.array([getattr(s, stage) for s in online]), arr)
    assert set(online[-1].signals) == set(whole.signals)  # the residual tests' statistics
    for name, arr in whole.signals.items():
        np.testing.assert_array_equal([s.signals[name] for s in online], arr)
    if air == "record":  # the compared stretch is not idle: a fault is declared
        assert (whole.declared_modes != "none").any()


def test_compiled_inputs_equal_their_numpy_statement(rough):
    """The compiled running sums are the numpy moving averages (docs/estimator.md)."""
    from fdd_harness.estimation import classifier as clf

    cfg = settings_for()
    c = model_inputs(rough.meas, rough.cmd, cfg.input_settings(), 0.01)
    m = rough.meas
    wind = wind_from_air_data(m[:, :3], m[:, MX["airspeed_mps"]], m[:, MX["alpha_rad"]],
                              m[:, MX["beta_rad"]])
    prev = np.vstack([wind[:1], wind[:-1]])
    np.testing.assert_array_equal(
        c[:, 4:7], clf.moving_average(prev, int(round(cfg.air_smooth_s / 0.01))))
    level = level_wind(m, wind, 0.01)
    sigma = turbulence_intensity(np.vstack([level[:1], level[:-1]]), cfg, 0.01)
    q = cfg.q_velocity_mps
    np.testing.assert_array_equal(c[:, 7], (q + cfg.turbulence_q_velocity_per_mps * sigma)**2
                                  - q**2)
    for j in range(3):  # each rate's gain weighted per axis
        b = cfg.q_rate_rad_s + cfg.turbulence_q_rate_per_m * cfg.turbulence_rate_axes[j] * sigma
        np.testing.assert_array_equal(c[:, 8 + j], b**2 - cfg.q_rate_rad_s**2)
    # what the gate and the confirmation read: the intensity as the surface offset it is
    # worth at the reference airspeed (docs/estimator.md, "Turbulence and the airspeed")
    v_ref = cfg.turbulence_reference_airspeed_mps
    assert v_ref == 30.0
    np.testing.assert_array_equal(
        c[:, 11], sigma * (v_ref / np.maximum(m[:, MX["airspeed_mps"]], MIN_SCALED_AIRSPEED_MPS)))
    assert sigma.max() > 0  # the turbulence is seen


def test_online_refuses_a_sample_of_the_wrong_shape(record):
    det = OnlineDetector(get("mmae_ukf"), settings_for(), MODEL, 0.01)
    with pytest.raises(ValueError):
        det.step(record.meas[0, :5], record.cmd[0])
