"""Request and response bodies. Field names are a contract; units are SI, in descriptions.

The labels of coded answers (regime, coupling effect, amplitude status, scope warnings, wheel
position) are the names of the domain's code enums, in lower case: :func:`labels` derives
them, so the domain's codes and the schema's choices cannot drift apart.
"""

from __future__ import annotations

import math
from enum import IntEnum, IntFlag, StrEnum
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias, get_origin

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from domain.batch import CASE_LAYOUT, DEFAULTED_FIELDS, WheelPosition
from domain.coupling import CouplingEffect, Regime
from domain.curving import kinematic_angle_of_attack
from domain.prediction import OUT_OF_SCOPE, AmplitudeSource, AmplitudeStatus, ScopeWarning
from service.jobs.status import JobStatus
from service.struct_models import bounds as field_bounds

_PI_2 = math.pi / 2
#: Largest angle of attack a case may give [rad] (about 5.7°; curving gives a few mrad).
MAX_ANGLE_OF_ATTACK = 0.1
#: Smallest curve radius a case may give [m] (tramway depot curves reach about 15 m).
MIN_CURVE_RADIUS = 10.0
#: Longest case id [characters].
MAX_ID_LENGTH = 128


def labels(codes: type[IntEnum] | type[IntFlag]) -> dict[int, str]:
    """Code → label of a domain code enum: the member names in lower case (a flag enum's
    zero member sets no flag and has no label)."""
    return {
        int(m): m.name.lower()
        for m in codes
        if m.name is not None and not (issubclass(codes, IntFlag) and int(m) == 0)
    }


REGIME_LABELS = labels(Regime)
EFFECT_LABELS = labels(CouplingEffect)
AMPLITUDE_STATUS_LABELS = labels(AmplitudeStatus)
#: A level's source; NONE is null in an answer.
AMPLITUDE_SOURCE_LABELS = {k: v for k, v in labels(AmplitudeSource).items() if k}
WARNING_LABELS = labels(ScopeWarning)
POSITION_LABELS = {int(p): p.label for p in WheelPosition}

if TYPE_CHECKING:  # the Literals below are built from the tables at run time
    RegimeLabel: TypeAlias = str
    EffectLabel: TypeAlias = str
    AmplitudeStatusLabel: TypeAlias = str
    AmplitudeSourceLabel: TypeAlias = str
    WarningLabel: TypeAlias = str
    PositionLabel: TypeAlias = str
else:
    RegimeLabel = Literal[tuple(REGIME_LABELS.values())]
    EffectLabel = Literal[tuple(EFFECT_LABELS.values())]
    AmplitudeStatusLabel = Literal[tuple(AMPLITUDE_STATUS_LABELS.values())]
    AmplitudeSourceLabel = Literal[tuple(AMPLITUDE_SOURCE_LABELS.values())]
    WarningLabel = Literal[tuple(WARNING_LABELS.values())]
    PositionLabel = Literal[tuple(POSITION_LABELS.values())]


def interval(gt: float | None, ge: float | None, le: float | None, lt: float | None) -> str:
    """The allowed range in interval notation: ``(0, 1e+04]``."""
    low = f"({gt:g}" if gt is not None else f"[{ge:g}" if ge is not None else "(-inf"
    high = f"{le:g}]" if le is not None else f"{lt:g})" if lt is not None else "inf)"
    return f"{low}, {high}"


def _quantity(
    description: str,
    unit: str,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    note: str = "",
    default: Any = None,
) -> Any:
    """A physical number: finite, in ``unit`` (SI), within physically wide bounds that the
    description states (and the error messages repeat, see :data:`QUANTITIES`)."""
    return Field(
        default=default,
        description=f"{description} [{unit}], in {interval(gt, ge, le, lt)} {unit}.{note}",
        allow_inf_nan=False,
        gt=gt,
        ge=ge,
        le=le,
        lt=lt,
        json_schema_extra={"unit": unit},
    )


def _angle(description: str, note: str = "", le: float = _PI_2) -> Any:
    """An angle [rad] in [0, le]: the description says which angle, the note more."""
    return _quantity(description, "rad", ge=0, le=le, note=note)


_FLAT_RAIL = ("mass", "damping", "stiffness")
_NUMBER = {"type": "number"}


def _given(key: str, kind: str) -> dict[str, Any]:
    return {"required": [key], "properties": {key: {"type": kind}}}


#: The rail's one-form rule (Rail._one_form) in JSON Schema: not a contact-direction value
#: together with a vertical or lateral mode.
_ONE_RAIL_FORM: dict[str, Any] = {
    "not": {
        "allOf": [
            {"anyOf": [_given(k, "number") for k in _FLAT_RAIL]},
            {"anyOf": [_given(d, "object") for d in ("vertical", "lateral")]},
        ]
    }
}
_RAIL_MODE = {
    "type": "object",
    "required": list(_FLAT_RAIL),
    "properties": dict.fromkeys(_FLAT_RAIL, _NUMBER),
}


def _complete_case() -> dict[str, Any]:
    """A case without a preset: every section, with every field the model needs (the
    domain's defaulted ones aside), and the rail whole in one of its forms."""
    sections: dict[str, Any] = {}
    for field, path in CASE_LAYOUT.items():
        section, _, leaf = path.partition(".")
        if field in DEFAULTED_FIELDS or section == "rail":
            continue
        node = sections.setdefault(section, {"type": "object", "required": [], "properties": {}})
        node["required"].append(leaf)
        node["properties"][leaf] = {"type": "string" if leaf == "position" else "number"}
    # The wheel's one mode, or its modes.
    wheel = sections["wheel"]
    single = [k for k in wheel["required"] if k != "position"]
    wheel["required"] = ["position"]
    wheel["anyOf"] = [
        {"required": single, "properties": {k: _NUMBER for k in single}},
        _given("modes", "array"),
    ]
    # The angle of attack, or the curve geometry it is estimated from.
    operation = sections["operation"]
    operation["required"].remove("angle_of_attack")
    operation["anyOf"] = [
        _given("angle_of_attack", "number"),
        {"allOf": [_given("curve_radius", "number"), _given("wheelbase", "number")]},
    ]
    sections["rail"] = {
        "anyOf": [
            _RAIL_MODE,
            {
                "type": "object",
                "required": ["vertical", "lateral"],
                "properties": {"vertical": _RAIL_MODE, "lateral": _RAIL_MODE},
            },
        ]
    }
    return {"required": list(sections), "properties": sections}


#: What the service accepts of a case, beyond each field's own schema: a preset (whose rail a
#: contact-direction rail replaces only whole), or every field the model needs.
_CASE_FORMS: dict[str, Any] = {
    "anyOf": [
        {
            "required": ["preset"],
            "properties": {
                "preset": {"type": "string"},
                "rail": {
                    "anyOf": [
                        {"type": "null"},
                        {"not": {"anyOf": [_given(k, "number") for k in _FLAT_RAIL]}},
                        _RAIL_MODE,
                    ]
                },
            },
        },
        _complete_case(),
    ]
}


