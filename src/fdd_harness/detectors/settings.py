"""Detector settings: each detector declares every setting once, in one pydantic model (type,
bounds, default, unit in its name, a one-line description). That model validates a
scenario's ``fdd:`` section (and each ``compare:`` entry), fills the effective configuration
of every summary, feeds the ``fdd-harness detectors`` listing and is what the detector's
runner reads.

The shared pieces, composed by the built-in detectors:

- :class:`DetectorSettings`: what every detector has (``method``, ``name``, ``modes``,
  ``onboard_model``); a plug-in's settings subclass it.
- :class:`FilterSettings`: a filter over the onboard model (R, Q, sigma points, what the
  model is fed: air data, adaptive process noise, actuator model), with the ``paper`` and
  ``robust`` presets of those fields.
- :class:`BankSettings`: the paper's classifier over a bank of hypothesis filters (floor,
  moving average, ratio decision, confirmation, declaration gate, cross-feed), with the
  presets' classifier fields.

A preset (``preset: robust``, the default, or ``paper``) fills the fields it names; a field
given beside it overrides it.
"""

from __future__ import annotations

import math
import types
import typing
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator

from fdd_harness.config import ConfigError, StrictModel
from fdd_harness.estimation.inputs import InputSettings
from fdd_harness.estimation.onboard import load_onboard_model
from fdd_harness.vocabulary import BANK_MODES, SINGLE_MODES, ordered_modes

ALL_COMMANDS = ("aileron", "elevator", "rudder", "throttle")
MAX_WINDOW_SAMPLES = 10_000  # maf_window, confirm_samples and other windows (documented)
MAX_NOISE = {"velocity_mps": 20.0, "angle_deg": 30.0, "rate_dps": 100.0}
NAME_PATTERN = r"^[A-Za-z0-9_]+$"
DEFAULT_PRESET = "robust"


class AssumedNoise(StrictModel):
    """The sensor noise the filters' R assumes (what the filters are told, not the truth)."""

    velocity_mps: float = Field(gt=0, le=MAX_NOISE["velocity_mps"])
    angle_deg: float = Field(gt=0, le=MAX_NOISE["angle_deg"])
    rate_dps: float = Field(gt=0, le=MAX_NOISE["rate_dps"])


class DetectorSettings(StrictModel):
    """What every detector's settings have. A detector's own model subclasses this with
    ``method: Literal["its_name"] = "its_name"`` and its own fields."""

    #: the modes a detector of this kind can declare, and the ones it must carry
    OFFERED_MODES: ClassVar[tuple[str, ...]] = SINGLE_MODES
    REQUIRED_MODES: ClassVar[tuple[str, ...]] = SINGLE_MODES
    #: the onboard-model structures it runs on (empty: it reads no model)
    MODEL_STRUCTURES: ClassVar[tuple[str, ...]] = ("rigid_body_6dof",)
    #: the aircraft folder whose ``onboard_model.yaml`` it flies when ``onboard_model`` is not
    #: given (None: the scenario's aircraft, the one JSBSim flies)
    DEFAULT_AIRCRAFT: ClassVar[str | None] = None

    method: str = Field(description="the detector (fdd-harness detectors lists them)")
    name: str | None = Field(None, pattern=NAME_PATTERN, max_length=40,
                             description="its name in summary.json and the CSV (default: "
                             "primary, or the compare entry's name)")
    modes: list[str] = Field(list(SINGLE_MODES), min_length=1, max_length=len(BANK_MODES),
                             description="the hypotheses it may declare")
    onboard_model: str | None = Field(None, description="an onboard-model file (relative to "
                                      "the scenario's folder; default: the aircraft's own)")

    @field_validator("modes")
    @classmethod
    def _modes(cls, v: list[str]) -> list[str]:
        return list(ordered_modes(v, require=cls.REQUIRED_MODES, offered=cls.OFFERED_MODES))

    @field_validator("onboard_model")
    @classmethod
    def _model_file(cls, v: str | None, info: ValidationInfo) -> str | None:
        """Resolved against the scenario's folder and validated now (a bad file is named
        with its key before any work)."""
        if v is None:
            return v
        base = (info.context or {}).get("base_dir")
        path = Path(v) if Path(v).is_absolute() or base is None else Path(base) / v
        try:
            model = load_onboard_model(path)
        except ConfigError as exc:
            raise ValueError("; ".join(exc.errors)) from None
        if cls.MODEL_STRUCTURES and model.structure not in cls.MODEL_STRUCTURES:
            raise ValueError(f"{path}: structure {model.structure}: this detector runs on "
                             f"{' or '.join(cls.MODEL_STRUCTURES)}")
        return str(model.path)

    # -- what the detector needs and offers (the listing and the checks read these) -------
    @property
    def uses_air_data(self) -> bool:
        """Whether it needs the measured airspeed, alpha and beta."""
        return False

    def input_settings(self) -> InputSettings:
        """What the onboard model is fed: by default each :class:`InputSettings` field at
        the default :class:`BankSettings` declares for it, so the commands as they are (no
        actuator model, no air data, no adaptive noise)."""
        return InputSettings.of(_FIELD_DEFAULTS)

    def commands_needed(self, model) -> tuple[str, ...]:
        """The commands it reads with its onboard ``model``, of ``aileron, elevator, rudder,
        throttle`` (a log without one of them is refused for it; by default all four)."""
        return ALL_COMMANDS

    def channels_needed(self, model) -> tuple[str, ...]:
        """The log's further named series it reads (``pitch_demand_rad``, ...), given its
        onboard model: it is given exactly these, a log without one is refused for it, and
        a post-fault output (``servo_out_*``, ``*_out``) or the truth is never one. None by
        default."""
        return ()

    def model_aircraft(self, scenario_aircraft: str) -> str:
        """The aircraft whose onboard model it flies without ``onboard_model``."""
        return self.DEFAULT_AIRCRAFT or scenario_aircraft

    def with_assumed_noise(self, velocity_mps: float, angle_deg: float,
                           rate_dps: float) -> DetectorSettings:
        """These settings with the sensor noise of the flight filled in where they leave it
        to the flight (no change for detectors that assume none)."""
        return self

    def effective(self) -> dict[str, Any]:
        """The settings as JSON-ready data (``summary.json``'s ``config`` and
        ``detectors.<name>.settings``)."""
        return self.model_dump(mode="json")


