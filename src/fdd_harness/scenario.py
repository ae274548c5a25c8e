"""Scenario files: the one place YAML is read and validated (pydantic, unknown keys
forbidden, frozen). Errors name the file, the field path, the bad value and what is expected.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from fdd_harness.autopilot import PID, AutopilotGains
from fdd_harness.bank import BankConfig
from fdd_harness.faults import KINDS, SURFACE_SIDES, Fault
from fdd_harness.paths import known_aircraft
from fdd_harness.scoring import DEFAULT_CLEAR_GRACE_S

SURFACE_LIMIT_DEG = {"aileron": 15.0, "left_aileron": 15.0, "right_aileron": 15.0,
                     "elevator": 25.0, "rudder": 20.0}


class ScenarioError(ValueError):
    """Bad scenario input; ``errors`` holds one line per problem."""

    def __init__(self, errors: list[str]) -> None:
        super().__init__("\n".join(errors))
        self.errors = errors


class _Strict(BaseModel):
    # strict: no silent coercion of "90" or true into numbers; finite numbers only
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Initial(_Strict):
    airspeed_mps: float = Field(30.0, gt=0)
    altitude_m: float = Field(300.0, gt=0)


class TargetsCfg(_Strict):
    airspeed_mps: float | None = Field(None, gt=0)
    altitude_m: float | None = Field(None, gt=0)
    roll_deg: float = Field(0.0, ge=-45, le=45)


class PIDCfg(_Strict):
    kp: float
    ki: float
    kd: float
    integral_limit: float = Field(gt=0)


class GainsCfg(_Strict):
    """Any loop left out keeps its default (fdd_harness.autopilot.AutopilotGains)."""

    roll: PIDCfg | None = None
    pitch: PIDCfg | None = None
    altitude_to_pitch: PIDCfg | None = None
    airspeed: PIDCfg | None = None
    yaw_damper_rad_per_rad_s: float | None = None


class AutopilotCfg(_Strict):
    targets: TargetsCfg = TargetsCfg()
    gains: GainsCfg = GainsCfg()


class NoiseCfg(_Strict):
    velocity_mps: float
    angle_deg: float
    rate_dps: float
    airspeed_mps: float | None = None
    altitude_m: float = 0.5

    @field_validator("velocity_mps", "angle_deg", "rate_dps", "airspeed_mps", "altitude_m")
    @classmethod
    def _positive(cls, v: float | None, info: ValidationInfo) -> float | None:
        if v is None:
            return v
        zero_ok = bool(info.context and info.context.get("allow_zero_noise"))
        if not math.isfinite(v) or v < 0 or (v == 0 and not zero_ok):
            raise ValueError("expected a noise standard deviation > 0" +
                             (" (0 allowed in a sweep)" if not zero_ok else " or 0"))
        return v


class SensorsCfg(_Strict):
    noise_std: NoiseCfg = NoiseCfg(velocity_mps=0.02, angle_deg=0.02, rate_dps=0.02)


class FaultCfg(_Strict):
    surface: Literal["aileron", "left_aileron", "right_aileron", "elevator", "rudder"]
    kind: Literal["floating", "lock_in_place", "hard_over", "loss_of_effectiveness"]
    start_s: float = Field(ge=0)
    end_s: float
    amplitude_deg: float | None = Field(None, gt=0)
    center_deg: float | None = None
    position_deg: float | None = None
    effectiveness: float | None = Field(None, ge=0, lt=1)

    @model_validator(mode="after")
    def _consistent(self) -> FaultCfg:
        lim = SURFACE_LIMIT_DEG[self.surface]
        if not self.end_s > self.start_s:
            raise ValueError(f"end_s {self.end_s} must be after start_s {self.start_s}")
        need = {"floating": "amplitude_deg", "loss_of_effectiveness": "effectiveness"}
        allowed = {"floating": {"amplitude_deg", "center_deg"},
                   "lock_in_place": {"position_deg"}, "hard_over": {"position_deg"},
                   "loss_of_effectiveness": {"effectiveness"}}[self.kind]
        if self.kind in need and getattr(self, need[self.kind]) is None:
            raise ValueError(f"a {self.kind} fault needs {need[self.kind]}")
        for opt in ("amplitude_deg", "center_deg", "position_deg", "effectiveness"):
            if getattr(self, opt) is not None and opt not in allowed:
                raise ValueError(f"{opt} does not apply to a {self.kind} fault "
                                 f"(it takes {sorted(allowed)})")
        if self.amplitude_deg is not None and self.amplitude_deg > lim:
            raise ValueError(f"amplitude_deg {self.amplitude_deg} is past the {self.surface} "
                             f"limit of {lim} deg")
        for name in ("center_deg", "position_deg"):
            v = getattr(self, name)
            if v is not None and abs(v) > lim:
                raise ValueError(f"{name} {v} is past the {self.surface} limit of +-{lim} deg")
        return self

    def to_fault(self) -> Fault:
        def rad(d: float | None) -> float | None:
            return None if d is None else math.radians(d)

        return Fault(surface=self.surface, kind=self.kind, start_s=self.start_s,
                     end_s=self.end_s, amplitude_rad=rad(self.amplitude_deg),
                     center_rad=rad(self.center_deg), position_rad=rad(self.position_deg),
                     effectiveness=self.effectiveness)


_BANK = BankConfig()

#: Named classifier configurations (method.md sections 2-3). ``paper``: the paper exactly
#: (alpha_i dropped, each fault filter fed the other's latest estimate); ``robust``: the full
#: Gaussian likelihood and the command cross-fed (meets the targets against our plant).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"use_alpha_term": False, "cross_feed": "estimate"},
    "robust": {"use_alpha_term": True, "cross_feed": "command"},
}
DEFAULT_PRESET = "robust"


class AssumedNoiseCfg(_Strict):
    """The sensor noise the filters' R assumes (what the filters are told, not the truth)."""

    velocity_mps: float = Field(gt=0)
    angle_deg: float = Field(gt=0)
    rate_dps: float = Field(gt=0)