def _whole(value: Any) -> Any:
    # JSON Schema's integer includes 4000.0; strict mode would refuse it, and nothing else.
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


#: An integer field: an int, or a float with no fraction (as JSON Schema's integer).
WholeNumber = Annotated[int, BeforeValidator(_whole)]


class _Input(BaseModel):
    # strict: "74.5" is not a number; forbid: an unknown field is an error, never ignored.
    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)


#: Most wheel modes a case may give.
MAX_WHEEL_MODES = 32
#: Longest wheel mode label [characters].
MAX_LABEL_LENGTH = 64
#: The single mode's fields of a wheel, which wheel.modes stands instead of.
SINGLE_MODE_FIELDS = ("mass", "damping", "stiffness", "mode_angle")
#: The wheel's one-mode-form rule (Wheel._one_mode_form) in JSON Schema.
_ONE_MODE_FORM: dict[str, Any] = {
    "not": {
        "allOf": [
            _given("modes", "array"),
            {"anyOf": [_given(k, "number") for k in SINGLE_MODE_FIELDS]},
        ]
    }
}


class Wheel(_Input):
    """The squealing wheel: one axial mode (mass, damping, stiffness, mode_angle), or
    several as ``modes``, each coupled with the rail as the paper couples its one mode."""

    model_config = ConfigDict(json_schema_extra=_ONE_MODE_FORM)

    mass: float | None = _quantity("Wheel modal mass m_w", "kg", ge=0.1, le=1e4)
    damping: float | None = _quantity("Wheel modal damping c_w", "N·s/m", ge=0, le=1e6)
    stiffness: float | None = _quantity("Wheel modal stiffness k_w", "N/m", ge=1e3, le=1e12)
    position: PositionLabel | None = Field(
        default=None,
        description="Wheel in the curve: leading_outer (sliding direction d_w = -1) or "
        "leading_inner (d_w = +1).",
    )
    mode_angle: float | None = _angle(
        "Angle q between the wheel mode direction and the contact plane",
        " Absent: q equals the contact angle (axial wheel mode).",
    )
    modes: list[WheelMode] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_WHEEL_MODES,
        description=f"The wheel's axial modes, 1 to {MAX_WHEEL_MODES}, instead of the single "
        "mode's mass, damping, stiffness and mode_angle (giving both is an error; a preset's "
        "single mode is replaced). Each is coupled with the rail as the paper couples its one "
        "mode, which assumes well-separated wheel modes (docs/MODEL.md §10); the answer is "
        "that of the mode with the largest growth rate, every mode's beside it.",
    )

    @model_validator(mode="after")
    def _one_mode_form(self) -> Wheel:
        if self.modes is not None:
            given = [k for k in SINGLE_MODE_FIELDS if getattr(self, k) is not None]
            if given:
                raise ValueError(
                    "give the wheel either as one mode (mass, damping, stiffness, mode_angle) "
                    f"or as modes, not both (wheel.{given[0]} with wheel.modes)"
                )
        return self


class RailMode(_Input):
    """Rail modal parameters in one direction."""

    mass: float | None = _quantity("Rail modal mass", "kg", ge=0.1, le=1e5)
    damping: float | None = _quantity("Rail modal damping", "N·s/m", ge=0, le=1e7)
    stiffness: float | None = _quantity("Rail modal stiffness", "N/m", ge=0, le=1e12)


class Rail(_Input):
    """The rail mode: either directly in the contact direction (mass, damping, stiffness) or
    as vertical and lateral modes, rotated to the contact angle by (A.1)."""

    model_config = ConfigDict(json_schema_extra=_ONE_RAIL_FORM)

    mass: float | None = _quantity(
        "Rail modal mass in the contact direction m_r", "kg", ge=0.1, le=1e5
    )
    damping: float | None = _quantity(
        "Rail modal damping in the contact direction c_r", "N·s/m", ge=0, le=1e7
    )
    stiffness: float | None = _quantity(
        "Rail modal stiffness in the contact direction k_r", "N/m", ge=0, le=1e12
    )
    vertical: RailMode | None = Field(default=None, description="Vertical rail mode.")
    lateral: RailMode | None = Field(default=None, description="Lateral rail mode.")

    @model_validator(mode="after")
    def _one_form(self) -> Rail:
        flat = (self.mass, self.damping, self.stiffness) != (None, None, None)
        if flat and (self.vertical is not None or self.lateral is not None):
            raise ValueError(
                "give the rail either as mass/damping/stiffness or as vertical/lateral, not both"
            )
        return self


class WheelMode(_Input):
    """One axial mode of a wheel of several (``wheel.modes``)."""

    mass: float = _quantity("Wheel modal mass m_w", "kg", ge=0.1, le=1e4, default=...)
    damping: float = _quantity("Wheel modal damping c_w", "N·s/m", ge=0, le=1e6, default=...)
    stiffness: float = _quantity("Wheel modal stiffness k_w", "N/m", ge=1e3, le=1e12, default=...)
    mode_angle: float | None = _angle(
        "Angle q between the mode's direction and the contact plane",
        " Absent: q equals the contact angle (axial wheel mode).",
    )
    label: str | None = Field(
        default=None,
        max_length=MAX_LABEL_LENGTH,
        description=f"The mode's name (such as (0,3,0)), at most {MAX_LABEL_LENGTH} "
        "characters, echoed in wheel_modes.",
    )
    rail: Rail | None = Field(
        default=None,
        description="The rail's modal parameters at this mode's frequency, in either form; it "
        "stands instead of the case's rail for this mode (merged with a preset's rail as the "
        "case's rail would be). Absent: the case's rail.",
    )


Wheel.model_rebuild()  # its modes refer to WheelMode, defined after it beside Rail


class Contact(_Input):
    """Wheel–rail contact."""

    stiffness: float | None = _quantity("Hertzian contact stiffness k_H", "N/m", ge=1e5, le=1e11)
    normal_load: float | None = _quantity("Nominal normal load N", "N", ge=1, le=1e6)
    angle: float | None = _angle(
        "Contact angle θ_c between the lateral direction and the contact plane"
    )


class Creep(_Input):
    """de Beer creep curve (5) and, optionally, the bilinear slopes (15)."""

    static_friction: float | None = _quantity(
        "Static friction coefficient constant μ_s", "-", gt=0, le=2
    )
    critical_creep: float | None = _quantity("Critical creep ξ_c", "-", ge=1e-5, le=0.1)
    contact_parameter: float | None = _quantity(
        "Contact parameter k_z3 of the de Beer curve", "N", ge=1, le=1e9
    )
    slip_slope: float | None = _quantity(
        "Bilinear slip-region slope k_z1",
        "-",
        gt=0,
        le=5,
        note=" Absent: tuned to the de Beer curve by (35).",
    )
    sliding_slope: float | None = _quantity(
        "Bilinear full-sliding slope k_z2 (negative for falling friction)",
        "-",
        ge=-5,
        le=5,
        note=" Absent: tuned by (35).",
    )


