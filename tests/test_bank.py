"""The MMAE bank: compiled against reference, and estimator-only runs on the model's own data."""

import math
from dataclasses import replace

import numpy as np
import pytest

from fdd_harness.detectors import settings_for
from fdd_harness.detectors.mmae import run_bank
from fdd_harness.estimation.model import f
from fdd_harness.estimation.onboard import default_params
from fdd_harness.flight.fly import FlightPlan, fly
from fdd_harness.flight.plant import TX
from helpers import fault
from reference_bank import run_reference

PARAMS = default_params()
DT = 0.01


def bank(**fields):
    """The bank's settings over the library defaults (the paper preset), R at 0.02."""
    return settings_for("mmae_ukf", preset="paper", **fields)


#: 8 s at 30 m/s, the aileron floating +-7 deg over [2, 6] s
FLOAT_8S = FlightPlan(duration_s=8.0, faults=(fault("aileron", "floating", 2.0, 6.0,
                                                    amplitude_rad=math.radians(7.0)),))


def own_model_flight(n, aileron_offset_rad=0.0, start=100, seed=0, noise=0.02,
                     elevator_offset_rad=0.0, elevator_start=None):
    """Data from the estimator's own model: gentle commanded manoeuvres, the aileron
    optionally stuck ``aileron_offset_rad`` off its command from step ``start``, the elevator
    ``elevator_offset_rad`` off its command from ``elevator_start``."""
    rng = np.random.default_rng(seed)
    x = np.array([29.978, 0.0, 1.135, 0.0, 0.0, 0.0, 0.0, 0.0379])
    de_trim = 0.0315
    meas = np.empty((n, 8))
    cmd = np.empty((n, 4))
    cmd[0] = (0.0, de_trim, 0.0, 0.095)
    std = np.array([noise] * 3 + [math.radians(noise)] * 5)
    meas[0] = x + std * rng.standard_normal(8)
    stuck = None
    for k in range(1, n):
        # a roll and pitch autopilot on the true state keeps the model near trim
        da = -0.2 * x[6] - 0.2 * x[3] + 0.01 * math.sin(k * DT * 1.3)
        de = de_trim + 0.8 * (x[7] - 0.0379) + 0.12 * x[4]
        c = np.array([da, de, 0.3 * x[5], 0.095])
        actual = c.copy()
        if aileron_offset_rad and k >= start:
            if stuck is None:  # stuck 3 deg off the command it had at onset
                stuck = cmd[start - 1, 0] + aileron_offset_rad
            actual[0] = stuck
        if elevator_offset_rad and k >= elevator_start:
            actual[1] = cmd[elevator_start - 1, 1] + elevator_offset_rad
        x = f(x, actual, PARAMS, DT)
        cmd[k] = c
        meas[k] = x + std * rng.standard_normal(8)
    return meas, cmd


