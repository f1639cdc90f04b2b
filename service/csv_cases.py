"""A CSV batch's cases column by column: the CSV fast path to the merge.

A CSV body is a table; the merge (:func:`service.case_input.merge_presets`) takes a table.
Rather than build a nested object per row for the decoder and read it back into columns,
each column is converted and checked as a whole against what the schema's models declare
(:class:`_Field`, derived from the models, never restated): numbers parsed as the row path
parses them (``float``) and held to the field's bounds, texts to their length and choices,
every wheel mode to its required fields, and each model's own "after" validators (the rail's
one form, the curve geometry's, the wheel's one mode form) run on the row's values. A row
this path has any doubt about is handed to the models whole (:func:`doubtful`), whose
messages are the service's contract; what the models accept of it joins the columns.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass
from typing import Any, Literal, Union, get_args, get_origin

import numpy as np
from pydantic import BaseModel

from service.case_input import LEAVES, MODE_LEAVES, MODES, CsvRows, ModeColumns, read_columns
from service.schemas import Case
from service.struct_models import after_validators, bounds, lengths


@dataclass(frozen=True)
class _Field:
    """What the schema declares of one leaf."""

    kind: Literal["number", "text"]
    low: float = -math.inf  #: bound, inclusive unless ``low_open``
    high: float = math.inf  #: bound, inclusive unless ``high_open``
    low_open: bool = False
    high_open: bool = False
    longest: int | None = None  #: characters, for a text
    choices: frozenset[str] | None = None  #: the labels a text may be
    required: bool = False  #: within its object (a wheel mode's mass, damping, stiffness)


def _field(annotation: Any, info: Any) -> _Field | None:
    union = get_origin(annotation) in (Union, types.UnionType)
    kind = next(a for a in get_args(annotation) if a is not type(None)) if union else annotation
    if get_origin(kind) is Literal:
        return _Field("text", choices=frozenset(get_args(kind)), required=info.is_required())
    if kind is str:
        longest = lengths(info.metadata).get("max_length")
        return _Field("text", longest=longest, required=info.is_required())
    if kind is float:
        found = bounds(info.metadata)
        return _Field(
            "number",
            low=found.get("gt", found.get("ge", -math.inf)),
            high=found.get("lt", found.get("le", math.inf)),
            low_open="gt" in found,
            high_open="lt" in found,
            required=info.is_required(),
        )
    return None


@dataclass(frozen=True)
class _Object:
    """A model in the case's tree, where it sits and what it holds."""

    model: type[BaseModel]
    path: str  #: dotted, from the case ("" for the case; "wheel.modes.3.rail")
    leaves: dict[str, _Field]  #: name → field
    objects: dict[str, _Object]  #: name → nested model
    lists: dict[str, tuple[_Object, ...]]  #: name → the model of each position


def _tree(model: type[BaseModel], path: str = "") -> _Object:
    leaves: dict[str, _Field] = {}
    objects: dict[str, _Object] = {}
    lists: dict[str, tuple[_Object, ...]] = {}
    for name, info in model.model_fields.items():
        where = f"{path}.{name}" if path else name
        for sub in (info.annotation, *get_args(info.annotation)):
            if isinstance(sub, type) and issubclass(sub, BaseModel):
                objects[name] = _tree(sub, where)
                break
            if get_origin(sub) is list:
                item = get_args(sub)[0]
                longest = lengths(info.metadata)["max_length"]
                lists[name] = tuple(_tree(item, f"{where}.{k}") for k in range(longest))
                break
        else:
            found = _field(info.annotation, info)
            if found is None:
                raise TypeError(f"no CSV reading of {where}: {info.annotation!r}")
            leaves[name] = found
    return _Object(model, path, leaves, objects, lists)


_CASE = _tree(Case)


class _Table:
    """A CSV block's columns, converted, with the rows in doubt."""

    def __init__(self, parsed: CsvRows) -> None:
        self.size = len(parsed.cells)
        self.doubtful = np.zeros(self.size, dtype=bool)
        for i in parsed.errors:
            self.doubtful[i] = True
        good = [row for i, row in enumerate(parsed.cells) if i not in parsed.errors]
        width = len(parsed.header)
        cells = list(zip(*good, strict=True)) if good else [()] * width
        if len(good) != self.size:  # the failed rows' cells are empty in every column
            where = [i for i in range(self.size) if i not in parsed.errors]
            spread = []
            for column in cells:
                full = [""] * self.size
                for i, cell in zip(where, column, strict=True):
                    full[i] = cell
                spread.append(tuple(full))
            cells = spread
        self.raw = {h: list(c) for h, c in zip(parsed.header, cells, strict=True) if h}

    def values(self, path: str, spec: _Field) -> tuple[list[Any], np.ndarray[Any, Any]]:
        """A column's values (None where the cell is empty) and where they are given; a
        cell that breaks its field puts its row in doubt."""
        raw = self.raw[path]
        if spec.kind == "text":
            texts = [c.strip() or None for c in raw]
            for i, v in enumerate(texts):
                if v is not None and (
                    (spec.longest is not None and len(v) > spec.longest)
                    or (spec.choices is not None and v not in spec.choices)
                ):
                    self.doubtful[i] = True
            return texts, np.array([v is not None for v in texts], dtype=bool)
        try:  # numpy parses a text as float() does (tests/test_csv_cases.py)
            numbers = np.array(raw, dtype=float)
            absent = np.zeros(self.size, dtype=bool)
        except ValueError:
            numbers, absent = self._numbers(raw)
        bad = ~np.isfinite(numbers)
        bad |= (numbers <= spec.low) if spec.low_open else (numbers < spec.low)
        bad |= (numbers >= spec.high) if spec.high_open else (numbers > spec.high)
        self.doubtful |= bad & ~absent
        values: list[Any] = numbers.tolist()
        for i in np.flatnonzero(absent).tolist():
            values[i] = None
        return values, ~absent

    def _numbers(self, raw: list[str]) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
        numbers = np.full(len(raw), math.nan)
        absent = np.zeros(len(raw), dtype=bool)
        for i, cell in enumerate(raw):
            text = cell.strip()
            if not text:
                absent[i] = True
                continue
            try:
                numbers[i] = float(text)
            except ValueError:
                self.doubtful[i] = True  # not a number: the models say so
                absent[i] = True
        return numbers, absent


