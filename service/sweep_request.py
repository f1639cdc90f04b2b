"""POST /sweep: a case and one or two axes of its fields, to the domain's grid
(:class:`domain.sweep.SweepGrid`), every field named by its dotted path.

The case is checked as every case is (its schema, its preset merged, its rail and curve
forms): once, with each swept field at its axis's first value. Every value of every axis is
then checked against the field's range at once (as arrays), and the angle of attack that
swept curve geometry implies against its limit, so that every grid point is a case /predict
would take.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import ValidationError

from domain.arrays import Array
from domain.sweep import SweepGrid
from domain.variation import VariedCase, VariedInput
from service import case_input
from service.body_validation import readable
from service.case_input import (
    ANGLE_OF_ATTACK,
    CURVING,
    FIELD_OF,
    batch_fields,
)
from service.problems import ProblemError, from_validation_errors
from service.schemas import (
    DEFAULT_SWEEP_OUTPUTS,
    MAX_ANGLE_OF_ATTACK,
    MAX_SWEEP_POINTS,
    MAX_SWEEP_VALUES,
    QUANTITIES,
    SINGLE_MODE_FIELDS,
    SWEEP_FIELDS,
    Case,
    SweepAxis,
    SweepRequest,
    valid_range,
)

if set(case_input.VARIABLE_LEAVES) != set(SWEEP_FIELDS):
    raise ImportError("the sweep schema's fields and the case's numbers disagree")
#: The fields each wheel mode gives its own value of (a rail of its own: read_sweep checks).
_PER_MODE = frozenset(f"wheel.{k}" for k in SINGLE_MODE_FIELDS)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its grid, the case's fields as axes name them, and the outputs."""

    grid: SweepGrid
    axes: list[SweepAxis]
    outputs: tuple[str, ...]
    case: Case

    @property
    def units(self) -> list[str]:
        """The unit of each axis's values (- for factors)."""
        return ["-" if a.relative else QUANTITIES[a.field][0] for a in self.axes]

    @property
    def title(self) -> str:
        """The case as a plot's title names it: its id, else its preset, else "case"."""
        return self.case.id or self.case.preset or "case"


def _problem(where: str, message: str, status: int = 422) -> ProblemError:
    return ProblemError(
        status, f"{where}: {message}", [{"field": where, "message": message, "type": "value_error"}]
    )


def axis_values(axis: SweepAxis) -> Array:
    """The values of an axis: as listed, or ``num`` from start to stop, evenly or at equal
    ratios (``scale``)."""
    if axis.values is not None:
        return np.asarray(axis.values, dtype=float)
    assert axis.start is not None and axis.stop is not None and axis.num is not None
    if axis.scale == "log":
        return np.geomspace(axis.start, axis.stop, axis.num)
    return np.linspace(axis.start, axis.stop, axis.num)


def _set_leaf(case: dict[str, Any], path: str, value: float) -> None:
    node = case
    *heads, leaf = path.split(".")
    for head in heads:
        node = node.setdefault(head, {})
    node[leaf] = value


def _under_case(exc: ProblemError) -> ProblemError:
    """A case's problem, its fields named under ``case.``."""
    if exc.status != 422:
        return exc
    errors = [{**e, "field": f"case.{e['field']}"} for e in exc.errors or ()]
    return ProblemError(exc.status, f"case.{exc.detail}", errors or None)


def _merged(case: Case, axes: list[SweepAxis], values: list[Array]) -> case_input.MergedCases:
    """The case merged with its preset: the checks of any case (schema, preset, rail and
    curve forms), problems naming ``case.…``. A case that lacks a field an axis gives is
    checked with each absolutely swept field at its first value (the curve geometry aside: a
    radius goes with a wheelbase, and :func:`read_sweep` says which form is missing)."""
    try:
        return case_input.merged_cases([case], "")
    except ProblemError as exc:
        if exc.status != 422:
            raise
        first = exc  # the case as given; with the axes' fields filled in it may be whole
    nested = case.model_dump(exclude_unset=True)
    for axis, v in zip(axes, values, strict=True):
        if not axis.relative and axis.field not in CURVING:
            _set_leaf(nested, axis.field, float(v[0]))
    try:
        return case_input.merged_cases([Case.model_validate(nested)], "")
    except ValidationError:
        raise _under_case(first) from None
    except ProblemError as exc:
        raise _under_case(exc) from None


def _check_field(k: int, axis: SweepAxis, axes: list[SweepAxis], several: bool) -> None:
    where = f"axes.{k}.field"
    if any(a.field == axis.field for a in axes[:k]):
        raise _problem(where, f"{axis.field} is swept by axes.{k - 1} already")
    if several and axis.field in _PER_MODE and not axis.relative:
        raise _problem(
            where,
            f"each wheel mode has its own {axis.field}: sweep it as relative (factors of each "
            "mode's value)",
        )


