"""Answers from the domain's results: /predict records (JSON and CSV) and /stability models.

Formatting only: every number comes from :mod:`domain.prediction` or
:mod:`domain.stability`; codes become the labels of :mod:`service.schemas`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from operator import attrgetter
from typing import Any

import msgspec
import numpy as np
from pydantic import BaseModel

from domain.coupling import Regime
from domain.prediction import SCOPE_WARNING_TEXT, ScopeWarning, SquealPrediction, Unpredictable
from domain.stability import StabilityAnalysis
from domain.wheel_modes import dominant_modes
from service.case_input import WheelRows
from service.problems import MAX_REPORTED_ERRORS, ProblemError
from service.schemas import (
    AMPLITUDE_SOURCE_LABELS,
    AMPLITUDE_STATUS_LABELS,
    EFFECT_LABELS,
    REGIME_LABELS,
    WARNING_LABELS,
    ClosedForm,
    CreepState,
    Prediction,
    Scope,
    ScopeIssue,
    WheelModeResult,
    WheelStability,
)
from service.struct_models import struct_for

#: Why a case has no prediction: the problem's type and message, by Unpredictable code.
_UNPREDICTABLE = {
    Unpredictable.STATIC_DIVERGENCE: (
        "statically_divergent",
        "the structure diverges statically instead of vibrating: the contact's "
        "friction-coupled stiffness k_H·f (negative here) makes an eigenvalue of K φ = λ M φ "
        "non-positive, so a mode has no frequency and the squeal model does not apply; check "
        "wheel.stiffness and contact.stiffness (a real wheel is about 100 times stiffer than "
        "|k_H·f|)",
    ),
    Unpredictable.NON_OSCILLATORY_GROWTH: (
        "non_oscillatory_growth",
        "the steady sliding state diverges without oscillating: the creep's negative damping "
        "μ′(ξ_o)·N/V_0 exceeds a mode's critical damping, so the fastest exponent is real and "
        "there is no tonal squeal to predict; check contact.normal_load, "
        "operation.rolling_speed and the wheel's mass and stiffness",
    ),
    Unpredictable.NEGATIVE_FRICTION: (
        "negative_friction",
        "the case's bilinear creep curve (15) gives a negative friction coefficient at the "
        "nominal creepage (creep.sliding_slope extrapolated past zero friction); check "
        "creep.slip_slope, creep.sliding_slope and creep.critical_creep",
    ),
    Unpredictable.NOT_FINITE: (
        "not_computed",
        "the model has no finite answer for this case: its parameters are each inside their "
        "ranges but together overflow or make the linear system singular; check their units "
        "and magnitudes",
    ),
}

#: Why a case has no prediction, as a label (the problem's type), by Unpredictable code.
UNPREDICTABLE_LABELS = {int(code): kind for code, (kind, _) in _UNPREDICTABLE.items()}


def require_computed(
    result: SquealPrediction | StabilityAnalysis, prefix: str, wheels: WheelRows | None = None
) -> None:
    """422 naming every case (the first :data:`MAX_REPORTED_ERRORS`) the model could not
    compute, with the reason: an answer with a non-finite number where the schema promises
    one, or a prediction for a structure that does not vibrate, is never sent. With
    ``wheels`` the rows are wheel modes, and a mode is named by its place in wheel.modes."""
    codes = result.unpredictable()
    failed = np.flatnonzero(codes != Unpredictable.NONE).tolist()[:MAX_REPORTED_ERRORS]
    if not failed:
        return
    fields = [row_field(i, prefix, wheels) for i in failed]
    errors = unpredictable_errors(codes, failed, fields)
    raise ProblemError(422, f"{errors[0]['field']}: {errors[0]['message']}.", errors)


def row_field(row: int, prefix: str, wheels: WheelRows | None = None) -> str:
    """The field that names a row of a batch (``cases.3``, ``cases.3.wheel.modes.1``; for a
    single case, ``(body)`` or ``wheel.modes.1``)."""
    case, mode = (row, None) if wheels is None else wheels.located(row)
    where = f"{prefix}{case}" if prefix else ""
    if mode is None:
        return where or "(body)"
    return f"{where}.wheel.modes.{mode}" if where else f"wheel.modes.{mode}"


def unpredictable_errors(
    codes: np.ndarray[Any, Any], failed: list[int], fields: list[str]
) -> list[dict[str, str]]:
    """The error of each case ``failed`` (positions in ``codes``) that the model could not
    compute, named ``fields``: why, in words and as a code."""
    errors = []
    for i, field in zip(failed, fields, strict=True):
        kind, message = _UNPREDICTABLE[Unpredictable(int(codes.flat[i]))]
        errors.append({"field": field, "message": message, "type": kind})
    return errors


def _nullable(a: np.ndarray[Any, Any]) -> list[float | None]:
    return [v if math.isfinite(v) else None for v in a.tolist()]


_PredictionStruct = struct_for(Prediction, omit_defaults=True)
_ModeStruct = struct_for(WheelModeResult)
_Creep = struct_for(CreepState)
_ClosedForm = struct_for(ClosedForm)
_Scope = struct_for(Scope)
_Issue = struct_for(ScopeIssue)
_WARNING_LISTS: dict[int, list[Any]] = {}


def _warnings(flags: int) -> list[Any]:
    # The flag words recur across a batch: build each list once and share it.
    found = _WARNING_LISTS.get(flags)
    if found is None:
        found = [
            _Issue(code=WARNING_LABELS[int(w)], message=SCOPE_WARNING_TEXT[ScopeWarning(w)])
            for w in WARNING_LABELS
            if flags & w
        ]
        _WARNING_LISTS[flags] = found
    return found


#: Each wheel mode's result fields (``wheel_modes.0.spl``), the index aside (the position
#: in the column's name is the index).
MODE_FIELDS = tuple(f for f in WheelModeResult.model_fields if f != "index")


#: Where each result field comes from: its kind, the prediction's array and, for a code, the
#: labels of its values. Kinds: ``number``; ``nullable`` (null where not finite); ``bool``;
#: ``int``; ``label`` (a code's label, null where the table has none); ``flags`` (a scope
#: warning flag word). The one mapping from the domain's arrays to the answer's fields: the
#: JSON records (:func:`prediction_columns`) and the CSV columns (:mod:`service.csv_answers`)
#: are both made from it.
FIELD_SOURCES: dict[str, tuple[str, Callable[[SquealPrediction], Any], dict[int, str] | None]] = {
    "squeal": ("bool", attrgetter("squeal"), None),
    "spl": ("nullable", attrgetter("spl"), None),
    "velocity_amplitude": ("nullable", attrgetter("velocity_amplitude"), None),
    "amplitude_source": ("label", attrgetter("amplitude_source"), AMPLITUDE_SOURCE_LABELS),
    "velocity_amplitude_taylor": ("nullable", attrgetter("velocity_amplitude_taylor"), None),
    "frequency": ("number", attrgetter("frequency"), None),
    "growth_rate": ("number", attrgetter("growth_rate"), None),
    "mode": ("int", attrgetter("mode"), None),
    "closed_form.squeal": ("bool", attrgetter("closed_form_squeal"), None),
    "closed_form.growth_rate": ("number", attrgetter("closed_form_growth_rate"), None),
    "regime": ("label", attrgetter("regime"), REGIME_LABELS),
    "coupling_effect": ("label", attrgetter("coupling_effect"), EFFECT_LABELS),
    "modal_damping": ("number", attrgetter("modal_damping"), None),
    "creep.friction": ("number", attrgetter("friction"), None),
    "creep.nominal_creepage": ("number", attrgetter("nominal_creepage"), None),
    "creep.slip_slope": ("number", attrgetter("slip_slope"), None),
    "creep.sliding_slope": ("number", attrgetter("sliding_slope"), None),
    "creep.local_slope": ("number", attrgetter("local_slope"), None),
    "scope.within_creep_model": ("bool", attrgetter("within_creep_model"), None),
    "scope.amplitude_status": ("label", attrgetter("amplitude_status"), AMPLITUDE_STATUS_LABELS),
    "scope.non_proportionality": ("nullable", attrgetter("non_proportionality"), None),
    "scope.reverse_sliding_limit": ("number", attrgetter("reverse_sliding_limit"), None),
    "scope.warnings": ("flags", attrgetter("warnings"), None),
}


def _as_list(kind: str, values: Any, labels: dict[int, str] | None) -> list[Any]:
    if kind == "nullable":
        return _nullable(values)
    if kind == "label":
        assert labels is not None
        return [labels.get(c) for c in values.tolist()]
    found: list[Any] = values.tolist()
    return found


def prediction_columns(p: SquealPrediction) -> dict[str, list[Any]]:
    """Every result field of a /predict record, a column of Python values per prediction row
    (None where the record has null), by :data:`FIELD_SOURCES`; ``scope.warnings`` as flag
    words."""
    return {
        field: _as_list(kind, get(p), labels)
        for field, (kind, get, labels) in FIELD_SOURCES.items()
    }


def dominant_rows(p: SquealPrediction, wheels: WheelRows | None) -> list[int] | None:
    """The prediction row of each case (its dominant wheel mode); None: a row per case."""
    if wheels is None:
        return None
    rows: list[int] = dominant_modes(p.growth_rate.ravel(), wheels.counts).tolist()
    return rows


def prediction_records(
    p: SquealPrediction,
    ids: Sequence[str | None] | None = None,
    inputs: Sequence[dict[str, Any]] | None = None,
    wheels: WheelRows | None = None,
) -> list[Any]:
    """One /predict record per case, in batch order, as structs that encode to the
    :class:`service.schemas.Prediction` JSON (field for field); each with its case's id and
    inputs where given (an absent one is left out of the JSON).

    With ``wheels``, the prediction's rows are wheel modes (:class:`WheelRows`): a case's
    record is that of its dominant mode (:func:`domain.wheel_modes.dominant_modes`), and a
    case that gives wheel.modes has ``wheel_mode`` and every mode's ``wheel_modes``."""
    found = prediction_columns(p)
    P, C, S, F = _PredictionStruct, _Creep, _Scope, _ClosedForm
    records = [
        P(
            squeal=sq,
            spl=spl,
            velocity_amplitude=A,
            amplitude_source=src,
            velocity_amplitude_taylor=At,
            frequency=fr,
            growth_rate=gr,
            mode=mo,
            closed_form=F(squeal=csq, growth_rate=cgr),
            regime=rg,
            coupling_effect=ce,
            modal_damping=md,
            creep=C(
                friction=mu,
                nominal_creepage=xo,
                slip_slope=k1,
                sliding_slope=k2,
                local_slope=dmu,
            ),
            scope=S(
                within_creep_model=wi,
                amplitude_status=st,
                non_proportionality=fnp,
                reverse_sliding_limit=lim,
                warnings=_warnings(w),
            ),
        )
        for (
            sq,
            spl,
            A,
            src,
            At,
            fr,
            gr,
            mo,
            csq,
            cgr,
            rg,
            ce,
            md,
            mu,
            xo,
            k1,
            k2,
            dmu,
            wi,
            st,
            fnp,
            lim,
            w,
        ) in zip(*found.values(), strict=True)
    ]
    dominant = dominant_rows(p, wheels)
    if wheels is not None and dominant is not None:
        modes = [
            _ModeStruct(index=0, label=label, **dict(zip(MODE_FIELDS[1:], values, strict=True)))
            for label, *values in zip(
                wheels.labels, *(found[f] for f in MODE_FIELDS[1:]), strict=True
            )
        ]
        placed = []
        for start, k, given, row in zip(
            wheels.starts, wheels.counts, wheels.given, dominant, strict=True
        ):
            record = records[row]
            if given:
                mine = modes[start : start + k]
                for j, mode in enumerate(mine):
                    mode.index = j + 1
                record.wheel_mode = row - start + 1
                record.wheel_modes = mine
            placed.append(record)
        records = placed
    # Set afterwards, and only where given: two more keywords per record would cost a
    # batch of 10,000 half as much again.
    if ids is not None:
        for record, case_id in zip(records, ids, strict=True):
            if case_id is not None:
                record.id = case_id
    if inputs is not None:
        for record, given_inputs in zip(records, inputs, strict=True):
            record.inputs = given_inputs
    return records