def _fill_preset(cls, data: Any) -> Any:
    """``preset``'s values under the fields given (the fields given win)."""
    if not isinstance(data, dict):
        return data
    preset = data.get("preset", DEFAULT_PRESET)
    if not isinstance(preset, str) or preset not in cls.PRESETS:
        return data  # the field's own validation names the bad preset
    fields = cls.model_fields
    return {**{k: v for k, v in cls.PRESETS[preset].items() if k in fields}, **data}


#: The filter and model-input fields of each preset: ``paper`` the paper's model (still air,
#: no actuator model), ``robust`` the configuration that meets the targets against our plant
#: (chosen on the held-out sweeps environment_holdout and tuning_holdout: docs/estimator.md).
FILTER_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"air_relative": False, "turbulence_q_velocity_per_mps": 0.0,
              "turbulence_q_rate_per_m": 0.0, "actuator_tau_s": 0.0},
    "robust": {"air_relative": True, "air_smooth_s": 0.1,
               "turbulence_q_velocity_per_mps": 0.15, "turbulence_q_rate_per_m": 0.3,
               "turbulence_rate_axes": [1.0, 0.12, 0.14], "turbulence_floor_mps": 0.05,
               "actuator_tau_s": 0.02},
}


class FilterSettings(DetectorSettings):
    """A Kalman filter over the onboard model: noise, sigma points, what the model is fed
    (docs/estimator.md)."""

    PRESETS: ClassVar[dict[str, dict[str, Any]]] = FILTER_PRESETS

    preset: Literal["paper", "robust"] = Field(DEFAULT_PRESET, description="named settings "
                                               "(fields given beside it override it)")
    assumed_noise_std: AssumedNoise | None = Field(None, description="what R assumes "
                                                   "(default: the scenario's sensor noise)")
    r_floor_scale: float = Field(1.0, gt=0, le=100, description="R's std never below this "
                                 "times the r_*_floor values")
    r_velocity_floor_mps: float = Field(0.01, gt=0, le=10, description="floor of R's "
                                        "velocity std")
    r_angle_floor_deg: float = Field(0.01, gt=0, le=10, description="floor of R's angle std")
    r_rate_floor_dps: float = Field(0.01, gt=0, le=10, description="floor of R's rate std")
    q_velocity_mps: float = Field(0.005, gt=0, le=10, description="process noise std per "
                                  "step: velocities")
    q_rate_rad_s: float = Field(0.005, gt=0, le=10, description="process noise std per step: "
                                "rates")
    q_angle_rad: float = Field(0.0002, gt=0, le=10, description="process noise std per step: "
                               "angles")
    q_surface_rad: float = Field(0.004, gt=0, le=10, description="random walk std per step "
                                 "of an estimated surface")
    p0_surface_deg: float = Field(2.0, gt=0, le=30, description="initial std of an estimated "
                                  "surface")
    sigma_alpha: float = Field(0.5, gt=0, le=1, description="Van der Merwe sigma-point "
                               "spread")
    sigma_beta: float = Field(2.0, ge=0, le=10, description="Van der Merwe prior knowledge "
                              "(2: Gaussian)")
    sigma_kappa: float = Field(0.0, ge=-5, le=10, description="Van der Merwe secondary "
                               "scaling")
    air_relative: bool = Field(False, description="aerodynamics from the air-relative "
                               "velocity of the measured air data (False: as if the air were "
                               "still)")
    air_smooth_s: float = Field(0.5, gt=0, le=60, description="the inferred wind, averaged "
                                "over this long")
    turbulence_q_velocity_per_mps: float = Field(0.0, ge=0, le=10, description="velocity "
                                                 "process-noise std per m/s of turbulence "
                                                 "intensity (0: off)")
    turbulence_q_rate_per_m: float = Field(0.0, ge=0, le=10, description="rate process-noise "
                                           "std (rad/s) per m/s of intensity (0: off)")
    turbulence_rate_axes: list[Annotated[float, Field(ge=0, le=10)]] = Field(
        [1.0, 1.0, 1.0], min_length=3, max_length=3, description="the rate gain's weight on "
        "roll, pitch and yaw rate")
    turbulence_window_s: float = Field(2.0, gt=0, le=60, description="window of the "
                                       "turbulence intensity")
    turbulence_smooth_s: float = Field(0.5, gt=0, le=60, description="smoothing of the wind "
                                       "before its intensity is judged")
    turbulence_floor_mps: float = Field(0.2, ge=0, le=20, description="intensity below this "
                                        "counts as none")
    actuator_tau_s: float = Field(0.0, ge=0, le=1, description="onboard actuator model: "
                                  "first-order lag (0: the command is the position)")
    actuator_rate_limit_rad_s: float = Field(5.236, gt=0, le=100, description="onboard "
                                             "actuator model: rate limit")

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        return _fill_preset(cls, data)

    @property
    def judges_turbulence(self) -> bool:
        """Whether the turbulence intensity is computed (for the adaptive process noise)."""
        return self.turbulence_q_velocity_per_mps > 0 or self.turbulence_q_rate_per_m > 0

    @property
    def uses_air_data(self) -> bool:
        return bool(self.air_relative) or self.judges_turbulence

    def input_settings(self) -> InputSettings:
        """Each :class:`InputSettings` field is the setting of its name (the airspeed
        scaling, which a single filter has no gate for: BankSettings' default)."""
        return InputSettings.of(self, fallback=_FIELD_DEFAULTS)

    def with_assumed_noise(self, velocity_mps: float, angle_deg: float,
                           rate_dps: float) -> FilterSettings:
        if self.assumed_noise_std is not None:
            return self
        return self.model_copy(update={"assumed_noise_std": AssumedNoise(
            velocity_mps=velocity_mps, angle_deg=angle_deg, rate_dps=rate_dps)})

    # -- the filters' matrices ------------------------------------------------------------
    def R(self) -> np.ndarray:
        """Measurement noise of the 8 measured states: the assumed noise, floored."""
        n = self.assumed_noise_std
        if n is None:
            raise ValueError("assumed_noise_std: not filled in (with_assumed_noise)")
        s = self.r_floor_scale
        vel = max(n.velocity_mps, s * self.r_velocity_floor_mps)
        ang = math.radians(max(n.angle_deg, s * self.r_angle_floor_deg))
        rate = math.radians(max(n.rate_dps, s * self.r_rate_floor_dps))
        return np.diag(np.array([vel, vel, vel, rate, rate, rate, ang, ang]) ** 2)

    def q8(self) -> np.ndarray:
        """Process-noise variances of the 8 measured states per step."""
        return np.array([self.q_velocity_mps] * 3 + [self.q_rate_rad_s] * 3
                        + [self.q_angle_rad] * 2) ** 2