#: Operation's curving rule (Operation._one_curving_form) in JSON Schema: the curve radius
#: and the wheelbase together or not at all, and never with an angle of attack.
_ONE_CURVING_FORM: dict[str, Any] = {
    "allOf": [
        {"not": {"allOf": [_given(a, "number"), {"not": _given(b, "number")}]}}
        for a, b in (("curve_radius", "wheelbase"), ("wheelbase", "curve_radius"))
    ]
    + [{"not": {"allOf": [_given("angle_of_attack", "number"), _given("curve_radius", "number")]}}]
}


class Operation(_Input):
    """Curving condition: the angle of attack, or the curve geometry it is estimated from."""

    model_config = ConfigDict(json_schema_extra=_ONE_CURVING_FORM)

    angle_of_attack: float | None = _angle(
        "Angle of attack θ_A",
        f" A wheelset in a curve stays below {MAX_ANGLE_OF_ATTACK:g} rad "
        f"({math.degrees(MAX_ANGLE_OF_ATTACK):.1f}°).",
        le=MAX_ANGLE_OF_ATTACK,
    )
    rolling_speed: float | None = _quantity("Rolling speed V_0", "m/s", ge=0.1, le=150)
    curve_radius: float | None = _quantity(
        "Curve radius R",
        "m",
        ge=MIN_CURVE_RADIUS,
        le=1e5,
        note=" With operation.wheelbase, instead of angle_of_attack: the leading wheelset's "
        "angle of attack is then estimated as wheelbase / (2 · curve_radius), the first-order "
        "kinematic estimate for a rigid bogie whose leading axle runs in flange contact "
        "(docs/MODEL.md §9); a measured angle of attack replaces it. It replaces a preset's "
        "angle of attack.",
    )
    wheelbase: float | None = _quantity(
        "Bogie wheelbase b (distance between its axles)",
        "m",
        ge=0.5,
        le=20,
        note=" With operation.curve_radius, instead of angle_of_attack.",
    )

    @model_validator(mode="after")
    def _one_curving_form(self) -> Operation:
        radius, base = self.curve_radius, self.wheelbase
        if (radius is None) != (base is None):
            raise ValueError(
                "operation.curve_radius and operation.wheelbase go together: give both, or "
                "operation.angle_of_attack"
            )
        if radius is None or base is None:
            return self
        if self.angle_of_attack is not None:
            raise ValueError(
                "give operation.angle_of_attack or operation.curve_radius with "
                "operation.wheelbase, not both"
            )
        angle = kinematic_angle_of_attack(base, radius)
        if angle > MAX_ANGLE_OF_ATTACK:
            raise ValueError(
                f"operation.wheelbase / (2 · operation.curve_radius) = {base:g} m / "
                f"(2 · {radius:g} m) = {angle:.3g} rad, above the largest angle of attack, "
                f"{MAX_ANGLE_OF_ATTACK:g} rad"
            )
        return self


class Acoustics(_Input):
    """Sound radiation."""

    spl_offset: float | None = _quantity(
        "Sound radiation and transmission constant SPL_const of (9)", "dB", ge=0, le=250
    )


class Case(_Input):
    """One squeal case. `preset` names a built-in parameter set (GET /presets); the fields
    given here override it, field by field within each object. Without a preset every field
    except the optional ones (mode_angle, slip_slope, sliding_slope) is required."""

    model_config = ConfigDict(json_schema_extra=_CASE_FORMS)

    id: str | None = Field(
        default=None,
        max_length=MAX_ID_LENGTH,
        description=f"The caller's own id of the case (a curve's id in an asset system), at "
        f"most {MAX_ID_LENGTH} characters: echoed as the first field of its result.",
    )
    preset: str | None = Field(default=None, description="Built-in parameter set to start from.")
    wheel: Wheel | None = None
    rail: Rail | None = None
    contact: Contact | None = None
    creep: Creep | None = None
    operation: Operation | None = None
    acoustics: Acoustics | None = None


class BatchRequest(_Input):
    """Many cases, answered in order."""

    cases: list[Case] = Field(
        min_length=1, description="The cases, at least one and at most the service's batch limit."
    )


class SimulationSettings(_Input):
    """Time-domain run settings."""

    duration: float = _quantity("Physical time", "s", gt=0, le=60, default=3.0)
    initial_velocity: float = _quantity(
        "Initial wheel velocity ẏ_w(0)", "m/s", ge=-10, le=10, default=0.02
    )
    sample_rate: float | None = _quantity(
        "Output sample rate",
        "Hz",
        gt=0,
        le=1e8,
        note=" Absent: 20 √(k_w/m_w)/2π. At least 8 √(k_w/m_w)/2π and at most 2,000,000 "
        "samples in all.",
    )
    max_points: WholeNumber = Field(
        default=4000,
        ge=2,
        le=100_000,
        description="History points returned (min/max-preserving decimation).",
    )


class SimulationRequest(Case):
    """A case plus the run settings."""

    simulation: SimulationSettings | None = None


#: Most inputs of a risk analysis.
MAX_UNCERTAIN = 32
#: Most samples of a risk analysis.
MAX_SAMPLES = 1_000_000
#: Most model evaluations of one risk analysis (samples × (inputs + 2) with sensitivity).
MAX_EVALUATIONS = 10_000_000


class _Spread(_Input):
    relative: bool = Field(
        default=False,
        description="The parameters are factors of the case's own value of the field (so that "
        "one specification serves every curve of a batch).",
    )


class UniformSpread(_Spread):
    kind: Literal["uniform"]
    low: float = Field(allow_inf_nan=False, description="Lower end, in the field's unit.")
    high: float = Field(allow_inf_nan=False, description="Upper end, above low.")

    @model_validator(mode="after")
    def _ordered(self) -> UniformSpread:
        if not self.low < self.high:
            raise ValueError("low must be below high")
        return self


class NormalSpread(_Spread):
    kind: Literal["normal"]
    mean: float = Field(allow_inf_nan=False, description="Mean, in the field's unit.")
    sd: float = Field(gt=0, allow_inf_nan=False, description="Standard deviation, above 0.")


class LognormalSpread(_Spread):
    kind: Literal["lognormal"]
    median: float = Field(gt=0, allow_inf_nan=False, description="Median, above 0.")
    sigma: float = Field(
        gt=0, le=5, allow_inf_nan=False, description="Standard deviation of the logarithm."
    )


class TriangularSpread(_Spread):
    kind: Literal["triangular"]
    low: float = Field(allow_inf_nan=False)
    mode: float = Field(allow_inf_nan=False)
    high: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self) -> TriangularSpread:
        if not (self.low <= self.mode <= self.high and self.low < self.high):
            raise ValueError("low <= mode <= high, with low below high")
        return self


Spread = Annotated[
    UniformSpread | NormalSpread | LognormalSpread | TriangularSpread,
    Field(discriminator="kind"),
]


