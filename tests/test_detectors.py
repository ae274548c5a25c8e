"""The detectors, each against a reference: the EKF step against filterpy's
ExtendedKalmanFilter, the IMM mixing against filterpy's IMMEstimator on a linear two-mode
system, the chi-square threshold's false-alarm probability on pure noise, the surface
estimator on a fixed offset, the four-mode bank against the three-mode bank; and end to end,
every detector on a 3 deg aileron lock in the onboard model's own data."""

import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter, IMMEstimator, KalmanFilter

from fdd_harness.detectors import Record, get, names, settings_for
from fdd_harness.detectors import chi2 as chi2_mod
from fdd_harness.detectors.base import run_detector as run_with
from fdd_harness.detectors.imm import mix, run_imm, transition_matrix
from fdd_harness.detectors.mmae import bank_matrices, initial_states, run_bank
from fdd_harness.estimation import kernels
from fdd_harness.estimation.inputs import model_inputs
from fdd_harness.estimation.model import hypothesis_step
from fdd_harness.estimation.onboard import OnboardModel
from fdd_harness.experiments.scenario import validate_mapping
from test_bank import PARAMS, bank, own_model_flight

DT = 0.01
M = 8
FOUR = ("none", "aileron", "elevator", "aileron+elevator")


#: the detectors that fly the rigid-body model (the real-log detectors run on their own
#: models at a log's step: tests/test_log_detectors.py)
METHODS = tuple(n for n in names() if "rigid_body_6dof" in get(n).settings.MODEL_STRUCTURES)
MODEL = OnboardModel.from_vector(PARAMS)


def robust(method: str = "mmae_ukf", **kw):
    """The robust preset's settings (what scenarios get by default) less what needs the air
    data (own-model records have none), with changes."""
    base = {"preset": "robust", "air_relative": False, "turbulence_q_velocity_per_mps": 0.0,
            "turbulence_q_rate_per_m": 0.0}
    if "declare_offset_per_mps" in get(method).settings.model_fields:
        base["declare_offset_per_mps"] = 0.0
    if "confirm_samples_per_mps" in get(method).settings.model_fields:
        base["confirm_samples_per_mps"] = 0.0
    return settings_for(method, **{**base, **kw})


def run_detector(method, rec, cfg, params=None, chunk_steps=2000):
    """``method`` over ``rec`` with ``cfg`` (settings of another method: its fields
    carried over, as a scenario's compare entry would give them)."""
    det = get(method)
    if cfg.method != method:
        own = det.settings.model_fields
        cfg = robust(method, **{k: v for k, v in cfg.model_dump().items()
                                if k in own and k != "method"})
    return run_with(det, cfg, rec, MODEL, chunk_steps)


def record(meas, cmd) -> Record:
    return Record(np.round(np.arange(len(meas)) * DT, 6), meas, cmd, DT)


# -- EKF ---------------------------------------------------------------------------------------

def _jac(x, kind, c, oa, oe):
    n = len(x)
    F = np.zeros((kernels.NMAX, kernels.NMAX))
    fx = np.zeros(kernels.NMAX)
    scratch = [np.zeros(kernels.NMAX) for _ in range(5)]
    xx = np.zeros(kernels.NMAX)
    xx[:n] = x
    kernels.jacobian(xx, n, kind, c, oa, oe, PARAMS, DT, scratch[0], fx, F, *scratch[1:])
    return F[:n, :n], fx[:n]


@pytest.mark.parametrize("kind", [0, 1, 2, 3])
def test_ekf_jacobian_matches_a_richardson_difference_of_the_model(kind):
    meas, cmd = own_model_flight(50, seed=1)
    c = model_inputs(meas, cmd, bank().input_settings(), DT)[20]
    n = kernels.KIND_DIMS[kind]
    x = np.r_[meas[20], [cmd[20, 0], cmd[20, 1]][: n - M] if kind != 2 else [cmd[20, 1]]]
    F, fx = _jac(x, kind, c, 0.01, 0.03)

    def f(s):
        return hypothesis_step(s, kind, c, 0.01, 0.03, PARAMS, DT)

    np.testing.assert_allclose(fx, f(x), rtol=0, atol=1e-14)
    ref = np.zeros((n, n))
    for j in range(n):  # Richardson extrapolation of central differences: O(h^4)
        h = 1e-3 * max(1.0, abs(x[j]))
        e = np.zeros(n)
        e[j] = 1.0
        d1 = (f(x + h * e) - f(x - h * e)) / (2 * h)
        d2 = (f(x + h / 2 * e) - f(x - h / 2 * e)) / h
        ref[:, j] = (4 * d2 - d1) / 3
    np.testing.assert_allclose(F, ref, rtol=0, atol=1e-8)
    assert np.abs(F - np.eye(n)).max() > 1e-3  # the model does move the state


