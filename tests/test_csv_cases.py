"""The CSV fast path (service.csv_cases) against the models: a CSV batch answers as the same
cases sent as JSON, which the msgspec structs and the pydantic models decide, row for row,
good rows and bad, with wheel modes, their rails and every kind of bad cell."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

pytestmark = pytest.mark.anyio

TABLE1 = "meehan2020"


@given(st.text(alphabet="0123456789+-eE._ infINFnaN,x١", max_size=12))
def test_numpy_reads_a_number_as_python_does(text: str) -> None:
    # The fast path parses a column with numpy, the row path each cell with float().
    try:
        expected: float | None = float(text)
    except ValueError:
        expected = None
    try:
        found: float | None = float(np.array([text], dtype=float)[0])
    except ValueError:
        found = None
    if expected is None or found is None:
        assert expected is found
    else:
        assert found == expected or (np.isnan(found) and np.isnan(expected))


#: Cells a row may hold, good and bad, by column.
CELLS: dict[str, list[str]] = {
    "id": ["c", "x" * 129, ""],
    "preset": [TABLE1, TABLE1, TABLE1, "no-such-preset", ""],
    "wheel.position": ["", "", "leading_inner", "sideways"],
    "wheel.mass": ["", "", "", "70", "-1"],
    "operation.curve_radius": ["", "150", "12", "5", "abc"],
    "operation.wheelbase": ["", "2.5", "2.5", "2.5", " 2.5 "],
    "contact.angle": ["", "0.16", "3", "nan"],
    "wheel.modes.0.mass": ["74.5", "60", "", "-3"],
    "wheel.modes.0.damping": ["103", "50", "", "1e9"],
    "wheel.modes.0.stiffness": ["3.57e9", "8e9", "8e9", ""],
    "wheel.modes.0.label": ["", "(0,2,0)", "y" * 65],
    "wheel.modes.0.rail.mass": ["", "", "40"],
    "wheel.modes.0.rail.damping": ["", "", "8e3"],
    "wheel.modes.0.rail.stiffness": ["", "", "1.2e9"],
    "wheel.modes.0.rail.vertical.mass": ["", "", "", "50"],
    "wheel.modes.1.mass": ["", "55", "55"],
    "wheel.modes.1.damping": ["", "400", ""],
    "wheel.modes.1.stiffness": ["", "1.6e10", "1.6e10"],
    "wheel.modes.1.mode_angle": ["", "0.05", "7"],
}


def _nested(header: list[str], row: list[str]) -> dict[str, Any]:
    """A row as the JSON case it stands for (numbers where they read as numbers)."""
    case: dict[str, Any] = {}
    for column, cell in zip(header, row, strict=True):
        cell = cell.strip()
        if not cell:
            continue
        *heads, leaf = column.split(".")
        node = case
        for head in heads:
            node = node.setdefault(head, {})
        text = leaf in ("id", "preset", "position", "label")
        try:
            number = float(cell)
        except ValueError:
            number = None
        # JSON has no NaN: a non-finite number stays text, refused in the same field.
        node[leaf] = cell if text or number is None or not np.isfinite(number) else number
    modes = case.get("wheel", {}).get("modes")
    if modes is not None:
        numbers = sorted(int(k) for k in modes)
        if numbers != list(range(len(numbers))):
            return {"gap": True}
        case["wheel"]["modes"] = [modes[str(k)] for k in numbers]
    return case


async def test_csv_rows_answer_as_their_json_cases(client: httpx.AsyncClient) -> None:
    rng = np.random.default_rng(5)
    header = list(CELLS)
    # Mostly good rows (the first choice of each column), every kind of bad cell somewhere.
    rows = []
    for _ in range(600):
        rows.append(
            [
                CELLS[c][0 if rng.random() < 0.93 else int(rng.integers(len(CELLS[c])))]
                for c in header
            ]
        )
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows([header, *rows])
    r = await client.post(
        "/predict/batch?on_error=report",
        content=out.getvalue(),
        headers={"content-type": "text/csv", "accept": "application/json"},
    )
    assert r.status_code == 200, r.text
    from_csv = r.json()["results"]
    cases = [_nested(header, row) for row in rows]
    kept = [i for i, c in enumerate(cases) if "gap" not in c]
    r = await client.post(
        "/predict/batch?on_error=report",
        content=json.dumps({"cases": [cases[i] for i in kept]}),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 200, r.text[:2000]
    from_json = r.json()["results"]
    good = bad = 0
    for j, i in enumerate(kept):
        a, b = from_csv[i], from_json[j]
        if "error" in b:
            bad += 1
            assert "error" in a, (rows[i], b)
            fields = [e["field"].split(".", 2)[-1] for e in b["error"].get("errors", [])]
            found = [e["field"].split(".", 2)[-1] for e in a["error"].get("errors", [])]
            assert found == fields, (rows[i], a, b)
        else:
            good += 1
            assert a == b, rows[i]
    for i in set(range(len(rows))) - set(kept):  # a gap: the CSV's own error
        assert "without gaps" in from_csv[i]["error"]["detail"]
    assert good > 50 and bad > 50, (good, bad)
