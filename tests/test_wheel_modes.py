"""A wheel of several modes (issue 10, point 2): each mode coupled with the rail as the
paper couples its one, the wheel's answer that of the mode that grows fastest.

The oracle of every mode's answer is the service's own single-mode answer of that mode (the
case with the mode's fields as wheel.mass, damping, stiffness, mode_angle and its rail as the
case's rail), which the paper's reference tests pin; the oracle of the dominant mode is the
largest growth rate among those single-mode answers.
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import httpx
import numpy as np
import pytest

from domain.wheel_modes import dominant_modes, mode_starts
from service import batch_answers
from service.schemas import MAX_WHEEL_MODES
from service.simulation_request import prepare

pytestmark = pytest.mark.anyio

TABLE1 = "meehan2020"
CSV = {"content-type": "text/csv"}
#: Three modes of a wheel around Table 1's (its (0,2,0) at 1102 Hz): a stiffer one that
#: grows faster, one with a rail of its own at a contact angle, and Table 1's own.
MODES: list[dict[str, Any]] = [
    {"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9, "label": "(0,2,0)"},
    {"mass": 60.0, "damping": 50.0, "stiffness": 8.0e9, "label": "(0,3,0)"},
    {
        "mass": 55.0,
        "damping": 400.0,
        "stiffness": 1.6e10,
        "mode_angle": 0.05,
        "rail": {"mass": 40.0, "damping": 8.0e3, "stiffness": 1.2e9},
    },
]
#: The fields of each wheel_modes item, checked against the single-mode answer.
ITEM_FIELDS = (
    "squeal",
    "spl",
    "velocity_amplitude",
    "frequency",
    "growth_rate",
    "regime",
    "coupling_effect",
    "modal_damping",
)


async def post(client: httpx.AsyncClient, url: str, body: Any, **kw: Any) -> httpx.Response:
    content = body if isinstance(body, (bytes, str)) else json.dumps(body)
    headers = {"content-type": "application/json", **kw.pop("headers", {})}
    return await client.post(url, content=content, headers=headers, **kw)


def single(mode: dict[str, Any], **case: Any) -> dict[str, Any]:
    """The case of one mode alone, as a wheel of one mode."""
    wheel = {k: mode[k] for k in ("mass", "damping", "stiffness", "mode_angle") if k in mode}
    body: dict[str, Any] = {"preset": TABLE1, **case, "wheel": wheel}
    if "rail" in mode:
        body["rail"] = mode["rail"]
    return body


def several(modes: list[dict[str, Any]], **case: Any) -> dict[str, Any]:
    return {"preset": TABLE1, **case, "wheel": {"modes": modes}}


def test_dominant_modes_against_a_loop() -> None:
    rng = np.random.default_rng(7)
    counts = rng.integers(1, 6, 200)
    growth = rng.normal(size=int(counts.sum())).round(1)  # ties within wheels
    growth[rng.random(growth.size) < 0.05] = np.nan
    found = dominant_modes(growth, counts)
    for start, k, row in zip(mode_starts(counts), counts, found, strict=True):
        mine = [g if np.isfinite(g) else -np.inf for g in growth[start : start + k]]
        assert row == start + mine.index(max(mine))


@pytest.mark.parametrize("angle", [0.0, 0.16])
async def test_every_mode_is_its_single_mode_prediction(
    client: httpx.AsyncClient, angle: float
) -> None:
    contact = {"contact": {"angle": angle}}
    r = await post(client, "/predict", several(MODES, **contact))
    assert r.status_code == 200, r.text
    answer = r.json()
    singles = []
    for mode in MODES:
        s = await post(client, "/predict", single(mode, **contact))
        assert s.status_code == 200, s.text
        singles.append(s.json())
    assert [m["index"] for m in answer["wheel_modes"]] == [1, 2, 3]
    assert [m["label"] for m in answer["wheel_modes"]] == ["(0,2,0)", "(0,3,0)", None]
    for item, alone in zip(answer["wheel_modes"], singles, strict=True):
        assert {k: item[k] for k in ITEM_FIELDS} == {k: alone[k] for k in ITEM_FIELDS}
    growth = [s["growth_rate"] for s in singles]
    dominant = growth.index(max(growth))
    assert answer["wheel_mode"] == dominant + 1
    # Every top-level field is the dominant mode's, as it answers alone.
    top = {k: v for k, v in answer.items() if k not in ("wheel_mode", "wheel_modes")}
    assert top == singles[dominant]
    assert answer["squeal"] == any(s["squeal"] for s in singles)


async def test_a_wheel_of_one_mode_answers_as_today(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict", {"preset": TABLE1})
    assert "wheel_mode" not in r.json() and "wheel_modes" not in r.json()
    s = await post(client, "/stability", {"preset": TABLE1})
    assert "wheel_mode" not in s.json() and "wheel_modes" not in s.json()
    # wheel.modes of one mode: the same numbers, with the mode beside them.
    one = await post(client, "/predict", several(MODES[:1]))
    assert one.json()["wheel_mode"] == 1
    assert {k: v for k, v in one.json().items() if not k.startswith("wheel_mode")} == r.json()


async def test_stability_per_wheel_mode(client: httpx.AsyncClient) -> None:
    contact = {"contact": {"angle": 0.16}}
    r = await post(client, "/stability", several(MODES, **contact))
    assert r.status_code == 200, r.text
    answer = r.json()
    singles = [(await post(client, "/stability", single(m, **contact))).json() for m in MODES]
    for k, (item, alone) in enumerate(zip(answer["wheel_modes"], singles, strict=True)):
        assert item["index"] == k + 1
        assert {f: v for f, v in item.items() if f not in ("index", "label")} == alone
    growth = [max(s["operating_point"]["growth_rates"]) for s in singles]
    dominant = growth.index(max(growth))
    assert answer["wheel_mode"] == dominant + 1
    top = {f: v for f, v in answer.items() if f not in ("wheel_mode", "wheel_modes")}
    assert top == singles[dominant]


async def test_a_batch_of_wheels_is_one_domain_call(
    client: httpx.AsyncClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    sizes: list[int] = []
    real = batch_answers.predict

    def counted(batch: Any, *args: Any, **kw: Any) -> Any:
        sizes.append(int(np.prod(batch.shape)))
        return real(batch, *args, **kw)

    monkeypatch.setattr(batch_answers, "predict", counted)
    cases = [several(MODES, id="a"), {"preset": TABLE1, "id": "b"}, several(MODES[1:], id="c")]
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 200, r.text
    assert sizes == [3 + 1 + 2]  # cases × modes, in one call
    results = r.json()["results"]
    assert [x["id"] for x in results] == ["a", "b", "c"]
    assert "wheel_modes" not in results[1]
    assert len(results[0]["wheel_modes"]) == 3 and len(results[2]["wheel_modes"]) == 2
    # The third wheel's modes are the first wheel's second and third.
    assert results[2]["wheel_modes"][0]["spl"] == results[0]["wheel_modes"][1]["spl"]


async def test_csv_wheel_modes_match_json(client: httpx.AsyncClient) -> None:
    leaves = ("mass", "damping", "stiffness", "label")
    header = ["id", "preset"] + [f"wheel.modes.{k}.{f}" for k in range(2) for f in leaves]
    line = ["w1", TABLE1] + [str(MODES[k].get(f, "")) for k in range(2) for f in leaves]
    # The second wheel gives one mode: the cells of its second mode are empty.
    short = ["w2", TABLE1] + [str(MODES[1].get(f, "")) for f in leaves] + [""] * 4
    body = (
        "\n".join(
            ",".join(f'"{c}"' if "," in c else c for c in row) for row in (header, line, short)
        )
        + "\n"
    )
    r = await post(client, "/predict/batch", body, headers=CSV)
    assert r.status_code == 200, r.text
    rows = list(csv.DictReader(io.StringIO(r.text)))
    j = await post(client, "/predict", several(MODES[:2]))
    answer = j.json()
    assert rows[0]["wheel_mode"] == str(answer["wheel_mode"])
    for k in range(2):
        assert rows[0][f"wheel_modes.{k}.label"] == answer["wheel_modes"][k]["label"]
        assert float(rows[0][f"wheel_modes.{k}.spl"]) == answer["wheel_modes"][k]["spl"]
    assert rows[1]["wheel_mode"] == "1" and rows[1]["wheel_modes.1.spl"] == ""
    assert float(rows[1]["wheel_modes.0.frequency"]) == answer["wheel_modes"][1]["frequency"]


async def test_inputs_list_each_resolved_mode(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict?include=inputs", several(MODES))
    inputs = r.json()["inputs"]
    modes = inputs["wheel"]["modes"]
    assert [m["mass"] for m in modes] == [m["mass"] for m in MODES]
    assert "mode_angle" not in modes[0] and modes[2]["mode_angle"] == 0.05
    assert modes[0]["label"] == "(0,2,0)" and "rail" not in modes[0]
    # The mode's own rail, resolved to vertical and lateral modes; the case's is the preset's.
    assert modes[2]["rail"]["vertical"] == MODES[2]["rail"] == modes[2]["rail"]["lateral"]
    assert inputs["rail"]["vertical"]["mass"] == 57.6
    assert "mass" not in inputs["wheel"] and inputs["wheel"]["position"] == "leading_outer"


@pytest.mark.parametrize(
    ("wheel", "field"),
    [
        ({"mass": 70.0, "modes": MODES[:1]}, "wheel"),
        ({"modes": []}, "wheel.modes"),
        ({"modes": MODES[:1] * (MAX_WHEEL_MODES + 1)}, "wheel.modes"),
        ({"modes": [{"mass": 70.0, "damping": 10.0}]}, "wheel.modes.0.stiffness"),
        ({"modes": [{**MODES[0], "damping": -1.0}]}, "wheel.modes.0.damping"),
    ],
    ids=["both-forms", "none", "too-many", "incomplete", "out-of-range"],
)
async def test_wheel_mode_errors_name_the_field(
    client: httpx.AsyncClient, wheel: dict[str, Any], field: str
) -> None:
    r = await post(client, "/predict", {"preset": TABLE1, "wheel": wheel})
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    fields = [e["field"] for e in r.json()["errors"]]
    assert field in fields, fields
    if field == "wheel":
        assert "wheel.mass with wheel.modes" in r.json()["detail"]
    if field == "wheel.modes.0.damping":
        assert "N·s/m" in r.json()["errors"][0]["message"]


async def test_an_unpredictable_mode_is_named(client: httpx.AsyncClient) -> None:
    # A mode far softer than the contact's friction stiffness diverges statically.
    bad = {"mass": 74.5, "damping": 103.0, "stiffness": 1e3}
    body = several([MODES[0], bad], contact={"stiffness": 1e11, "angle": 0.16})
    r = await post(client, "/predict", body)
    assert r.status_code == 422, r.text
    assert r.json()["errors"][0]["field"] == "wheel.modes.1"
    batch = {"cases": [{"preset": TABLE1}, {**body, "id": "x"}]}
    r = await post(client, "/predict/batch?on_error=report", batch)
    results = r.json()["results"]
    assert "squeal" in results[0]
    assert results[1]["id"] == "x"
    assert results[1]["error"]["errors"][0]["field"] == "cases.1.wheel.modes.1"


async def test_csv_mode_gap_is_named_by_line_and_column(client: httpx.AsyncClient) -> None:
    body = (
        "id,preset,wheel.modes.0.mass,wheel.modes.0.damping,wheel.modes.0.stiffness,"
        "wheel.modes.1.mass,wheel.modes.1.damping,wheel.modes.1.stiffness\n"
        f"ok,{TABLE1},74.5,103,3.57e9,,,\n"
        f"gap,{TABLE1},,,,60,50,8e9\n"
    )
    r = await post(client, "/predict/batch", body, headers=CSV)
    assert r.status_code == 422
    assert r.json()["detail"].startswith("CSV line 3, column wheel.modes.1.mass:")
    r = await post(client, "/predict/batch?on_error=report", body, headers=CSV)
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert rows[0]["error"] == "" and rows[0]["wheel_mode"] == "1"
    assert rows[1]["id"] == "gap" and rows[1]["error"].startswith("CSV line 3, column")


async def test_a_simulation_runs_the_dominant_mode(client: httpx.AsyncClient) -> None:
    contact = {"contact": {"angle": 0.16}}
    body = several(MODES, **contact)
    answer = (await post(client, "/predict", body)).json()
    request = prepare(json.dumps({**body, "simulation": {"duration": 0.5}}).encode())
    k = answer["wheel_mode"]
    assert request["wheel_mode"] == k
    alone = prepare(json.dumps({**single(MODES[k - 1], **contact)}).encode())
    assert request["case"] == alone["case"]


async def test_a_modes_own_rail_is_named_as_the_modes(client: httpx.AsyncClient) -> None:
    # No preset: a mode's partial rail misses its lateral mode, named under the mode.
    case = {
        "wheel": {
            "position": "leading_outer",
            "modes": [
                {**MODES[0], "rail": {"vertical": {"mass": 50.0, "damping": 1e4, "stiffness": 1e9}}}
            ],
        },
        "rail": {"mass": 40.0, "damping": 8e3, "stiffness": 1.2e9},
        "contact": {"stiffness": 1.12e9, "normal_load": 1000.0, "angle": 0.0},
        "creep": {"static_friction": 0.478, "critical_creep": 0.007, "contact_parameter": 2.733e5},
        "operation": {"angle_of_attack": 0.016, "rolling_speed": 17.8},
        "acoustics": {"spl_offset": 130.0},
    }
    r = await post(client, "/predict", case)
    assert r.status_code == 422, r.text
    fields = [e["field"] for e in r.json()["errors"]]
    assert fields == [f"wheel.modes.0.rail.lateral.{f}" for f in ("mass", "damping", "stiffness")]