def test_ekf_step_equals_filterpy_extended_kalman_filter():
    meas, cmd = own_model_flight(300, aileron_offset_rad=math.radians(3.0), start=100)
    cfg = bank(use_alpha_term=True, cross_feed="command")
    c = model_inputs(meas, cmd, cfg.input_settings(), DT)
    kind, n = 1, M + 1
    _, _, Qs, P0s, R = bank_matrices(cfg)
    Q = Qs[1, :n, :n]
    x = initial_states(meas, cmd)[1, :n].copy()
    P = P0s[1, :n, :n].copy()

    ref = ExtendedKalmanFilter(n, M)
    ref.x, ref.P, ref.Q, ref.R = x.copy(), P.copy(), Q.copy(), R.copy()
    xs = np.zeros(kernels.NMAX)
    xs[:n] = x
    Ps = np.zeros((kernels.NMAX, kernels.NMAX))
    Ps[:n, :n] = P
    s = kernels.filter_scratch()
    H = np.eye(M, n)
    for k in range(1, len(meas)):
        oe = c[k, 1]
        F, fx = _jac(ref.x, kind, c[k], 0.0, oe)
        ref.F = F
        ref.x = fx  # predict_x: the model step (filterpy's default is the linear F x)
        ref.P = F @ ref.P @ F.T + ref.Q
        ref.update(meas[k], HJacobian=lambda s: H, Hx=lambda s: s[:M])
        ok = kernels.ekf_step(xs, Ps, n, kind, c[k], 0.0, oe, meas[k], PARAMS, DT, Q, R, s)
        assert ok
        np.testing.assert_allclose(xs[:n], ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(Ps[:n, :n], ref.P, rtol=0, atol=1e-9)
        np.testing.assert_allclose(s.res, ref.y, rtol=0, atol=1e-9)
    assert abs(xs[M] - (cmd[99, 0] + math.radians(3.0))) < math.radians(0.5)


def test_ekf_and_ukf_banks_agree_on_own_model_data():
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500)
    cfg = robust()
    u = run_bank(meas, cmd, PARAMS, DT, cfg)
    e = run_bank(meas, cmd, PARAMS, DT, robust("mmae_ekf"))
    assert not np.array_equal(u.states, e.states)  # two filters, not one
    np.testing.assert_allclose(e.states[1, :, M], u.states[1, :, M], atol=math.radians(0.05))
    assert (e.declared != u.declared).mean() < 0.01


# -- IMM ---------------------------------------------------------------------------------------

def test_imm_mixing_equals_filterpy_imm_estimator_on_a_linear_two_mode_system():
    rng = np.random.default_rng(5)
    dt = 0.1
    Fs = [np.array([[1, dt], [0, 1]]), np.array([[1, dt], [0, 0.95]])]
    Qs = [np.diag([1e-4, 1e-4]), np.diag([1e-3, 1.0])]  # steady; manoeuvring
    H, R = np.array([[1.0, 0.0]]), np.array([[0.05]])
    T = transition_matrix(2, 0.03)
    mu0 = np.array([0.9, 0.1])
    filters = []
    for F, Q in zip(Fs, Qs, strict=True):
        kf = KalmanFilter(2, 1)
        kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = np.array([0.0, 1.0]), np.eye(2), F, Q, H, R
        filters.append(kf)
    ref = IMMEstimator(filters, mu0.copy(), T)
    x = np.array([[0.0, 1.0], [0.0, 1.0]])
    P = np.array([np.eye(2), np.eye(2)])
    mu = mu0.copy()
    hist, run = np.zeros((1, 2)), np.zeros(4, dtype=np.int64)
    age = kernels.gate_ages(2)
    truth = np.array([0.0, 1.0])
    mu_after = []
    for k in range(1, 80):
        truth = Fs[0] @ truth
        if k >= 40:  # a manoeuvre: the velocity jumps about
            truth[1] += rng.standard_normal()
        z = H @ truth + 0.05 * rng.standard_normal(1)
        xm, Pm, cbar = np.zeros_like(x), np.zeros_like(P), np.zeros(2)
        mix(mu, T, x, P, xm, Pm, cbar)
        logp = np.zeros(2)
        for j in range(2):  # a textbook KF per mode on the mixed prior
            xp, Pp = Fs[j] @ xm[j], Fs[j] @ Pm[j] @ Fs[j].T + Qs[j]
            S = H @ Pp @ H.T + R
            K = Pp @ H.T @ np.linalg.inv(S)
            r = z - H @ xp
            x[j], P[j] = xp + K @ r, (np.eye(2) - K @ H) @ Pp
            maha = float(r @ np.linalg.solve(S, r))
            logp[j] = math.log(cbar[j]) - 0.5 * (maha + math.log(np.linalg.det(S))
                                                 + math.log(2 * math.pi))
        chain = kernels.Chain(mu, hist, run, age, True, 0.0, 2.0, 0.9, 1, 0.0, 0, 0, 0, 0.0,
                              np.zeros(2))
        kernels.chain_step(k, logp, chain, np.zeros(2), np.zeros(2), np.ones(2), 0.0)
        ref.predict()
        ref.update(z)
        np.testing.assert_allclose(mu, ref.mu, rtol=0, atol=1e-9)
        for j in range(2):
            np.testing.assert_allclose(x[j], ref.filters[j].x, rtol=0, atol=1e-9)
            np.testing.assert_allclose(P[j], ref.filters[j].P, rtol=0, atol=1e-9)
        mu_after.append(mu[1] if k >= 40 else 0.0)
    assert max(mu_after) > 0.9  # the second mode took over after the switch