def _read(table: _Table, node: _Object, columns: dict[str, Any]) -> np.ndarray[Any, Any] | None:
    """Read the leaves under ``node`` into ``columns`` (by their dotted paths; a list's
    counts under its own), check its required fields and run its model's after validators
    on every row that gives it; the rows that give it, or None where no column lies under
    it."""
    prefix = f"{node.path}." if node.path else ""
    if node.path and not any(h.startswith(prefix) for h in table.raw):
        return None
    n = table.size
    present = np.zeros(n, dtype=bool)
    values: dict[str, Any] = {}  # name → its column, its rows (an object), or its counts
    leaves: dict[str, np.ndarray[Any, Any]] = {}
    for name, spec in node.leaves.items():
        path = prefix + name
        if path in table.raw:
            columns[path], leaves[name] = table.values(path, spec)
            values[name] = columns[path]
            present |= leaves[name]
    for name, sub in node.objects.items():
        found = _read(table, sub, columns)
        if found is not None:
            values[name] = found
            present |= found
    for name, items in node.lists.items():
        counts = np.zeros(n, dtype=np.intp)
        for k, item in enumerate(items):
            has = _read(table, item, columns)
            if has is None:
                continue
            # A mode given after one that is not: a gap, which the models word.
            table.doubtful |= has & (counts != k)
            counts += has & (counts == k)
        columns[prefix + name] = values[name] = counts
        present |= counts > 0
    for name, spec in node.leaves.items():
        if spec.required:
            table.doubtful |= present & ~leaves.get(name, np.zeros(n, dtype=bool))
    checks = after_validators(node.model)
    if checks:
        _validated(table, node, values, present, checks)
    return present


def _validated(
    table: _Table,
    node: _Object,
    values: dict[str, Any],
    present: np.ndarray[Any, Any],
    checks: list[Any],
) -> None:
    """Run a model's after validators on a stand-in of each row that gives the object (its
    leaves' values, its objects and lists as given or not); a row they refuse is in doubt."""
    names = list(node.model.model_fields)
    getters: list[Any] = []
    for name in names:
        found = values.get(name)
        if found is None:
            getters.append(None)
        elif name in node.objects:
            getters.append([True if v else None for v in found.tolist()])
        elif name in node.lists:
            getters.append([list(range(c)) if c else None for c in found.tolist()])
        else:
            getters.append(found)
    for i in np.flatnonzero(present & ~table.doubtful).tolist():
        standing = types.SimpleNamespace(
            **{name: None if g is None else g[i] for name, g in zip(names, getters, strict=True)}
        )
        try:
            for check in checks:
                check(standing)
        except (ValueError, TypeError, AssertionError):
            table.doubtful[i] = True


@dataclass(frozen=True)
class CsvCases:
    """A CSV block's cases as the merge's columns (:func:`service.case_input.read_columns`
    form), with their presets and ids, and the rows this path leaves to the models."""

    columns: dict[str, Any]
    presets: list[str | None]
    ids: list[str | None]
    doubtful: list[int]


def csv_cases(parsed: CsvRows) -> CsvCases:
    """The cases of a CSV block, column by column."""
    table = _Table(parsed)
    found: dict[str, Any] = {}
    _read(table, _CASE, found)
    n = table.size
    columns: dict[str, Any] = {p: found.get(p) or [None] * n for p in LEAVES}
    counts = found.get(MODES)
    columns[MODES] = None
    if counts is not None and counts.any():
        columns[MODES] = ModeColumns(
            counts.tolist(),
            [
                {leaf: found.get(f"{MODES}.{k}.{leaf}") or [None] * n for leaf in MODE_LEAVES}
                for k in range(int(counts.max()))
            ],
        )
    ids = found.get("id") or [None] * n
    for i, given in parsed.failed_ids.items():  # a row that is no case still has its id
        ids[i] = given
    return CsvCases(
        columns,
        found.get("preset") or [None] * n,
        ids,
        np.flatnonzero(table.doubtful).tolist(),
    )


def with_case(cases: CsvCases, i: int, case: Any) -> None:
    """Put a case the models accepted (a row in doubt) into row ``i`` of the columns."""
    one = read_columns([case])
    for path in LEAVES:
        cases.columns[path][i] = one[path][0]
    cases.presets[i] = case.preset
    given: Any = one[MODES]
    if given is None:
        if cases.columns[MODES] is not None:
            cases.columns[MODES].counts[i] = 0
            for leaves in cases.columns[MODES].leaves:
                for column in leaves.values():
                    column[i] = None
        return
    modes = cases.columns[MODES]
    if modes is None:
        modes = cases.columns[MODES] = ModeColumns(
            [0] * len(cases.presets),
            [],
        )
    while len(modes.leaves) < len(given.leaves):
        modes.leaves.append({leaf: [None] * len(cases.presets) for leaf in MODE_LEAVES})
    modes.counts[i] = given.counts[0]
    for k, leaves in enumerate(modes.leaves):
        for leaf, column in leaves.items():
            column[i] = given.leaves[k][leaf][0] if k < len(given.leaves) else None