class RiskSettings(_Input):
    """What is uncertain, and how it is sampled (the fields a risk request adds to a case)."""

    uncertainty: dict[str, Spread] = Field(
        min_length=1,
        max_length=MAX_UNCERTAIN,
        description="Dotted case field (as a CSV column: creep.static_friction, "
        "operation.angle_of_attack, contact.angle, rail.vertical.damping, wheel.damping, "
        "operation.curve_radius, …) → its distribution: uniform {low, high}, normal {mean, "
        "sd}, lognormal {median, sigma}, triangular {low, mode, high}, by `kind`; drawn "
        "within the field's valid range (the distribution truncated to it).",
    )
    samples: WholeNumber = Field(
        default=20_000, ge=2, le=MAX_SAMPLES, description="Samples of the uncertain fields."
    )
    seed: WholeNumber = Field(
        default=0, ge=0, le=2**63 - 1, description="The same request and seed give the same answer."
    )
    method: Literal["sobol", "random"] = Field(
        default="sobol",
        description="sobol: scrambled Sobol points (scipy.stats.qmc); random: pseudo-random.",
    )


class RiskRequest(Case, RiskSettings):
    """A case and the uncertainty of its fields."""

    model_config = ConfigDict(json_schema_extra=_CASE_FORMS)

    sensitivity: bool = Field(
        default=True,
        description="Sobol indices of each field (samples × (fields + 2) evaluations).",
    )


class RiskBatchRequest(RiskSettings):
    """Cases sharing one uncertainty specification (a relative one fits each case)."""

    cases: list[Case] = Field(
        min_length=1, description="The cases, at least one and at most the service's batch limit."
    )


#: Most grid points of a sweep (points × wheel modes: the rows evaluated).
MAX_SWEEP_POINTS = 1_000_000
#: Most values a sweep answers (grid points × outputs): its answer's size and memory.
MAX_SWEEP_VALUES = 12_000_000
#: Most values an axis may list (a longer axis is given by start, stop and num).
MAX_AXIS_VALUES = 100_000

#: The answers a sweep gives at every grid point: /predict's result fields (dotted as its
#: CSV columns), /stability's (modes.0 and modes.1 the two coupled modes) and why a point
#: has no answer.
SWEEP_PREDICTION_OUTPUTS = (
    "squeal",
    "spl",
    "velocity_amplitude",
    "amplitude_source",
    "velocity_amplitude_taylor",
    "frequency",
    "growth_rate",
    "mode",
    "closed_form.squeal",
    "closed_form.growth_rate",
    "regime",
    "coupling_effect",
    "modal_damping",
    "creep.friction",
    "creep.nominal_creepage",
    "creep.slip_slope",
    "creep.sliding_slope",
    "creep.local_slope",
    "scope.within_creep_model",
    "scope.amplitude_status",
    "scope.non_proportionality",
    "scope.reverse_sliding_limit",
    "scope.warnings",
)
SWEEP_STABILITY_OUTPUTS = (
    "discriminant",
    "coupling_factor",
    "uncoupled_frequencies.wheel",
    "uncoupled_frequencies.rail",
    *(
        f"modes.{k}.{name}"
        for k in (0, 1)
        for name in ("frequency", "growth_rate", "modal_damping", "effective_damping")
    ),
    *(f"exact.{k}.{name}" for k in (0, 1) for name in ("frequency", "growth_rate")),
    *(f"operating_point.{k}.{name}" for k in (0, 1) for name in ("frequency", "growth_rate")),
)
SWEEP_OUTPUTS = (
    *SWEEP_PREDICTION_OUTPUTS,
    *SWEEP_STABILITY_OUTPUTS,
    "wheel_mode",
    "unpredictable",
)
#: What a sweep answers unless ``outputs`` says.
DEFAULT_SWEEP_OUTPUTS = (
    "squeal",
    "spl",
    "velocity_amplitude",
    "frequency",
    "growth_rate",
    "regime",
    "modal_damping",
    "unpredictable",
)
# ---------------------------------------------------------------- responses


class _Output(BaseModel):
    model_config = ConfigDict(frozen=True)


class CreepState(_Output):
    friction: float = Field(
        description="de Beer friction coefficient at the nominal creepage μ(ξ_o) [-]."
    )
    nominal_creepage: float = Field(description="ξ_o = θ_A / cos θ_c [-].")
    slip_slope: float = Field(description="k_z1 used [-].")
    sliding_slope: float = Field(description="k_z2 used [-].")
    local_slope: float = Field(
        description="dμ/dξ of the case's creep curve at ξ_o (the de Beer curve (5), or (15) "
        "where both slopes are given), which sets the onset: negative is falling friction [-]."
    )


class ClosedForm(_Output):
    squeal: bool = Field(description="The paper's verdict: a mode of (19) grows.")
    growth_rate: float = Field(
        description="σ of (19) of the closed form's dominant mode, with the bilinear slope of "
        "(35) [1/s]."
    )


class ScopeIssue(_Output):
    code: WarningLabel
    message: str


class Scope(_Output):
    within_creep_model: bool = Field(
        description="The amplitude is a number inside the bilinear creep model's range."
    )
    amplitude_status: AmplitudeStatusLabel = Field(
        description="Why velocity_amplitude is what it is."
    )
    non_proportionality: float | None = Field(
        description="f_np of (36) [-]; null when infinite (one-way coupling)."
    )
    reverse_sliding_limit: float = Field(
        description="Amplitude at which the creep reaches reverse full sliding [m/s]."
    )
    warnings: list[ScopeIssue]


class WheelModeResult(_Output):
    """One wheel mode's prediction, coupled with the rail as the paper couples its one mode."""

    index: int = Field(description="The mode's 1-based position in wheel.modes.")
    label: str | None = Field(description="The mode's label, where it gives one.")
    squeal: bool = Field(description="The mode's steady sliding state is unstable.")
    spl: float | None = Field(description="Its sound pressure level (9) [dB]; null without one.")
    velocity_amplitude: float | None = Field(
        description="Its limit-cycle wheel velocity amplitude [m/s]; null without a level."
    )
    frequency: float = Field(
        description="Damped frequency of its fastest exponent at the operating point [Hz]."
    )
    growth_rate: float = Field(
        description="Growth rate of its fastest exponent at the operating point [1/s]."
    )
    regime: RegimeLabel
    coupling_effect: EffectLabel
    modal_damping: float = Field(
        description="System modal damping c_si of its closed form's dominant mode [N·s/m]."
    )