def test_confirmation_lengthens_with_the_turbulence_intensity():
    """confirm_samples + floor(confirm_samples_per_mps x turbulence) samples in a row: the
    kernel's chain and the numpy reference's confirm agree, sample by sample."""
    from fdd_harness.estimation import classifier as clf

    turb = np.r_[np.zeros(40), np.full(60, 0.5), np.full(60, 0.26), np.zeros(40)]
    p, hist = np.empty(3), np.zeros((20, 3))
    run, age = np.zeros(4, dtype=np.int64), kernels.gate_ages(3)
    kernels.chain_start(0.001, p, hist, np.zeros(3), np.zeros(3))
    declared, decided = [], []
    for k in range(1, len(turb) + 1):
        fault = 30 <= k < 60 or 75 <= k < 200
        logp = np.log(np.array([1.0, 1e-9, 1e-9] if not fault else [1e-9, 1.0, 1e-9]))
        chain = kernels.Chain(p, hist, run, age, True, 0.001, 14.0, 0.95, 10, 40.0, 0, 0, 0,
                              0.0, np.zeros(2))
        dec = np.zeros(3)
        declared.append(kernels.chain_step(k, logp, chain, np.zeros(3), dec,
                                           np.ones(3), turb[k - 1]))
        decided.append(dec.copy())
    need = 10 + np.floor(40.0 * turb).astype(np.int64)
    np.testing.assert_array_equal(declared, clf.confirm(np.array(decided), 0.95, need))
    above = np.array([d[1] > 0.95 for d in decided])
    runlen = np.zeros(len(above), dtype=np.int64)
    for k, a in enumerate(above):
        runlen[k] = (runlen[k - 1] + 1 if k else 1) if a else 0
    np.testing.assert_array_equal(declared, np.where(above & (runlen >= need), 1, 0))
    # in turbulence the run must last longer than in still air: fewer samples declared
    assert np.sum(declared) < np.sum(above & (runlen >= 10))


def test_a_leaky_confirmation_survives_short_gaps_and_agrees_with_numpy():
    """confirm_decrement 2: a sample of no fault takes 2 samples off the run instead of
    ending it; the kernel and the numpy reference agree sample by sample, a run broken by
    single-sample gaps is declared where the paper's run never is, and a long gap still
    ends it."""
    from fdd_harness.estimation import classifier as clf

    pattern = ([1] * 6 + [0]) * 6 + [0] * 30 + [1] * 12 + [2] * 12 + [0] * 10
    decided = np.zeros((len(pattern), 3))
    decided[np.arange(len(pattern)), pattern] = 1.0
    for dec in (0, 2):
        run = np.zeros(4, dtype=np.int64)
        kern = [kernels.confirm_step(m, run, 10, dec) for m in pattern]
        np.testing.assert_array_equal(kern, clf.confirm(decided, 0.95, 10, dec))
    paper = clf.confirm(decided, 0.95, 10)
    leaky = clf.confirm(decided, 0.95, 10, 2)
    assert not paper[:42].any()  # six runs of 6 never make 10 in a row
    first = int(np.flatnonzero(leaky)[0])
    assert leaky[first] == 1 and first < 42  # 6, 5+6, ... reaches 10 within the gaps
    # 30 samples of no fault end it: the run of 36 - 6 x 2 = 24 stands declared while it is
    # at least 10, 7 more samples at 2 a sample
    assert leaky[42:49].all() and not leaky[49:72].any()
    # another fault mode starts its own run, as in the paper (and its run of 12 outlasts
    # its end by one sample: 12 - 2 >= 10)
    np.testing.assert_array_equal(leaky[72:96], paper[72:96])
    assert leaky[96] == 2 and paper[96] == 0 and not leaky[97:].any()


