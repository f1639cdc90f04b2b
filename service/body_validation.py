"""Request bodies checked against the pydantic models in bounded time and memory.

A valid body is decoded by msgspec into the models' structs
(:func:`service.struct_models.struct_for`) and nothing else runs. A body msgspec refuses goes
to the pydantic models, whose messages are the service's contract, after checks that bound
what a caller can make them do:

1. **Members.** Every member of a JSON object and every element of an array after the first
   is preceded by a comma, so the commas of a body bound its keys and items. They are
   counted in C at memory speed before anything is decoded: a body with more than a case's
   fields allow (:func:`check_members`) repeats or invents keys, or holds more items than
   the batch limit, and is refused at once. This is the bound on keys per object.
2. **Syntax.** The body is read to its end by msgspec, nothing kept (:func:`readable`): a
   syntax error, or nesting deeper than the decoders follow, is a 400.
3. **Items.** A batch's cases are delimited (slices of the body), counted (413) and handed to
   the models one by one until :data:`service.problems.MAX_REPORTED_ERRORS` errors are found.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from functools import cache
from typing import Any, get_args, get_origin

import msgspec
from pydantic import BaseModel, TypeAdapter, ValidationError

from service.problems import MAX_REPORTED_ERRORS, ProblemError, from_validation_errors
from service.struct_models import lengths, struct_for

Loc = tuple[str | int, ...]


@cache  # a model's fields are fixed: counted once
def _fields(model: type[BaseModel]) -> int:
    """Fields of a model, those of the models it nests included (a list of models counts
    as its one field: see :func:`_lists`)."""
    count = 0
    for info in model.model_fields.values():
        count += 1
        for sub in (info.annotation, *get_args(info.annotation)):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                count += _fields(sub)
    return count


@cache
def _lists(model: type[BaseModel]) -> dict[str, int]:
    """Field name → most fields of a bounded list of models the model (or a model it nests)
    holds under that name (``modes``: 32 wheel modes written out in full)."""
    found: dict[str, int] = {}
    for name, info in model.model_fields.items():
        for sub in (info.annotation, *get_args(info.annotation)):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                for key, most in _lists(sub).items():
                    found[key] = max(found.get(key, 0), most)
            elif get_origin(sub) is list:
                item = get_args(sub)[0]
                longest = lengths(info.metadata).get("max_length")
                if isinstance(item, type) and issubclass(item, BaseModel) and longest:
                    found[name] = max(found.get(name, 0), longest * (_fields(item) + 1))
    return found


def members_per_item(model: type[BaseModel]) -> int:
    """Most commas one object of ``model`` may hold without its lists of models: twice its
    fields, room for a case written out in full with every field and none repeated."""
    return 2 * _fields(model)


def check_members(body: bytes, model: type[BaseModel], items: int = 1) -> None:
    """Refuse a body with more commas than ``items`` objects of ``model`` can hold: 422 for
    one object, 413 for a batch (it holds more than ``items`` cases).

    A list of models (a wheel's modes) adds the commas of its longest, written out in full,
    once for each time its key occurs in the body, at most once per item: a body without
    wheel modes is held to the bound of cases without them.
    """
    per_item = members_per_item(model)
    most = items * (per_item + 1)
    for key, fields in _lists(model).items():
        occurs = min(body.count(b'"%s"' % key.encode()), items)
        most += occurs * 2 * fields
    commas = body.count(b",")
    if commas <= most:
        return
    if items == 1:
        raise ProblemError(
            422,
            f"(body): {commas:,} members; a case has at most {per_item // 2} fields (a key "
            "repeated or invented?)",
            [{"field": "(body)", "message": "too many members", "type": "too_many_members"}],
        )
    raise ProblemError(
        413, f"cases: the body holds more items than the limit of {items} cases allows."
    )


_SYNTAX = msgspec.json.Decoder(msgspec.Raw)
_OFFSET = re.compile(r"\(byte (\d+)\)")
#: Literals that are not JSON but that pydantic reads (as non-finite numbers), with the
#: characters that may precede them.
_NON_FINITE = ((b"NaN", b""), (b"Infinity", b"-"))
_NUMBER_END = frozenset(b" \t\r\n,]}")
#: Most NaN and Infinity literals named by field; more is a 400.
MAX_NON_FINITE_LITERALS = 10


def malformed(exc: Exception) -> ProblemError:
    """400 for a body that is not JSON (or nests deeper than a decoder follows)."""
    if isinstance(exc, RecursionError):
        return ProblemError(400, "The body is not valid JSON: it nests too deeply.")
    return ProblemError(400, f"The body is not valid JSON: {exc}")


def readable(body: bytes) -> bytes:
    """The body if it is JSON, read to its end and nothing kept; 400 otherwise.

    ``NaN`` and ``Infinity`` are not JSON, but pydantic reads them, and a caller sending one
    learns more from the field it sits in than from a byte offset: each (at most
    :data:`MAX_NON_FINITE_LITERALS`) is replaced by ``1e999``, a JSON number too large for a
    float, which the models then refuse by field as not finite. Byte offsets in a 400 are
    those of the body as sent.
    """
    shifts: list[tuple[int, int]] = []  # (offset in the rewritten body, length change)
    for _ in range(MAX_NON_FINITE_LITERALS + 1):
        try:
            _SYNTAX.decode(body)
            return body
        except RecursionError as exc:
            raise malformed(exc) from None
        except msgspec.DecodeError as exc:
            found = _OFFSET.search(str(exc))
            at = int(found[1]) if found else -1
            token = next(
                (
                    t
                    for t, before in _NON_FINITE
                    if at >= 0
                    and body.startswith(t, at)
                    and (at == 0 or body[at - 1 : at] != b"-" or before == b"-")
                    and (at + len(t) == len(body) or body[at + len(t)] in _NUMBER_END)
                ),
                None,
            )
            if token is None:
                raise ProblemError(
                    400, f"The body is not valid JSON: {_sent(exc, shifts)}"
                ) from None
            body = body[:at] + b"1e999" + body[at + len(token) :]
            shifts.append((at, len(b"1e999") - len(token)))
    raise ProblemError(
        400,
        f"The body is not valid JSON: more than {MAX_NON_FINITE_LITERALS} NaN or Infinity "
        "literals (JSON has neither; every number is finite).",
    )


def _sent(exc: Exception, shifts: list[tuple[int, int]]) -> str:
    """msgspec's message with its byte offset in the body as sent."""

    def original(match: re.Match[str]) -> str:
        offset = int(match[1])
        for at, change in reversed(shifts):
            if offset > at:
                offset -= change
        return f"(byte {offset})"

    return _OFFSET.sub(original, str(exc))


def _prefixed(errors: Sequence[Any], prefix: Loc) -> list[dict[str, Any]]:
    return [{**e, "loc": (*prefix, *e.get("loc", ()))} for e in errors]


class BodyValidator:
    """msgspec's struct decoder and the pydantic model of one model."""

    def __init__(self, model: type[BaseModel]) -> None:
        self.model = model
        self.struct: Any = struct_for(model)
        self._fast = msgspec.json.Decoder(self.struct)
        self._adapter: TypeAdapter[Any] = TypeAdapter(model)

    def fast(self, body: bytes | msgspec.Raw) -> Any:
        """The struct of a valid body; msgspec's exception otherwise."""
        return self._fast.decode(body)

    def json_item(self, raw: bytes | msgspec.Raw, prefix: Loc) -> tuple[Any, list[Any]]:
        """One JSON object: ``(value, [])`` where valid, ``(None, errors)`` otherwise."""
        try:
            return self._fast.decode(raw), []
        except msgspec.ValidationError:
            return self._checked(self._adapter.validate_json, bytes(raw), prefix)

    def python_item(self, item: Any, prefix: Loc) -> tuple[Any, list[Any]]:
        """One object already decoded (a CSV row: flat, bounded, scalars only)."""
        try:
            return msgspec.convert(item, self.struct), []
        except msgspec.ValidationError:
            return self._checked(self._adapter.validate_python, item, prefix)

    @staticmethod
    def _checked(validate: Callable[[Any], Any], body: Any, prefix: Loc) -> tuple[Any, list[Any]]:
        try:
            return validate(body), []
        except ValidationError as exc:
            return None, _prefixed(exc.errors(), prefix)


def validate_items(
    validator: BodyValidator, items: Sequence[Any], prefix: str, *, python: bool = False
) -> tuple[list[Any], list[Any]]:
    """Each item validated (``prefix`` and its index name an item in errors) until
    :data:`MAX_REPORTED_ERRORS` errors are found: the values and the errors."""
    values: list[Any] = []
    errors: list[Any] = []
    check = validator.python_item if python else validator.json_item
    for i, item in enumerate(items):
        value, found = check(item, (prefix, i) if prefix else ())
        values.append(value)
        errors.extend(found)
        if len(errors) >= MAX_REPORTED_ERRORS:
            break
    return values, errors


def validated(
    validator: BodyValidator, items: Sequence[Any], prefix: str, *, python: bool = False
) -> list[Any]:
    """:func:`validate_items`, or one problem of its errors."""
    values, errors = validate_items(validator, items, prefix, python=python)
    if errors:
        raise from_validation_errors(errors)
    return values


def model_errors(validator: BodyValidator, body: bytes) -> list[Any]:
    """The models' errors of a JSON body (none if they accept it)."""
    return validator.json_item(body, ())[1]


def validated_json(validator: BodyValidator, body: bytes) -> Any:
    """One JSON object body validated against the validator's model: its struct, or (for a
    body only the models accept) its model."""
    check_members(body, validator.model)
    try:
        return validator.fast(body)
    except (msgspec.DecodeError, RecursionError):  # msgspec.ValidationError included
        pass
    return validated(validator, [readable(body)], "")[0]


_TOP = msgspec.json.Decoder(dict[str, msgspec.Raw])
_LIST = msgspec.json.Decoder(list[msgspec.Raw])


def batch_items(
    body: bytes, key: str = "cases"
) -> tuple[list[msgspec.Raw] | msgspec.Raw | None, list[dict[str, Any]]]:
    """The undecoded items of a ``{key: [...]}`` body (each a slice of it) and the errors of
    its other members, pydantic-style; the raw ``key`` member in place of the list where it
    is not an array (the models then say what it is), None where it is absent."""
    try:
        top = _TOP.decode(readable(body))
    except msgspec.ValidationError:
        return None, [{"loc": (), "msg": "Input should be an object", "type": "model_type"}]
    except RecursionError as exc:
        raise malformed(exc) from None
    errors = [
        {"loc": (name,), "msg": "Extra inputs are not permitted", "type": "extra_forbidden"}
        for name in top
        if name != key
    ]
    raw = top.get(key)
    if raw is None:
        errors.insert(0, {"loc": (key,), "msg": "Field required", "type": "missing"})
        return None, errors
    try:
        return list(_LIST.decode(raw)), errors
    except msgspec.ValidationError:
        return raw, errors
