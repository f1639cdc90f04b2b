"""The fast path from a JSON body to the domain's batch arrays.

Validating 10,000 cases through the pydantic models costs about half a second on the
reference machine, many times the prediction itself. Here the body is decoded by msgspec into
structs generated from the very same pydantic models (same fields, same bounds, unknown fields
forbidden), then read column by column. The fast path only ever *accepts*: whenever anything
is off (a decoding or bound error, a missing field, an unknown preset, both rail forms) it
raises :class:`IrregularInputError` and the caller runs the pydantic path, whose verdict and error
messages are the service's contract. A test checks that the two paths agree.
"""

from __future__ import annotations

import types
from functools import cache
from operator import attrgetter
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
import msgspec
import numpy as np
from pydantic import BaseModel

from domain.prediction import SquealCase
from service.columns import (
    LEAVES,
    RAIL_FIELDS,
    FloatArray,
    check_count,
    preset_cases,
    squeal_case,
)
from service.schemas import BatchRequest, Case, RailMode


class IrregularInputError(Exception):
    """The fast path declines; the schema path decides."""


def _meta(metadata: list[Any]) -> msgspec.Meta:
    bounds: dict[str, float] = {}
    for m in metadata:
        for kind in ("gt", "ge", "lt", "le"):
            if isinstance(m, getattr(annotated_types, kind.capitalize())):
                bounds[kind] = getattr(m, kind)
    meta: Any = msgspec.Meta  # its overloads cannot type a computed set of bounds
    return meta(**bounds)  # type: ignore[no-any-return]


def struct_for(model: type[BaseModel]) -> Any:
    """The msgspec struct generated from a pydantic model (responses use them too)."""
    return _struct(model, _BUILT)


def _translate(annotation: Any, metadata: list[Any], built: dict[type, Any]) -> Any:
    origin = get_origin(annotation)
    if origin in (Union, types.UnionType):
        members = [a for a in get_args(annotation) if a is not type(None)]
        assert len(members) == 1, annotation
        return _translate(members[0], metadata, built) | None
    if origin is list:
        return list[_translate(get_args(annotation)[0], [], built)]  # type: ignore[misc]
    if origin is Literal:
        return annotation
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return _struct(annotation, built)
    if annotation is float:
        return Annotated[float, _meta(metadata)]
    if annotation in (str, bool, int):
        return annotation
    raise TypeError(f"no msgspec translation for {annotation!r}")


def _struct(model: type[BaseModel], built: dict[type, Any]) -> Any:
    """A msgspec struct type with the model's fields and bounds, unknown fields forbidden.

    gc=False: the structs hold numbers, strings and other structs only, so they cannot form
    reference cycles, and ten thousand of them then cost the cyclic collector nothing.
    """
    if model not in built:
        fields: list[tuple[Any, ...]] = []
        for name, info in model.model_fields.items():
            kind = _translate(info.annotation, info.metadata, built)
            if info.is_required():
                fields.append((name, kind))
            else:
                fields.append((name, kind, info.default))
        built[model] = msgspec.defstruct(
            f"Fast{model.__name__}",
            fields,
            forbid_unknown_fields=True,
            kw_only=True,
            gc=False,
        )
    return built[model]


_BUILT: dict[type, Any] = {}
CaseStruct = _struct(Case, _BUILT)
BatchStruct = _struct(BatchRequest, _BUILT)
_CASE_DECODER = msgspec.json.Decoder(CaseStruct)
_CASE_LIST: Any = list[CaseStruct]  # type: ignore[valid-type]
_BATCH_DECODER = msgspec.json.Decoder(BatchStruct)
_SECTIONS = ("wheel", "contact", "creep", "operation", "acoustics")

_EMPTY = {
    name: _BUILT[get_args(Case.model_fields[name].annotation)[0]]() for name in (*_SECTIONS, "rail")
}
_RAIL_MODE_EMPTY = _BUILT[RailMode]()


@cache
def _required() -> dict[str, tuple[str, ...]]:
    return {obj: tuple(f for o, f, req in LEAVES if o == obj and req) for obj in _SECTIONS}