def test_the_gate_holds_a_fault_back_only_for_gate_hold_samples():
    """The chain with the evidence all for the aileron and its gate shut throughout:
    gate_hold_samples 0 never declares; 50 declares once the ungated decision has named the
    aileron 50 samples in a row, plus the confirmation; the numpy statement of the hold
    (classifier.held_open) opens at the same sample."""
    from fdd_harness.estimation import classifier as clf

    def chain(hold, n=120):
        p, hist = np.empty(3), np.zeros((20, 3))
        run, age = np.zeros(4, dtype=np.int64), kernels.gate_ages(3)
        kernels.chain_start(0.001, p, hist, np.zeros(3), np.zeros(3))
        out, filt = [], []
        for k in range(1, n + 1):
            logp = np.log(np.array([1e-6, 1.0, 1e-6])) + np.log(p)
            c = kernels.Chain(p, hist, run, age, True, 0.001, 14.0, 0.95, 10, 0.0, 0, hold, 0,
                              0.0, np.zeros(2))
            f = np.zeros(3)
            out.append(kernels.chain_step(k, logp, c, f, np.zeros(3),
                                          np.array([1.0, 0.0, 1.0]), 0.0))
            filt.append(f.copy())
        return np.array(out), np.array(filt)

    shut, _ = chain(0)
    assert (shut == 0).all()
    held, filt = chain(50)
    opened = clf.held_open(filt, 14.0, 0.95, 50)[:, 1]
    k_open = int(np.flatnonzero(opened)[0])
    ungated = clf.decide(filt, 14.0)[:, 1] > 0.95
    k_first = int(np.flatnonzero(ungated)[0])
    assert k_open == k_first + 49 and ungated[k_first:k_open + 1].all()
    assert (held[:k_open + 9] == 0).all() and (held[k_open + 9:] == 1).all()


def test_imm_without_switching_is_the_mmae_bank():
    """Transition probabilities -> 0: no mixing, c = mu, so the IMM is the MMAE bank."""
    meas, cmd = own_model_flight(800, aileron_offset_rad=math.radians(3.0), start=300)
    for modes in (FOUR[:3], FOUR):
        cfg = robust("imm", modes=modes, switch_probability=1e-300)
        a = run_bank(meas, cmd, PARAMS, DT, cfg)
        b = run_imm(meas, cmd, PARAMS, DT, cfg)
        np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-12, equal_nan=True)
        np.testing.assert_allclose(b.raw, a.raw, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(b.declared, a.declared)
    mixed = run_imm(meas, cmd, PARAMS, DT, robust("imm", switch_probability=1e-3))
    plain = run_bank(meas, cmd, PARAMS, DT, robust())
    assert np.abs(mixed.states[1, :, :M + 1] - plain.states[1, :, :M + 1]).max() > 1e-4


def test_imm_kernel_equals_a_numpy_imm_with_full_space_mixing():
    """The compiled IMM at a real switch probability, four unequal filters, against the
    mixing docs/detectors.md states written out in numpy over ukf.py's filter steps."""
    import reference_ukf as ukf
    from fdd_harness.estimation import classifier as clf

    meas, cmd = own_model_flight(120, aileron_offset_rad=math.radians(3.0), start=40)
    cfg = robust("imm", modes=list(FOUR), switch_probability=1e-3)
    assert cfg.cross_feed == "command"  # the robust preset: the commands cross-fed
    got = run_imm(meas, cmd, PARAMS, DT, cfg)
    c = model_inputs(meas, cmd, cfg.input_settings(), DT)
    dims = [8, 9, 9, 10]
    slots = [list(range(8)), [*range(8), 8], [*range(8), 9], list(range(10))]
    T = transition_matrix(4, 1e-3)
    _, _, Q, P0, R = bank_matrices(cfg)
    x0 = initial_states(meas, c, FOUR)
    est = [ukf.Estimate(x0[f, :d].copy(), P0[f, :d, :d].copy()) for f, d in enumerate(dims)]
    sps = [ukf.SigmaPoints(d, cfg.sigma_alpha, cfg.sigma_beta, cfg.sigma_kappa) for d in dims]
    mu = clf.initial_probabilities(cfg.probability_floor, 4)
    raw = [mu]
    states = [[e.x for e in est]]
    for k in range(1, len(meas)):
        oa, oe = c[k, 0], c[k, 1]
        xf, Pf = np.zeros((4, 10)), np.zeros((4, 10, 10))
        for f in range(4):
            xf[f, 8:] = (oa, oe)  # what each assumes of a surface it does not carry
            xf[f, slots[f]] = est[f].x
            Pf[f][np.ix_(slots[f], slots[f])] = est[f].P
        cbar = T.T @ mu
        lls = np.empty(4)
        for j in range(4):
            w = T[:, j] * mu / cbar[j]
            xm = w @ xf
            Pm = sum(w[i] * (Pf[i] + np.outer(xf[i] - xm, xf[i] - xm)) for i in range(4))
            prior = ukf.Estimate(xm[slots[j]], Pm[np.ix_(slots[j], slots[j])])
            prior, _ = ukf.predict(prior, lambda s, j=j, ck=c[k], oa=oa, oe=oe: hypothesis_step(
                s, j, ck, oa, oe, PARAMS, DT), Q[j, :dims[j], :dims[j]], sps[j])
            up = ukf.update(prior, meas[k], R, 8)
            est[j] = up.estimate
            lls[j] = clf.log_likelihood(up.mahalanobis_sq, up.log_det_S, 8, True)
        mu = clf.bayes_step(cbar, lls, cfg.probability_floor)
        raw.append(mu)
        states.append([e.x for e in est])
    np.testing.assert_allclose(got.raw, np.array(raw), rtol=0, atol=1e-9)
    for f, d in enumerate(dims):
        np.testing.assert_allclose(got.states[f, :, :d], np.array([s[f] for s in states]),
                                   rtol=0, atol=1e-9)
    assert np.array(raw)[60:, 1].max() > 0.5  # the aileron mode took over: mixing at work


# -- chi-square ------------------------------------------------------------------------------

@pytest.mark.parametrize("pfa,window", [(0.01, 10), (0.05, 40)])
def test_chi2_threshold_gives_its_false_alarm_probability_on_pure_noise(pfa, window):
    rng = np.random.default_rng(11)
    n_tests = 20_000
    innov = rng.standard_normal((n_tests * window, M))
    maha = (innov**2).sum(axis=1)  # white innovations, S = I
    group = (innov[:, chi2_mod.ROLL_YAW] ** 2).sum(axis=1)
    total_thr, group_thr = chi2_mod.thresholds(pfa, window)
    ring = np.zeros(window)
    ring_g = np.zeros(window)
    over = over_g = 0
    for k in range(len(maha)):
        s = chi2_mod.window_sum(ring, k, maha[k])
        g = chi2_mod.window_sum(ring_g, k, group[k])
        if k % window == window - 1:  # disjoint windows: independent tests
            over += s > total_thr
            over_g += g > group_thr
    sd = math.sqrt(pfa * (1 - pfa) / n_tests)
    assert abs(over / n_tests - pfa) < 3.5 * sd
    assert abs(over_g / n_tests - pfa) < 3.5 * sd


def test_chi2_isolates_by_channel_group():
    for offset, start in ((3.0, 500),):
        meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(offset), start=start)
        res = run_detector("residual_chi2", record(meas, cmd), robust(), PARAMS)
        d = res.declared_modes
        assert (d[:start] == "none").all()
        assert (d[start + 100:] == "aileron").mean() > 0.95
        assert res.signals["chi2_roll_yaw"][start + 100:].mean() > \
            5 * res.signals["chi2_pitch"][start + 100:].mean()


