"""The CSV answer of a prediction: its columns made from the domain's arrays
(:data:`service.responses.FIELD_SOURCES`) and written by polars.

Writing the numbers is the cost of a CSV answer: Python spells a float in about half a
microsecond on this machine, and a network's answer holds millions of them; polars writes
the same shortest round-trip decimals (``0.00001`` where Python writes ``1e-05``) about ten
times as fast, from the arrays, without a Python object per cell.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import polars as pl

from domain.prediction import SCOPE_WARNING_TEXT, SquealPrediction
from service.case_input import WheelRows
from service.responses import FIELD_SOURCES, MODE_FIELDS, dominant_rows
from service.schemas import WARNING_LABELS

_KINDS = {"number": pl.Float64, "nullable": pl.Float64, "bool": pl.Boolean, "int": pl.Int64}
if set(WARNING_LABELS) - {int(w) for w in SCOPE_WARNING_TEXT}:
    raise ImportError("a scope warning has no label")


def _flag_codes(flags: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """The ';'-joined codes of each flag word (each distinct word spelled once); null, an
    empty cell, where it sets none (polars quotes an empty text)."""
    words, inverse = np.unique(flags, return_inverse=True)
    spelled = np.array(
        [
            ";".join(WARNING_LABELS[w] for w in WARNING_LABELS if int(word) & w) or None
            for word in words
        ],
        dtype=object,
    )
    found: np.ndarray[Any, Any] = spelled[inverse.ravel()] if words.size else spelled
    return found


def _labelled(codes: np.ndarray[Any, Any], labels: dict[int, str]) -> np.ndarray[Any, Any]:
    table = np.array([labels.get(c) for c in range(int(codes.max(initial=0)) + 1)], dtype=object)
    found: np.ndarray[Any, Any] = table[codes.astype(np.intp)]
    return found


def column_values(kind: str, values: Any, labels: dict[int, str] | None) -> tuple[Any, Any]:
    """A field's values as an array polars takes, and its polars type."""
    a = np.asarray(values)
    if kind == "nullable":
        return np.where(np.isfinite(a), a, np.nan), pl.Float64
    if kind == "label":
        assert labels is not None
        return _labelled(a, labels), pl.String
    if kind == "flags":
        return _flag_codes(a), pl.String
    return a, _KINDS[kind]


def _column(name: str, values: Any, dtype: Any) -> pl.Series:
    if values.dtype == object:  # labels and codes: polars takes texts as a list
        return pl.Series(name, values.tolist(), dtype=dtype)
    return pl.Series(name, values, dtype=dtype, nan_to_null=dtype == pl.Float64)


def _series(name: str, values: Any, dtype: Any, rows: Any, size: int) -> pl.Series:
    """A column of ``size`` request rows: ``values[rows[i]]`` where ``rows[i]`` ≥ 0, null
    elsewhere."""
    taken = np.asarray(rows, dtype=np.intp)
    present = taken >= 0
    if taken.size == size and present.all():
        return _column(name, values[taken], dtype)
    out = pl.Series(name, [None] * size, dtype=dtype)
    where = np.flatnonzero(present)
    if where.size:
        out = out.scatter(where, _column(name, values[taken[where]], dtype))
    return out


def _text(name: str, texts: Sequence[str | None]) -> pl.Series:
    return pl.Series(name, list(texts), dtype=pl.String)


