"""What every detector's onboard model is fed, per sample, from what an onboard computer
has (measured states and air data, the commands): the modelled surface positions, the wind
inferred from the air data, and the adaptive process noise (docs/estimator.md)."""

from __future__ import annotations

import math

import numpy as np

from fdd_harness import classifier as clf
from fdd_harness.detectors.kernels import actuator_lag

#: Columns of :func:`model_inputs`.
INPUT_COLUMNS = ("aileron_rad", "elevator_rad", "rudder_rad", "throttle", "wind_u_mps",
                 "wind_v_mps", "wind_w_mps", "dq_velocity_var", "dq_rate_var")


def model_inputs(meas: np.ndarray, cmd: np.ndarray, cfg, dt_s: float = 0.01) -> np.ndarray:
    """The model's inputs per step, ``[da, de, dr, throttle, wind_u, wind_v, wind_w,
    dq_vel, dq_rate]``: the commands (through the actuator model when ``cfg.actuator_tau_s``
    > 0); with ``cfg.air_relative`` the wind in body axes inferred from the previous
    sample's measurements (what is known when the step is predicted); with adaptive process
    noise the extra velocity and rate variance. ``cfg`` is a
    :class:`fdd_harness.detectors.mmae.BankConfig` (any object with its fields)."""
    from fdd_harness.model import wind_from_air_data
    from fdd_harness.sensors import MX

    out = np.zeros((len(cmd), 9))
    out[:, :4] = cmd
    if cfg.actuator_tau_s > 0:
        out[:, :3] = actuator_positions(out[:, :3], cfg.actuator_tau_s,
                                        cfg.actuator_rate_limit_rad_s, dt_s)
    adaptive = cfg.turbulence_q_velocity_per_mps > 0 or cfg.turbulence_q_rate_per_m > 0
    if cfg.air_relative or adaptive:
        if meas.shape[1] <= MX["beta_rad"]:
            raise ValueError("air_relative and adaptive process noise need the measured "
                             f"airspeed, alpha and beta (meas columns {MX['airspeed_mps']}-"
                             f"{MX['beta_rad']}); got {meas.shape[1]} columns")
        wind = wind_from_air_data(meas[:, :3], meas[:, MX["airspeed_mps"]],
                                  meas[:, MX["alpha_rad"]], meas[:, MX["beta_rad"]])
        prev = np.vstack([wind[:1], wind[:-1]])  # what is known when step k is predicted
        if cfg.air_relative:  # smoothed: sensor noise is white, the wind is not
            out[:, 4:7] = clf.moving_average(prev, max(1, int(round(cfg.air_smooth_s / dt_s))))
        if adaptive:
            sigma = turbulence_intensity(prev, cfg, dt_s)
            for col, q, gain in ((7, cfg.q_velocity_mps, cfg.turbulence_q_velocity_per_mps),
                                 (8, cfg.q_rate_rad_s, cfg.turbulence_q_rate_per_m)):
                out[:, col] = (q + gain * sigma) ** 2 - q**2
    return np.ascontiguousarray(out)


def actuator_positions(cmd_rad: np.ndarray, tau_s: float, rate_limit_rad_s: float,
                       dt_s: float) -> np.ndarray:
    """Surface positions from commands (n, k) through a first-order lag of ``tau_s`` (exact
    discretisation) and a rate limit, starting at the first command (trimmed flight)."""
    c = np.ascontiguousarray(cmd_rad, dtype=np.float64)
    out = np.empty_like(c)
    actuator_lag(c, 1.0 - math.exp(-dt_s / tau_s), rate_limit_rad_s * dt_s, out)
    return out


def turbulence_intensity(wind: np.ndarray, cfg, dt_s: float) -> np.ndarray:
    """Causal turbulence intensity (m/s) from the inferred wind (n, 3): the std over the
    last ``turbulence_window_s`` of the wind smoothed over ``turbulence_smooth_s`` (three
    axes in quadrature), with what white sensor noise leaves in it taken out (its variance
    per sample is half the mean squared step-to-step change, the turbulence barely moving
    in one sample; smoothing over m samples leaves 1/m of it), less
    ``turbulence_floor_mps``, never below 0."""
    m = max(1, int(round(cfg.turbulence_smooth_s / dt_s)))
    w = max(2, int(round(cfg.turbulence_window_s / dt_s)))
    smooth = clf.moving_average(wind, m)
    mean = clf.moving_average(smooth, w)
    var = np.clip(clf.moving_average(smooth**2, w) - mean**2, 0.0, None).sum(axis=1)
    step = np.vstack([np.zeros((1, 3)), np.diff(wind, axis=0)])
    noise_var = 0.5 * clf.moving_average(step**2, w).sum(axis=1)
    turb = np.sqrt(np.clip(var - noise_var / m, 0.0, None))
    return np.clip(turb - cfg.turbulence_floor_mps, 0.0, None)