# -- surface estimate ------------------------------------------------------------------------

def test_surface_estimate_recovers_a_fixed_offset():
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500)
    res = run_detector("surface_estimate", record(meas, cmd), robust(), PARAMS)
    stuck = cmd[499, 0] + math.radians(3.0)
    assert np.abs(res.surfaces["aileron"][700:] - stuck).max() < math.radians(0.3)
    pos = model_inputs(meas, cmd, robust().input_settings(), DT)[:, 1]
    assert np.abs(res.surfaces["elevator"][700:] - pos[700:]).max() < math.radians(0.3)
    d = res.declared_modes
    assert (d[:500] == "none").all() and (d[600:] == "aileron").mean() > 0.95


# -- four modes --------------------------------------------------------------------------------

def test_four_mode_bank_reduces_to_three_mode_bank_while_the_fourth_is_at_the_floor():
    floor = 0.001
    for kw, n_at_floor in ((dict(seed=3), 3000),
                           (dict(aileron_offset_rad=math.radians(3.0), start=1500), 1500)):
        meas, cmd = own_model_flight(3000, **kw)
        four = run_bank(meas, cmd, PARAMS, DT, robust(modes=list(FOUR), probability_floor=floor))
        # the three-mode bank's floor f / (1 - f) is the four-mode floor seen in three modes
        three = run_bank(meas, cmd, PARAMS, DT, robust(probability_floor=floor / (1 - floor)))
        np.testing.assert_array_equal(four.states[:3], three.states)  # the same filters
        at_floor = np.isclose(four.raw[:, 3], floor, rtol=0, atol=1e-15)
        upto = len(at_floor) if at_floor.all() else int(np.argmin(at_floor))
        assert upto >= n_at_floor  # the comparison covers the fault-free flight
        np.testing.assert_allclose(four.raw[:upto, :3] / (1 - floor), three.raw[:upto],
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(four.filtered[:upto, :3] / (1 - floor),
                                   three.filtered[:upto], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(four.declared[:upto], three.declared[:upto])
    # at the onset the fourth leaves the floor: it nests the aileron hypothesis (it can
    # explain a stuck aileron too), so from there the two banks differ, and the four-mode
    # bank must still tell aileron from both (test_every_detector_finds_...)
    assert upto == 1500 and four.raw[1500:1600, 3].max() > 10 * floor


def test_four_mode_bank_declares_both_when_both_are_stuck():
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500,
                                 elevator_offset_rad=math.radians(2.0), elevator_start=900)
    res = run_detector("mmae_ukf", record(meas, cmd), robust(modes=list(FOUR)), PARAMS)
    d = res.declared_modes
    assert (d[:500] == "none").all()
    assert (d[600:900] == "aileron").mean() > 0.9
    assert (d[1000:] == "aileron+elevator").mean() > 0.9


# -- end to end ------------------------------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("modes", [FOUR[:3], FOUR])
def test_every_detector_finds_a_3_deg_aileron_lock_on_own_model_data(method, modes):
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500)
    res = run_detector(method, record(meas, cmd), robust(modes=list(modes)), PARAMS)
    assert res.failed_at == 0 and res.modes == modes
    d = res.declared_modes
    assert (d[:500] == "none").all(), method
    assert (d[600:] == "aileron").mean() > 0.9, (method, set(d[600:]))
    assert res.fused.shape == (1500, 8)
    assert res.wall_s > 0 and res.steps_per_s > 0


