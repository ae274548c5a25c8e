"""Fly the truth plant under the autopilot, with faults and sensors: plant -> sensors -> record.

The autopilot reads only the measurements, never the estimator, so a whole flight can be
flown first and the estimator bank run over its record afterwards (data flows one way).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fdd_harness.autopilot import Autopilot, AutopilotGains, Targets
from fdd_harness.faults import Fault, FaultSchedule
from fdd_harness.plant import TRUTH_NAMES, TX, Commands, Plant, Trim
from fdd_harness.sensors import MX, NoiseStd, Sensors

CMD_NAMES = ("aileron_cmd_rad", "elevator_cmd_rad", "rudder_cmd_rad", "throttle_cmd")
#: What the autopilot reads, in :meth:`Autopilot.command`'s argument order.
AUTOPILOT_INPUTS = ("phi_rad", "theta_rad", "p_rad_s", "q_rad_s", "r_rad_s", "airspeed_mps",
                    "altitude_m")


@dataclass(frozen=True)
class FlightRecord:
    """One flight, a row per sample. ``cmd[k]`` is the command applied over
    (t[k-1], t[k]]; ``cmd[0]`` is the trim."""

    t_s: np.ndarray
    truth: np.ndarray  # (n, len(TRUTH_NAMES))
    meas: np.ndarray  # (n, len(MEAS_NAMES))
    cmd: np.ndarray  # (n, 4)
    trim: Trim
    status: str  # "ok" or why the flight ended early

    @property
    def n(self) -> int:
        return len(self.t_s)


def fly(plant: Plant, *, airspeed_mps: float, altitude_m: float, duration_s: float,
        targets: Targets | None, gains: AutopilotGains | None, faults: list[Fault],
        noise: NoiseStd, seed_sequence: np.random.SeedSequence) -> FlightRecord:
    """Trim, then fly ``duration_s`` at the plant's sample time.

    ``seed_sequence`` gives two child streams: sensors, then fault motions.
    """
    sensor_seed, fault_seed = seed_sequence.spawn(2)
    dt = plant.dt_s
    n = int(round(duration_s / dt)) + 1
    trim = plant.trim(airspeed_mps, altitude_m)
    targets = targets or Targets(airspeed_mps=airspeed_mps, altitude_m=altitude_m)
    ap = Autopilot(trim, targets, dt, gains)
    schedule = FaultSchedule(faults, np.random.default_rng(fault_seed))
    sensors = Sensors(noise, np.random.default_rng(sensor_seed))

    t = np.arange(n) * dt
    truth = np.full((n, len(TRUTH_NAMES)), np.nan)
    cmd = np.full((n, 4), np.nan)
    plant.truth(truth[0])
    # the sensor noise of every step, drawn at once (the same stream as one draw a step);
    # the autopilot's seven inputs are measured as scalars in the loop, the whole
    # measurement vector after it (the same arithmetic, vectorised)
    noise = sensors.std * sensors.draws(n)
    ap_in = [(TX[name], MX[name]) for name in AUTOPILOT_INPUTS]
    c = Commands(np.radians(trim.aileron_deg), np.radians(trim.elevator_deg),
                 np.radians(trim.rudder_deg), trim.throttle)
    cmd[0] = (c.aileron_rad, c.elevator_rad, c.rudder_rad, c.throttle)
    status = "ok"
    last = n
    for k in range(1, n):
        tr, nz = truth[k - 1].tolist(), noise[k - 1].tolist()
        c = ap.command(*[tr[i] + nz[j] for i, j in ap_in])
        if schedule.faults:
            hooks = schedule.hooks(t[k - 1], truth[k - 1])
            if hooks:
                plant.set_hooks(hooks)
        status = plant.step_into(c, truth[k])
        cmd[k] = c
        if status != "ok":
            last = k + 1
            status = f"{status} at t = {t[k]:.2f} s"
            break
    meas = sensors.measure_all(truth[:last], noise[:last])
    return FlightRecord(t_s=t[:last], truth=truth[:last], meas=meas, cmd=cmd[:last],
                        trim=trim, status=status)