#: The classifier fields of each preset: ``paper`` drops alpha_i and feeds each fault filter
#: the other's latest estimate, with no declaration gate; ``robust`` keeps the full Gaussian
#: likelihood, feeds the command, gates declarations on the estimated surface offset, and
#: asks a longer confirmation in turbulence (docs/estimator.md, "Confirmation in
#: turbulence"), both reading the turbulence as the surface offset it is worth at 30 m/s
#: ("Turbulence and the airspeed"; each chosen on the envelope tuning sweeps, judged on the
#: held-out ones).
BANK_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {**FILTER_PRESETS["paper"], "use_alpha_term": False, "cross_feed": "estimate",
              "declare_min_offset_deg": 0.0, "declare_offset_per_mps": [0.0, 0.0],
              "confirm_samples_per_mps": 0.0, "turbulence_reference_airspeed_mps": 0.0},
    "robust": {**FILTER_PRESETS["robust"], "use_alpha_term": True, "cross_feed": "command",
               "declare_min_offset_deg": 1.0, "declare_offset_per_mps": [4.0, 4.0],
               "confirm_samples_per_mps": 40.0, "turbulence_reference_airspeed_mps": 30.0},
}


class BankSettings(FilterSettings):
    """The paper's classifier over a bank of hypothesis filters (docs/method.md sections
    2-5): Bayes with a floor, moving average, ratio decision, confirmation; and the
    declaration gate of the robust preset (docs/estimator.md)."""

    OFFERED_MODES: ClassVar[tuple[str, ...]] = BANK_MODES
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = BANK_PRESETS

    use_alpha_term: bool = Field(description="keep the Gaussian normalisation alpha_i in the "
                                 "likelihood (the paper drops it)")
    cross_feed: Literal["estimate", "command"] = Field(
        description="what each fault filter takes for the surface it does not monitor: the "
        "other filter's latest estimate (the paper) or its command")
    probability_floor: float = Field(0.001, ge=0, lt=1 / 3, description="no mode "
                                     "probability below this")
    maf_window: int = Field(20, ge=1, le=MAX_WINDOW_SAMPLES, description="moving-average "
                            "window (samples)")
    ratio_threshold: float = Field(14.0, gt=1, le=1e12, description="decision: the top "
                                   "mode's probability over the next one's")
    confirm_probability: float = Field(0.95, gt=0, lt=1, description="confirmation: the "
                                       "decided probability to exceed")
    confirm_samples: int = Field(10, ge=1, le=MAX_WINDOW_SAMPLES, description="confirmation: "
                                 "samples in a row")
    confirm_samples_per_mps: float = Field(0.0, ge=0, le=MAX_WINDOW_SAMPLES, description=
                                           "... plus these samples per m/s of turbulence "
                                           "intensity (rounded down)")
    confirm_decrement: int = Field(0, ge=0, le=MAX_WINDOW_SAMPLES, description=
                                   "confirmation: a sample of no fault ends the run (0, the "
                                   "paper) or takes this many samples off it (a leaky count)")
    declare_min_offset_deg: float = Field(0.0, ge=0, le=30, description="a fault mode is "
                                          "declared only while its surface estimate is this "
                                          "far from the modelled position")
    declare_offset_per_mps: list[Annotated[float, Field(ge=0, le=30)]] = Field(
        [0.0, 0.0], min_length=2, max_length=2, description="... plus these (deg; aileron, "
        "elevator) per m/s of turbulence intensity")
    gate_hold_samples: int = Field(0, ge=0, le=MAX_WINDOW_SAMPLES, description="the gate "
                                   "holds a fault back only until the ungated decision has "
                                   "named it this many samples in a row (0: always)")
    gate_latch_samples: int = Field(0, ge=0, le=MAX_WINDOW_SAMPLES, description="a fault "
                                    "filter's gate, once open, stays open this many samples "
                                    "more (a float's offset swings through the command: "
                                    "0, each sample's offset alone)")
    turbulence_reference_airspeed_mps: float = Field(
        0.0, ge=0, le=100, description="the airspeed at which the gate's widening and the "
        "confirmation's lengthening hold as set: elsewhere they read the turbulence "
        "intensity times this over the measured airspeed (0: as set at every airspeed)")

    @field_validator("declare_offset_per_mps", mode="before")
    @classmethod
    def _one_for_both(cls, v: Any) -> Any:
        """One number is the widening of both surfaces' gates."""
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if not 0 <= v <= 30:
                raise ValueError("expected 0 to 30 deg per m/s, or [aileron, elevator]")
            return [float(v), float(v)]
        return v

    @model_validator(mode="after")
    def _floor(self) -> BankSettings:
        if self.probability_floor * len(self.modes) >= 1:
            raise ValueError(f"probability_floor {self.probability_floor} with "
                             f"{len(self.modes)} modes: expected below 1/{len(self.modes)}")
        return self

    @property
    def judges_turbulence(self) -> bool:
        """Also for the gate's widening."""
        return (super().judges_turbulence or any(v > 0 for v in self.declare_offset_per_mps)
                or self.confirm_samples_per_mps > 0)


