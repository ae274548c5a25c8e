"""Each setting is declared once, in a detector's pydantic model: the bundles the compiled
kernels read (:class:`InputSettings`, the :class:`AdaptiveNoise` and :class:`Lag` of the
model inputs, the classifier's :class:`Chain`) are read from the model by name, with no
default of their own, so a value given or a default changed in the model is what the
kernels get. The scenario's defaults are the flight plan's."""

import dataclasses
import math

import numpy as np
import pytest
from pydantic import Field

from fdd_harness.detectors import get, names, settings_for
from fdd_harness.detectors.base import Context, make_runner
from fdd_harness.detectors.mmae import MmaeUkfSettings
from fdd_harness.detectors.settings import BankSettings, FilterSettings
from fdd_harness.estimation.inputs import (
    NOISE_SETTINGS,
    AdaptiveNoise,
    InputSettings,
    InputsState,
    model_inputs,
)
from fdd_harness.estimation.kernels import CHAIN_SETTINGS, Chain, gate_ages
from fdd_harness.estimation.onboard import OnboardModel, default_params
from fdd_harness.experiments.plan import flight_plan
from fdd_harness.experiments.scenario import validate_mapping
from fdd_harness.flight.fly import FlightPlan
from fdd_harness.signals import MEAS_NAMES

DT = 0.01
INPUT_FIELDS = tuple(f.name for f in dataclasses.fields(InputSettings))
#: every input setting away from its default (and from each preset's value)
CHANGED_INPUTS = {"actuator_tau_s": 0.03, "actuator_rate_limit_rad_s": 4.0,
                  "air_relative": True, "air_smooth_s": 0.3, "q_velocity_mps": 0.006,
                  "q_rate_rad_s": 0.007, "turbulence_q_velocity_per_mps": 0.11,
                  "turbulence_q_rate_per_m": 0.21, "turbulence_rate_axes": [0.9, 0.2, 0.3],
                  "turbulence_window_s": 1.5, "turbulence_smooth_s": 0.4,
                  "turbulence_floor_mps": 0.07, "turbulence_reference_airspeed_mps": 25.0}
#: every classifier setting of the chain away from its default and presets
CHANGED_CHAIN = {"use_alpha_term": False, "probability_floor": 0.002, "ratio_threshold": 9.0,
                 "confirm_probability": 0.9, "confirm_samples": 7,
                 "confirm_samples_per_mps": 3.0, "confirm_decrement": 2,
                 "gate_hold_samples": 40, "gate_latch_samples": 12,
                 "declare_min_offset_deg": 1.5,
                 "declare_offset_per_mps": [2.0, 3.0]}


def own_default(name: str):
    """The default BankSettings declares for a field (no preset applied)."""
    return BankSettings.model_fields[name].get_default(call_default_factory=True)


def bound(cfg: InputSettings) -> list:
    """What the model inputs' kernel is handed from ``cfg`` (its Lag, WindState and
    AdaptiveNoise bundles), flattened to (field, shape, values)."""
    state = InputsState(cfg, DT, len(MEAS_NAMES))
    bundles = state.bind(np.zeros((1, 11)), np.zeros((1, 4)), np.zeros((1, 12)))[2:5]
    return [(f"{type(b).__name__}.{k}", np.shape(v), np.asarray(v).tolist())
            for b in bundles for k, v in zip(b._fields, b, strict=True)]


def test_the_bundles_declare_no_default_and_name_only_settings():
    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(InputSettings))
    assert Chain._field_defaults == {} and AdaptiveNoise._field_defaults == {}
    for name in INPUT_FIELDS:  # a BankSettings field, or what its fields judge
        assert name in BankSettings.model_fields or isinstance(
            getattr(BankSettings, name, None), property), name
    assert set(NOISE_SETTINGS) <= set(INPUT_FIELDS) and len(NOISE_SETTINGS) >= 9
    assert set(CHAIN_SETTINGS) <= set(BankSettings.model_fields)
    assert CHAIN_SETTINGS == ("use_alpha_term", "probability_floor", "ratio_threshold",
                              "confirm_probability", "confirm_samples",
                              "confirm_samples_per_mps", "confirm_decrement",
                              "gate_hold_samples", "gate_latch_samples")


