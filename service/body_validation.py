"""Request bodies checked against the pydantic models in bounded time and memory.

Three decoders look at a JSON body, cheapest first:

1. msgspec into the models' structs (:func:`service.struct_models.struct_for`): a valid body
   is decoded here and nothing else runs.
2. msgspec into the models' shapes (:func:`service.struct_models.shape_for`): an item larger
   than :data:`SMALL_ITEM` with an unknown key, an array where an object belongs or an object
   where a number belongs is refused at its first offence, in constant memory, however many
   keys follow. This is the bound on keys per object: an object of the right shape holds the
   schema's keys only, and a small item few keys in all.
3. The pydantic models, whose messages are the service's contract, for an item of the right
   shape or a small one, item by item (a batch's cases, a CSV's rows) until
   :data:`service.problems.MAX_REPORTED_ERRORS` errors are found. Their work is then bounded by
   the reported errors, the schema's leaves and :data:`SMALL_ITEM`, never by what a caller
   chose to send.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

import msgspec
from pydantic import BaseModel, TypeAdapter, ValidationError

from service.problems import MAX_REPORTED_ERRORS, ProblemError, from_validation_errors
from service.struct_models import shape_for, struct_for

Loc = tuple[str | int, ...]

#: An item (a case) of at most this many bytes [B] goes to the models whatever its shape, so
#: that every case a person or a program writes gets the models' full error list; a larger
#: one of the wrong shape is refused at its first offence. 16 KiB hold at most a few thousand
#: keys, a few milliseconds of the models' time; a case written out in full is under 1 KiB.
SMALL_ITEM = 16 * 1024

_UNKNOWN = re.compile(r"Object contains unknown field `(?P<name>.*)`")
_MISSING = re.compile(r"Object missing required field `(?P<name>.*)`")
_EXPECTED = re.compile(r"Expected `(?P<want>[^`]*)`, got `(?P<got>[^`]*)`")
_STEP = re.compile(r"\.([^.\[]+)|\[(\d+)\]")


def _location(path: str) -> Loc:
    """``$.cases[3].wheel`` as ``("cases", 3, "wheel")``."""
    return tuple(name if name else int(index) for name, index in _STEP.findall(path))


def _shape_error(exc: msgspec.ValidationError, prefix: Loc) -> dict[str, Any]:
    """msgspec's refusal as a pydantic-style error (``loc``, ``msg``, ``type``)."""
    message, _, path = str(exc).partition(" - at `")
    loc = (*prefix, *_location(path.rstrip("`")))
    if unknown := _UNKNOWN.fullmatch(message):
        return {
            "loc": (*loc, unknown["name"]),
            "msg": "Extra inputs are not permitted",
            "type": "extra_forbidden",
        }
    if missing := _MISSING.fullmatch(message):
        return {"loc": (*loc, missing["name"]), "msg": "Field required", "type": "missing"}
    if expected := _EXPECTED.fullmatch(message):
        want = expected["want"].replace(" | null", "")
        if want == "object":
            text = f"Input should be an object, not {expected['got']}"
        elif want == "array":
            text = f"Input should be an array, not {expected['got']}"
        else:
            text = f"Input should be a number or a string, not {expected['got']}"
        return {"loc": loc, "msg": text, "type": "shape"}
    return {"loc": loc, "msg": message, "type": "shape"}


def malformed(exc: Exception) -> ProblemError:
    """400 for a body that is not JSON (or nests deeper than a decoder follows)."""
    if isinstance(exc, RecursionError):
        return ProblemError(400, "The body is not valid JSON: it nests too deeply.")
    return ProblemError(400, f"The body is not valid JSON: {exc}")


def _prefixed(errors: Sequence[Any], prefix: Loc) -> list[dict[str, Any]]:
    return [{**e, "loc": (*prefix, *e.get("loc", ()))} for e in errors]