class Prediction(_Output):
    id: str | None = Field(
        default=None, description="The case's id, where the case gives one (absent otherwise)."
    )
    squeal: bool = Field(
        description="The steady sliding state is unstable: the fastest exponent of (1)–(6) "
        "linearised exactly at the operating point grows (docs/MODEL.md §4a)."
    )
    spl: float | None = Field(
        description="Sound pressure level (9) of velocity_amplitude [dB]; null without a level."
    )
    velocity_amplitude: float | None = Field(
        description="Limit-cycle wheel velocity amplitude [m/s], from the source named by "
        "amplitude_source; 0 without squeal, null where there is no level (see "
        "scope.amplitude_status and scope.warnings)."
    )
    amplitude_source: AmplitudeSourceLabel | None = Field(
        description="What gave the level: energy_balance (23), or simulation (the nonlinear "
        "engine, with ?amplitude=simulate); null without one."
    )
    velocity_amplitude_taylor: float | None = Field(
        description="Taylor closed form (24) of the amplitude [m/s]."
    )
    frequency: float = Field(
        description="Damped frequency Im s/2π of the fastest exponent at the operating point [Hz]."
    )
    growth_rate: float = Field(
        description="Growth rate Re s of the fastest exponent at the operating point [1/s]."
    )
    mode: int = Field(
        description="Mode of the fastest exponent, 1 (wheel branch) or 2, numbered as the "
        "closed-form modes."
    )
    closed_form: ClosedForm = Field(
        description="The paper's closed-form verdict, the explanation of the mechanism."
    )
    regime: RegimeLabel
    coupling_effect: EffectLabel
    modal_damping: float = Field(
        description="System modal damping c_si of the closed form's dominant mode, c_si- "
        "under stiffness coupling [N·s/m]."
    )
    creep: CreepState
    scope: Scope
    wheel_mode: int | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: the 1-based index of its dominant mode, "
        "the one with the largest growth rate, which every field above describes (absent for "
        "a wheel of one mode).",
    )
    wheel_modes: list[WheelModeResult] | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: every mode's answer, in the order "
        "given (absent for a wheel of one mode).",
    )
    inputs: dict[str, Any] | None = Field(
        default=None,
        description="With ?include=inputs: the case it was computed from, fully resolved (the "
        "preset merged, the rail as vertical and lateral modes, the angle of attack filled in "
        "from any curve geometry), in the case's own layout and units (absent otherwise).",
    )


class UncoupledFrequencies(_Output):
    wheel: float | None = Field(
        description="ω_w/2π including the contact stiffness [Hz]; null where ω_w² ≤ 0 (the "
        "contact's friction stiffness outweighs the wheel's own, the rail still holds it)."
    )
    rail: float = Field(description="ω_r/2π including the contact stiffness [Hz].")


class Mode(_Output):
    index: int = Field(description="Mode number, 1 (wheel branch) or 2, as docs/MODEL.md §3.")
    frequency: float = Field(description="Re(√λ_i)/2π [Hz].")
    modal_mass: float = Field(description="Re(m_i) [kg].")
    modal_damping: float = Field(description="c_si, c_si- under stiffness coupling [N·s/m].")
    modal_damping_pair: list[float] | None = Field(
        description="(c_si-, c_si+) under stiffness coupling [N·s/m]; null otherwise."
    )
    forcing_factor: float = Field(description="Re(k_Fi) [-].")
    effective_damping: float = Field(description="c_si + k_Fi k_z k_z3a / V_0 [N·s/m].")
    growth_rate: float = Field(description="σ_i (19) with c_si [1/s].")
    growth_rate_pair: list[float] | None = Field(
        description="σ_i with (c_si-, c_si+) under stiffness coupling: the growing and the "
        "decaying member of the coupled pair [1/s]; null otherwise."
    )


class Exact(_Output):
    growth_rates: list[float] = Field(
        description="Real parts of the linearised system's eigenvalues, by frequency [1/s]."
    )
    frequencies: list[float] = Field(description="Damped frequencies |Im s|/2π [Hz].")


class Optimum(_Output):
    mode_angle: float | None = Field(
        description="q of maximum viscous amplification, ½ atan μ (27) [rad]; null for the "
        "leading inner wheel, which coupling never amplifies."
    )
    coupling_factor: float | None = Field(description="f at that angle [-].")
    decay_mode_angle: float = Field(description="q of maximum decay (27) [rad].")
    decay_coupling_factor: float = Field(description="f at that angle [-].")
    max_stiffness_coupling_damping: float | None = Field(
        description="|c_s|max of stiffness coupling at matched modes (30) [N·s/m]; null where "
        "the uncoupled wheel frequency is."
    )


class OperatingPointModes(_Output):
    squeal: bool = Field(description="The fastest exponent grows: the verdict of /predict.")
    growth_rates: list[float] = Field(
        description="Re s of modes 1 and 2, (1)–(6) linearised at the steady state [1/s]."
    )
    frequencies: list[float] = Field(description="Damped frequencies Im s/2π [Hz].")
    mode: int = Field(description="The mode of the fastest exponent, 1 or 2.")
    friction: float = Field(description="μ(ξ_o) of the case's creep curve [-].")
    local_slope: float = Field(description="dμ/dξ of the case's creep curve at ξ_o [-].")
    static_normal_force: float = Field(
        description="Dynamic normal force F_N (3) of the steady state; the creep damping acts "
        "on N + F_N [N]."
    )


class Stability(_Output):
    regime: RegimeLabel
    coupling_effect: EffectLabel
    discriminant: float = Field(description="D of (25) [rad⁴/s⁴].")
    coupling_factor: float = Field(description="f(μ, q) = sin q (sin q + d_w μ cos q) [-].")
    friction: float = Field(description="μ(ξ_o) in the coupling terms [-].")
    uncoupled_frequencies: UncoupledFrequencies
    modes: list[Mode]
    exact: Exact = Field(
        description="Exact eigenvalues of the closed form's linearisation (bilinear slope): "
        "the cross-check of (19)."
    )
    operating_point: OperatingPointModes = Field(
        description="Exact eigenvalues at the steady sliding state with the local creep slope: "
        "the verdict."
    )
    closed_form: ClosedForm
    non_proportionality: float | None = Field(description="f_np (36) [-]; null when infinite.")
    optimum: Optimum


class WheelModeStability(Stability):
    """One wheel mode's stability analysis."""

    index: int = Field(description="The mode's 1-based position in wheel.modes.")
    label: str | None = Field(description="The mode's label, where it gives one.")


class WheelStability(Stability):
    """The /stability answer: that of the wheel's (dominant) mode, and for a wheel given as
    wheel.modes every mode's."""

    wheel_mode: int | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: the 1-based index of the mode with the "
        "largest growth rate at the operating point, which the fields above describe (absent "
        "for a wheel of one mode).",
    )
    wheel_modes: list[WheelModeStability] | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: every mode's analysis, in order.",
    )


class Percentiles(_Output):
    p5: float
    p50: float
    p95: float


class SobolIndex(_Output):
    first_order: float | None = Field(description="First-order Sobol index S_i [-].")
    total: float | None = Field(description="Total Sobol index S_Ti (Jansen) [-].")
    first_order_interval: list[float | None] = Field(description="95 % interval of S_i.")
    total_interval: list[float | None] = Field(description="95 % interval of S_Ti.")


class FieldSensitivity(_Output):
    squeal: SobolIndex = Field(description="Of the squeal indicator (0 or 1).")
    spl: SobolIndex = Field(
        description="Of the SPL over the samples that squeal with a level: what moves the "
        "level given squeal."
    )