#: Every setting's own default (no preset applied, no field validated): what
#: :meth:`DetectorSettings.input_settings` reads where a detector's settings lack a field.
_FIELD_DEFAULTS = BankSettings.model_construct()


# -- the listing (fdd-harness detectors) --------------------------------------------------

#: A setting's unit, read from the end of its name (the names carry their units).
UNIT_SUFFIXES = (("_rad2_s2", "rad^2/s^2"), ("_rad_s", "rad/s"), ("_per_mps", "per m/s"),
                 ("_per_m", "per m"), ("_mps", "m/s"), ("_dps", "deg/s"), ("_deg", "deg"),
                 ("_rad", "rad"), ("_nats", "nats"), ("_samples", "samples"), ("_db", "dB"),
                 ("_s", "s"), ("_m", "m"))
_BOUND_KEYS = ("gt", "ge", "lt", "le", "min_length", "max_length")


def unit_of(name: str) -> str | None:
    """The unit a setting's name ends with (``q_rate_rad_s``: rad/s), or None."""
    return next((unit for suffix, unit in UNIT_SUFFIXES if name.endswith(suffix)), None)


def _limits(metadata) -> dict[str, Any]:
    return {k: getattr(m, k) for m in metadata for k in _BOUND_KEYS
            if getattr(m, k, None) is not None}