_ENCODER = msgspec.json.Encoder()


def encode(content: Any) -> bytes:
    """JSON bytes of records (structs) and plain containers."""
    return _ENCODER.encode(content)


def _csv_columns(model: type[BaseModel], prefix: str = "") -> list[str]:
    out: list[str] = []
    for name, info in model.model_fields.items():
        if name in ("id", "inputs", "wheel_mode", "wheel_modes"):
            continue  # columns of their own: the id and inputs first, the wheel modes last
        sub = info.annotation
        if isinstance(sub, type) and issubclass(sub, BaseModel):
            out += _csv_columns(sub, f"{name}.")
        else:
            out.append(f"{prefix}{name}")
    return out


#: The CSV result columns: the fields of :class:`service.schemas.Prediction`, nested ones
#: dotted.
CSV_COLUMNS = tuple(_csv_columns(Prediction))
if tuple(FIELD_SOURCES) != CSV_COLUMNS or not set(MODE_FIELDS[1:]) <= set(FIELD_SOURCES):
    raise ImportError("service.schemas.Prediction and the records' fields disagree")


def finite_or_none(x: Any) -> float | None:
    """A number of an answer, null where it is not finite."""
    v = float(x)
    return v if math.isfinite(v) else None


def wheel_stability(a: StabilityAnalysis, wheels: WheelRows | None) -> WheelStability:
    """The /stability answer of an analysed case, whose rows are its wheel modes where it
    gives wheel.modes (``wheels``): the dominant mode's analysis, then every mode's."""
    if wheels is None or not wheels.given[0]:
        return WheelStability.model_validate(_stability_fields(a, 0))
    op = a.linearisation.operating_point
    k = wheels.counts[0]
    dominant = int(dominant_modes(op.pick(op.growth_rates).ravel(), [k])[0])
    modes = [
        {"index": r + 1, "label": wheels.labels[r], **_stability_fields(a, r)} for r in range(k)
    ]
    return WheelStability.model_validate(
        {**_stability_fields(a, dominant), "wheel_mode": dominant + 1, "wheel_modes": modes}
    )