def _check_range(k: int, axis: SweepAxis, values: Array, own: Array | None) -> None:
    """Every value of the axis (times each mode's own, for a relative axis) inside the
    field's range."""
    low, high = valid_range(axis.field)
    unit, allowed = QUANTITIES[axis.field]
    if own is None:
        if values.min() >= low and values.max() <= high:
            return
        at = int(np.flatnonzero((values < low) | (values > high))[0])
        bad = float(values[at])
        if axis.values is not None:
            field = f"values.{at}"
        else:  # spaced: the end that lies outside
            assert axis.start is not None and axis.stop is not None
            outside = not low <= axis.start <= high
            field, bad = ("start", axis.start) if outside else ("stop", axis.stop)
        raise _problem(
            f"axes.{k}.{field}",
            f"{axis.field} = {bad:g} {unit} is outside its range {allowed} {unit}",
        )
    field = "values" if axis.values is not None else "start"
    products = np.multiply.outer(values, own)
    if np.isfinite(products).all() and products.min() >= low and products.max() <= high:
        return
    raise _problem(
        f"axes.{k}.{field}",
        f"relative: the factors {values.min():g} to {values.max():g} take {axis.field} "
        f"(the case's {', '.join(f'{v:g}' for v in own[:4])} {unit}) outside its range "
        f"{allowed} {unit}",
    )


def _base_of(k: int, axis: SweepAxis, base: dict[str, Any], curving: Any) -> tuple[str, Array]:
    """The domain's input an axis varies, and the case's own value(s) of it."""
    if axis.field in CURVING:
        if curving is None:
            raise _problem(
                f"axes.{k}.field",
                "the case gives an angle of attack, not the curve geometry (operation."
                "curve_radius with operation.wheelbase)",
            )
        return axis.field.rsplit(".", 1)[1], np.array([curving[CURVING.index(axis.field)]])
    if axis.field == ANGLE_OF_ATTACK and curving is not None:
        raise _problem(
            f"axes.{k}.field", "the case gives the curve geometry: sweep it, not the angle"
        )
    name = FIELD_OF[axis.field]
    return name, np.asarray(base[name], dtype=float)


def read_sweep(body: bytes) -> Sweep:
    """A POST /sweep body checked and made the domain's grid; a problem naming the field
    (``case.…``, ``axes.k.…``, ``outputs``) otherwise."""
    try:
        request = SweepRequest.model_validate_json(readable(body))
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    axes = request.axes
    wheel = request.case.wheel
    several = wheel is not None and wheel.modes is not None and len(wheel.modes) > 1
    values = [axis_values(a) for a in axes]
    for k, axis in enumerate(axes):
        _check_field(k, axis, axes, several)
        if not axis.relative:
            _check_range(k, axis, values[k], None)
    points = math.prod(v.size for v in values)
    if points > MAX_SWEEP_POINTS:
        raise _problem("axes", f"{points:,} grid points; at most {MAX_SWEEP_POINTS:,}")
    merged = _merged(request.case, axes, values)
    wheels = merged.wheels
    own_rails = several and wheels is not None and any(wheels.own_rail)
    for k, axis in enumerate(axes):
        if own_rails and axis.field[:5] == "rail." and not axis.relative:
            raise _problem(
                f"axes.{k}.field",
                f"a wheel mode gives a rail of its own, and so its own {axis.field}: sweep it "
                "as relative (factors of each mode's value)",
            )
    base = batch_fields(merged)
    curving = None
    if merged.curving is not None:
        curving = (float(merged.curving[CURVING[0]][0]), float(merged.curving[CURVING[1]][0]))
    inputs = []
    for k, axis in enumerate(axes):
        name, own = _base_of(k, axis, base, curving)
        if axis.relative:
            if not (np.isfinite(own).all() and (own != 0).all()):
                unit, allowed = QUANTITIES[axis.field]
                derived = " (absent, it is derived from the case)" if np.isnan(own).any() else ""
                raise _problem(
                    f"axes.{k}.relative",
                    f"the case's {axis.field} is {', '.join(f'{v:g}' for v in own[:4])}{derived}: "
                    f"no non-zero value to scale; sweep it absolutely, in {allowed} {unit}",
                )
            _check_range(k, axis, values[k], own)
        inputs.append(VariedInput(name, axis.relative))
    modes = int(np.size(next(iter(base.values()))))
    if points * modes > MAX_SWEEP_POINTS:
        raise _problem(
            "axes",
            f"{points:,} grid points × {modes} wheel modes = {points * modes:,} cases; at most "
            f"{MAX_SWEEP_POINTS:,}",
        )
    grid = SweepGrid(VariedCase(base, inputs, curving), tuple(values))
    if any(a.field in CURVING for a in axes):
        _check_curving(grid)
    outputs = tuple(dict.fromkeys(request.outputs or DEFAULT_SWEEP_OUTPUTS))
    if points * len(outputs) > MAX_SWEEP_VALUES:
        raise _problem(
            "outputs",
            f"{points:,} grid points × {len(outputs)} outputs = {points * len(outputs):,} "
            f"values; at most {MAX_SWEEP_VALUES:,} (fewer outputs, or fewer points)",
        )
    return Sweep(grid, axes, outputs, request.case)


def _check_curving(grid: SweepGrid) -> None:
    """The angle of attack the swept curve geometry implies, at its largest, within the
    model's limit (as a case's own geometry is checked)."""
    ends = tuple(np.array([a.min(), a.max()]) for a in grid.axes)
    corners = SweepGrid(grid.case, ends)  # b / 2R is monotone in each: its corners bound it
    angle = float(np.max(corners.case.fields(corners.points())["angle_of_attack"]))
    if angle > MAX_ANGLE_OF_ATTACK:
        raise _problem(
            "axes",
            f"the swept operation.wheelbase / (2 · operation.curve_radius) reaches {angle:.3g} "
            f"rad, above the largest angle of attack, {MAX_ANGLE_OF_ATTACK:g} rad",
        )