def test_offset_gate_opens_beyond_the_offset_and_widens_with_the_turbulence():
    kinds = np.array([0, 1, 2, 3])
    x = np.zeros((4, kernels.NMAX))
    x[1, M] = math.radians(2.0)  # aileron filter: 2 deg from the modelled 0
    x[2, M] = math.radians(0.5)  # elevator filter: 0.5 deg
    x[3, M:M + 2] = math.radians(0.5), math.radians(-3.0)
    row = np.zeros(12)
    gate = np.empty(4)
    kernels.offset_gate(kinds, x, row, math.radians(1.0), np.radians([4.0, 4.0]), gate)
    assert list(gate) == [1.0, 1.0, 0.0, 1.0]
    row[11] = 0.5  # 0.5 m/s of turbulence: the limit is 1 + 4 x 0.5 = 3 deg
    kernels.offset_gate(kinds, x, row, math.radians(1.0), np.radians([4.0, 4.0]), gate)
    assert list(gate) == [1.0, 0.0, 0.0, 1.0]
    kernels.offset_gate(kinds, x, row, 0.0, np.zeros(2), gate)  # no gate: the paper's
    assert list(gate) == [1.0, 1.0, 1.0, 1.0]
    # each surface its own widening: 2 deg of elevator passes 1 + 1 x 0.5, not 1 + 4 x 0.5
    x[2, M] = math.radians(2.0)
    kernels.offset_gate(kinds, x, row, math.radians(1.0), np.radians([4.0, 1.0]), gate)
    assert list(gate) == [1.0, 0.0, 1.0, 1.0]
    kernels.offset_gate(kinds, x, row, math.radians(1.0), np.radians([4.0, 4.0]), gate)
    assert list(gate) == [1.0, 0.0, 0.0, 1.0]


def test_the_gate_holds_back_a_declaration_and_ends_a_standing_one():
    """The chain with the evidence all for the aileron: gate shut, nothing is declared; gate
    open, declared after the moving average and the confirmation; gate shut again (the
    surface back at its command, as after a fault clears), the declaration ends at once
    though the probabilities still favour the aileron (a float passing through its command
    drops it too: the price, docs/estimator.md)."""
    def chain(gates, latch=0):
        p, hist = np.empty(3), np.zeros((20, 3))
        run, age = np.zeros(4, dtype=np.int64), kernels.gate_ages(3)
        kernels.chain_start(0.001, p, hist, np.zeros(3), np.zeros(3))
        out = []
        for k, g in enumerate(gates, start=1):
            logp = np.log(np.array([1e-6, 1.0, 1e-6])) + np.log(p)
            chain = kernels.Chain(p, hist, run, age, True, 0.001, 14.0, 0.95, 10, 0.0, 0, 0,
                                  latch, 0.0, np.zeros(2))
            out.append(kernels.chain_step(k, logp, chain, np.zeros(3), np.zeros(3),
                                          np.array([1.0, g, 1.0]), 0.0))
        return np.array(out)

    assert (chain([0.0] * 60) == 0).all()
    declared = chain([1.0] * 40 + [0.0] * 20 + [1.0] * 30)
    assert (declared[:25] == 0).all() and (declared[35:40] == 1).all()
    assert (declared[40:60] == 0).all()
    # open again: a new declaration, confirmed anew (10 samples)
    assert (declared[60:69] == 0).all() and (declared[69:] == 1).all()
    # gate_latch_samples 5: a gate, once open, stays open 5 samples more; the declaration
    # outlives the shut gate by 5 samples, and a gate open one sample in six (a float
    # swinging through its command) holds a declaration that 0 never makes
    latched = chain([1.0] * 40 + [0.0] * 20 + [1.0] * 30, latch=5)
    assert (latched[35:45] == 1).all() and (latched[45:60] == 0).all()
    blink = ([1.0] + [0.0] * 5) * 15
    assert (chain(blink) == 0).all()
    held = chain(blink, latch=5)
    assert (held[:25] == 0).all() and (held[35:] == 1).all()
    # the numpy statement of the latch (the reference bank's) agrees
    from fdd_harness.estimation import classifier as clf

    g = np.array([[1.0, b, 1.0] for b in blink]) > 0
    np.testing.assert_array_equal(clf.latched(g, 5)[:, 1], np.ones(len(blink), dtype=bool))
    np.testing.assert_array_equal(clf.latched(g, 2)[:, 1],
                                  np.array(([True] * 3 + [False] * 3) * 15))
    np.testing.assert_array_equal(clf.latched(g, 0), g)


