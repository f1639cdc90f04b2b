"""Nested answers as CSV: one row per answer, nested fields dotted (``spl.p50``,
``probability_interval.0``, ``wheel_damping.threshold``), absent ones empty; for the answers
of /risk/batch and /mitigate/batch, whose columns follow what the answers hold."""

from __future__ import annotations

import csv
import io
from typing import Any


def flat_csv(answers: list[dict[str, Any]]) -> bytes:
    """The answers as CSV: the columns are every dotted leaf of any answer, in the order of
    first appearance; booleans are ``true``/``false``, nulls and absent leaves empty."""
    rows = [_flat(a) for a in answers]
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow(["" if row.get(c) is None else _cell(row[c]) for c in columns])
    return out.getvalue().encode()


def _cell(value: Any) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _flat(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out |= _flat(v, f"{prefix}{k}.")
        return out
    if isinstance(value, list):
        out = {}
        for k, v in enumerate(value):
            out |= _flat(v, f"{prefix}{k}.")
        return out
    return {prefix[:-1]: value}