class FddCfg(_Strict):
    """The bank's settings. ``preset`` fills ``use_alpha_term`` and ``cross_feed``; fields
    given beside it override it. Other defaults are :class:`fdd_harness.bank.BankConfig`'s."""

    preset: Literal["paper", "robust"] = DEFAULT_PRESET
    maf_window: int = Field(_BANK.maf_window, ge=1)
    ratio_threshold: float = Field(_BANK.ratio_threshold, gt=1)
    confirm_probability: float = Field(_BANK.confirm_probability, gt=0, lt=1)
    confirm_samples: int = Field(_BANK.confirm_samples, ge=1)
    probability_floor: float = Field(_BANK.probability_floor, ge=0, lt=1 / 3)
    use_alpha_term: bool
    cross_feed: Literal["estimate", "command"]
    q_velocity_mps: float = Field(_BANK.q_velocity_mps, gt=0)
    q_rate_rad_s: float = Field(_BANK.q_rate_rad_s, gt=0)
    q_angle_rad: float = Field(_BANK.q_angle_rad, gt=0)
    q_surface_rad: float = Field(_BANK.q_surface_rad, gt=0)
    #: what R assumes; None: the scenario's sensor noise
    assumed_noise_std: AssumedNoiseCfg | None = None

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        preset = data.get("preset", DEFAULT_PRESET)
        if not isinstance(preset, str) or preset not in PRESETS:
            return data  # the field validator names the bad preset
        return {**PRESETS[preset], **data}


class ReportCfg(_Strict):
    skip_initial_s: float = Field(10.0, ge=0)
    #: a declaration is supported this long after its fault ends (the scoring contract)
    clear_grace_s: float = Field(DEFAULT_CLEAR_GRACE_S, ge=0)


