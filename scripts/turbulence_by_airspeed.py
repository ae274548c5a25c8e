"""What the turbulence is worth to a fault filter, by airspeed (docs/estimator.md,
"Turbulence and the airspeed"): the one-step roll- and pitch-rate residual of the onboard
model fed the truth plant's true state, surfaces and air-relative velocity (what is left is
the turbulence's rotational part, which no sensor measures), and that residual as the
aileron or elevator offset that would make it (over the model's own response to a 3 deg
offset at the same sample).

    .venv/bin/python scripts/turbulence_by_airspeed.py [--seeds 2] [--duration-s 60]

Level flight at 300 m on the default aircraft, light and moderate turbulence, two seeds a
cell; a few seconds a flight.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from fdd_harness.estimation.model import f
from fdd_harness.estimation.onboard import default_params
from fdd_harness.flight.air import SEVERITY, Air, Turbulence
from fdd_harness.flight.fly import FlightPlan, fly
from fdd_harness.flight.plant import TX, Plant

AIRSPEEDS_MPS = (22, 26, 30, 40, 55)
SETTLE_S = 5.0  # the first seconds (trim, the turbulence starting) are not counted
OFFSET_DEG = 3.0


def residuals(plant: Plant, airspeed_mps: float, severity: str, seed: int, duration_s: float,
              dt_s: float = 0.01) -> tuple[float, float, float, float]:
    """(roll-rate residual std, pitch-rate residual std, mean |roll-rate response| to a
    3 deg aileron offset, the same for the elevator on pitch rate), rad/s per step."""
    params = default_params()
    air = Air(turbulence=Turbulence(severity, SEVERITY[severity][0]))
    rec = fly(plant, FlightPlan(duration_s=duration_s, airspeed_mps=airspeed_mps,
                                altitude_m=300.0, air=air), np.random.SeedSequence(seed))
    t = rec.truth
    x = t[:, :8]
    va, al, be = t[:, TX["airspeed_mps"]], t[:, TX["alpha_rad"]], t[:, TX["beta_rad"]]
    v_air = np.column_stack([va * np.cos(al) * np.cos(be), va * np.sin(be),
                             va * np.sin(al) * np.cos(be)])
    wind = x[:, :3] - v_air  # the wind in body axes: what the model's aerodynamics take off
    err, d_ail, d_elev = [], [], []
    for k in range(int(SETTLE_S / dt_s), rec.n):
        u = np.array([t[k - 1, TX["aileron_eff_rad"]], t[k - 1, TX["elevator_eff_rad"]],
                      t[k - 1, TX["rudder_eff_rad"]], rec.cmd[k, 3], *wind[k - 1]])
        pred = f(x[k - 1], u, params, dt_s)
        err.append(x[k, 3:5] - pred[3:5])
        ua, ue = u.copy(), u.copy()
        ua[0] += math.radians(OFFSET_DEG)
        ue[1] += math.radians(OFFSET_DEG)
        d_ail.append(abs(f(x[k - 1], ua, params, dt_s)[3] - pred[3]))
        d_elev.append(abs(f(x[k - 1], ue, params, dt_s)[4] - pred[4]))
    e = np.array(err)
    return float(e[:, 0].std()), float(e[:, 1].std()), float(np.mean(d_ail)), \
        float(np.mean(d_elev))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--duration-s", type=float, default=60.0)
    args = ap.parse_args()
    plant = Plant()
    print("| turbulence | airspeed (m/s) | roll-rate residual (rad/s per step) | pitch-rate "
          "residual | aileron offset it is worth (deg) | elevator offset (deg) |")
    print("|---|---|---|---|---|---|")
    for severity in ("light", "moderate"):
        for va in AIRSPEEDS_MPS:
            r = np.mean([residuals(plant, va, severity, s, args.duration_s)
                         for s in range(1, args.seeds + 1)], axis=0)
            print(f"| {severity} | {va} | {r[0]:.4f} | {r[1]:.4f} | "
                  f"{OFFSET_DEG * r[0] / r[2]:.2f} | {OFFSET_DEG * r[1] / r[3]:.2f} |")


if __name__ == "__main__":
    main()