class BodyValidator:
    """The three decoders of one model (see the module's description)."""

    def __init__(self, model: type[BaseModel]) -> None:
        self.struct: Any = struct_for(model)
        self._fast = msgspec.json.Decoder(self.struct)
        self._shape = msgspec.json.Decoder(shape_for(model))
        self._adapter: TypeAdapter[Any] = TypeAdapter(model)

    def fast(self, body: bytes | msgspec.Raw) -> Any:
        """The struct of a valid body; msgspec's exception otherwise."""
        return self._fast.decode(body)

    def json_item(self, raw: bytes | msgspec.Raw, prefix: Loc) -> tuple[Any, list[Any]]:
        """One JSON object: ``(value, [])`` where valid, ``(None, errors)`` otherwise."""
        try:
            return self._fast.decode(raw), []
        except msgspec.ValidationError:
            pass
        try:
            self._shape.decode(raw)
        except msgspec.ValidationError as exc:
            if len(raw) > SMALL_ITEM:
                return None, [_shape_error(exc, prefix)]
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


def validated(
    validator: BodyValidator, items: Sequence[Any], prefix: str, *, python: bool = False
) -> list[Any]:
    """Each item validated (``prefix`` and its index name an item in errors), or one problem
    of at most :data:`MAX_REPORTED_ERRORS` errors, the first items' first."""
    values: list[Any] = []
    errors: list[Any] = []
    check = validator.python_item if python else validator.json_item
    for i, item in enumerate(items):
        value, found = check(item, (prefix, i) if prefix else ())
        values.append(value)
        errors.extend(found)
        if len(errors) >= MAX_REPORTED_ERRORS:
            break
    if errors:
        raise from_validation_errors(errors)
    return values


_SYNTAX = msgspec.json.Decoder(msgspec.Raw)
_OFFSET = re.compile(r"invalid character \(byte (\d+)\)")
#: Literals that are not JSON but that pydantic reads (as non-finite numbers).
_NON_FINITE = (b"NaN", b"Infinity")


def readable(body: bytes) -> bytes:
    """The body if it is JSON, read to its end and nothing kept; 400 otherwise.

    ``NaN`` and ``Infinity`` are not JSON, but pydantic reads them, and a caller sending one
    learns more from the field it sits in than from a byte offset: each is replaced by
    ``1e999``, a JSON number too large for a float, which the models then refuse by field as
    not finite. At most :data:`MAX_REPORTED_ERRORS` are replaced; more is a 400.
    """
    for _ in range(MAX_REPORTED_ERRORS + 1):
        try:
            _SYNTAX.decode(body)
            return body
        except RecursionError as exc:
            raise malformed(exc) from None
        except msgspec.DecodeError as exc:
            offset = _OFFSET.search(str(exc))
            at = int(offset[1]) if offset else -1
            token = next((t for t in _NON_FINITE if offset and body.startswith(t, at)), None)
            if token is None:
                raise malformed(exc) from None
            body = body[:at] + b"1e999" + body[at + len(token) :]
    raise ProblemError(400, "The body is not valid JSON: too many NaN or Infinity literals.")


def validated_json(validator: BodyValidator, body: bytes) -> Any:
    """One JSON object body validated against the validator's model: its struct, or (for a
    body only the models accept) its model."""
    try:
        return validator.fast(body)
    except (msgspec.DecodeError, RecursionError):  # msgspec.ValidationError included
        pass
    return validated(validator, [readable(body)], "")[0]


def _list_of_raw(key: str) -> msgspec.json.Decoder[Any]:
    shape = msgspec.defstruct(
        f"Raw_{key}", [(key, list[msgspec.Raw])], forbid_unknown_fields=True, gc=False
    )
    return msgspec.json.Decoder(shape)


_RAW_CASES = _list_of_raw("cases")


def raw_cases(body: bytes) -> list[msgspec.Raw]:
    """The undecoded cases of a ``{"cases": [...]}`` body: its shape checked, its items
    merely delimited (each a slice of the body)."""
    try:
        return list(_RAW_CASES.decode(readable(body)).cases)
    except msgspec.ValidationError as exc:
        raise from_validation_errors([_shape_error(exc, ())]) from None
    except (msgspec.DecodeError, RecursionError) as exc:
        raise malformed(exc) from None