def _stability_fields(a: StabilityAnalysis, index: int) -> dict[str, Any]:
    lin = a.linearisation
    m, op = lin.modes, lin.operating_point
    i = index
    stiff = int(m.regime[i]) == Regime.STIFFNESS_COUPLING
    modes = [
        {
            "index": k + 1,
            "frequency": float(m.frequency[i, k]),
            "modal_mass": float(m.modal_mass[i, k].real),
            "modal_damping": float(m.system_modal_damping[i, k]),
            "modal_damping_pair": m.system_modal_damping_pair[i, k].tolist() if stiff else None,
            "forcing_factor": float(m.forcing_factor[i, k].real),
            "effective_damping": float(lin.effective_damping[i, k]),
            "growth_rate": float(lin.growth_rates[i, k]),
            "growth_rate_pair": a.growth_rate_pairs[i, k].tolist() if stiff else None,
        }
        for k in range(2)
    ]
    return {
        "regime": REGIME_LABELS[int(m.regime[i])],
        "coupling_effect": EFFECT_LABELS[int(a.coupling_effect[i])],
        "discriminant": float(m.discriminant[i]),
        "coupling_factor": float(m.coupling_factor[i]),
        "friction": float(lin.friction[i]),
        "uncoupled_frequencies": {
            "wheel": finite_or_none(a.wheel_frequency[i]),
            "rail": float(a.rail_frequency[i]),
        },
        "modes": modes,
        "exact": {
            "growth_rates": a.exact.growth_rates[i].tolist(),
            "frequencies": a.exact.frequencies[i].tolist(),
        },
        "operating_point": {
            "squeal": bool(op.pick(op.growth_rates)[i] > 0),
            "growth_rates": op.growth_rates[i].tolist(),
            "frequencies": op.frequencies[i].tolist(),
            "mode": int(op.dominant[i]) + 1,
            "friction": float(op.friction[i]),
            "local_slope": float(op.creep_slope[i]),
            "static_normal_force": float(op.static_normal_force[i]),
        },
        "closed_form": {
            "squeal": bool(lin.growth_rates[i].max() > 0),
            "growth_rate": float(lin.growth_rates[i].max()),
        },
        "non_proportionality": finite_or_none(a.non_proportionality[i]),
        "optimum": optimum_fields(a, i),
    }


#: The Optimum schema's fields, each from its array of the analysis: the mode angles of (27)
#: and the extreme damping of stiffness coupling (30).
_OPTIMUM: dict[str, Callable[[StabilityAnalysis], Any]] = {
    "mode_angle": lambda a: a.optimum.amplification_angle,
    "coupling_factor": lambda a: a.optimum.amplification_factor,
    "decay_mode_angle": lambda a: a.optimum.decay_angle,
    "decay_coupling_factor": lambda a: a.optimum.decay_factor,
    "max_stiffness_coupling_damping": lambda a: a.max_stiffness_coupling_damping,
}


def optimum_fields(a: StabilityAnalysis, i: int) -> dict[str, Any]:
    """The closed-form optima of row ``i`` (the Optimum schema), null where not finite."""
    return {name: finite_or_none(of(a)[i]) for name, of in _OPTIMUM.items()}


def optimum_columns(a: StabilityAnalysis) -> dict[str, list[float]]:
    """The closed-form optima of every row, a list per Optimum field (NaN where it has no
    value, which the JSON encoder writes as null)."""
    return {name: np.ravel(of(a)).tolist() for name, of in _OPTIMUM.items()}