class Risk(_Output):
    id: str | None = Field(
        default=None, description="The case's id, where the case gives one (absent otherwise)."
    )
    samples: int = Field(description="Samples drawn.")
    probability: float | None = Field(
        description="Fraction of the samples that squeal (of those the model has an answer "
        "for); null where it has none."
    )
    probability_interval: list[float] = Field(
        description="Wilson's 95 % interval of the probability."
    )
    spl: Percentiles | None = Field(
        description="5th, 50th and 95th percentiles of the SPL of the squealing samples with a "
        "level [dB]; null without one."
    )
    frequency: Percentiles | None = Field(
        description="Percentiles of the squeal frequency of the squealing samples [Hz]."
    )
    regimes: dict[str, float] = Field(description="Fraction of the samples in each regime.")
    amplitude_status: dict[str, float] = Field(
        description="Fraction of the samples in each amplitude status."
    )
    out_of_scope: float = Field(
        description="Fraction of the samples with a scope warning of the analytical model ("
        + ", ".join(WARNING_LABELS[int(w)] for w in WARNING_LABELS if w & OUT_OF_SCOPE)
        + ")."
    )
    uncomputed: float = Field(
        description="Fraction of the samples the model has no answer for (left out of the rest)."
    )
    sensitivity: dict[str, FieldSensitivity] | None = Field(
        default=None, description="Sobol indices by uncertain field (with risk.sensitivity)."
    )


class RiskBatchResponse(_Output):
    results: list[Risk] = Field(description="One per case, in order.")


LeverLabel = Literal[
    "wheel_damping",
    "rail_damping",
    "sliding_slope",
    "static_friction",
    "angle_of_attack",
    "contact_angle",
    "rolling_speed",
]
Direction = Literal["raise", "lower", "none"]


class LeverTarget(_Output):
    value: float | None = Field(
        description="The lever's value nearest the case's at which the SPL is at or below "
        "target_spl (the case's own value where it already is; a value without squeal where "
        "the level jumps there from above the target), in the lever's unit; null where none "
        "lies within its range."
    )
    change: float | None = Field(description="(value − current) / |current| [-].")
    direction: Direction | None = Field(description="Which way the lever moves.")
    feasible: bool = Field(description="Such a value lies within the lever's range.")


class LeverAnswer(_Output):
    lever: LeverLabel
    field: str = Field(
        description="The case field it moves (rail.damping: a common factor on "
        "rail.vertical.damping and rail.lateral.damping; wheel.modes.K.damping for a mode of "
        "wheel.modes)."
    )
    current: float = Field(
        description="The case's value: wheel damping [N·s/m]; the rail damping factor, 1 [-]; "
        "the creep curve's local slope at ξ_o per critical creep, ξ_c dμ/dξ, the unit of k_z2 "
        "in (15) [-]; static friction [-]; angle of attack [rad]; contact angle [rad]; "
        "rolling speed [m/s]."
    )
    threshold: float | None = Field(
        description="The value nearest the case's at which the verdict's growth rate reaches "
        "zero, every other field held: for a squealing case the first value without squeal, "
        "for a quiet one the first with it (the margin); null where none lies within range."
    )
    change: float | None = Field(
        description="(threshold − current) / |current|, the rank's key [-]; null without a "
        "threshold or where the current value is 0."
    )
    direction: Direction | None = Field(description="Which way the lever moves to its threshold.")
    feasible: bool = Field(description="A threshold lies within the lever's range.")
    spl_after: float | None = Field(
        description="The SPL at the threshold [dB]; null where it does not squeal there (a "
        "squealing case's threshold) or (23) gives no level."
    )
    range: list[float | None] = Field(
        description="The range searched: the field's valid range (for the rail damping, the "
        "factors keeping both dampings in theirs; for the sliding slope, those keeping the "
        "slip slope positive; empty (nulls) where ξ_o ≤ ξ_c)."
    )
    target: LeverTarget | None = Field(
        default=None, description="With ?target_spl: where the SPL falls to the target."
    )


class MitigationFields(_Output):
    squeal: bool = Field(description="The verdict of /predict.")
    kind: Literal["mitigation", "margin"] = Field(
        description="mitigation: the case squeals and each threshold stops it; margin: it is "
        "quiet and each threshold is how far the lever can move before squeal starts."
    )
    growth_rate: float = Field(description="The verdict's growth rate, as /predict [1/s].")
    spl: float | None = Field(description="The case's SPL, as /predict [dB].")
    frequency: float | None = Field(description="The fastest exponent's frequency [Hz].")
    levers: list[LeverAnswer] = Field(
        description="Every lever, ranked: by |change| (the least first), then those whose "
        "own value is zero by their absolute change, then those without a threshold."
    )
    optimum: Optimum = Field(description="The closed-form optima of /stability.")


class WheelModeMitigation(MitigationFields):
    """One wheel mode's levers."""

    index: int = Field(description="The mode's 1-based position in wheel.modes.")
    label: str | None = Field(description="The mode's label, where it gives one.")


class _CaseId(_Output):
    id: str | None = Field(
        default=None, description="The case's id, where the case gives one (absent otherwise)."
    )


class Mitigation(MitigationFields, _CaseId):
    """The /mitigate answer: the levers of the case (of its dominant wheel mode), and for a
    wheel given as wheel.modes every mode's."""

    wheel_mode: int | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: the 1-based index of the dominant mode, "
        "whose levers the fields above are (absent otherwise). A change stops the wheel's "
        "squeal where it stops every squealing mode's: see wheel_modes.",
    )
    wheel_modes: list[WheelModeMitigation] | None = Field(
        default=None, description="Every mode's levers, in order (absent for a single mode)."
    )


class Readiness(_Output):
    status: Literal["ready"]
    workers_ready_at: str = Field(
        description="When the first live worker had its kernel loaded (ISO 8601, UTC)."
    )
    live_workers: int = Field(description="Worker processes whose supervisor beat within a lease.")


class PresetSummary(_Output):
    name: str
    description: str


class PresetDetail(_Output):
    name: str
    description: str
    case: Case = Field(description="The parameter set as a case body (SI units).")


class PresetList(_Output):
    presets: list[PresetSummary]


class Problem(_Output):
    """RFC 9457 problem details."""

    type: str = "about:blank"
    title: str
    status: int
    detail: str
    instance: str | None = None
    errors: list[dict[str, str]] | None = Field(
        default=None, description="Each offending field: {field, message, type}."
    )


class RowError(_Output):
    """A batch row that could not be answered (?on_error=report), in its place."""

    id: str | None = Field(default=None, description="The case's id, where it gives one.")
    error: Problem = Field(description="Why: the problem the row alone would have been.")


class BatchResponse(_Output):
    results: list[Prediction | RowError] = Field(
        description="One per case, in order; with ?on_error=report a row that failed is a "
        "RowError in its place."
    )


class MitigationBatchResponse(_Output):
    results: list[Mitigation | RowError] = Field(
        description="One per case, in order; with ?on_error=report a row that failed is a "
        "RowError in its place."
    )


class History(_Output):
    time: list[float] = Field(description="[s]")
    wheel_displacement: list[float] = Field(description="y_w [m]")
    wheel_velocity: list[float] = Field(description="ẏ_w [m/s]")
    rail_displacement: list[float] = Field(description="y_r [m]")
    rail_velocity: list[float] = Field(description="ẏ_r [m/s]")
    normal_force: list[float] = Field(description="Dynamic normal force F_N (3) [N]")
    friction_force: list[float] = Field(description="Lateral friction force F_f (4) [N]")
    creepage: list[float] = Field(description="Lateral creepage ξ (6) [-]")