def prediction_csv(
    p: SquealPrediction | None,
    wheels: WheelRows | None = None,
    where: Sequence[int] | None = None,
    size: int | None = None,
    ids: Sequence[str | None] | None = None,
    inputs: Sequence[dict[str, Any] | None] | None = None,
    input_columns: Sequence[str] = (),
    errors: Sequence[str | None] | None = None,
    modes: int | None = None,
    header: bool = True,
) -> bytes:
    """The CSV answer of a prediction: one line per request row, the row at ``where[j]``
    that of prediction case j (default: one row per case, in order; ``p`` None: no good
    row). A case whose rows are wheel modes (``wheels``) answers with its dominant mode's.

    With ``ids``, an ``id`` column first; with ``inputs``, the columns ``input_columns`` of
    each row's inputs next (as ``inputs.wheel.mass``); the result columns (dotted, as the
    JSON's fields); where cases give several wheel modes, ``wheel_mode`` and the columns of
    ``modes`` modes (``wheel_modes.0.spl``; default: the most a case has); with ``errors``,
    an ``error`` column last, holding a failed row's problem detail (its result cells are
    empty). Booleans are true/false, absent values empty cells, the scope warnings
    ';'-joined codes, texts quoted where they need it (RFC 4180). ``header=False`` leaves
    the header line out (the blocks of a stream after its first).
    """
    dominant = dominant_rows(p, wheels) if p is not None else None
    cases = 0 if p is None else int(p.squeal.size) if dominant is None else len(dominant)
    if size is None:
        size = cases if where is None else len(where)
    # The prediction row of each request row (-1: none).
    case_of = np.full(size, -1, dtype=np.intp)
    if p is not None:
        rows = np.arange(cases) if dominant is None else np.asarray(dominant, dtype=np.intp)
        case_of[np.arange(cases) if where is None else np.asarray(where, dtype=np.intp)] = rows
    columns: list[pl.Series] = []
    if ids is not None:
        columns.append(_text("id", ids))
    if inputs is not None:
        for path in input_columns:
            keys = path.split(".")
            given = [_leaf(case, keys) for case in inputs]
            kind = pl.String if keys[-1] in ("label", "position") else pl.Float64
            columns.append(pl.Series(f"inputs.{path}", given, dtype=kind, strict=False))
    arrays: dict[str, tuple[Any, Any]] = {}
    for field, (sort, get, labels) in FIELD_SOURCES.items():
        found = (
            (np.zeros(0), _KINDS.get(sort, pl.String))
            if p is None
            else column_values(sort, get(p), labels)
        )
        arrays[field] = found
        columns.append(_series(field, found[0], found[1], case_of, size))
    if modes is None:
        modes = 0
        if wheels is not None:
            modes = max(
                (k for k, g in zip(wheels.counts, wheels.given, strict=True) if g), default=0
            )
    if modes:
        columns += _mode_columns(arrays, wheels, case_of, size, modes)
    if errors is not None:
        columns.append(_text("error", errors))
    return pl.DataFrame(columns).write_csv(include_header=header).encode()


def _mode_columns(
    arrays: dict[str, tuple[Any, Any]],
    wheels: WheelRows | None,
    case_of: np.ndarray[Any, Any],
    size: int,
    modes: int,
) -> list[pl.Series]:
    """``wheel_mode`` and each wheel mode's columns, up to ``modes`` modes."""
    if wheels is None:
        empty = [pl.Series("wheel_mode", [None] * size, dtype=pl.Int64)]
        return empty + [
            pl.Series(f"wheel_modes.{k}.{f}", [None] * size, dtype=pl.String)
            for k in range(modes)
            for f in MODE_FIELDS
        ]
    starts = np.asarray(wheels.starts, dtype=np.intp)
    counts = np.asarray(wheels.counts, dtype=np.intp)
    given = np.asarray(wheels.given, dtype=bool)
    owner = wheels.owner  # the case of each prediction row
    row = np.where(case_of >= 0, case_of, 0)
    case = np.where(case_of >= 0, owner[row], -1)
    mine = (case >= 0) & given[np.maximum(case, 0)]
    index = np.where(mine, row - starts[np.maximum(case, 0)] + 1, -1)
    shown = [int(v) if m else None for v, m in zip(index.tolist(), mine.tolist(), strict=True)]
    columns = [pl.Series("wheel_mode", shown, dtype=pl.Int64)]
    labels = np.array(wheels.labels, dtype=object)
    for k in range(modes):
        safe = np.maximum(case, 0)
        has = mine & (k < counts[safe])
        of_k = np.where(has, starts[safe] + k, -1)
        for field in MODE_FIELDS:
            values, dtype = (labels, pl.String) if field == "label" else arrays[field]
            columns.append(_series(f"wheel_modes.{k}.{field}", values, dtype, of_k, size))
    return columns


def _leaf(nested: dict[str, Any] | None, keys: list[str]) -> Any:
    node: Any = nested
    for key in keys:
        if isinstance(node, list):  # wheel.modes: the key is the position
            node = node[int(key)] if int(key) < len(node) else None
        elif isinstance(node, dict):
            node = node.get(key)
        else:
            return None
    return node if not isinstance(node, dict | list) else None
