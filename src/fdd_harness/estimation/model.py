"""The onboard model's structure ``rigid_body_6dof``: ``f(x, u, params, dt_s) -> x_next``
(docs/method.md section 1), and its parameters.

Euler-integrated rigid-body equations in body axes for the 8 states
``x = [u, v, w, p, q, r, phi, theta]`` (m/s, rad/s, rad), with aerodynamic forces and
moments linear in alpha, beta, rates and surfaces (Beard and McLain form), thrust from
throttle and airspeed, and gravity. Inputs ``u = [da, de, dr, throttle]`` (rad, 0..1).

The parameters come from an onboard-model file (:mod:`fdd_harness.estimation.onboard`;
``aircraft/arcaa_uas/onboard_model.yaml`` by default), never from the JSBSim aircraft;
docs/estimator.md lists every way the two differ. The functions are compiled with numba
(``cache=True``) and called from the filter kernels; calling them from Python works too.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from pydantic import Field, model_validator

from fdd_harness.config import StrictModel

STATE_NAMES = ("u_mps", "v_mps", "w_mps", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad",
               "theta_rad")
SX = {name: i for i, name in enumerate(STATE_NAMES)}
INPUT_NAMES = ("aileron_rad", "elevator_rad", "rudder_rad", "throttle")
N_STATES = 8

_COEF = {"ge": -10.0, "le": 10.0}  # a dimensionless coefficient or derivative: |c| <= 10


class RigidBody6DofParams(StrictModel):
    """The parameters of ``rigid_body_6dof`` (SI; coefficients dimensionless, ``_per_rad``
    per radian, rate derivatives per unit of the nondimensional rate). Bounds: what is
    physical for a small fixed-wing aircraft, generously."""

    mass_kg: float = Field(gt=0, le=10_000, description="mass")
    jx_kgm2: float = Field(gt=0, le=1e5, description="roll moment of inertia")
    jy_kgm2: float = Field(gt=0, le=1e5, description="pitch moment of inertia")
    jz_kgm2: float = Field(gt=0, le=1e5, description="yaw moment of inertia")
    jxz_kgm2: float = Field(ge=-1e5, le=1e5, description="product of inertia")
    wing_area_m2: float = Field(gt=0, le=1000, description="reference wing area")
    span_m: float = Field(gt=0, le=100, description="wing span")
    chord_m: float = Field(gt=0, le=50, description="mean aerodynamic chord")
    air_density_kgm3: float = Field(gt=0, le=2.0, description="air density (constant)")
    gravity_mps2: float = Field(ge=9.0, le=10.5, description="gravity")
    CL0: float = Field(**_COEF, description="lift at zero alpha")
    CLalpha_per_rad: float = Field(gt=0, le=20, description="lift slope")
    CLq: float = Field(ge=-100, le=100, description="lift per pitch rate")
    CLde_per_rad: float = Field(**_COEF, description="lift per elevator")
    CDp: float = Field(ge=0, le=2, description="parasitic drag")
    CDde_per_rad: float = Field(ge=0, le=10, description="drag per |elevator|")
    oswald_e: float = Field(gt=0, le=1, description="Oswald efficiency")
    CY0: float = Field(**_COEF, description="side force at zero sideslip")
    CYbeta_per_rad: float = Field(**_COEF, description="side force per sideslip")
    CYp: float = Field(**_COEF, description="side force per roll rate")
    CYr: float = Field(**_COEF, description="side force per yaw rate")
    CYda_per_rad: float = Field(**_COEF, description="side force per aileron")
    CYdr_per_rad: float = Field(**_COEF, description="side force per rudder")
    Cl0: float = Field(**_COEF, description="rolling moment at zero sideslip")
    Clbeta_per_rad: float = Field(**_COEF, description="dihedral effect")
    Clp: float = Field(**_COEF, description="roll damping")
    Clr: float = Field(**_COEF, description="rolling moment per yaw rate")
    Clda_per_rad: float = Field(**_COEF, description="aileron effectiveness")
    Cldr_per_rad: float = Field(**_COEF, description="rolling moment per rudder")
    Cm0: float = Field(**_COEF, description="pitching moment at zero alpha")
    Cmalpha_per_rad: float = Field(**_COEF, description="pitch stiffness")
    Cmq: float = Field(ge=-200, le=200, description="pitch damping")
    Cmde_per_rad: float = Field(**_COEF, description="elevator effectiveness")
    Cn0: float = Field(**_COEF, description="yawing moment at zero sideslip")
    Cnbeta_per_rad: float = Field(**_COEF, description="weathercock stability")
    Cnp: float = Field(**_COEF, description="yawing moment per roll rate")
    Cnr: float = Field(**_COEF, description="yaw damping")
    Cnda_per_rad: float = Field(**_COEF, description="adverse yaw per aileron")
    Cndr_per_rad: float = Field(**_COEF, description="rudder effectiveness")
    max_power_w: float = Field(ge=0, le=1e7, description="shaft power at full throttle")
    propulsive_efficiency: float = Field(gt=0, le=1, description="propeller efficiency")
    thrust_min_airspeed_mps: float = Field(gt=0, le=100, description="airspeed below which "
                                           "the thrust stops growing")

    @model_validator(mode="after")
    def _inertia(self) -> RigidBody6DofParams:
        if not self.jx_kgm2 * self.jz_kgm2 > self.jxz_kgm2**2:
            raise ValueError(f"jxz_kgm2 {self.jxz_kgm2}: the inertia tensor is not positive "
                             f"definite (expected jx * jz > jxz^2)")
        return self

    def vector(self) -> np.ndarray:
        """Packed for the compiled kernels (order of :data:`PARAM_NAMES`), with derived
        inertia constants appended."""
        base = [getattr(self, n) for n in PARAM_NAMES]
        jx, jy, jz, jxz = self.jx_kgm2, self.jy_kgm2, self.jz_kgm2, self.jxz_kgm2
        gam = jx * jz - jxz**2
        derived = [
            jxz * (jx - jy + jz) / gam,  # G1
            (jz * (jz - jy) + jxz**2) / gam,  # G2
            jz / gam,  # G3
            jxz / gam,  # G4
            (jz - jx) / jy,  # G5
            jxz / jy,  # G6
            ((jx - jy) * jx + jxz**2) / gam,  # G7
            jx / gam,  # G8
            math.pi * self.oswald_e * self.span_m**2 / self.wing_area_m2,  # pi e AR
        ]
        return np.array(base + derived, dtype=np.float64)


PARAM_NAMES = tuple(RigidBody6DofParams.model_fields)
_P = {name: i for i, name in enumerate(PARAM_NAMES)}
_N = len(PARAM_NAMES)
(I_MASS, I_JY, I_S, I_B, I_C, I_RHO, I_G, I_CL0, I_CLA, I_CLQ, I_CLDE, I_CDP, I_CDDE,
 I_CY0, I_CYB, I_CYP, I_CYR, I_CYDA, I_CYDR, I_CL0R, I_CLB, I_CLP, I_CLR, I_CLDA, I_CLDR,
 I_CM0, I_CMA, I_CMQ, I_CMDE, I_CN0, I_CNB, I_CNP, I_CNR, I_CNDA, I_CNDR, I_PMAX, I_ETA,
 I_VMIN) = (_P[n] for n in (
    "mass_kg", "jy_kgm2", "wing_area_m2", "span_m", "chord_m", "air_density_kgm3",
    "gravity_mps2", "CL0", "CLalpha_per_rad", "CLq", "CLde_per_rad", "CDp", "CDde_per_rad",
    "CY0", "CYbeta_per_rad", "CYp", "CYr", "CYda_per_rad", "CYdr_per_rad", "Cl0",
    "Clbeta_per_rad", "Clp", "Clr", "Clda_per_rad", "Cldr_per_rad", "Cm0", "Cmalpha_per_rad",
    "Cmq", "Cmde_per_rad", "Cn0", "Cnbeta_per_rad", "Cnp", "Cnr", "Cnda_per_rad",
    "Cndr_per_rad", "max_power_w", "propulsive_efficiency", "thrust_min_airspeed_mps"))
I_G1, I_G2, I_G3, I_G4, I_G5, I_G6, I_G7, I_G8, I_PIEAR = range(_N, _N + 9)


@numba.njit(cache=True, fastmath=False)
def derivatives(x, da, de, dr, throttle, prm, out, wu=0.0, wv=0.0, ww=0.0):
    """State derivative of the 8-state model into ``out`` (no allocation).

    ``x[:3]`` is the velocity over the ground (body axes, as an INS gives it); ``(wu, wv,
    ww)`` the wind in body axes, so the aerodynamics see the air-relative velocity
    ``x[:3] - wind`` (zero wind: the two are the same). Steady wind over the step."""
    u, v, w, p, q, r, phi, theta = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]
    ua, vaa, wa = u - wu, v - wv, w - ww  # air-relative
    va = math.sqrt(ua * ua + vaa * vaa + wa * wa)
    if va < 1.0:
        va = 1.0
    alpha = math.atan2(wa, ua)
    sb = vaa / va
    if sb > 1.0:
        sb = 1.0
    elif sb < -1.0:
        sb = -1.0
    beta = math.asin(sb)
    qbar_s = 0.5 * prm[I_RHO] * va * va * prm[I_S]
    b2v = prm[I_B] / (2.0 * va)
    c2v = prm[I_C] / (2.0 * va)
    cl_alpha = prm[I_CL0] + prm[I_CLA] * alpha
    cl = cl_alpha + prm[I_CLQ] * c2v * q + prm[I_CLDE] * de
    cd = prm[I_CDP] + cl_alpha * cl_alpha / prm[I_PIEAR] + prm[I_CDDE] * abs(de)
    ca, sa = math.cos(alpha), math.sin(alpha)
    fx = qbar_s * (-cd * ca + cl * sa)
    fz = qbar_s * (-cd * sa - cl * ca)
    fy = qbar_s * (prm[I_CY0] + prm[I_CYB] * beta + prm[I_CYP] * b2v * p
                   + prm[I_CYR] * b2v * r + prm[I_CYDA] * da + prm[I_CYDR] * dr)
    vt = va if va > prm[I_VMIN] else prm[I_VMIN]
    thrust = prm[I_ETA] * throttle * prm[I_PMAX] / vt
    roll = qbar_s * prm[I_B] * (prm[I_CL0R] + prm[I_CLB] * beta + prm[I_CLP] * b2v * p
                                + prm[I_CLR] * b2v * r + prm[I_CLDA] * da + prm[I_CLDR] * dr)
    pitch = qbar_s * prm[I_C] * (prm[I_CM0] + prm[I_CMA] * alpha + prm[I_CMQ] * c2v * q
                                 + prm[I_CMDE] * de)
    yaw = qbar_s * prm[I_B] * (prm[I_CN0] + prm[I_CNB] * beta + prm[I_CNP] * b2v * p
                               + prm[I_CNR] * b2v * r + prm[I_CNDA] * da + prm[I_CNDR] * dr)
    m = prm[I_MASS]
    g = prm[I_G]
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    out[0] = r * v - q * w - g * sth + (fx + thrust) / m
    out[1] = p * w - r * u + g * cth * sphi + fy / m
    out[2] = q * u - p * v + g * cth * cphi + fz / m
    out[3] = (prm[I_G1] * p * q - prm[I_G2] * q * r + prm[I_G3] * roll + prm[I_G4] * yaw)
    out[4] = (prm[I_G5] * p * r - prm[I_G6] * (p * p - r * r) + pitch / prm[I_JY])
    out[5] = (prm[I_G7] * p * q - prm[I_G1] * q * r + prm[I_G4] * roll + prm[I_G8] * yaw)
    out[6] = p + (q * sphi + r * cphi) * sth / cth
    out[7] = q * cphi - r * sphi


@numba.njit(cache=True)
def step_into(x, da, de, dr, throttle, prm, dt_s, xdot, out, wu=0.0, wv=0.0, ww=0.0):
    """One Euler step of the first 8 entries of ``x`` into ``out`` (no allocation); the
    wind ``(wu, wv, ww)`` in body axes as :func:`derivatives` takes it."""
    derivatives(x, da, de, dr, throttle, prm, xdot, wu, wv, ww)
    for i in range(N_STATES):
        out[i] = x[i] + dt_s * xdot[i]


def f(x: np.ndarray, u: np.ndarray, params: np.ndarray, dt_s: float) -> np.ndarray:
    """``x_next = f(x, u, params, dt_s)``: one Euler step of the 8-state model.

    ``params`` is :meth:`ModelParams.vector`; ``u = [da, de, dr, throttle]``, optionally
    followed by the wind in body axes ``[wu, wv, ww]`` (m/s).
    """
    x = np.asarray(x, dtype=np.float64)
    out = np.empty(N_STATES)
    wind = (float(u[4]), float(u[5]), float(u[6])) if len(u) > 4 else (0.0, 0.0, 0.0)
    step_into(x, float(u[0]), float(u[1]), float(u[2]), float(u[3]), params, float(dt_s),
              np.empty(N_STATES), out, *wind)
    return out


def hypothesis_step(s: np.ndarray, kind: int, cmd: np.ndarray, other_a: float,
                    other_e: float, params: np.ndarray, dt_s: float) -> np.ndarray:
    """One model step of a hypothesis ``kind`` filter's state ``s`` (8, 9 or 10 long; kind 0
    no fault, 1 aileron, 2 elevator, 3 both): the surfaces it carries are its states (random
    walks, carried unchanged); the others are the commands (kind 0) or ``other_a`` /
    ``other_e``. ``cmd``: ``[da, de, dr, throttle]``, optionally the body wind after them. The
    numpy statement the filterpy bank (``benchmarks/bank.py``) and the tests' reference bank
    step with."""
    m = N_STATES
    da = cmd[0] if kind == 0 else (s[m] if kind in (1, 3) else other_a)
    de = cmd[1] if kind == 0 else (s[m] if kind == 2 else (s[m + 1] if kind == 3 else other_e))
    out = np.empty(m)
    wind = (cmd[4], cmd[5], cmd[6]) if len(cmd) > 4 else (0.0, 0.0, 0.0)
    step_into(s, da, de, cmd[2], cmd[3], params, dt_s, np.empty(m), out, *wind)
    return np.r_[out, s[m:]]


def wind_from_air_data(meas_vel_body_mps: np.ndarray, airspeed_mps: np.ndarray,
                       alpha_rad: np.ndarray, beta_rad: np.ndarray) -> np.ndarray:
    """The wind in body axes an onboard computer infers: the measured velocity over the
    ground minus the air-relative velocity from the measured air data (airspeed, angle of
    attack, sideslip; ``alpha = atan2(w, u)``, ``beta = asin(v / V)`` as the model uses).
    Arrays of n samples; returns (n, 3)."""
    va = np.asarray(airspeed_mps, dtype=float)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    cb, sb = np.cos(beta_rad), np.sin(beta_rad)
    air = np.stack([va * ca * cb, va * sb, va * sa * cb], axis=1)
    return np.asarray(meas_vel_body_mps, dtype=float) - air