def bounds_of(cls: type[DetectorSettings], name: str) -> dict[str, Any]:
    """What a setting accepts, as its declaration says: ``gt``/``ge``/``lt``/``le``, a
    list's ``min_length``/``max_length`` and its items' bounds (``each``), the
    ``choices`` of a literal (of ``modes``: the modes the detector offers)."""
    info = cls.model_fields[name]
    out = _limits(info.metadata)
    ann = info.annotation
    union = typing.get_origin(ann) in (typing.Union, types.UnionType)
    args = [a for a in typing.get_args(ann) if a is not type(None)] if union else [ann]
    if str in args:  # a name's length is in characters
        out = {("min_chars" if k == "min_length" else "max_chars" if k == "max_length"
                else k): v for k, v in out.items()}
    for a in args:
        if typing.get_origin(a) is Literal:
            out["choices"] = list(typing.get_args(a))
        elif typing.get_origin(a) is list and typing.get_args(a):
            item = typing.get_args(a)[0]
            if typing.get_origin(item) is Annotated:
                each = _limits([m for f in typing.get_args(item)[1:]
                                for m in getattr(f, "metadata", [f])])
                if each:
                    out["each"] = each
    if name == "modes":
        out["choices"] = list(cls.OFFERED_MODES)
    return out


def _effective(cls: type[DetectorSettings], data: dict) -> dict[str, Any] | None:
    try:
        return cls.model_validate(data).model_dump(mode="json")
    except (ValidationError, ValueError, TypeError):  # a plug-in's required fields
        return None


def describe_settings(cls: type[DetectorSettings]) -> dict[str, Any]:
    """Every setting of a settings model as the listing shows it: its real default (the
    default preset applied), its value under each preset, whether it must be given, its
    unit and bounds, its description."""
    presets = list(getattr(cls, "PRESETS", None) or {})
    base = _effective(cls, {})
    per = {p: _effective(cls, {"preset": p}) for p in presets}
    rows = []
    for name, info in cls.model_fields.items():
        if name == "method":
            continue
        if base is not None:
            default = base[name]
        elif info.is_required():
            default = None
        else:
            default = info.get_default(call_default_factory=True)
            if hasattr(default, "model_dump"):
                default = default.model_dump(mode="json")
        row = {"name": name, "default": default,
               "required": base is None and info.is_required(),
               "unit": unit_of(name), "bounds": bounds_of(cls, name),
               "description": info.description or ""}
        if presets and name != "preset":
            row["preset_defaults"] = {p: (v or {}).get(name) for p, v in per.items()}
        rows.append(row)
    return {"presets": presets,
            "default_preset": DEFAULT_PRESET if presets else None, "settings": rows}