class Scenario(_Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_-]+$")
    duration_s: float = Field(gt=0)
    dt_s: float = Field(0.01, gt=0, le=0.1)
    seed: int = Field(0, ge=0)
    aircraft: str = "arcaa_uas"
    initial: Initial = Initial()
    autopilot: AutopilotCfg = AutopilotCfg()
    sensors: SensorsCfg = SensorsCfg()
    faults: list[FaultCfg] = []
    fdd: FddCfg = FddCfg.model_validate({})
    report: ReportCfg = ReportCfg()

    @field_validator("faults", mode="before")
    @classmethod
    def _empty_faults(cls, v: Any) -> Any:
        return [] if v is None else v  # "faults:" with nothing under it

    @field_validator("aircraft")
    @classmethod
    def _known_aircraft(cls, v: str) -> str:
        known = known_aircraft()
        if v not in known:
            raise ValueError(f"unknown aircraft; expected one of {known}")
        return v

    @model_validator(mode="after")
    def _faults_inside_the_run(self) -> Scenario:
        for i, f in enumerate(self.faults):
            if f.start_s >= self.duration_s or f.end_s > self.duration_s:
                raise ValueError(f"faults.{i}: window [{f.start_s}, {f.end_s}] s is outside "
                                 f"the run [0, {self.duration_s}] s")
        return self

    # -- conversions to the library's own types ------------------------------------------
    def gains(self) -> AutopilotGains:
        g = self.autopilot.gains
        base = AutopilotGains()
        kw: dict[str, Any] = {}
        for loop in ("roll", "pitch", "altitude_to_pitch", "airspeed"):
            cfg = getattr(g, loop)
            if cfg is not None:
                kw[loop] = PID(cfg.kp, cfg.ki, cfg.kd, cfg.integral_limit)
        if g.yaw_damper_rad_per_rad_s is not None:
            kw["yaw_damper_rad_per_rad_s"] = g.yaw_damper_rad_per_rad_s
        return AutopilotGains(**{**base.__dict__, **kw})

    def fault_list(self) -> list[Fault]:
        return [f.to_fault() for f in self.faults]

    def effective(self, seed: int | None = None) -> dict[str, Any]:
        """The whole configuration after defaults and presets, as JSON-ready data (the
        ``config`` of every summary); ``seed`` replaces the scenario's when given."""
        data = self.model_dump(mode="json")
        if seed is not None:
            data["seed"] = int(seed)
        return data


def _format(where: str, err: dict[str, Any]) -> str:
    path = ".".join(str(p) for p in err["loc"]) or "(top level)"
    value = err.get("input")
    shown = "{...}" if isinstance(value, dict) else repr(value)
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "missing":
        shown, msg = "missing", "a required field"

    if err["type"] == "extra_forbidden":
        msg = "unknown field (check the spelling)"
    return f"{where}: {path}: {shown}: {msg}"


def validate_mapping(data: Any, where: str, *, allow_zero_noise: bool = False) -> Scenario:
    if not isinstance(data, dict):
        raise ScenarioError([f"{where}: expected a YAML mapping at the top level, got "
                             f"{type(data).__name__}"])
    try:
        return Scenario.model_validate(data, context={"allow_zero_noise": allow_zero_noise})
    except ValidationError as exc:
        raise ScenarioError([_format(where, e) for e in exc.errors()]) from None


def read_yaml(path: str | Path) -> Any:
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ScenarioError([f"{p}: cannot read: {exc.strerror}"]) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError([f"{p}: not valid YAML: {str(exc).splitlines()[0]}"]) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate one scenario file; raises :class:`ScenarioError`."""
    return validate_mapping(read_yaml(path), str(path))


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def config_sha256(config: dict[str, Any]) -> str:
    """A stable hash of an effective configuration (sorted keys, compact JSON)."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


__all__ = ["KINDS", "SURFACE_SIDES", "Scenario", "ScenarioError", "load_scenario"]
