"""From request bodies to the domain's batch arrays: parsing, presets, completeness."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import TypeAdapter, ValidationError

from domain.prediction import SquealCase
from service import fastpath
from service.columns import (
    CASE_ADAPTER,
    LEAVES,
    RAIL_FIELDS,
    check_count,
    preset,
    preset_cases,
    squeal_case,
)
from service.problems import ProblemError, from_validation_errors
from service.schemas import BatchRequest, Case, Rail, RailMode

BATCH_ADAPTER: TypeAdapter[BatchRequest] = TypeAdapter(BatchRequest)

_EMPTY = Case()


def parse_case(body: bytes) -> Case:
    try:
        return CASE_ADAPTER.validate_json(body)
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None


def parse_batch(body: bytes, limit: int) -> list[Case]:
    try:
        cases = BATCH_ADAPTER.validate_json(body).cases
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    check_count(len(cases), limit)
    return cases


def case_from_json(body: bytes) -> SquealCase:
    """One case body to the domain's arrays: the fast path, else the schema's verdict."""
    try:
        return fastpath.resolve_case(body)
    except fastpath.IrregularInputError:
        return resolve([parse_case(body)])


def batch_from_json(body: bytes, limit: int) -> SquealCase:
    """A batch body ``{cases: [...]}`` to the domain's arrays."""
    try:
        return fastpath.resolve_batch(body, limit)
    except fastpath.IrregularInputError:
        return resolve(parse_batch(body, limit), prefix="cases.")


def batch_from_csv(body: bytes, limit: int) -> SquealCase:
    """A CSV body to the domain's arrays, by the fast path when it takes the rows."""
    rows = csv_rows(body)
    try:
        return fastpath.resolve_objects(rows, limit)
    except fastpath.IrregularInputError:
        check_count(len(rows), limit)
        try:
            parsed = BATCH_ADAPTER.validate_python({"cases": rows}).cases
        except ValidationError as exc:
            raise from_validation_errors(exc.errors()) from None
        return resolve(parsed, prefix="cases.")


def _csv_value(column: str, text: str) -> Any:
    if column in ("preset", "wheel.position"):
        return text
    try:
        return float(text)
    except ValueError:
        return text  # left to the schema, which names the field and says it is not a number


