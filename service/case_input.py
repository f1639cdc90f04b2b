"""Every way a case reaches the domain, and the one way it gets there.

A request body (JSON for one case or a batch, CSV rows), the CLI's case and a stored job
request all become a :class:`domain.batch.CaseBatch` through the same three steps:

1. **columns**: the case objects, pydantic models or the msgspec structs generated from them
   (same attribute names), are read leaf by leaf into columns, ``None`` where absent;
2. **merge**: :func:`merge_presets` fills each column from the case's preset, once per
   distinct preset, applies the rail-form rule and names every missing field;
3. **build**: :func:`build_batch` turns the merged columns into the domain's arrays.

JSON (and CSV rows) are decoded by msgspec first, into structs that carry the pydantic models'
fields, bounds and validators (:mod:`service.struct_models`); whenever that decoder refuses a
body, its shape and then the pydantic models decide, in bounded time
(:mod:`service.body_validation`), and the models' error messages are the service's contract.
Past decoding the two paths share every step.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cache, cached_property
from operator import attrgetter, itemgetter
from typing import Any, get_args

import msgspec
import numpy as np
from pydantic import BaseModel, TypeAdapter, ValidationError

from domain.batch import CASE_LAYOUT, DEFAULTED_FIELDS, CaseBatch, sliding_direction
from domain.curving import kinematic_angle_of_attack
from domain.parameters import PRESETS
from domain.wheel_modes import mode_starts
from service.body_validation import (
    BodyValidator,
)
from service.problems import MAX_REPORTED_ERRORS, ProblemError, from_validation_errors
from service.schemas import MAX_WHEEL_MODES, SINGLE_MODE_FIELDS, BatchRequest, Case, WheelMode
from service.struct_models import struct_for

# ------------------------------------------------------------------ the leaf table


def _model_of(annotation: Any) -> type[BaseModel] | None:
    for a in (annotation, *get_args(annotation)):
        if isinstance(a, type) and issubclass(a, BaseModel):
            return a
    return None


#: A wheel's several modes (a list of :class:`service.schemas.WheelMode`), which rows of
#: their own carry to the domain.
MODES = "wheel.modes"


def _leaf_paths(model: type[BaseModel], prefix: str = "") -> list[str]:
    paths: list[str] = []
    for name, info in model.model_fields.items():
        if name in ("id", "preset") or f"{prefix}{name}" == MODES:
            continue
        sub = _model_of(info.annotation)
        path = f"{prefix}{name}"
        paths += _leaf_paths(sub, f"{path}.") if sub is not None else [path]
    return paths


#: Every leaf of a case body, derived from :class:`service.schemas.Case`.
LEAVES: tuple[str, ...] = tuple(_leaf_paths(Case))
#: The rail in the contact direction (it stands for both the vertical and the lateral form).
RAIL_FLAT = tuple(p for p in LEAVES if p.startswith("rail.") and p.count(".") == 1)
#: The leaves the domain takes (:data:`domain.batch.CASE_LAYOUT`), in the schema's order.
#: The curve geometry that may stand instead of the angle of attack (domain.curving).
CURVING = ("operation.curve_radius", "operation.wheelbase")
ANGLE_OF_ATTACK = "operation.angle_of_attack"
DOMAIN_LEAVES = tuple(p for p in LEAVES if p not in RAIL_FLAT and p not in CURVING)
RAIL_DIRECTIONAL = tuple(p for p in DOMAIN_LEAVES if p.startswith("rail."))
#: The contact-direction leaf each vertical or lateral rail leaf takes its value from.
FLAT_OF = {p: f"rail.{p.rsplit('.', 1)[1]}" for p in RAIL_DIRECTIONAL}
_FIRST_OF_FLAT = {f: next(p for p in RAIL_DIRECTIONAL if FLAT_OF[p] == f) for f in RAIL_FLAT}
#: The field of :class:`domain.batch.CaseBatch` of each domain leaf.
FIELD_OF = {path: name for name, path in CASE_LAYOUT.items()}
_FIELD_OF = FIELD_OF
#: Leaves without which a case cannot be computed (the domain's defaulted fields aside).
REQUIRED = frozenset(p for p in DOMAIN_LEAVES if _FIELD_OF[p] not in DEFAULTED_FIELDS)
#: Leaves holding a label rather than a number.
LABEL_LEAVES = frozenset({"wheel.position"})
#: CSV columns read as text: the case's id, its preset and its labels.
TEXT_COLUMNS = frozenset({"id", "preset", *LABEL_LEAVES})
#: The numbers a case's variations may set (a risk analysis's uncertain fields, a sweep's
#: axes): every number of the domain's case, and the curve geometry where the case gives it.
VARIABLE_LEAVES = tuple(p for p in DOMAIN_LEAVES if p not in LABEL_LEAVES) + CURVING

if set(DOMAIN_LEAVES) != set(CASE_LAYOUT.values()) or set(FLAT_OF.values()) != set(RAIL_FLAT):
    raise ImportError("service.schemas.Case and domain.batch.CASE_LAYOUT describe different cases")

#: The leaves of one wheel mode, relative to the mode (``mass``, ``rail.vertical.mass``).
MODE_LEAVES: tuple[str, ...] = tuple(_leaf_paths(WheelMode))
#: The wheel leaves that each of a wheel's modes gives (its single mode's, which they replace).
_MODE_OWN = tuple(f"wheel.{k}" for k in SINGLE_MODE_FIELDS)
#: The rail leaves a mode's own rail gives, in both forms.
_RAIL_LEAVES = RAIL_FLAT + RAIL_DIRECTIONAL
if set(_MODE_OWN) - set(DOMAIN_LEAVES) or {
    f"rail.{p.partition('.')[2]}" for p in MODE_LEAVES if p.startswith("rail.")
} != set(_RAIL_LEAVES):
    raise ImportError("service.schemas.WheelMode and the case's leaves disagree")


def _attribute(objects: list[Any] | None, name: str, n: int) -> list[Any] | None:
    """Attribute ``name`` of each object (None where the object is absent); None for a
    column of nothing but absences (a section no case gives)."""
    if objects is None:
        return None
    if None in objects:
        column = [None if o is None else getattr(o, name) for o in objects]
    else:
        column = list(map(attrgetter(name), objects))
    # A column whose first value is given is not all absent: no need to count.
    return None if column[0] is None and column.count(None) == n else column


def read_columns(items: Sequence[Any]) -> dict[str, Any]:
    """Column per leaf of case objects (models or structs; ``None`` where absent)."""
    n = len(items)
    objects: dict[str, list[Any] | None] = {"": list(items)}
    columns: dict[str, list[Any]] = {}
    for prefix, parent, head, names in _OBJECTS:
        found = objects[prefix] = _attribute(objects[parent], head, n)
        paths = [f"{prefix}.{name}" for name in names]
        if found is None:
            columns.update((p, [None] * n) for p in paths)
        elif None in found:
            for p, name in zip(paths, names, strict=True):
                columns[p] = [None if o is None else getattr(o, name) for o in found]
        else:
            for p, name in zip(paths, names, strict=True):
                columns[p] = list(map(attrgetter(name), found))
    out: dict[str, Any] = {p: columns[p] for p in LEAVES}
    wheels = objects["wheel"]
    modes = _attribute(wheels, "modes", n) if wheels is not None else None
    out[MODES] = None if modes is None else _mode_columns(modes)
    return out


@dataclass(frozen=True)
class ModeColumns:
    """The wheel modes of cases, column by column: how many each case gives (0: none, it
    has the wheel's single mode), and for each position in wheel.modes a column per leaf of
    a mode (:data:`MODE_LEAVES`; None where absent or beyond a case's modes)."""

    counts: list[int]
    leaves: list[dict[str, list[Any]]]

    def subset(self, keep: Sequence[int]) -> ModeColumns | None:
        counts = [self.counts[i] for i in keep]
        if not any(counts):
            return None
        most = max(counts)
        return ModeColumns(
            counts,
            [{p: take(c, keep) for p, c in leaves.items()} for leaves in self.leaves[:most]],
        )


def _mode_columns(modes: list[Any]) -> ModeColumns:
    """The columns of the wheel modes of case objects (each a list of mode objects or None)."""
    counts = [0 if m is None else len(m) for m in modes]
    leaves = []
    for k in range(max(counts)):
        of_k = [m[k] if m is not None and k < len(m) else None for m in modes]
        columns: dict[str, list[Any]] = {}
        for path in MODE_LEAVES:
            keys = path.split(".")
            column = []
            for mode in of_k:
                node = mode
                for key in keys:
                    node = getattr(node, key) if node is not None else None
                column.append(node)
            columns[path] = column
        leaves.append(columns)
    return ModeColumns(counts, leaves)


def _objects() -> tuple[tuple[str, str, str, tuple[str, ...]], ...]:
    """(prefix, parent prefix, attribute, leaf names) of every object holding leaves, each
    after its parent."""
    found: dict[str, tuple[str, str, list[str]]] = {}
    for path in LEAVES:
        *heads, leaf = path.split(".")
        for i in range(len(heads)):
            prefix = ".".join(heads[: i + 1])
            found.setdefault(prefix, (".".join(heads[:i]), heads[i], []))
        found[".".join(heads)][2].append(leaf)
    return tuple((p, parent, head, tuple(names)) for p, (parent, head, names) in found.items())


_OBJECTS = _objects()


# ------------------------------------------------------------------ presets


@dataclass(frozen=True)
class _Preset:
    leaves: dict[str, Any]  # every leaf the preset sets
    rail: tuple[Any, ...]  # its rail as the six directional leaves
    directional: bool  # its rail is given as vertical + lateral modes


@cache
def preset_cases() -> dict[str, Case]:
    """The built-in parameter sets, validated through the same schema as requests."""
    adapter: TypeAdapter[Case] = TypeAdapter(Case)
    return {name: adapter.validate_python(values) for name, values in PRESETS.items()}


def preset(name: str) -> Case:
    """A built-in parameter set; 404 problem for an unknown name."""
    try:
        return preset_cases()[name]
    except KeyError:
        known = ", ".join(sorted(preset_cases()))
        raise ProblemError(404, f"Unknown preset {name!r}; known presets: {known}.") from None


@cache
def _preset(name: str | None) -> _Preset:
    if name is None:
        return _Preset({}, (None,) * 6, False)
    columns = read_columns([preset(name)])
    leaves = {p: columns[p][0] for p in LEAVES if columns[p][0] is not None}
    flat = tuple(leaves.get(p) for p in RAIL_FLAT)
    directional = any(p in leaves for p in RAIL_DIRECTIONAL)
    rail = tuple(leaves.get(p) for p in RAIL_DIRECTIONAL) if directional else flat + flat
    return _Preset(leaves, rail, directional)


# ------------------------------------------------------------------ merge


@dataclass(frozen=True)
class WheelRows:
    """Where the wheel modes of cases that give ``wheel.modes`` sit: one row per mode, the
    modes of a case in consecutive rows (a case of one mode is one row)."""

    counts: list[int]  #: rows of each case
    given: list[bool]  #: each case gives wheel.modes
    labels: list[str | None]  #: each row's mode label
    own_rail: list[bool]  #: each row's mode gives a rail of its own

    @cached_property
    def positions(self) -> list[int]:
        """Each row's position in its case's wheel.modes (0 for a case that gives none)."""
        return [k for n in self.counts for k in range(n)]

    @cached_property
    def starts(self) -> list[int]:
        """The first row of each case."""
        starts: list[int] = mode_starts(self.counts).tolist()
        return starts

    @cached_property
    def owner(self) -> np.ndarray[Any, Any]:
        """The case of each row."""
        return np.repeat(np.arange(len(self.counts)), self.counts)

    def located(self, row: int) -> tuple[int, int | None]:
        """The case of a row, and its mode's position in the case's wheel.modes (None for a
        case that gives none)."""
        case = int(self.owner[row])
        return case, (row - self.starts[case] if self.given[case] else None)

    def rows(self, keep: Sequence[int]) -> list[int]:
        """The rows of the cases ``keep``, in that order."""
        starts = self.starts
        return [r for i in keep for r in range(starts[i], starts[i] + self.counts[i])]

    def subset(self, keep: Sequence[int]) -> WheelRows | None:
        """The wheels of the cases ``keep``; None where none of them gives wheel.modes."""
        if not any(self.given[i] for i in keep):
            return None
        rows = self.rows(keep)
        return WheelRows(
            [self.counts[i] for i in keep],
            [self.given[i] for i in keep],
            [self.labels[r] for r in rows],
            [self.own_rail[r] for r in rows],
        )


def take(column: list[Any], rows: Sequence[int]) -> list[Any]:
    """The entries ``rows`` of a column, in that order."""
    if len(rows) < 2:
        return [column[r] for r in rows]
    return list(itemgetter(*rows)(column))


@dataclass(frozen=True)
class MergedCases:
    """The cases with their presets applied: a column per domain leaf, ``None`` where absent,
    one row per case, or per wheel mode where a case gives ``wheel.modes`` (``wheels``)."""

    columns: dict[str, list[Any]]
    size: int  #: rows
    complete: frozenset[str]  #: the columns that hold no None
    #: The curve geometry columns (None where a case gives an angle of attack), or None where
    #: no case gives one.
    curving: dict[str, list[Any]] | None = None
    #: The rows of each case, where any case gives wheel.modes (None: a row per case).
    wheels: WheelRows | None = None

    @property
    def cases(self) -> int:
        """Cases (rows, unless cases give several wheel modes)."""
        return self.size if self.wheels is None else len(self.wheels.counts)

    def subset(self, keep: Sequence[int]) -> MergedCases:
        """The cases at positions ``keep``, in that order."""
        rows = keep if self.wheels is None else self.wheels.rows(keep)
        columns = {p: take(c, rows) for p, c in self.columns.items()}
        curving = {p: take(c, rows) for p, c in self.curving.items()} if self.curving else None
        wheels = None if self.wheels is None else self.wheels.subset(keep)
        return MergedCases(columns, len(rows), self.complete, curving, wheels)

    def case(self, index: int, curving: bool = True) -> dict[str, Any]:
        """Case ``index`` as a nested object (absent leaves left out): the domain's leaves,
        then (``curving``) any curve geometry its angle of attack was estimated from; a case
        of several wheel modes with each mode's own leaves in ``wheel.modes``."""
        w = self.wheels
        if w is None or not w.given[index]:
            row = index if w is None else w.starts[index]
            return self._nested(row, (), curving)
        first = w.starts[index]
        rows = range(first, first + w.counts[index])
        shared = next((r for r in rows if not w.own_rail[r]), None)
        nested = self._nested(first, _MODE_OWN + (_RAIL_LEAVES if shared is None else ()), curving)
        if shared is not None and shared != first:  # the case's rail, from a mode using it
            nested["rail"] = self._nested(shared, (), False)["rail"]
        modes = []
        for r in rows:
            own = self.row_case(r)
            mode = {k: v for k, v in own["wheel"].items() if k in SINGLE_MODE_FIELDS}
            if w.labels[r] is not None:
                mode["label"] = w.labels[r]
            if w.own_rail[r]:
                mode["rail"] = own["rail"]
            modes.append(mode)
        nested.setdefault("wheel", {})["modes"] = modes
        return nested

    def row_case(self, row: int) -> dict[str, Any]:
        """Row ``row`` as a case of one wheel mode (its domain leaves)."""
        nested = self._nested(row, (), False)
        wheel = nested.get("wheel", {})
        # A mode's NaN angle stands for an absent one (_mode_rows): the domain's default.
        if not math.isfinite(wheel.get("mode_angle", 0.0)):
            del wheel["mode_angle"]
        return nested

    def _nested(self, row: int, leave_out: Sequence[str], curving: bool) -> dict[str, Any]:
        nested: dict[str, Any] = {}
        given = (self.columns | self.curving) if curving and self.curving else self.columns
        for path, column in given.items():
            if column[row] is None or path in leave_out:
                continue
            *heads, leaf = path.split(".")
            node = nested
            for h in heads:
                node = node.setdefault(h, {})
            node[leaf] = column[row]
        return nested


def _mode_rows(
    presets: Sequence[str | None], columns: dict[str, Any], numbers: Sequence[int]
) -> tuple[list[str | None], dict[str, list[Any]], list[int], WheelRows]:
    """A row per wheel mode of each case that gives ``wheel.modes`` (the case's leaves, the
    mode's own in place of the wheel's single mode, its rail in place of the case's); the
    presets, columns and case numbers of the rows, and where they sit."""
    modes: ModeColumns = columns[MODES]
    counts = [max(k, 1) for k in modes.counts]
    owner = [i for i, k in enumerate(counts) for _ in range(k)]
    rows = {p: take(c, owner) for p, c in columns.items() if p != MODES}
    labels: list[str | None] = [None] * len(owner)
    own_rail = [False] * len(owner)
    starts = mode_starts(counts).tolist()
    for k, leaves in enumerate(modes.leaves):
        cases = [i for i, n in enumerate(modes.counts) if n > k]
        at = [starts[i] + k for i in cases]
        for path, name in zip(_MODE_OWN, SINGLE_MODE_FIELDS, strict=True):
            column, target = leaves[name], rows[path]
            for i, r in zip(cases, at, strict=True):
                target[r] = column[i]
        angles = rows["wheel.mode_angle"]
        for r in at:
            # NaN, not None: absent means the domain's default q = θ_c, never a preset's q.
            if angles[r] is None:
                angles[r] = math.nan
        label = leaves["label"]
        for i, r in zip(cases, at, strict=True):
            labels[r] = label[i]
        rail = [leaves[path] for path in _RAIL_LEAVES]
        for i, r in zip(cases, at, strict=True):
            given = [column[i] for column in rail]
            if given.count(None) != len(given):
                own_rail[r] = True
                for path, value in zip(_RAIL_LEAVES, given, strict=True):
                    rows[path][r] = value
    wheels = WheelRows(counts, [k > 0 for k in modes.counts], labels, own_rail)
    return take(list(presets), owner), rows, [numbers[i] for i in owner], wheels


def _where(prefix: str, i: int) -> str:
    return f"{prefix}{i}." if prefix else ""


def merge_presets(
    presets: Sequence[str | None],
    columns: dict[str, list[Any]],
    prefix: str = "",
    numbers: Sequence[int] | None = None,
) -> MergedCases:
    """Apply each case's preset, field by field, and check that nothing required is missing.

    A rail given in the contact direction (``rail.mass`` …) is given whole and replaces the
    preset's rail; a vertical/lateral rail is merged leaf by leaf with the preset's when the
    preset has that form too, and replaces it otherwise. ``prefix`` is ``"cases."`` for a
    batch, so that problems name ``cases.3.wheel.mass``; ``numbers`` are the numbers
    problems give the cases (default: their positions).
    """
    n = len(presets)
    wheels = None
    if columns.get(MODES) is not None:
        numbered = range(n) if numbers is None else numbers
        presets, columns, numbers, wheels = _mode_rows(presets, columns, numbered)
        n = len(presets)
    curving = _estimated_angles(columns, n)
    # A case gives one form of rail at most: both decoders refuse both (Rail's validator).
    flat = _given(columns, RAIL_FLAT, n)
    directional = _given(columns, RAIL_DIRECTIONAL, n)
    groups: dict[str | None, list[int]] = {}
    for i, name in enumerate(presets):
        groups.setdefault(name, []).append(i)
    bases = {name: _preset(name) for name in groups}  # 404 for an unknown preset
    merged: dict[str, list[Any]] = {}
    complete: set[str] = set()  # columns known to hold no None (each None scan costs)
    for path in DOMAIN_LEAVES:
        if path in RAIL_DIRECTIONAL:
            continue
        column = columns[path]
        if None not in column:
            complete.add(path)
        else:
            filled = 0
            for name, rows in groups.items():
                default = bases[name].leaves.get(path)
                if default is None:
                    continue
                filled += 1
                if len(groups) == 1:
                    column = (
                        [default] * n  # no case gives it
                        if column[0] is None and column.count(None) == n
                        else [default if v is None else v for v in column]
                    )
                else:
                    column = list(column)
                    for i in rows:
                        if column[i] is None:
                            column[i] = default
            if filled == len(groups):
                complete.add(path)
        merged[path] = column
    merged.update(_merge_rail(groups, bases, columns, flat, directional, complete))
    rail_of = None
    if wheels is not None:
        rail_of = [
            f"{MODES}.{k}." if own else ""
            for own, k in zip(wheels.own_rail, wheels.positions, strict=True)
        ]
    missing = _missing(merged, complete, flat, prefix, numbers, rail_of)
    if missing:
        raise ProblemError(422, f"{missing[0]['field']}: {missing[0]['message']}", missing[:50])
    return MergedCases(
        {p: merged[p] for p in DOMAIN_LEAVES}, n, frozenset(complete), curving, wheels
    )


def _estimated_angles(columns: dict[str, list[Any]], n: int) -> dict[str, list[Any]] | None:
    """Fill the angle of attack of each case that gives the curve geometry instead (the
    schema's validator allows one form or the other, never both), in ``columns``; the
    geometry columns, or None where no case gives them."""
    radius, wheelbase = (columns[p] for p in CURVING)
    if radius.count(None) == n:
        return None
    columns[ANGLE_OF_ATTACK] = [
        a if r is None else kinematic_angle_of_attack(b, r)
        for a, r, b in zip(columns[ANGLE_OF_ATTACK], radius, wheelbase, strict=True)
    ]
    return {p: columns[p] for p in CURVING}


def _given(columns: dict[str, list[Any]], paths: Iterable[str], n: int) -> list[bool]:
    """Which cases give any of the leaves ``paths``."""
    given: list[bool] | None = None
    for p in paths:
        column = columns[p]
        if None not in column:
            return [True] * n
        if column.count(None) != n:
            mine = [v is not None for v in column]
            given = mine if given is None else [a or b for a, b in zip(given, mine, strict=True)]
    return given if given is not None else [False] * n


def _merge_rail(
    groups: dict[str | None, list[int]],
    bases: dict[str | None, _Preset],
    columns: dict[str, list[Any]],
    flat: list[bool],
    directional: list[bool],
    complete: set[str],
) -> dict[str, list[Any]]:
    """The six directional rail columns (``flat``: the case gave the rail in the contact
    direction; ``directional``: as vertical/lateral modes); adds those with no None to
    ``complete``."""
    out: dict[str, list[Any]] = {}
    for j, path in enumerate(RAIL_DIRECTIONAL):
        given = columns[path]
        flat_leaf = columns[FLAT_OF[path]]
        column = (
            [f if is_flat else v for v, f, is_flat in zip(given, flat_leaf, flat, strict=True)]
            if any(flat)
            else list(given)
        )
        for name, rows in groups.items():
            base = bases[name]
            default = base.rail[j]
            if default is None or None not in column:
                continue
            if len(groups) == 1 and not any(flat) and (base.directional or not any(directional)):
                column = [default if v is None else v for v in column]
                continue
            for i in rows:
                # The preset's rail applies unless the case gives the other form of rail.
                if column[i] is None and not flat[i] and (base.directional or not directional[i]):
                    column[i] = default
        if None not in column:
            complete.add(path)
        out[path] = column
    return out


def _missing(
    merged: dict[str, list[Any]],
    complete: set[str],
    flat: list[bool],
    prefix: str,
    numbers: Sequence[int] | None,
    rail_of: Sequence[str] | None = None,
) -> list[dict[str, str]]:
    """Every required leaf still absent: the non-rail leaves leaf by leaf, then the rail case
    by case (a contact-direction rail under its own leaf names; a wheel mode's own rail
    under the mode's, ``rail_of[i]`` being ``wheel.modes.K.`` for such a row)."""
    errors: list[dict[str, str]] = []

    named: set[str] = set()  # a case of several wheel modes misses a field once

    def add(i: int, field: str, message: str) -> None:
        row = i if numbers is None else numbers[i]
        where = f"{_where(prefix, row)}{field}"
        if where not in named:
            named.add(where)
            errors.append({"field": where, "message": message, "type": "missing"})

    for path in DOMAIN_LEAVES:
        if path in REQUIRED and path not in complete and path not in FLAT_OF:
            for i, value in enumerate(merged[path]):
                if value is None:
                    add(i, path, "Field required")
    rail = [p for p in RAIL_DIRECTIONAL if p in REQUIRED and p not in complete]
    if rail:
        for i in range(len(flat)):
            owner = rail_of[i] if rail_of is not None else ""
            if flat[i]:
                for leaf in RAIL_FLAT:
                    if merged[_FIRST_OF_FLAT[leaf]][i] is None:
                        add(
                            i,
                            owner + leaf,
                            "Field required with the rail given in the contact direction",
                        )
            else:
                for p in rail:
                    if merged[p][i] is None:
                        add(i, owner + p, "Field required")
    return errors


# ------------------------------------------------------------------ build


def build_batch(merged: MergedCases) -> CaseBatch:
    """The domain's batch of merged cases."""
    return CaseBatch.from_columns(batch_columns(merged))


def batch_fields(merged: MergedCases) -> dict[str, Any]:
    """The arrays of merged cases by the field names of :class:`domain.batch.CaseBatch`
    (an absent defaulted leaf NaN, as the batch takes it)."""
    return {_FIELD_OF[path]: array for path, array in batch_columns(merged).items()}


def batch_columns(merged: MergedCases) -> dict[str, Any]:
    """The domain's arrays of merged cases by leaf (an absent defaulted leaf is NaN)."""
    arrays: dict[str, Any] = {}
    complete: list[str] = []
    for path, column in merged.columns.items():
        if path in LABEL_LEAVES:
            arrays[path] = sliding_direction(column)
        elif path in merged.complete:
            complete.append(path)
        else:
            arrays[path] = np.array([math.nan if v is None else v for v in column], dtype=float)
    # The complete columns in one array: one conversion for them all.
    arrays.update(
        zip(complete, np.array([merged.columns[p] for p in complete], float), strict=True)
    )
    return arrays


def merged_cases(items: Sequence[Any], prefix: str) -> MergedCases:
    return merge_presets([c.preset for c in items], read_columns(items), prefix)


# ------------------------------------------------------------------ entry points

CASE_ADAPTER: TypeAdapter[Case] = TypeAdapter(Case)
CASE_VALIDATOR = BodyValidator(Case)
BATCH_VALIDATOR = BodyValidator(BatchRequest)
BATCH_DECODER = msgspec.json.Decoder(struct_for(BatchRequest))
CASE_LIST: Any = list[CASE_VALIDATOR.struct]  # type: ignore[name-defined]


def check_count(n: int, limit: int) -> None:
    """413 above the batch limit, 422 for an empty batch."""
    if n > limit:
        raise ProblemError(413, f"cases: {n} cases exceed the limit of {limit} per request.")
    if n == 0:
        raise ProblemError(
            422,
            "cases: at least one case is required.",
            [{"field": "cases", "message": "empty", "type": "too_short"}],
        )


def _validated(parse: Any, body: Any) -> Any:
    try:
        return parse(body)
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None


def batch_from_cases(cases: Sequence[Case], prefix: str = "cases.") -> CaseBatch:
    """Validated case models to the domain's batch."""
    return build_batch(merged_cases(cases, prefix))


def stored_case(case: dict[str, Any]) -> Case:
    """A stored case (a job's request, as :func:`service.simulation_request.prepare` wrote
    it, or an earlier release did), validated again."""
    validated: Case = _validated(CASE_ADAPTER.validate_python, case)
    return validated


def batch_from_stored(case: dict[str, Any]) -> CaseBatch:
    """A stored case to the domain's batch of one, validated again."""
    return batch_from_cases([stored_case(case)], prefix="")


def _csv_value(column: str, text: str) -> Any:
    if column in TEXT_COLUMNS or column in _MODE_TEXT:
        return text
    try:
        return float(text)
    except ValueError:
        return text  # left to the schema, which names the field and says it is not a number


#: Most columns of a CSV body: every leaf of a case, its id and preset and every leaf of
#: each of its wheel modes, with room to spare.
MAX_CSV_COLUMNS = 2 * (len(LEAVES) + 2 + MAX_WHEEL_MODES * len(MODE_LEAVES))
#: Longest CSV cell [characters]: a number, a label or a preset name is far shorter.
MAX_CSV_CELL = 256


@dataclass(frozen=True)
class CsvRows:
    """The rows of a CSV body: the header, each row's cells and the line it starts on (the
    header is line 1)."""

    header: list[str]
    cells: list[list[str]]  #: each row's cells as read (a row that failed: [])
    lines: list[int]
    #: Rows that are not cases as they stand (a wrong number of cells, a value in a column
    #: without a name), each with its problem (only where asked to report them).
    errors: dict[int, ProblemError] = field(default_factory=dict)
    #: The id cell of each such row, where it has one.
    failed_ids: dict[int, str] = field(default_factory=dict)

    def nested(self, i: int) -> dict[str, Any]:
        """Row ``i`` as a nested case object; dotted column names (``wheel.mass``), an empty
        cell absent; wheel modes as the list ``wheel.modes`` (422 for a gap in it)."""
        nested: dict[str, Any] = {}
        for column, cell in zip(self.header, self.cells[i], strict=True):
            cell = cell.strip()
            if not cell or not column:
                continue
            *heads, leaf = column.split(".")
            node = nested
            for head in heads:
                node = node.setdefault(head, {})
            node[leaf] = _csv_value(column, cell)
        _listed_modes(nested, self.header, self.lines[i], i)
        return nested


def csv_rows(body: bytes, limit: int | None = None, report: bool = False) -> CsvRows:
    """The rows of a CSV body, their cells as read; a column without a name (a trailing
    comma) is left out. With ``report`` a row that cannot be a case (a wrong number of
    cells, a value in a column without a name) is an error of its own, else the request's.

    The header is measured before anything is parsed, and every cell is bounded, so that a
    body of a million columns or one huge cell is refused at once, in constant memory; rows
    are counted as they are read, so that more than ``limit`` of them (or of blank lines) is
    refused without reading the rest.
    """
    head = body[: body.find(b"\n")] if b"\n" in body else body
    columns = head.count(b",") + 1
    if columns > MAX_CSV_COLUMNS:
        raise ProblemError(
            400, f"CSV header: {columns:,} columns; at most {MAX_CSV_COLUMNS} are accepted."
        )
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ProblemError(400, "The CSV body is not UTF-8.") from None
    csv.field_size_limit(MAX_CSV_CELL)  # the csv module's own bound, process-wide
    reader = csv.reader(io.StringIO(text))
    try:
        return _rows(reader, limit, report)
    except csv.Error as exc:  # a cell longer than MAX_CSV_CELL, a stray NUL
        raise ProblemError(
            400,
            f"CSV line {reader.line_num}: {exc} (a cell holds at most {MAX_CSV_CELL} characters).",
        ) from None


#: The columns a CSV body may have: the id, the preset and every leaf of a case, and of
#: each of its wheel modes (``wheel.modes.0.mass``, numbered from 0).
CSV_COLUMNS = frozenset(
    {"id", "preset", *LEAVES}
    | {f"{MODES}.{k}.{leaf}" for k in range(MAX_WHEEL_MODES) for leaf in MODE_LEAVES}
)
_MODE_TEXT = frozenset(f"{MODES}.{k}.label" for k in range(MAX_WHEEL_MODES))


def _header(reader: Any) -> list[str]:
    """The header row, refused before any row is read if a column is not a case field or
    comes twice (so every row is bounded by the schema's leaves)."""
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ProblemError(400, "The CSV body has no header row.") from None
    unknown = [h for h in header if h and h not in CSV_COLUMNS]
    if unknown:
        message = "not a case field (columns are dotted case fields, such as wheel.mass)"
        raise ProblemError(
            422,
            f"CSV column {unknown[0]!r} is {message}.",
            [
                {"field": h, "message": message, "type": "extra_forbidden"}
                for h in unknown[:MAX_REPORTED_ERRORS]
            ],
        )
    twice = sorted({h for h in header if h and header.count(h) > 1})
    if twice:
        raise ProblemError(400, f"CSV column {twice[0]!r} comes twice in the header.")
    return header


def _rows(reader: Any, limit: int | None, report: bool) -> CsvRows:
    header = _header(reader)
    unnamed = [k for k, h in enumerate(header) if not h]
    id_at = header.index("id") if "id" in header else None
    failed_ids: dict[int, str] = {}
    rows: list[list[str]] = []
    lines: list[int] = []
    errors: dict[int, ProblemError] = {}
    blank = 0
    while True:
        # The line the row starts on: a quoted cell may hold line breaks, which the reader
        # counts as it reads the row.
        line = reader.line_num + 1
        row = next(reader, None)
        if row is None:
            break
        if not any(cell.strip() for cell in row):
            blank += 1
            if limit is not None and blank > limit:
                raise ProblemError(400, f"CSV: more than {limit} blank lines.")
            continue
        if limit is not None and len(rows) == limit:
            raise ProblemError(
                413, f"cases: more than {limit} CSV rows; the limit is {limit} per request."
            )
        problem = None
        if len(row) != len(header):
            problem = ProblemError(
                400, f"CSV line {line} has {len(row)} cells; the header has {len(header)}."
            )
        else:
            held = next((row[k].strip() for k in unnamed if row[k].strip()), None)
            if held is not None:
                problem = ProblemError(
                    422, f"CSV line {line}: a column without a name holds {held!r}."
                )
        if problem is not None:
            if not report:
                raise problem
            errors[len(rows)] = problem
            if id_at is not None and id_at < len(row) and row[id_at].strip():
                failed_ids[len(rows)] = row[id_at].strip()
            row = []
        rows.append(row)
        lines.append(line)
    return CsvRows(header, rows, lines, errors, failed_ids)


def _listed_modes(nested: dict[str, Any], header: list[str], line: int, row: int) -> None:
    """A row's ``wheel.modes.<k>`` objects as the list ``wheel.modes``, numbered from 0
    without gaps (a mode whose cells are all empty ends the list)."""
    wheel = nested.get("wheel")
    found = wheel.get("modes") if isinstance(wheel, dict) else None
    if found is None:
        return
    numbers = sorted(int(k) for k in found)
    if numbers != list(range(len(numbers))):
        gap = next(k for k in range(len(numbers)) if str(k) not in found)
        after = next(k for k in numbers if k > gap)
        column = next(h for h in header if h.startswith(f"{MODES}.{after}."))
        message = (
            f"wheel mode {after} is given but wheel mode {gap} is not; the modes are "
            "numbered from 0 without gaps"
        )
        raise ProblemError(
            422,
            f"CSV line {line}, column {column}: {message}.",
            [
                {
                    "field": f"cases.{row}.{column}",
                    "message": message,
                    "type": "mode_gap",
                    "line": str(line),
                    "column": column,
                }
            ],
        )
    assert isinstance(wheel, dict)  # it holds the modes found
    wheel["modes"] = [found[str(k)] for k in numbers]


def input_columns(curving: bool, modes: int) -> tuple[str, ...]:
    """The leaves of resolved cases, as CSV columns of their inputs: the domain's, then the
    curve geometry (``curving``), then each of ``modes`` wheel modes' leaves
    (``wheel.modes.0.mass``)."""
    columns = DOMAIN_LEAVES + (CURVING if curving else ())
    return columns + tuple(f"{MODES}.{k}.{leaf}" for k in range(modes) for leaf in MODE_LEAVES)


def merged_input_columns(merged: MergedCases | None) -> tuple[str, ...]:
    """:func:`input_columns` of merged cases: the curve geometry where a case gives it, the
    most wheel modes a case gives."""
    if merged is None:
        return input_columns(False, 0)
    most = 0
    if merged.wheels is not None:
        given = zip(merged.wheels.counts, merged.wheels.given, strict=True)
        most = max((k for k, g in given if g), default=0)
    return input_columns(merged.curving is not None, most)