#: The squeal measures of a run, as a job's result and a campaign's results give them.
SimulatedAmplitude = Annotated[
    float | None,
    Field(description="Half the peak-to-peak wheel velocity over the final settled cycles [m/s]."),
]
SimulatedSpl = Annotated[float | None, Field(description="(9) of that amplitude [dB].")]
SimulatedFrequency = Annotated[
    float | None, Field(description="Oscillation frequency, final cycles [Hz].")
]
SimulatedGrowthRate = Annotated[
    float | None,
    Field(description="Growth rate of the cycle amplitude in the exponential phase [1/s]."),
]
TimeToSteady = Annotated[
    float | None, Field(description="Time to 90 % of the steady amplitude [s].")
]


class SimulationOutcome(_Output):
    velocity_amplitude: SimulatedAmplitude
    spl: SimulatedSpl
    frequency: SimulatedFrequency
    growth_rate: SimulatedGrowthRate
    time_to_steady: TimeToSteady
    peak_velocity: float | None = Field(description="Largest wheel velocity, final cycles [m/s].")
    trough_velocity: float | None = Field(
        description="Smallest wheel velocity, final cycles [m/s]."
    )
    min_creepage: float | None = Field(description="Smallest creepage after the first cycle [-].")
    max_creepage: float | None = Field(description="Largest creepage after the first cycle [-].")
    reverse_sliding: bool = Field(description="The creepage reached reverse full sliding.")
    contact_loss: bool = Field(description="N + F_N < 0 at some time.")
    settled: bool = Field(description="The cycle amplitude varies < 1 % over the final cycles.")
    sample_rate: float = Field(description="[Hz]")
    steps: int = Field(description="Accepted integrator steps.")
    rejected_steps: int = Field(description="Rejected integrator steps.")
    wall_time: float = Field(description="Wall time of the integration [s].")
    history: History | None = Field(
        default=None,
        description="The decimated history; null when asked for without it (?history=false; "
        "GET /simulate/{id}/history has it alone, as JSON or CSV).",
    )


class JobProblem(_Output):
    type: str
    title: str
    status: int
    detail: str
    code: str | None = Field(
        default=None,
        description="Why the job failed: step_budget, time_budget, step_too_small, non_finite "
        "(the case could not be completed), worker_lost (the lease of its last attempt ran "
        "out: SQUEAL_MAX_ATTEMPTS) or internal.",
    )


class Job(_Output):
    id: str
    case_id: str | None = Field(
        default=None, description="The id the case of the request gave, if any."
    )
    wheel_mode: int | None = Field(
        default=None,
        description="For a wheel given as wheel.modes: the 1-based index of the mode simulated, "
        "its dominant mode (the largest growth rate, as /predict's wheel_mode).",
    )
    status: JobStatus
    progress: float = Field(description="Completed fraction, 0..1.")
    created_at: str
    started_at: str | None
    finished_at: str | None
    result: SimulationOutcome | None
    error: JobProblem | None
    expires_at: str | None = Field(
        default=None,
        description="When the finished job and its result are deleted (the service's "
        "retention after finished_at); null while it runs.",
    )
    attempts: int = Field(
        default=0,
        description="Runs started: more than 1 where a worker died (or was cut off) and the "
        "job was queued again, at most SQUEAL_MAX_ATTEMPTS.",
    )
    campaign_id: str | None = Field(default=None, description="Its campaign, if any.")
    request_id: str | None = Field(
        default=None, description="The X-Request-ID of the request that submitted it."
    )


class JobSummary(_Output):
    id: str
    status: JobStatus
    progress: float
    created_at: str
    started_at: str | None
    finished_at: str | None


class JobList(_Output):
    jobs: list[JobSummary]
    total: int
    limit: int
    offset: int


#: Most cases of one campaign.
MAX_CAMPAIGN_CASES = 10_000


class CampaignRequest(_Input):
    """Cases to simulate with the same run settings, submitted, followed and read as one."""

    cases: list[Case] = Field(
        min_length=1,
        max_length=MAX_CAMPAIGN_CASES,
        description=f"The cases, 1 to {MAX_CAMPAIGN_CASES:,}, each with its own id (unique "
        "within the campaign): a job each.",
    )
    simulation: SimulationSettings | None = None


class CampaignStatus(StrEnum):
    """Where a campaign is: queued (no job started), running, or finished as succeeded
    (every job), failed (some job failed) or cancelled (some job cancelled, none failed)."""

    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"


class CampaignCounts(_Output):
    queued: int
    running: int
    succeeded: int
    failed: int
    cancelled: int


class Campaign(_Output):
    id: str
    status: CampaignStatus
    total: int = Field(description="Cases (jobs) of the campaign.")
    counts: CampaignCounts = Field(description="Its jobs by state.")
    progress: float = Field(
        description="Completed fraction, 0..1: finished jobs count whole, running ones by "
        "their progress."
    )
    created_at: str
    finished_at: str | None = Field(description="When its last job ended; null until then.")
    results: str = Field(description="Where its results are (GET).")


class CampaignResult(_Output):
    id: str = Field(description="The case's id.")
    job_id: str = Field(description="Its job (GET /simulate/{job_id}: the history).")
    status: JobStatus
    velocity_amplitude: SimulatedAmplitude
    spl: SimulatedSpl
    frequency: SimulatedFrequency
    growth_rate: SimulatedGrowthRate
    time_to_steady: TimeToSteady
    error: JobProblem | None = Field(description="Why the job failed; null otherwise.")


class CampaignResults(_Output):
    campaign: Campaign
    results: list[CampaignResult] = Field(description="A row per case, in the order given.")


class SweptAxis(_Output):
    field: str = Field(description="The dotted case field.")
    values: list[float] = Field(description="Its values along the axis (factors where relative).")
    relative: bool = Field(description="The values are factors of the case's own.")
    unit: str = Field(description="The field's unit (- for a factor or a pure number).")


class SweepResponse(_Output):
    axes: list[SweptAxis]
    results: dict[str, list[Any]] = Field(
        description="Each output over the grid: nested arrays of the grid's shape (a list "
        "along the first axis, of lists along the second); null where a point has no value."
    )


# ---------------------------------------------------------------- quantities


def _quantities(
    model: type[BaseModel], prefix: str = "", limits: dict[str, dict[str, float]] | None = None
) -> dict[str, tuple[str, str]]:
    """(unit, allowed interval) of every physical number of a body, by dotted path; its
    bounds into ``limits``."""
    found: dict[str, tuple[str, str]] = {}
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        for sub in (info.annotation, *getattr(info.annotation, "__args__", ())):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                found.update(_quantities(sub, f"{path}.", limits))
            for item in getattr(sub, "__args__", ()) if get_origin(sub) is list else ():
                if isinstance(item, type) and issubclass(item, BaseModel):
                    found.update(_quantities(item, f"{path}.*.", limits))  # every item alike
        extra = info.json_schema_extra
        if isinstance(extra, dict) and "unit" in extra:
            bounds = field_bounds(info.metadata)
            if limits is not None:
                limits[path] = bounds
            found[path] = (
                str(extra["unit"]),
                interval(bounds.get("gt"), bounds.get("ge"), bounds.get("le"), bounds.get("lt")),
            )
    return found


