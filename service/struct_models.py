"""msgspec structs generated from the pydantic models: the same fields, bounds, defaults and
"after" model validators.

pydantic validates 10,000 cases in about half a second, many times the prediction itself;
msgspec decodes into these structs (and encodes them) at a small fraction of that. The
request path decodes with them (:mod:`service.case_input`), the response path encodes with
them (:mod:`service.responses`); the pydantic models stay the single definition of both.
"""

from __future__ import annotations

import sys
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
import msgspec
from pydantic import BaseModel


def bounds(metadata: list[Any]) -> dict[str, float]:
    """The bounds (``gt``, ``ge``, ``lt``, ``le``) a field's metadata declares."""
    found: dict[str, float] = {}
    for m in metadata:
        for kind in ("gt", "ge", "lt", "le"):
            if isinstance(m, getattr(annotated_types, kind.capitalize())):
                found[kind] = getattr(m, kind)
    return found


def lengths(metadata: list[Any]) -> dict[str, int]:
    """The ``min_length`` and ``max_length`` a list's or a text's metadata declares."""
    return {
        k: getattr(m, k)
        for m in metadata
        for k in ("min_length", "max_length")
        if getattr(m, k, None) is not None
    }


def after_validators(model: type[BaseModel]) -> list[Any]:
    """A model's "after" model validators (functions of the object, reading attributes)."""
    return [
        d.func
        for d in model.__pydantic_decorators__.model_validators.values()
        if d.info.mode == "after"
    ]


def _meta(metadata: list[Any]) -> msgspec.Meta:
    bounds_of = bounds(metadata)
    for m in metadata:
        if getattr(m, "allow_inf_nan", None) is False:
            # Finite, as pydantic's allow_inf_nan=False: ±inf and NaN fail these bounds.
            bounds_of.setdefault("ge", -sys.float_info.max)
            bounds_of.setdefault("le", sys.float_info.max)
    if "gt" in bounds_of:
        bounds_of.pop("ge", None)
    if "lt" in bounds_of:
        bounds_of.pop("le", None)
    meta: Any = msgspec.Meta  # its overloads cannot type a computed set of bounds
    return meta(**bounds_of)  # type: ignore[no-any-return]


def _post_init(model: type[BaseModel]) -> dict[str, Any]:
    """``__post_init__`` running the model's "after" validators on the struct (they read
    attributes only); a ValueError they raise becomes msgspec's ValidationError."""
    checks = after_validators(model)
    if not checks:
        return {}

    def post_init(self: Any) -> None:
        for check in checks:
            check(self)

    return {"__post_init__": post_init}


def _translate(annotation: Any, metadata: list[Any]) -> Any:
    origin = get_origin(annotation)
    if origin in (Union, types.UnionType):
        members = [a for a in get_args(annotation) if a is not type(None)]
        assert len(members) == 1, annotation
        return _translate(members[0], metadata) | None
    if origin is list:
        item: Any = list[_translate(get_args(annotation)[0], [])]  # type: ignore[misc]
        given: Any = lengths(metadata)  # msgspec.Meta's overloads cannot type a computed set
        return Annotated[item, msgspec.Meta(**given)] if given else item
    if origin is dict:
        return dict[str, Any]
    if origin is Literal:
        return annotation
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return struct_for(annotation)
    if annotation is float:
        return Annotated[float, _meta(metadata)]
    if annotation is str:
        longest = lengths(metadata).get("max_length")
        return Annotated[str, msgspec.Meta(max_length=longest)] if longest is not None else str
    if isinstance(annotation, type) and issubclass(annotation, (bool, int)):
        return annotation
    raise TypeError(f"no msgspec translation for {annotation!r}")


_BUILT: dict[tuple[type, bool], Any] = {}


def struct_for(model: type[BaseModel], omit_defaults: bool = False) -> Any:
    """The msgspec struct type of a pydantic model, unknown fields forbidden;
    ``omit_defaults`` leaves a field at its default out of the encoded JSON.

    gc=False: the structs hold numbers, strings, other structs and lists of them (a wheel's
    modes), built by the decoder, so they form no reference cycles, and ten thousand of them
    then cost the cyclic collector nothing.
    """
    key = (model, omit_defaults)
    if key not in _BUILT:
        fields: list[tuple[Any, ...]] = []
        for name, info in model.model_fields.items():
            kind = _translate(info.annotation, info.metadata)
            if info.is_required():
                fields.append((name, kind))
            else:
                fields.append((name, kind, info.default))
        _BUILT[key] = msgspec.defstruct(
            f"Fast{model.__name__}",
            fields,
            namespace=_post_init(model),
            forbid_unknown_fields=True,
            kw_only=True,
            gc=False,
            omit_defaults=omit_defaults,
        )
    return _BUILT[key]