@pytest.mark.parametrize("method", ["mmae_ukf", "mmae_ekf", "imm"])
def test_the_offset_gate_holds_a_declaration_back_until_the_offset_reaches_it(method):
    """A 3 deg aileron offset, gated at the robust preset's 1 deg and at 8 deg: the same
    filters and probabilities; with 8 deg the aileron is declared only where its estimate
    is 8 deg or more from the modelled position, so later (the offset starts at 7 deg and
    grows as the command moves away from the stuck surface)."""
    meas, cmd = own_model_flight(1500, aileron_offset_rad=math.radians(3.0), start=500)
    cfg = robust()
    assert cfg.declare_min_offset_deg == 1.0
    one = run_detector(method, record(meas, cmd), cfg, PARAMS)
    eight = run_detector(method, record(meas, cmd), robust(method, declare_min_offset_deg=8.0),
                         PARAMS)
    np.testing.assert_array_equal(one.probabilities["filtered"],
                                  eight.probabilities["filtered"])
    offset = np.abs(eight.surfaces["aileron"]
                    - model_inputs(meas, cmd, cfg.input_settings(), DT)[:, 0])
    declared = eight.declared_modes == "aileron"
    assert declared.any() and (one.declared_modes[600:] == "aileron").mean() > 0.9
    assert np.all(offset[declared] >= math.radians(8.0))
    assert declared.argmax() > (one.declared_modes == "aileron").argmax()
    assert (offset[one.declared_modes == "aileron"] < math.radians(8.0)).any()


def test_chunks_do_not_change_any_detector():
    meas, cmd = own_model_flight(700, aileron_offset_rad=math.radians(3.0), start=300)
    rec, cfg = record(meas, cmd), robust(modes=list(FOUR))
    for method in ("residual_chi2", "surface_estimate"):
        whole = run_detector(method, rec, cfg, PARAMS, chunk_steps=10_000)
        part = run_detector(method, rec, cfg, PARAMS, chunk_steps=7)
        np.testing.assert_array_equal(whole.declared, part.declared)
        np.testing.assert_array_equal(whole.fused, part.fused)
    imm = robust("imm", modes=list(FOUR))
    a = run_imm(meas, cmd, PARAMS, DT, imm, chunk_steps=10_000)
    b = run_imm(meas, cmd, PARAMS, DT, imm, chunk_steps=13)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.declared, b.declared)


# -- scenario contract -----------------------------------------------------------------------

BASE = {"name": "x", "duration_s": 20}


@pytest.mark.parametrize("fdd,compare,piece", [
    ({"switch_probability": 0.01}, [], "switch_probability applies to method imm"),
    ({"method": "imm", "chi2_window_samples": 5}, [], "applies to method residual_chi2"),
    ({"method": "kalman"}, [], "fdd.method"),
    ({"modes": ["none", "aileron"]}, [], "expected at least"),
    ({"modes": ["none", "aileron", "elevator", "rudder"]}, [], "unknown"),
    ({"modes": ["none", "aileron", "elevator", "aileron"]}, [], "listed twice"),
    ({"modes": list(FOUR), "probability_floor": 0.3}, [], "below 1/4"),
    ({}, [{"name": "primary", "fdd": {}}], "already a detector's name"),
    ({}, [{"name": "a", "fdd": {}}, {"name": "a", "fdd": {}}], "already a detector's name"),
    ({}, [{"name": "a b", "fdd": {}}], "compare.0.name"),
    ({}, [{"name": "faults", "fdd": {}}], "is a section of the scenario"),
    ({"name": "sensors"}, [], "is a section of the scenario"),
    ({}, [{"name": "a", "fdd": {"method": "imm", "surface_k_sigma": 3}}],
     "compare.0.fdd"),
    ({"turbulence_rate_axes": [1, 0.1]}, [], "fdd.turbulence_rate_axes: [1, 0.1]"),
    ({"turbulence_rate_axes": [1, -0.1, 0]}, [], "fdd.turbulence_rate_axes.1: -0.1"),
    ({"declare_min_offset_deg": -1}, [], "fdd.declare_min_offset_deg: -1"),
    ({"declare_offset_per_mps": [4, -2]}, [], "fdd.declare_offset_per_mps.1: -2"),
    ({"declare_offset_per_mps": [4, 4, 4]}, [], "fdd.declare_offset_per_mps"),
    ({"declare_offset_per_mps": "wide"}, [], "fdd.declare_offset_per_mps: 'wide'"),
    ({"declare_offset_per_mps": 31}, [], "fdd.declare_offset_per_mps: 31: expected 0 to 30"),
    ({"method": "residual_chi2", "declare_min_offset_deg": 3}, [],
     "fdd.declare_min_offset_deg: 3: declare_min_offset_deg applies to method mmae_ukf, "
     "mmae_ekf, imm, not residual_chi2"),
    ({}, [{"name": "s", "fdd": {"method": "surface_estimate", "declare_offset_per_mps": 2}}],
     "compare.0.fdd"),
])
def test_bad_detector_settings_are_refused(fdd, compare, piece):
    from fdd_harness.config import ConfigError

    with pytest.raises(ConfigError) as exc:
        validate_mapping({**BASE, "fdd": fdd, "compare": compare}, "t.yaml")
    assert piece in str(exc.value), str(exc.value)