#: The bounds (gt, ge, lt, le) of every physical number of a case or a simulation request.
BOUNDS: dict[str, dict[str, float]] = {}
#: Unit and allowed interval of every physical number of a case or a simulation request.
QUANTITIES: dict[str, tuple[str, str]] = _quantities(SimulationRequest, "", BOUNDS)


def _names(model: type[BaseModel], prefix: str = "") -> dict[str, str]:
    """The name of every physical number of a body (its description up to the unit), by
    dotted path: what a plot's axis calls it."""
    found: dict[str, str] = {}
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        for sub in (info.annotation, *getattr(info.annotation, "__args__", ())):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                found.update(_names(sub, f"{path}."))
        extra = info.json_schema_extra
        if isinstance(extra, dict) and "unit" in extra and info.description:
            found[path] = info.description.split(" [", 1)[0]
    return found


#: The name of every physical number of a case or a simulation request (``Contact angle
#: θ_c``), by dotted path.
QUANTITY_NAMES: dict[str, str] = _names(SimulationRequest)
#: A target SPL (/mitigate's query) [dB]: its range, and its unit in the 422 of a value outside.
TARGET_SPL_RANGE = (0.0, 200.0)
QUANTITIES["query.target_spl"] = ("dB", f"[{TARGET_SPL_RANGE[0]:g}, {TARGET_SPL_RANGE[1]:g}]")


def valid_range(path: str) -> tuple[float, float]:
    """A field's valid range (its BOUNDS), an open end moved in by one float."""
    b = BOUNDS[path]
    low = math.nextafter(b["gt"], math.inf) if "gt" in b else b.get("ge", -math.inf)
    high = math.nextafter(b["lt"], -math.inf) if "lt" in b else b.get("le", math.inf)
    return low, high


def _sweepable(model: type[BaseModel], prefix: str = "") -> list[str]:
    """The numbers of a case a sweep may vary: every physical number but a wheel mode's own
    (a list's) and the rail in the contact direction, which stands for both of its forms."""
    found: list[str] = []
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        for sub in (info.annotation, *getattr(info.annotation, "__args__", ())):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                found += _sweepable(sub, f"{path}.")
        extra = info.json_schema_extra
        flat = path in {f"rail.{k}" for k in _FLAT_RAIL}
        if isinstance(extra, dict) and "unit" in extra and not flat:
            found.append(path)
    return found


#: The case fields a sweep's axis may name (dotted).
SWEEP_FIELDS = tuple(_sweepable(Case))
if TYPE_CHECKING:
    SweepField: TypeAlias = str
else:
    SweepField = Literal[SWEEP_FIELDS]

_NULL = {"type": "null"}
#: An axis gives its values or start, stop and num (SweepAxis._one_form) in JSON Schema.
_ONE_AXIS_FORM: dict[str, Any] = {
    "oneOf": [
        {
            "required": ["values"],
            "properties": {
                "values": {"type": "array"},
                "start": _NULL,
                "stop": _NULL,
                "num": _NULL,
            },
        },
        {
            "required": ["start", "stop", "num"],
            "properties": {
                "values": _NULL,
                "start": _NUMBER,
                "stop": _NUMBER,
                # The bounds again: a generator reading the branch alone keeps them.
                "num": {"type": "integer", "minimum": 1, "maximum": MAX_SWEEP_POINTS},
            },
        },
    ]
}


if TYPE_CHECKING:
    SweepOutput: TypeAlias = str
else:
    SweepOutput = Literal[SWEEP_OUTPUTS]


class SweepAxis(_Input):
    """One axis of a sweep: a case field and its values, listed or spaced from start to
    stop."""

    model_config = ConfigDict(json_schema_extra=_ONE_AXIS_FORM)

    field: SweepField = Field(
        description="Dotted case field, as a CSV column: contact.angle, "
        "operation.angle_of_attack, operation.curve_radius, rail.vertical.damping, "
        "wheel.mode_angle, creep.static_friction, … (every number of the case; the curve "
        "geometry where the case gives it).",
    )
    values: list[float] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_AXIS_VALUES,
        description=f"The values, in the field's unit (a factor where relative), at most "
        f"{MAX_AXIS_VALUES:,}; or start, stop and num instead.",
    )
    start: float | None = Field(default=None, description="First value, in the field's unit.")
    stop: float | None = Field(default=None, description="Last value, in the field's unit.")
    num: WholeNumber | None = Field(
        default=None, ge=1, le=MAX_SWEEP_POINTS, description="Values from start to stop."
    )
    scale: Literal["linear", "log"] = Field(
        default="linear",
        description="Spacing from start to stop: linear, or log (equal ratios; start and stop "
        "of one sign, neither 0); the plot's axis scale either way (listed values of one sign, "
        "none 0, for log). num 1 gives start alone.",
    )
    relative: bool = Field(
        default=False,
        description="The values are factors of the case's own value (of each wheel mode's, "
        "for a wheel of several modes).",
    )

    @model_validator(mode="after")
    def _one_form(self) -> SweepAxis:
        spaced = (self.start, self.stop, self.num)
        if self.values is not None:
            if any(v is not None for v in spaced):
                raise ValueError("give values, or start, stop and num, not both")
            if not all(math.isfinite(v) for v in self.values):
                raise ValueError("values must be finite numbers")
            if self.scale == "log" and not (
                all(v > 0 for v in self.values) or all(v < 0 for v in self.values)
            ):
                raise ValueError("a log scale needs values of one sign, none 0")
            return self
        if any(v is None for v in spaced):
            raise ValueError("give values, or all of start, stop and num")
        assert self.start is not None and self.stop is not None
        if not (math.isfinite(self.start) and math.isfinite(self.stop)):
            raise ValueError("start and stop must be finite numbers")
        if self.scale == "log" and not self.start * self.stop > 0:
            raise ValueError("a log scale needs start and stop of one sign, neither 0")
        return self


class SweepRequest(_Input):
    """A case, one or two axes of its fields, and the answers wanted at every grid point."""

    case: Case = Field(description="The case held fixed but for the axes' fields.")
    axes: list[SweepAxis] = Field(
        min_length=1,
        max_length=2,
        description=f"One axis (a line) or two (a map, the first axis the rows); grid "
        f"points × wheel modes at most {MAX_SWEEP_POINTS:,}.",
    )
    outputs: list[SweepOutput] | None = Field(
        default=None,
        min_length=1,
        max_length=len(SWEEP_OUTPUTS),
        description="The answers at every grid point (default: "
        + ", ".join(DEFAULT_SWEEP_OUTPUTS)
        + "). /predict's fields, dotted; /stability's: modes.0 and modes.1 are the two "
        "coupled modes (closed form), exact.k the exact eigenvalues, operating_point.k the "
        "exponents at the operating point; wheel_mode: the dominant mode's place in wheel.modes "
        "(1-based; null without wheel.modes); unpredictable: why a point has no answer (null "
        "where it has one).",
    )