def test_compiled_bank_equals_the_reference_path(plant):
    rec = fly(plant, FLOAT_8S, np.random.SeedSequence(2))
    for cfg in (bank(), bank(use_alpha_term=True, maf_window=5,
                                         cross_feed="command"),
                bank(use_alpha_term=True, cross_feed="command", air_relative=True,
                           turbulence_q_velocity_per_mps=0.1, turbulence_q_rate_per_m=0.5,
                           actuator_tau_s=0.02)):
        fast = run_bank(rec.meas, rec.cmd, PARAMS, DT, cfg)
        ref = run_reference(rec.meas, rec.cmd, PARAMS, DT, cfg)
        assert fast.failed_at == ref.failed_at == 0
        np.testing.assert_allclose(fast.states, ref.states, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fast.raw, ref.raw, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fast.filtered, ref.filtered, rtol=0, atol=1e-9)
        np.testing.assert_allclose(fast.decided, ref.decided, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(fast.declared, ref.declared)
        np.testing.assert_allclose(fast.fused, ref.fused, rtol=0, atol=1e-9)
        assert fast.declared.max() > 0  # the compared runs do reach a declaration
        # chunked (as Ctrl-C needs) equals one call, bit for bit, whatever the chunk
        for chunk in (1, 7, 333, len(rec.t_s)):
            part = run_bank(rec.meas, rec.cmd, PARAMS, DT, cfg, chunk_steps=chunk)
            for name in ("states", "raw", "filtered", "decided", "declared", "repairs"):
                np.testing.assert_array_equal(getattr(part, name), getattr(fast, name))


def test_compiled_bank_equals_the_reference_path_in_turbulence_with_the_gate(plant):
    """The robust preset's per-axis rate noise and the declaration gate widening with the
    turbulence, in moderate turbulence: the compiled and the numpy path agree; the gate is
    shut on some samples the ratio test accepts (so it is exercised)."""
    from fdd_harness.estimation import classifier as clf
    from fdd_harness.estimation.inputs import model_inputs
    from fdd_harness.flight.air import SEVERITY, Air, Turbulence
    from reference_bank import gate_open

    moderate = Air(turbulence=Turbulence("moderate", SEVERITY["moderate"][0]))
    rec = fly(plant, replace(FLOAT_8S, air=moderate), np.random.SeedSequence(2))
    cfg = bank(use_alpha_term=True, cross_feed="command", air_relative=True,
                     air_smooth_s=0.1, turbulence_q_velocity_per_mps=0.15,
                     turbulence_q_rate_per_m=0.3, turbulence_rate_axes=[1.0, 0.12, 0.14],
                     turbulence_floor_mps=0.05, declare_min_offset_deg=1.0,
                     declare_offset_per_mps=[4.0, 4.0], actuator_tau_s=0.02)
    fast = run_bank(rec.meas, rec.cmd, PARAMS, DT, cfg)
    ref = run_reference(rec.meas, rec.cmd, PARAMS, DT, cfg)
    assert fast.failed_at == ref.failed_at == 0
    np.testing.assert_allclose(fast.states, ref.states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.filtered, ref.filtered, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.decided, ref.decided, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(fast.declared, ref.declared)
    assert fast.declared.max() > 0
    ins = model_inputs(rec.meas, rec.cmd, cfg.input_settings(), DT)
    shut = ~gate_open(fast.states, [0, 1, 2], ins, cfg)
    ungated = clf.decide(fast.filtered, cfg.ratio_threshold)
    top = ungated.argmax(axis=1)  # the mode the ratio test accepts (0: none)
    rows = np.flatnonzero(top > 0)
    assert shut[rows, top[rows]].any()  # ... and its own gate is shut on some samples
    turb = ins[:, 11] > 0  # the turbulence is seen, and the roll rate gets the most noise
    assert ins[:, 11].max() > 0.2 and np.all(ins[turb, 8] > ins[turb, 9])
    # the confirmation lengthened by the turbulence (the robust preset's 40 samples per m/s):
    # both paths again, and it declares later than the fixed confirmation above
    longer = cfg.model_copy(update={"confirm_samples_per_mps": 40.0})
    fast2 = run_bank(rec.meas, rec.cmd, PARAMS, DT, longer)
    ref2 = run_reference(rec.meas, rec.cmd, PARAMS, DT, longer)
    np.testing.assert_array_equal(fast2.declared, ref2.declared)
    np.testing.assert_allclose(fast2.decided, fast.decided, rtol=0, atol=1e-12)
    assert 0 < np.argmax(fast2.declared > 0) and (fast2.declared > 0).sum() < (
        fast.declared > 0).sum()
    # the decision settings off by default (docs/estimator.md): a leaky confirmation and a
    # gate that holds a fault back at most 30 samples; both paths agree, and each changes
    # the declarations here (the gate's hold opens it where the gate alone is shut)
    for update in ({"confirm_decrement": 2}, {"gate_hold_samples": 30},
                   {"confirm_decrement": 1, "gate_hold_samples": 30},
                   {"gate_latch_samples": 40}, {"gate_latch_samples": 25,
                                                "gate_hold_samples": 30}):
        var = longer.model_copy(update=update)
        fast3 = run_bank(rec.meas, rec.cmd, PARAMS, DT, var)
        ref3 = run_reference(rec.meas, rec.cmd, PARAMS, DT, var)
        np.testing.assert_allclose(fast3.decided, ref3.decided, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(fast3.declared, ref3.declared)
        assert not np.array_equal(fast3.declared, fast2.declared), update


def test_own_model_aileron_stuck_3_deg_off_is_declared_aileron():
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500)
    res = run_bank(meas, cmd, PARAMS, DT, bank())
    assert res.failed_at == 0
    assert res.declared[:500].max() == 0
    after = res.declared[600:]
    assert (after == 1).mean() > 0.95
    assert not (after == 2).any()
    est_err = res.aileron_est_rad[700:] - (cmd[499, 0] + math.radians(3.0))
    assert np.abs(est_err).max() < math.radians(0.5)


def test_own_model_no_fault_declares_nothing():
    meas, cmd = own_model_flight(3000, seed=3)
    res = run_bank(meas, cmd, PARAMS, DT, bank())
    assert res.declared.max() == 0
    assert res.filtered[:, 0].min() > 0.5
    assert res.repair_counts == [0, 0, 0]


def test_bank_probabilities_are_distributions(plant):
    meas, cmd = own_model_flight(800, aileron_offset_rad=math.radians(3.0), start=300)
    res = run_bank(meas, cmd, PARAMS, DT, bank())
    np.testing.assert_allclose(res.raw.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(res.filtered.sum(axis=1), 1.0, atol=1e-12)
    assert res.raw.min() >= 0.001 - 1e-15


def test_model_mismatch_is_real_but_small_next_to_a_3_deg_fault(plant):
    plan = FlightPlan(duration_s=20.0, faults=(fault("aileron", "floating", 5.0, 15.0,
                                                     amplitude_rad=math.radians(7.0)),))
    rec = fly(plant, plan, np.random.SeedSequence(4))
    X = rec.truth[:, :8]
    err, effect = [], []
    for k in range(1, rec.n):
        u = np.array([rec.truth[k - 1, TX["aileron_eff_rad"]],
                      rec.truth[k - 1, TX["elevator_eff_rad"]],
                      rec.truth[k - 1, TX["rudder_eff_rad"]], rec.cmd[k, 3]])
        pred = f(X[k - 1], u, PARAMS, DT)
        err.append(X[k] - pred)
        for i in (0, 1):
            u3 = u.copy()
            u3[i] += math.radians(3.0)
            effect.append(np.abs(f(X[k - 1], u3, PARAMS, DT) - pred))
    rms = np.sqrt(np.mean(np.square(err), axis=0))
    assert rms[:6].max() > 1e-5  # the two models do differ
    fx = np.array(effect).reshape(-1, 2, 8).mean(axis=0)
    assert rms[3] < 0.05 * fx[0, 3]  # roll rate: aileron effect 20x the mismatch
    assert rms[4] < 0.05 * fx[1, 4]  # pitch rate: elevator effect 20x the mismatch


def test_shape_errors_are_clear():
    with pytest.raises(ValueError, match=r"cmd: expected \(10, 4\)"):
        run_bank(np.zeros((10, 8)), np.zeros((9, 4)), PARAMS, DT, bank())


def test_wild_data_gives_no_silent_nan():
    """Huge noise, a jump in every state and a spike: the filters repair or stop, with a
    status, but never hand back NaN silently."""
    meas, cmd = own_model_flight(600, seed=5)
    rng = np.random.default_rng(9)
    wild = meas + rng.normal(0, 5.0, meas.shape)
    wild[300:] += 20.0
    wild[450, 3:6] = 1e6
    res = run_bank(wild, cmd, PARAMS, DT, bank())
    last = res.failed_at or len(wild)
    assert np.all(np.isfinite(res.states[:, :last, :8]))
    assert np.all(np.isfinite(res.raw[:last]))
    np.testing.assert_allclose(res.raw[:last].sum(axis=1), 1.0, atol=1e-12)
    if res.failed_at:
        assert np.isnan(res.raw[res.failed_at:]).all()
    else:  # this record pushes the fault filters' covariances out of positive definiteness
        assert sum(res.repair_counts[1:]) > 0  # ... and the repair path ran, counted


def test_steady_wind_in_a_turn_reads_as_no_turbulence():
    """The turbulence intensity is judged in the level frame: a steady 10 m/s wind seen
    from an aircraft turning at 0.2 rad/s (in body axes it turns with the aircraft) reads
    as still air; the same wind with a 1 m/s gust on top does not."""
    from fdd_harness.estimation.inputs import model_inputs
    from fdd_harness.signals import MX

    n, dt, r = 3000, 0.01, 0.2
    cfg = bank(air_relative=True, turbulence_q_rate_per_m=0.5,
                     turbulence_floor_mps=0.05)

    def record(gust_mps):
        psi = r * dt * np.arange(n)
        wind_ned = np.stack([np.full(n, 10.0), np.zeros(n), np.zeros(n)], axis=1)
        wind_ned[:, 2] += gust_mps * np.sin(2 * np.pi * 0.5 * dt * np.arange(n))
        body = np.stack([wind_ned[:, 0] * np.cos(psi) + wind_ned[:, 1] * np.sin(psi),
                         -wind_ned[:, 0] * np.sin(psi) + wind_ned[:, 1] * np.cos(psi),
                         wind_ned[:, 2]], axis=1)
        meas = np.zeros((n, 12))
        meas[:, 0] = 30.0 + body[:, 0]  # flying along x at 30 m/s through the air
        meas[:, 1:3] = body[:, 1:3]
        meas[:, MX["r_rad_s"]] = r
        meas[:, MX["airspeed_mps"]] = 30.0
        return model_inputs(meas, np.zeros((n, 4)), cfg.input_settings(), dt)

    still, gusty = record(0.0), record(1.0)
    assert np.abs(still[300:, 11]).max() < 1e-6  # the steady wind: no turbulence
    assert np.all(still[300:, 8:11] == 0.0)
    # the body-axis wind swings by 20 m/s over the turn: judged there, it would read ~7 m/s
    assert np.median(gusty[300:, 11]) > 0.4 and np.all(gusty[300:, 8] > 0)


def test_model_inputs_air_data_actuator_and_adaptive_noise():
    from fdd_harness.estimation.inputs import (
        actuator_positions,
        model_inputs,
        turbulence_intensity,
    )
    from fdd_harness.estimation.model import wind_from_air_data

    # the wind inferred from air data: ground velocity minus the air-relative velocity
    va, alpha, beta = 30.0, math.radians(4.0), math.radians(-2.0)
    air = np.array([va * math.cos(alpha) * math.cos(beta), va * math.sin(beta),
                    va * math.sin(alpha) * math.cos(beta)])
    wind = np.array([1.0, -2.0, 0.5])
    got = wind_from_air_data((air + wind)[None, :], np.array([va]), np.array([alpha]),
                             np.array([beta]))
    np.testing.assert_allclose(got[0], wind, atol=1e-12)
    # the actuator: a step moves at the rate limit, then closes in with the lag
    cmd = np.zeros((50, 1))
    cmd[1:] = 0.5
    pos = actuator_positions(cmd, 0.02, 5.0, 0.01)[:, 0]
    assert pos[1] == pytest.approx(0.05) and np.all(np.diff(pos) <= 0.05 + 1e-12)
    assert pos[-1] == pytest.approx(0.5, abs=1e-3)
    # adaptive process noise: none in still air at the assumed noise, more in turbulence
    rng = np.random.default_rng(0)
    cfg = bank(air_relative=True, turbulence_q_rate_per_m=0.5,
                     turbulence_q_velocity_per_mps=0.1)
    quiet = 0.02 * rng.standard_normal((1000, 3))
    assert np.all(turbulence_intensity(quiet, cfg, 0.01) == 0.0)
    # white sensor noise, even large, is thinned by the smoothing; a gusty (slow) wind is not
    white = 0.5 * rng.standard_normal((1000, 3))
    assert np.median(turbulence_intensity(white, cfg, 0.01)) < 0.05
    t = np.arange(1000) * 0.01
    gusty = np.stack([np.sin(2 * np.pi * 0.5 * t + ph) for ph in (0.0, 1.0, 2.0)], axis=1)
    assert np.median(turbulence_intensity(gusty, cfg, 0.01)[300:]) > 0.7
    meas = np.zeros((3, 12))
    meas[:, 8] = 30.0
    ins = model_inputs(meas, np.zeros((3, 4)), cfg.input_settings(), 0.01)
    assert ins.shape == (3, 12) and np.all(ins[:, 7:] == 0.0)