def csv_rows(body: bytes) -> list[dict[str, Any]]:
    """One nested case object per row; dotted column names (``wheel.mass``); an empty cell
    is absent."""
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ProblemError(400, "The CSV body is not UTF-8.") from None
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ProblemError(400, "The CSV body has no header row.") from None
    rows: list[dict[str, Any]] = []
    for line, row in enumerate(reader, start=2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise ProblemError(
                400, f"CSV line {line} has {len(row)} cells; the header has {len(header)}."
            )
        nested: dict[str, Any] = {}
        for column, cell in zip(header, row, strict=True):
            cell = cell.strip()
            if not cell:
                continue
            node = nested
            *heads, leaf = column.split(".")
            for h in heads:
                node = node.setdefault(h, {})
                if not isinstance(node, dict):
                    raise ProblemError(400, f"CSV column {column!r} clashes with another.")
            if leaf in node:
                raise ProblemError(400, f"CSV column {column!r} clashes with another.")
            node[leaf] = _csv_value(column, cell)
        rows.append(nested)
    return rows


def _rail(
    case: Rail | None, base: Rail | None, where: str, errors: list[dict[str, str]]
) -> tuple[Any, ...]:
    """(vertical m, c, k, lateral m, c, k) of one case's rail after the preset merge."""
    if case is not None and any(getattr(case, f) is not None for f in RAIL_FIELDS):
        flat = tuple(getattr(case, f) for f in RAIL_FIELDS)
        for f, v in zip(RAIL_FIELDS, flat, strict=True):
            if v is None:
                errors.append(
                    {
                        "field": f"{where}rail.{f}",
                        "message": "Field required with the rail given in the contact direction",
                        "type": "missing",
                    }
                )
        return (*flat, *flat)
    base_is_flat = base is not None and base.mass is not None
    if base_is_flat and (case is None or (case.vertical is None and case.lateral is None)):
        assert base is not None
        flat = (base.mass, base.damping, base.stiffness)
        return (*flat, *flat)
    out: list[Any] = []
    for direction in ("vertical", "lateral"):
        given: RailMode | None = getattr(case, direction) if case is not None else None
        fallback: RailMode | None = (
            getattr(base, direction) if base is not None and not base_is_flat else None
        )
        for f in RAIL_FIELDS:
            v = getattr(given, f) if given is not None else None
            if v is None and fallback is not None:
                v = getattr(fallback, f)
            if v is None:
                errors.append(
                    {
                        "field": f"{where}rail.{direction}.{f}",
                        "message": "Field required",
                        "type": "missing",
                    }
                )
            out.append(v)
    return tuple(out)


def resolve(cases: Sequence[Case], prefix: str = "") -> SquealCase:
    """Merge presets, check completeness and build the domain's batch arrays.

    ``prefix`` is ``"cases."`` for a batch, so that errors name ``cases.3.wheel.mass``.
    """
    n = len(cases)
    bases = [preset(c.preset) if c.preset is not None else _EMPTY for c in cases]
    where = [f"{prefix}{i}." if prefix else "" for i in range(n)]
    errors: list[dict[str, str]] = []
    columns: dict[tuple[str, str], list[Any]] = {}
    for obj in ("wheel", "contact", "creep", "operation", "acoustics"):
        given = [getattr(c, obj) for c in cases]
        fallback = [getattr(b, obj) for b in bases]
        for o, f, required in LEAVES:
            if o != obj:
                continue
            col = [None if g is None else getattr(g, f) for g in given]
            for i, v in enumerate(col):
                if v is None and fallback[i] is not None:
                    col[i] = getattr(fallback[i], f)
                if required and col[i] is None:
                    errors.append(
                        {
                            "field": f"{where[i]}{obj}.{f}",
                            "message": "Field required",
                            "type": "missing",
                        }
                    )
            columns[(obj, f)] = col
    rails = [_rail(c.rail, b.rail, w, errors) for c, b, w in zip(cases, bases, where, strict=True)]
    if errors:
        raise ProblemError(422, f"{errors[0]['field']}: {errors[0]['message']}", errors[:50])

    values = {
        f"{obj}.{f}": np.array([math.nan if v is None else v for v in col], dtype=float)
        for (obj, f), col in columns.items()
        if f != "position"
    }
    values["wheel.position"] = np.array(
        [-1.0 if p == "leading_outer" else 1.0 for p in columns[("wheel", "position")]]
    )
    return squeal_case(values, np.array(rails, dtype=float).reshape(n, 6))


def merged_case(case: Case) -> dict[str, Any]:
    """The case with its preset applied, as a plain nested dict (for the CLI and jobs)."""
    base = preset(case.preset).model_dump(exclude_none=True) if case.preset else {}
    given = case.model_dump(exclude_none=True, exclude={"preset"})
    rail_given = given.get("rail", {})
    if any(k in rail_given for k in RAIL_FIELDS) or (
        "mass" in base.get("rail", {}) and ("vertical" in rail_given or "lateral" in rail_given)
    ):
        base.pop("rail", None)  # the other rail form replaces the preset's wholesale
    for key, value in given.items():
        if isinstance(value, dict):
            node = base.setdefault(key, {})
            for k, v in value.items():
                if isinstance(v, dict):
                    node.setdefault(k, {}).update(v)
                else:
                    node[k] = v
        else:
            base[key] = value
    base.pop("preset", None)
    return base


__all__ = [
    "CASE_ADAPTER",
    "LEAVES",
    "RAIL_FIELDS",
    "check_count",
    "preset",
    "preset_cases",
    "squeal_case",
]