def _rail_tuple(rail: Any, base: Any) -> tuple[Any, ...]:
    """(vertical m, c, k, lateral m, c, k) of one case after the preset merge."""
    if rail is None:
        rail = base if base is not None else _EMPTY["rail"]
        base = None
    flat = (rail.mass, rail.damping, rail.stiffness)
    if flat != (None, None, None):
        if rail.vertical is not None or rail.lateral is not None:
            raise IrregularInputError
        return flat + flat
    if base is not None and base.mass is not None:
        base = None  # a flat preset rail is replaced wholesale by the directional form
    out: list[Any] = []
    for direction in ("vertical", "lateral"):
        given = getattr(rail, direction) or _RAIL_MODE_EMPTY
        fallback = (getattr(base, direction) if base is not None else None) or _RAIL_MODE_EMPTY
        for f in RAIL_FIELDS:
            v = getattr(given, f)
            out.append(getattr(fallback, f) if v is None else v)
    return tuple(out)


@cache
def _preset_structs() -> dict[str, Any]:
    return {
        n: msgspec.convert(preset_cases()[n].model_dump(exclude_none=True), CaseStruct)
        for n in preset_cases()
    }


def resolve_case(body: bytes) -> SquealCase:
    try:
        case = _CASE_DECODER.decode(body)
    except (msgspec.DecodeError, msgspec.ValidationError):
        raise IrregularInputError from None
    return _resolve([case])


def resolve_batch(body: bytes, limit: int) -> SquealCase:
    try:
        cases = _BATCH_DECODER.decode(body).cases
    except (msgspec.DecodeError, msgspec.ValidationError):
        raise IrregularInputError from None
    check_count(len(cases), limit)
    return _resolve(cases)


def resolve_objects(items: list[Any], limit: int) -> SquealCase:
    """Parsed case objects (such as CSV rows) to the batch arrays."""
    check_count(len(items), limit)
    try:
        structs = msgspec.convert(items, _CASE_LIST)
    except msgspec.ValidationError:
        raise IrregularInputError from None
    return _resolve(structs)


def _resolve(items: list[Any]) -> SquealCase:
    known = _preset_structs()
    names = [c.preset for c in items]
    distinct = set(names)
    if not distinct <= {None, *known}:
        raise IrregularInputError
    empty_case = CaseStruct()
    if len(distinct) == 1:
        name = next(iter(distinct))
        bases: list[Any] | None = None
        single = known[name] if name is not None else empty_case
    else:
        bases = [known[n] if n is not None else empty_case for n in names]
    columns: dict[str, FloatArray] = {}
    required = _required()
    for obj in _SECTIONS:
        empty = _EMPTY[obj]
        given = [getattr(c, obj) or empty for c in items]
        if bases is None:
            base_obj = getattr(single, obj) or empty
        else:
            base_objs = [getattr(b, obj) or empty for b in bases]
        for f in type(empty).__struct_fields__:
            col = list(map(attrgetter(f), given))
            if bases is None:
                default = getattr(base_obj, f)
                if default is not None and None in col:
                    col = [default if v is None else v for v in col]
            elif None in col:
                fallback = map(attrgetter(f), base_objs)
                col = [b if v is None else v for v, b in zip(col, fallback, strict=True)]
            if f in required[obj] and None in col:
                raise IrregularInputError
            if f == "position":
                columns[f"{obj}.{f}"] = np.where(
                    np.array(col, dtype=object) == "leading_outer", -1.0, 1.0
                )
            else:
                columns[f"{obj}.{f}"] = np.array(col, dtype=float)
    rails = [c.rail for c in items]
    if bases is None:
        base_rail = single.rail
        base_tuple = _rail_tuple(None, base_rail)
        rail_rows = [base_tuple if r is None else _rail_tuple(r, base_rail) for r in rails]
    else:
        rail_rows = [_rail_tuple(r, b.rail) for r, b in zip(rails, bases, strict=True)]
    if any(None in row for row in rail_rows):
        raise IrregularInputError
    rail = np.array(rail_rows, dtype=float).reshape(len(items), 6)
    return squeal_case(columns, rail)


__all__ = ["IrregularInputError", "resolve_batch", "resolve_case", "resolve_objects"]
