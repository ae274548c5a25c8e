"""Our compiled bank against a bank of three filterpy UKFs on the same model and data, in
one process. Prints, as its last line, one JSON object
``{"bank_steps_per_s": ..., "filterpy_bank_steps_per_s": ..., "ratio": ...}``.
Run: ``.venv/bin/python benchmarks/bank.py``.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from fdd_harness.detectors import settings_for
from fdd_harness.detectors.mmae import bank_matrices, initial_states, run_bank
from fdd_harness.estimation.model import N_STATES as M
from fdd_harness.estimation.model import hypothesis_step
from fdd_harness.estimation.onboard import default_params
from fdd_harness.flight.faults import make_fault
from fdd_harness.flight.fly import FlightPlan, fly
from fdd_harness.flight.plant import Plant

#: the flight every bank benchmark runs over: 150 s at 30 m/s, the aileron floating
FLOAT = FlightPlan(duration_s=150.0, faults=(make_fault(
    surface="aileron", kind="floating", start_s=30.0, end_s=40.0, amplitude_deg=7.0),))


def filterpy_bank(meas, cmd, params, dt, cfg, n_steps):
    """Three filterpy UKFs wired as our bank (classifier left out: it costs little)."""
    _, _, Q, P0, R = bank_matrices(cfg)
    x0 = initial_states(meas, cmd)
    filters = []
    for kind, dim in ((0, M), (1, M + 1), (2, M + 1)):
        def fx(s, dt, c, other, kind=kind):
            return hypothesis_step(s, kind, c, other, other, params, dt)

        kf = UnscentedKalmanFilter(dim, M, dt, hx=lambda s: s[:M], fx=fx,
                                   points=MerweScaledSigmaPoints(dim, cfg.sigma_alpha,
                                                                 cfg.sigma_beta,
                                                                 cfg.sigma_kappa))
        kf.x = x0[kind, :dim].copy()
        kf.P = P0[kind, :dim, :dim].copy()
        kf.Q = Q[kind, :dim, :dim]
        kf.R = R
        filters.append(kf)
    for k in range(1, n_steps):
        others = (0.0, filters[2].x[M], filters[1].x[M])
        for kf, other in zip(filters, others, strict=True):
            kf.predict(c=cmd[k], other=other)
            kf.update(meas[k, :M])


def main() -> dict:
    plant = Plant()
    rec = fly(plant, FLOAT, np.random.SeedSequence(0))
    params = default_params()
    cfg = settings_for("mmae_ukf", preset="paper")  # the library defaults
    run_bank(rec.meas[:50], rec.cmd[:50], params, 0.01, cfg)  # load the compiled code
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        run_bank(rec.meas, rec.cmd, params, 0.01, cfg)
        best = min(best, time.perf_counter() - t0)
    ours = (rec.n - 1) / best
    n_ref = 1500
    t0 = time.perf_counter()
    filterpy_bank(rec.meas, rec.cmd, params, 0.01, cfg, n_ref)
    ref = (n_ref - 1) / (time.perf_counter() - t0)
    out = {"bank_steps_per_s": round(ours), "filterpy_bank_steps_per_s": round(ref),
           "ratio": round(ours / ref, 1)}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
