"""POST /risk: a case and the distributions of its uncertain fields, to the domain's risk
analysis (:mod:`domain.risk`) and back, every field named by its dotted path."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import ValidationError

from domain.risk import (
    Distribution,
    Input,
    RiskDesign,
    UncertainCase,
    design,
    design_of,
    evaluate_cases,
    summarise,
    unit_design,
)
from domain.variation import CURVING_INPUTS
from service import case_input
from service.body_validation import readable
from service.case_input import (
    CURVING,
    DOMAIN_LEAVES,
    FIELD_OF,
    batch_fields,
    check_count,
)
from service.problems import ProblemError, from_validation_errors
from service.responses import finite_or_none
from service.schemas import (
    AMPLITUDE_STATUS_LABELS,
    MAX_EVALUATIONS,
    QUANTITIES,
    REGIME_LABELS,
    SINGLE_MODE_FIELDS,
    Case,
    RiskBatchRequest,
    RiskRequest,
    RiskSettings,
    valid_range,
)

#: The fields a risk analysis may make uncertain.
UNCERTAIN = case_input.VARIABLE_LEAVES


def _problem(field: str, message: str) -> ProblemError:
    where = f"uncertainty.{field}"
    return ProblemError(
        422, f"{where}: {message}", [{"field": where, "message": message, "type": "value_error"}]
    )


def _parameters(spread: Any) -> tuple[str, tuple[float, ...]]:
    kind = spread.kind
    if kind == "uniform":
        return kind, (spread.low, spread.high)
    if kind == "normal":
        return kind, (spread.mean, spread.sd)
    if kind == "lognormal":
        return kind, (spread.median, spread.sigma)
    return kind, (spread.low, spread.mode, spread.high)


#: The fields each wheel mode has its own value of (its single-mode fields, its rail).
_PER_MODE = tuple(f"wheel.{k}" for k in SINGLE_MODE_FIELDS) + tuple(
    p for p in DOMAIN_LEAVES if p.startswith("rail.")
)


def _input(
    path: str,
    spread: Any,
    base: dict[str, Any],
    curving: tuple[float, float] | None,
    several: bool = False,
) -> Input:
    """One uncertain field as the domain's input: its distribution truncated to the field's
    range (for a relative one, the range of the factor that keeps every wheel mode's value
    in range)."""
    if path not in UNCERTAIN:
        shown = path if len(path) <= 64 else path[:64] + "…"
        raise _problem(shown, "not a number of the case (fields are dotted, as wheel.damping)")
    if several and path in _PER_MODE and not spread.relative:
        raise _problem(
            path,
            "each wheel mode has its own value of this field: give the spread as relative "
            "(factors of each mode's value)",
        )
    if path in CURVING and curving is None:
        raise _problem(path, "the case gives an angle of attack, not the curve geometry")
    name = path.rsplit(".", 1)[1] if path in CURVING else FIELD_OF[path]
    low, high = valid_range(path)
    unit = QUANTITIES[path][0]
    if spread.relative:
        own = np.atleast_1d(
            (curving[CURVING_INPUTS.index(name)] if curving else math.nan)
            if path in CURVING
            else base[name]
        ).astype(float)
        if not np.isfinite(own).all() or (own == 0).any():
            raise _problem(path, "relative: the case gives no non-zero value of the field")
        ends = np.sort(np.stack([low / own, high / own]), axis=0)
        low, high = float(ends[0].max()), float(ends[1].min())
    kind, parameters = _parameters(spread)
    distribution = Distribution(kind, parameters, low, high)  # type: ignore[arg-type]
    if not distribution.mass() > 1e-9:
        shown = "" if unit == "-" else f" {unit}"
        raise _problem(
            path,
            f"the distribution puts no weight inside the field's range {QUANTITIES[path][1]}"
            f"{shown}{' (as factors of the case value)' if spread.relative else ''}",
        )
    return Input(name, distribution, spread.relative)


def _index(ix: Any, k: int) -> dict[str, Any]:
    return {
        "first_order": finite_or_none(float(ix.first_order[k])),
        "total": finite_or_none(float(ix.total[k])),
        "first_order_interval": [finite_or_none(float(v)) for v in ix.first_order_interval[k]],
        "total_interval": [finite_or_none(float(v)) for v in ix.total_interval[k]],
    }


def _validated(model: Any, body: bytes) -> Any:
    try:
        return model.model_validate_json(readable(body))
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None


def _uncertain_case(
    case: Case, settings: RiskSettings, number: int | None
) -> tuple[UncertainCase, list[str]]:
    """A case of the request with its preset merged and its uncertain fields as the domain's
    inputs; problems name it ``cases.<number>`` where it is one of a batch."""
    prefix = "" if number is None else "cases."
    try:
        merged = case_input.merge_presets(
            [case.preset],
            case_input.read_columns([case]),
            prefix,
            None if number is None else [number],
        )
    except ProblemError as exc:
        if exc.status == 404 and number is not None:  # the request's 404, naming the case
            raise ProblemError(404, f"cases.{number}.preset: {exc.detail}") from None
        raise
    base = batch_fields(merged)
    curving = None
    if merged.curving is not None:
        curving = (merged.curving[CURVING[0]][0], merged.curving[CURVING[1]][0])
    paths = list(settings.uncertainty)
    try:
        if "operation.angle_of_attack" in paths and any(p in CURVING for p in paths):
            raise _problem(
                "operation.angle_of_attack",
                "give the angle of attack or the curve geometry uncertain, not both",
            )
        several = merged.wheels is not None and merged.wheels.given[0]
        inputs = [_input(p, settings.uncertainty[p], base, curving, several) for p in paths]
    except ProblemError as exc:
        if number is None:
            raise
        # The uncertainty is the request's (it names the field); the case the message.
        raise ProblemError(422, f"cases.{number}: {exc.detail}", exc.errors) from None
    return UncertainCase(base, inputs, curving), paths


def _check_evaluations(evaluations: int, values: int, what: str) -> None:
    """422 for a request of more than MAX_EVALUATIONS model evaluations (samples × wheel
    modes × the designs evaluated) or sampled values (samples × fields: the designs'
    memory)."""
    if evaluations > MAX_EVALUATIONS or values > MAX_EVALUATIONS:
        raise ProblemError(
            422,
            f"samples: {what} make {evaluations:,} model evaluations (× wheel modes) and "
            f"{values:,} sampled values; at most {MAX_EVALUATIONS:,} of each.",
            [{"field": "samples", "message": "too many evaluations", "type": "value_error"}],
        )


def _answer(result: Any, paths: list[str], case_id: str | None) -> dict[str, Any]:
    answer: dict[str, Any] = {} if case_id is None else {"id": case_id}
    answer |= {
        "samples": result.samples,
        "probability": finite_or_none(result.probability),
        "probability_interval": list(result.probability_interval),
        "spl": result.spl,
        "frequency": result.frequency,
        "regimes": {REGIME_LABELS[c]: f for c, f in result.regimes.items()},
        "amplitude_status": {
            AMPLITUDE_STATUS_LABELS[c]: f for c, f in result.amplitude_status.items()
        },
        "out_of_scope": result.out_of_scope,
        "uncomputed": result.uncomputed,
    }
    if result.squeal_indices is not None and result.spl_indices is not None:
        answer["sensitivity"] = {
            p: {"squeal": _index(result.squeal_indices, k), "spl": _index(result.spl_indices, k)}
            for k, p in enumerate(paths)
        }
    return answer


def risk(body: bytes) -> dict[str, Any]:
    """The answer of a POST /risk body (the Risk schema)."""
    request = _validated(RiskRequest, body)
    case = Case.model_validate(
        request.model_dump(exclude={*RiskSettings.model_fields, "sensitivity"})
    )
    uncertain, paths = _uncertain_case(case, request, None)
    samples, sensitivity = request.samples, request.sensitivity
    d = len(uncertain.inputs)
    per_case = samples * (d + 2 if sensitivity else 1)
    _check_evaluations(
        per_case * uncertain.modes, samples * d, f"{samples:,} samples of {d} fields"
    )
    found = design(
        [i.distribution for i in uncertain.inputs], samples, request.seed, request.method
    )
    _, evaluated = next(
        evaluate_cases([uncertain], lambda _, k, n: found.between(k, k + n), [per_case])
    )
    return _answer(summarise(evaluated, samples, sensitivity), paths, case.id)


def risk_batch(body: bytes, sensitivity: bool, limit: int) -> list[dict[str, Any]]:
    """The answers of a POST /risk/batch body, one per case: every case on the same unit
    samples (common random numbers, so that their risks compare), one batch of cases ×
    samples × wheel modes in chunks, each case summarised as soon as it is evaluated."""
    request = _validated(RiskBatchRequest, body)
    check_count(len(request.cases), limit)
    prepared = [_uncertain_case(c, request, k) for k, c in enumerate(request.cases)]
    samples, d = request.samples, len(request.uncertainty)
    per_case = samples * (d + 2 if sensitivity else 1)
    cases = [u for u, _ in prepared]
    _check_evaluations(
        per_case * sum(u.modes for u in cases),
        samples * d,
        f"{len(prepared):,} cases × {samples:,} samples of {d} fields",
    )
    ua, ub = unit_design(samples, d, request.seed, request.method)
    # The values of each distribution once (cases of absolute spreads share them), and each
    # case's design while its rows are asked for.
    made: dict[tuple[Distribution, ...], RiskDesign] = {}

    def rows(c: int, start: int, count: int) -> Any:
        key = tuple(i.distribution for i in cases[c].inputs)
        if key not in made:
            if len(made) > 64:
                made.clear()
            made[key] = design_of(list(key), ua, ub)
        return made[key].between(start, start + count)

    answers: list[dict[str, Any]] = []
    for c, evaluated in evaluate_cases(cases, rows, [per_case] * len(cases)):
        result = summarise(evaluated, samples, sensitivity)
        answers.append(_answer(result, prepared[c][1], request.cases[c].id))
    return answers