def test_effective_config_fills_each_detectors_method_settings():
    scn = validate_mapping({**BASE, "compare": [{"name": "imm", "fdd": {"method": "imm"}},
                                                {"name": "c", "fdd": {
                                                    "method": "residual_chi2"}}]}, "t")
    eff = scn.effective()
    assert eff["fdd"]["name"] == "primary" and "switch_probability" not in eff["fdd"]
    imm_default = get("imm").settings.model_fields["switch_probability"].default
    chi2_default = get("residual_chi2").settings.model_fields["chi2_window_samples"].default
    assert eff["compare"][0]["fdd"]["switch_probability"] == imm_default == 1e-5
    assert eff["compare"][1]["fdd"]["chi2_window_samples"] == chi2_default == 50
    assert eff["compare"][1]["fdd"]["assumed_noise_std"] is not None
    # the effective settings are what the detectors run with: one model, one source
    assert eff["compare"][0]["fdd"] == {**scn.detectors()[1][1].effective(), "name": "imm"}


def test_gate_and_axis_settings_reach_the_detector_settings():
    """One number widens both surfaces' gates; the presets' gate and axes reach the settings
    the kernels read (the paper: no gate)."""
    rob = settings_for("mmae_ukf")
    assert rob.declare_min_offset_deg == 1.0
    assert rob.declare_offset_per_mps == [4.0, 4.0]
    assert rob.turbulence_rate_axes == [1.0, 0.12, 0.14]
    one = settings_for("mmae_ukf", declare_offset_per_mps=3)
    assert one.declare_offset_per_mps == [3.0, 3.0]
    paper = settings_for("mmae_ukf", preset="paper")
    assert paper.declare_min_offset_deg == 0.0 and paper.declare_offset_per_mps == [0.0, 0.0]


@pytest.mark.parametrize("method", ["residual_chi2", "surface_estimate"])
def test_methods_without_the_gate_do_not_carry_it_nor_need_its_air_data(method):
    """The robust preset's gate reaches only the methods that read it: the chi-square test
    and the surface estimator get none, so without the air-data inputs they run on a record
    with no air data (own-model data, 8 columns)."""
    cfg = settings_for(method, air_relative=False, turbulence_q_velocity_per_mps=0.0,
                       turbulence_q_rate_per_m=0.0)
    assert "declare_min_offset_deg" not in type(cfg).model_fields
    assert not cfg.uses_air_data
    meas, cmd = own_model_flight(800, aileron_offset_rad=math.radians(3.0), start=400)
    res = run_detector(method, record(meas, cmd), cfg, PARAMS)
    assert (res.declared_modes[500:] == "aileron").mean() > 0.9


def test_numpy_gate_equals_the_kernel_gate_on_random_states():
    """:func:`mmae.gate_open` (the reference path's gate) against
    :func:`kernels.offset_gate`, four modes, random states, intensities and settings."""
    from reference_bank import gate_open

    rng = np.random.default_rng(7)
    kinds = [0, 1, 2, 3]
    for _ in range(200):
        n = 5
        states = np.full((4, n, kernels.NMAX), np.nan)
        for f, d in enumerate((8, 9, 9, 10)):
            states[f, :, :d] = rng.normal(0.0, 0.05, (n, d))
        ins = np.zeros((n, 12))
        ins[:, :2] = rng.normal(0.0, 0.05, (n, 2))
        ins[:, 11] = rng.choice([0.0, 0.3, 1.0], n)
        cfg = bank(declare_min_offset_deg=float(rng.choice([0.0, 1.0, 2.0])),
                   declare_offset_per_mps=[float(v) for v in rng.choice([0.0, 1.0, 4.0], 2)])
        ref = gate_open(states, kinds, ins, cfg)
        gate = np.empty(4)
        for i in range(n):
            kernels.offset_gate(np.array(kinds), np.ascontiguousarray(states[:, i]), ins[i],
                                math.radians(cfg.declare_min_offset_deg),
                                np.radians(cfg.declare_offset_per_mps), gate)
            np.testing.assert_array_equal(gate > 0, ref[i])
