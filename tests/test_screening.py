"""Screening curves as an asset system holds them (issue 10): curve geometry instead of the
angle of attack, the caller's ids through every row, the resolved inputs, partial results
and CSV errors by line."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import httpx
import pytest

from domain.parameters import PRESETS

pytestmark = pytest.mark.anyio

CSV = {"content-type": "text/csv"}

#: Every case below starts from Table 1 (docs/MODEL.md §8).
TABLE1 = "meehan2020"
DIVERGENT = {"wheel": {"stiffness": 1e3}, "contact": {"stiffness": 1e11, "angle": 0.16}}


async def post(client: httpx.AsyncClient, url: str, body: Any, **kw: Any) -> httpx.Response:
    content = body if isinstance(body, (bytes, str)) else json.dumps(body)
    headers = {"content-type": "application/json", **kw.pop("headers", {})}
    return await client.post(url, content=content, headers=headers, **kw)


def rows_of(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


# ------------------------------------------------------------------ curve geometry


async def test_curve_geometry_stands_for_its_angle_of_attack(client: httpx.AsyncClient) -> None:
    # 2.5 m / (2 · 100 m) = 0.0125 rad, worked by hand: the estimate's answer is the
    # explicit angle's, field for field.
    curve = {"preset": TABLE1, "operation": {"curve_radius": 100.0, "wheelbase": 2.5}}
    explicit = {"preset": TABLE1, "operation": {"angle_of_attack": 0.0125}}
    r1, r2 = await post(client, "/predict", curve), await post(client, "/predict", explicit)
    assert r1.status_code == r2.status_code == 200, r1.text
    assert r1.json() == r2.json()
    assert r1.json()["creep"]["nominal_creepage"] == pytest.approx(0.0125)  # θ_c = 0
    # It replaces the preset's own angle of attack.
    preset = await post(client, "/predict", {"preset": TABLE1})
    assert PRESETS[TABLE1]["operation"]["angle_of_attack"] != 0.0125
    assert preset.json()["creep"]["nominal_creepage"] != r1.json()["creep"]["nominal_creepage"]
    # /stability and /simulate take it too.
    s1, s2 = await post(client, "/stability", curve), await post(client, "/stability", explicit)
    assert s1.status_code == 200 and s1.json() == s2.json()


async def test_curve_geometry_in_a_csv_batch(client: httpx.AsyncClient) -> None:
    body = (
        "id,preset,operation.curve_radius,operation.wheelbase,operation.angle_of_attack\n"
        f"c1,{TABLE1},100,2.5,\n"
        f"c2,{TABLE1},,,0.0125\n"
    )
    r = await client.post("/predict/batch?include=inputs", content=body, headers=CSV)
    assert r.status_code == 200, r.text
    first, second = rows_of(r.text)
    assert first["inputs.operation.angle_of_attack"] == "0.0125"
    assert first["inputs.operation.curve_radius"] == "100.0"
    assert second["inputs.operation.curve_radius"] == ""
    results = [k for k in first if not k.startswith("inputs.") and k != "id"]
    assert [first[k] for k in results] == [second[k] for k in results]


@pytest.mark.parametrize(
    ("operation", "named"),
    [
        (
            {"angle_of_attack": 0.01, "curve_radius": 100.0, "wheelbase": 2.5},
            ("operation.angle_of_attack", "operation.curve_radius", "operation.wheelbase"),
        ),
        ({"curve_radius": 100.0}, ("operation.curve_radius", "operation.wheelbase")),
        ({"wheelbase": 2.5}, ("operation.curve_radius", "operation.wheelbase")),
        # 20 m / (2 · 50 m) = 0.2 rad, above the 0.1 rad bound of the angle of attack.
        ({"curve_radius": 50.0, "wheelbase": 20.0}, ("0.2 rad", "0.1 rad")),
    ],
)
async def test_curve_geometry_errors_name_the_fields(
    client: httpx.AsyncClient, operation: dict[str, float], named: tuple[str, ...]
) -> None:
    r = await post(client, "/predict", {"preset": TABLE1, "operation": operation})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    detail = r.json()["detail"]
    assert detail.startswith("operation: ")
    for name in named:
        assert name in detail, detail


async def test_curve_geometry_bounds_have_units(client: httpx.AsyncClient) -> None:
    r = await post(
        client, "/predict", {"preset": TABLE1, "operation": {"curve_radius": 5.0, "wheelbase": 1}}
    )
    assert r.status_code == 422
    assert r.json()["detail"] == (
        "operation.curve_radius: 5 m is outside the allowed [10, 100000] m"
    )


# ------------------------------------------------------------------ ids and inputs


async def test_ids_come_back_first_and_only_where_given(client: httpx.AsyncClient) -> None:
    cases = [
        {"id": "curve-7", "preset": TABLE1},
        {"preset": TABLE1},
        {"id": "0042", "preset": TABLE1},
    ]
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 200, r.text
    first, second, third = r.json()["results"]
    assert next(iter(first)) == "id" and first["id"] == "curve-7"
    assert "id" not in second  # a case without an id answers as before
    assert third["id"] == "0042"
    assert {k: v for k, v in first.items() if k != "id"} == second
    one = await post(client, "/predict", {"id": "x", "preset": TABLE1})
    assert one.json()["id"] == "x"
    too_long = await post(client, "/predict", {"id": "x" * 129, "preset": TABLE1})
    assert too_long.status_code == 422 and too_long.json()["errors"][0]["field"] == "id"


async def test_csv_ids_are_text_and_the_first_column(client: httpx.AsyncClient) -> None:
    body = f'preset,id\n{TABLE1},0042\n{TABLE1},"Curve 12, down line"\n'
    r = await client.post("/predict/batch", content=body, headers=CSV)
    assert r.status_code == 200, r.text
    assert r.text.splitlines()[0].startswith("id,squeal,")
    assert [row["id"] for row in rows_of(r.text)] == ["0042", "Curve 12, down line"]
    # Without any id the columns are as before.
    r = await client.post("/predict/batch", content=f"preset\n{TABLE1}\n", headers=CSV)
    assert r.text.splitlines()[0].startswith("squeal,")


async def test_inputs_are_the_resolved_case(client: httpx.AsyncClient) -> None:
    case = {
        "preset": TABLE1,
        "wheel": {"mass": 80.0},
        "operation": {"curve_radius": 250.0, "wheelbase": 2.5},
    }
    r = await post(client, "/predict/batch?include=inputs", {"cases": [case]})
    [result] = r.json()["results"]
    inputs = result["inputs"]
    table1 = PRESETS[TABLE1]
    assert inputs["wheel"]["mass"] == 80.0  # given
    assert inputs["wheel"]["stiffness"] == table1["wheel"]["stiffness"]  # from the preset
    assert inputs["rail"]["vertical"] == table1["rail"]["vertical"]
    assert inputs["operation"] == {
        "angle_of_attack": pytest.approx(0.005),
        "rolling_speed": table1["operation"]["rolling_speed"],
        "curve_radius": 250.0,
        "wheelbase": 2.5,
    }
    # The inputs run again as a case give the same answer.
    again = {
        **inputs,
        "operation": {k: inputs["operation"][k] for k in ("angle_of_attack", "rolling_speed")},
    }
    r2 = await post(client, "/predict", again)
    assert r2.status_code == 200, r2.text
    assert r2.json() == {k: v for k, v in result.items() if k != "inputs"}
    plain = await post(client, "/predict/batch", {"cases": [case]})
    assert "inputs" not in plain.json()["results"][0]


# ------------------------------------------------------------------ partial results


BAD_ROWS: list[tuple[dict[str, Any], int, str]] = [
    ({"id": "range", "preset": TABLE1, "wheel": {"mass": 1e6}}, 422, "cases.1.wheel.mass"),
    ({"id": "preset", "preset": "nope"}, 422, "cases.2.preset"),
    ({"id": "missing", "wheel": {"mass": 74.5}}, 422, "cases.3.wheel.damping"),
    ({"id": "divergent", "preset": TABLE1, **DIVERGENT}, 422, "cases.4"),
]


async def test_report_answers_every_good_row_and_each_bad_one_in_place(
    client: httpx.AsyncClient,
) -> None:
    good = [
        {"id": "a", "preset": TABLE1},
        {"id": "b", "preset": TABLE1, "contact": {"angle": 0.16}},
    ]
    cases = [good[0], *(row for row, _, _ in BAD_ROWS), good[1]]
    r = await post(client, "/predict/batch?on_error=report", {"cases": cases})
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    assert [x["id"] for x in results] == ["a", "range", "preset", "missing", "divergent", "b"]
    for result, (_, status, field) in zip(results[1:5], BAD_ROWS, strict=True):
        error = result["error"]
        assert error["status"] == status and error["errors"][0]["field"] == field, error
        assert set(result) == {"id", "error"}
    # The good rows answer as they do alone.
    for result, case in ((results[0], good[0]), (results[5], good[1])):
        alone = await post(client, "/predict", case)
        assert result == alone.json()
    # Without report a bad row is the request's 422, as before.
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "cases.1.wheel.mass"


async def test_report_of_a_batch_with_no_good_row(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict/batch?on_error=report", {"cases": [{"preset": "nope"}]})
    assert r.status_code == 200
    [row] = r.json()["results"]
    assert row["id"] is None and "Unknown preset" in row["error"]["detail"]


async def test_csv_report_names_lines_and_columns(client: httpx.AsyncClient) -> None:
    body = (
        "id,preset,wheel.mass,contact.angle\n"  # line 1
        f"a,{TABLE1},,\n"  # line 2
        "\n"  # line 3: blank, skipped
        f"b,{TABLE1},1e6,\n"  # line 4: out of range
        f"c,{TABLE1},,0.16\n"  # line 5
        "d,nope,,\n"  # line 6: unknown preset
    )
    r = await client.post("/predict/batch?on_error=report", content=body, headers=CSV)
    assert r.status_code == 200, r.text
    rows = rows_of(r.text)
    header = list(rows[0])
    assert header[0] == "id" and header[-1] == "error"
    assert [row["id"] for row in rows] == ["a", "b", "c", "d"]
    assert rows[0]["error"] == rows[2]["error"] == ""
    assert rows[1]["error"].startswith("CSV line 4, column wheel.mass: 1e+06 kg is outside")
    assert rows[1]["squeal"] == rows[1]["spl"] == ""
    assert rows[3]["error"].startswith("CSV line 6, column preset: Unknown preset 'nope'")
    assert rows[0]["squeal"] == "true"
    # Without report the first bad row is the 422, by line and column.
    r = await client.post("/predict/batch", content=body, headers=CSV)
    assert r.status_code == 422
    error = r.json()["errors"][0]
    assert (error["line"], error["column"], error["field"]) == (
        "4",
        "wheel.mass",
        "cases.1.wheel.mass",
    )

    # A quoted cell may span lines: a row is named by the line it starts on.
    body = f'id,preset,wheel.mass\n"curve 7\ndown line",{TABLE1},1e6\na,{TABLE1},1e6\n'
    r = await client.post("/predict/batch", content=body, headers=CSV)
    assert [e["line"] for e in r.json()["errors"]] == ["2", "4"]


async def test_domain_errors_are_capped_as_before(client: httpx.AsyncClient) -> None:
    cases = [{"preset": TABLE1}] + [{"preset": TABLE1, **DIVERGENT}] * 60
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 422 and len(r.json()["errors"]) == 50
    assert r.json()["errors"][0]["field"] == "cases.1"
    r = await post(client, "/predict/batch?on_error=report", {"cases": cases})
    assert r.status_code == 200
    assert sum("error" in x for x in r.json()["results"]) == 60


async def test_csv_domain_errors_name_their_line(client: httpx.AsyncClient) -> None:
    body = (
        "preset,wheel.stiffness,contact.stiffness,contact.angle\n"
        f"{TABLE1},,,\n"
        f"{TABLE1},1e3,1e11,0.16\n"  # line 3: statically divergent
    )
    r = await client.post("/predict/batch", content=body, headers=CSV)
    assert r.status_code == 422
    error = r.json()["errors"][0]
    assert error["line"] == "3" and error["type"] == "statically_divergent"
    assert r.json()["detail"].startswith("CSV line 3: the structure diverges statically")