@pytest.mark.parametrize("method", ["mmae_ukf", "imm", "residual_chi2", "surface_estimate"])
def test_every_input_setting_given_reaches_the_kernels(method):
    cfg = settings_for(method, **({k: v for k, v in CHANGED_INPUTS.items()
                                   if k in get(method).settings.model_fields}))
    ins = cfg.input_settings()
    for name in INPUT_FIELDS:
        if name in type(cfg).model_fields or name == "judges_turbulence":
            want = getattr(cfg, name)
            want = tuple(want) if isinstance(want, list) else want
        else:  # a single filter has no gate to scale: BankSettings' own default
            want = own_default(name)
        assert getattr(ins, name) == want and type(getattr(ins, name)) is type(want), name
    assert ins.judges_turbulence and ins.actuator_tau_s == 0.03
    noise = InputsState(ins, DT, len(MEAS_NAMES)).noise
    for name in NOISE_SETTINGS:
        np.testing.assert_array_equal(getattr(noise, name), getattr(ins, name))
    assert noise.q_velocity_var == 0.006**2 and noise.q_rate_var == 0.007**2
    assert noise.smooth_samples == 40.0 and noise.dt_s == DT
    lag = InputsState(ins, DT, len(MEAS_NAMES)).lag
    assert lag.use and lag.gain == 1.0 - math.exp(-DT / 0.03) and lag.step == 4.0 * DT


def test_each_input_setting_changes_what_the_kernel_is_handed():
    """No field of InputSettings is dropped on the way to the kernel: changing any one
    changes the bundles it is handed."""
    base = settings_for("mmae_ukf", preset="paper").input_settings()
    for name, value in CHANGED_INPUTS.items():
        other = dataclasses.replace(base, **{name: tuple(value) if isinstance(value, list)
                                             else value})
        assert bound(other) != bound(base), name
    flipped = dataclasses.replace(base, judges_turbulence=not base.judges_turbulence)
    assert bound(flipped) != bound(base)


def test_a_changed_default_in_the_model_reaches_the_bundles():
    class Changed(MmaeUkfSettings):
        air_smooth_s: float = Field(0.37, gt=0, le=60)
        turbulence_floor_mps: float = Field(0.11, ge=0, le=20)
        confirm_samples: int = Field(13, ge=1, le=100)
        ratio_threshold: float = Field(11.0, gt=1, le=1e12)

    cfg = Changed.model_validate({"method": "mmae_ukf", "preset": "paper"})
    ins = cfg.input_settings()
    assert (ins.air_smooth_s, ins.turbulence_floor_mps) == (0.37, 0.11)
    chain = Chain.of(cfg, np.zeros(3), np.zeros((2, 3)), np.zeros(4, dtype=np.int64),
                     gate_ages(3))
    assert (chain.confirm_samples, chain.ratio_threshold) == (13, 11.0)


@pytest.mark.parametrize("method", ["icra2019_rls", "alfa_sequential"])
def test_a_detector_that_is_no_filter_is_fed_the_commands_as_they_are(method):
    """Its settings have no input field: each is BankSettings' own default, which models
    no actuator, no air data and no adaptive noise."""
    cfg = settings_for(method)
    ins = cfg.input_settings()
    for name in INPUT_FIELDS:
        want = False if name == "judges_turbulence" else own_default(name)
        want = tuple(want) if isinstance(want, list) else want
        assert getattr(ins, name) == want, name
    rng = np.random.default_rng(0)
    meas, cmd = rng.normal(size=(50, 11)), rng.normal(size=(50, 4))
    out = model_inputs(meas, cmd, ins, DT)
    np.testing.assert_array_equal(out[:, :4], cmd)
    assert not out[:, 4:].any()


@pytest.mark.parametrize("method", ["mmae_ukf", "mmae_ekf", "imm"])
def test_every_classifier_setting_given_reaches_the_chain(method):
    cfg = settings_for(method, **CHANGED_CHAIN)
    runner = make_runner(get(method), cfg,
                         Context(DT, OnboardModel.from_vector(default_params())))
    chain = runner.bundles(runner.alloc(1))[2]
    assert isinstance(chain, Chain)
    for name in CHAIN_SETTINGS:
        assert getattr(chain, name) == CHANGED_CHAIN[name], name
        assert type(getattr(chain, name)) is type(CHANGED_CHAIN[name]), name
    assert chain.gate_min_rad == math.radians(1.5)
    np.testing.assert_array_equal(chain.gate_per_mps_rad, np.radians([2.0, 3.0]))
    assert chain.p is runner.p and chain.hist is runner.hist and chain.run is runner.run


def test_the_filter_and_bank_settings_are_every_detector_the_kernels_take():
    """The bundles are read from FilterSettings (and BankSettings' chain): every built-in
    detector whose settings have input fields derives from FilterSettings."""
    for method in names():
        s = get(method).settings
        if set(INPUT_FIELDS) & set(s.model_fields):
            assert issubclass(s, FilterSettings), method


def test_a_scenario_without_a_start_or_noise_flies_the_plans_defaults():
    scn = validate_mapping({"name": "defaults", "duration_s": 20}, "test")
    plan, default = flight_plan(scn), FlightPlan()
    assert (plan.airspeed_mps, plan.altitude_m) == (default.airspeed_mps, default.altitude_m)
    assert plan.noise == default.noise
    assert settings_for("mmae_ukf").assumed_noise_std.model_dump() == {
        "velocity_mps": default.noise.velocity_mps, "angle_deg": default.noise.angle_deg,
        "rate_dps": default.noise.rate_dps}
