"""PID autopilot holding steady flight: roll on aileron, altitude through pitch on elevator,
airspeed on throttle, and a yaw damper on rudder.

It reads *measured* (noisy) states, as a real autopilot does, and adds its corrections to
the trimmed commands (JSBSim's trim leaves the aircraft balanced there). Gains use the
paper's form ``u = trim + kp e + ki int(e) + kd de/dt`` with ``de/dt = -rate`` for the
attitude loops, so the paper's gains (method.md section 7) plug in with their signs:
aileron (0.2279, 0.0027, 0.2) and elevator (-0.055, -0.01, -0.1). Our defaults differ
where the paper's did not hold our airframe (see docs/autopilot.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fdd_harness.plant import LIMIT_RAD, Commands, Trim


@dataclass(frozen=True)
class PID:
    kp: float
    ki: float
    kd: float
    integral_limit: float  # anti-windup clamp on ki * integral, output units


@dataclass(frozen=True)
class AutopilotGains:
    """Loop gains (SI: rad, m, m/s); see the module docstring for the form."""

    roll: PID = field(default_factory=lambda: PID(0.2279, 0.05, 0.2, math.radians(5.0)))
    pitch: PID = field(default_factory=lambda: PID(-0.8, -0.3, -0.12, math.radians(8.0)))
    altitude_to_pitch: PID = field(
        default_factory=lambda: PID(0.01, 0.001, 0.0, math.radians(5.0)))
    airspeed: PID = field(default_factory=lambda: PID(0.04, 0.005, 0.0, 0.4))
    yaw_damper_rad_per_rad_s: float = 0.3
    pitch_cmd_limit_rad: float = math.radians(10.0)
    altitude_filter_tau_s: float = 1.0  # first-order low-pass on the noisy altitude


@dataclass(frozen=True)
class Targets:
    airspeed_mps: float
    altitude_m: float
    roll_rad: float = 0.0


class Autopilot:
    """Stateful PID controller; :meth:`command` is called once per sample."""

    def __init__(self, trim: Trim, targets: Targets, dt_s: float,
                 gains: AutopilotGains | None = None) -> None:
        self.gains = gains or AutopilotGains()
        self.targets = targets
        self.dt_s = dt_s
        self.trim = trim
        self._theta_trim_rad = math.radians(trim.theta_deg)
        self._trim_rad = (math.radians(trim.aileron_deg), math.radians(trim.elevator_deg),
                          math.radians(trim.rudder_deg))
        self._i_roll = 0.0
        self._i_pitch = 0.0
        self._i_alt = 0.0
        self._i_speed = 0.0
        self._h_filt_m = float(trim.altitude_m)

    @staticmethod
    def _integrate(acc: float, err: float, ki: float, dt: float, limit: float) -> float:
        """One step of a clamped integrator (so that ``|ki * acc| <= limit``)."""
        acc += err * dt
        if ki != 0.0:
            bound = limit / abs(ki)
            acc = min(max(acc, -bound), bound)
        return acc

    def command(self, phi_rad: float, theta_rad: float, p_rad_s: float, q_rad_s: float,
                r_rad_s: float, airspeed_mps: float, altitude_m: float) -> Commands:
        """The commands for the next step from this step's measurements. Written flat (one
        call a sample, in the flight loop); the same arithmetic as the PID form above."""
        g, t, dt, tr = self.gains, self.targets, self.dt_s, self.trim
        integ = self._integrate
        # roll hold
        e = t.roll_rad - phi_rad
        roll = g.roll
        self._i_roll = integ(self._i_roll, e, roll.ki, dt, roll.integral_limit)
        da = self._trim_rad[0] + roll.kp * e + roll.ki * self._i_roll + roll.kd * (-p_rad_s)
        # altitude -> pitch attitude -> elevator
        self._h_filt_m += min(dt / g.altitude_filter_tau_s, 1.0) * (altitude_m - self._h_filt_m)
        eh = t.altitude_m - self._h_filt_m
        a2p = g.altitude_to_pitch
        self._i_alt = integ(self._i_alt, eh, a2p.ki, dt, a2p.integral_limit)
        theta_cmd = self._theta_trim_rad + a2p.kp * eh + a2p.ki * self._i_alt
        lim = g.pitch_cmd_limit_rad
        theta_cmd = min(max(theta_cmd, -lim), lim)
        e = theta_cmd - theta_rad
        pitch = g.pitch
        self._i_pitch = integ(self._i_pitch, e, pitch.ki, dt, pitch.integral_limit)
        de = self._trim_rad[1] + pitch.kp * e + pitch.ki * self._i_pitch \
            + pitch.kd * (-q_rad_s)
        # airspeed -> throttle
        ev = t.airspeed_mps - airspeed_mps
        spd = g.airspeed
        self._i_speed = integ(self._i_speed, ev, spd.ki, dt, spd.integral_limit)
        thr = tr.throttle + spd.kp * ev + spd.ki * self._i_speed
        # yaw damper (positive rudder yaws nose-left on this airframe)
        dr = self._trim_rad[2] + g.yaw_damper_rad_per_rad_s * r_rad_s
        return Commands(min(max(da, -_AIL), _AIL), min(max(de, -_ELEV), _ELEV),
                        min(max(dr, -_RUD), _RUD), min(max(thr, 0.0), 1.0))


_AIL, _ELEV, _RUD = LIMIT_RAD["aileron"], LIMIT_RAD["elevator"], LIMIT_RAD["rudder"]


def _clip(x: float, limit: float) -> float:
    return min(max(x, -limit), limit)
