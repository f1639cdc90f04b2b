"""POST /mitigate and /mitigate/batch (issue 11, point 3), each figure against an independent
oracle: the uncoupled wheel mode's closed form for the damper and the friction modifier, and
every threshold and target put back into /predict."""

from __future__ import annotations

import copy
import csv
import io
import json
from typing import Any, get_args

import httpx
import pytest

from domain.parameters import MEEHAN2020
from service.schemas import LeverLabel, Mitigation, MitigationBatchResponse

pytestmark = pytest.mark.anyio

JSON = {"content-type": "application/json"}


async def _post(client: httpx.AsyncClient, path: str, body: Any, **params: Any) -> httpx.Response:
    return await client.post(path, content=json.dumps(body), headers=JSON, params=params)


def _case(**changes: Any) -> dict[str, Any]:
    """Table 1 written out, with ``changes`` as {"contact.angle": 0.16, …}."""
    case = copy.deepcopy(MEEHAN2020)
    for path, value in changes.items():
        *head, leaf = path.split(".")
        node = case
        for key in head:
            node = node.setdefault(key, {})
        node[leaf] = value
    return case


def _moved(case: dict[str, Any], lever: str, value: float, creep: dict[str, Any]) -> Any:
    """The case with one lever at ``value``, as the lever's description says."""
    moved = copy.deepcopy(case)
    if lever == "wheel_damping":
        moved["wheel"]["damping"] = value
    elif lever == "rail_damping":
        for part in ("vertical", "lateral"):
            moved["rail"][part]["damping"] *= value
    elif lever == "sliding_slope":
        # The bilinear curve (15) through μ(ξ_o) with slope `value` per critical creep there.
        beyond = creep["nominal_creepage"] / case["creep"]["critical_creep"] - 1.0
        moved["creep"]["slip_slope"] = creep["friction"] - value * beyond
        moved["creep"]["sliding_slope"] = value
    elif lever == "static_friction":
        moved["creep"]["static_friction"] = value
    elif lever == "angle_of_attack":
        moved["operation"]["angle_of_attack"] = value
    elif lever == "contact_angle":
        moved["contact"]["angle"] = value  # Table 1's mode angle follows it (q = θ_c)
    else:
        moved["operation"]["rolling_speed"] = value
    return moved


async def test_table1_damper_and_friction_modifier_match_the_uncoupled_closed_form(
    client: httpx.AsyncClient,
) -> None:
    # At θ_c = 0 the wheel mode is uncoupled: it grows while c_w + N μ′(ξ_o)/V_0 < 0, with
    # μ′ the de Beer curve's local slope that /predict reports. The damper that stops it is
    # −N μ′/V_0; the friction modifier must bring μ′ to −c_w V_0/N, i.e. ξ_c μ′ in (15)'s unit.
    prediction = (await _post(client, "/predict", {"preset": "meehan2020"})).json()
    answer = (await _post(client, "/mitigate", {"preset": "meehan2020"})).json()
    Mitigation.model_validate(answer)
    assert list(answer)[:2] == ["squeal", "kind"] and "target" not in answer["levers"][0]
    levers = {lv["lever"]: lv for lv in answer["levers"]}
    n, v0 = 1000.0, 17.8
    slope = prediction["creep"]["local_slope"]
    assert answer["squeal"] and answer["kind"] == "mitigation"
    assert answer["growth_rate"] == pytest.approx(prediction["growth_rate"], rel=1e-12)
    assert answer["spl"] == pytest.approx(prediction["spl"], rel=1e-12)
    damper = levers["wheel_damping"]
    assert damper["threshold"] == pytest.approx(-n * slope / v0, rel=1e-9)
    assert damper["threshold"] == pytest.approx(250.47, abs=0.01)
    assert damper["direction"] == "raise" and damper["feasible"]
    assert damper["change"] == pytest.approx(damper["threshold"] / 103.0 - 1.0)
    modifier = levers["sliding_slope"]
    assert modifier["current"] == pytest.approx(0.007 * slope, rel=1e-12)
    assert modifier["threshold"] == pytest.approx(-0.007 * 103.0 * v0 / n, rel=1e-9)
    # The rail takes no part at θ_c = 0: its damping cannot stop the squeal.
    assert levers["rail_damping"]["current"] == 1.0
    assert not levers["rail_damping"]["feasible"] and levers["rail_damping"]["threshold"] is None
    # Ranked by the relative change, the levers without a threshold last.
    changes = [lv["change"] for lv in answer["levers"] if lv["change"] is not None]
    assert changes == sorted(changes, key=abs)
    feasible = [lv["feasible"] for lv in answer["levers"]]
    assert feasible == sorted(feasible, reverse=True)
    # The closed-form optima of /stability beside them.
    stability = (await _post(client, "/stability", {"preset": "meehan2020"})).json()
    assert answer["optimum"] == stability["optimum"]


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"contact.angle": 0.16},
        {"contact.angle": 0.16, "wheel.position": "leading_inner"},
        {"operation.angle_of_attack": 0.006},  # quiet: the margins
        {"wheel.damping": 400.0},  # quiet
    ],
)
async def test_every_threshold_put_back_gives_zero_growth(
    client: httpx.AsyncClient, changes: dict[str, Any]
) -> None:
    case = _case(**changes)
    prediction = (await _post(client, "/predict", case)).json()
    answer = (await _post(client, "/mitigate", case)).json()
    assert answer["squeal"] == prediction["squeal"]
    assert answer["kind"] == ("mitigation" if prediction["squeal"] else "margin")
    g0 = prediction["growth_rate"]
    found = 0
    for lever in answer["levers"]:
        if not lever["feasible"]:
            continue
        low, high = lever["range"]
        assert low <= lever["threshold"] <= high
        moved = _moved(case, lever["lever"], lever["threshold"], prediction["creep"])
        after = (await _post(client, "/predict", moved)).json()
        # The first value of the other verdict: zero growth to the root finder's tolerance.
        assert after["squeal"] != prediction["squeal"], lever
        assert abs(after["growth_rate"]) <= 1e-7 * max(1.0, abs(g0)), lever
        if after["squeal"]:  # a margin: the level where squeal starts
            assert lever["spl_after"] == after["spl"]
        else:
            assert lever["spl_after"] is None
        found += 1
    assert found >= 2


async def test_a_target_level_put_back_gives_the_target(client: httpx.AsyncClient) -> None:
    case = _case(**{"contact.angle": 0.16})
    prediction = (await _post(client, "/predict", case)).json()
    target = round(prediction["spl"] - 3.0, 1)
    answer = (await _post(client, "/mitigate", case, target_spl=target)).json()
    checked = 0
    for lever in answer["levers"]:
        reached = lever["target"]
        if not reached["feasible"]:
            assert reached["value"] is None
            continue
        moved = _moved(case, lever["lever"], reached["value"], prediction["creep"])
        after = (await _post(client, "/predict", moved)).json()
        if after["squeal"]:  # the level falls through the target: it is met there
            assert after["spl"] == pytest.approx(target, abs=1e-6), lever
        else:  # the level jumps from above the target to none at the threshold
            assert reached["value"] == pytest.approx(lever["threshold"], rel=1e-9)
        checked += 1
    assert checked >= 3
    # A target above the case's level is met already: no change on any lever.
    met = (await _post(client, "/mitigate", case, target_spl=prediction["spl"] + 1)).json()
    for lever in met["levers"]:
        assert lever["target"]["value"] == lever["current"]
        assert lever["target"]["change"] in (0.0, None)


async def test_a_batch_answers_each_case_as_mitigate(client: httpx.AsyncClient) -> None:
    cases = [
        {"id": "a", "preset": "meehan2020"},
        {"id": "b", "preset": "meehan2020", "contact": {"angle": 0.16}},
        {"id": "c", "preset": "meehan2020", "operation": {"angle_of_attack": 0.006}},
    ]
    batch = (await _post(client, "/mitigate/batch", {"cases": cases}, target_spl=100)).json()
    MitigationBatchResponse.model_validate(batch)  # the answers are the schema's
    for case, result in zip(cases, batch["results"], strict=True):
        alone = (await _post(client, "/mitigate", case, target_spl=100)).json()
        assert result == alone
    # CSV: a row per case, each lever's fields under its name with its rank.
    response = await client.post(
        "/mitigate/batch",
        content=json.dumps({"cases": cases}),
        headers={**JSON, "accept": "text/csv"},
    )
    assert response.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert [r["id"] for r in rows] == ["a", "b", "c"]
    # The levers' columns in one order, whatever each row's ranks.
    header = response.text.splitlines()[0].split(",")
    ranks = [c.removesuffix(".rank") for c in header if c.endswith(".rank")]
    assert ranks == list(get_args(LeverLabel))
    assert all(next(iter(result)) == "id" for result in batch["results"])
    for row, result in zip(rows, batch["results"], strict=True):
        for rank, lever in enumerate(result["levers"], start=1):
            name = lever["lever"]
            assert int(row[f"{name}.rank"]) == rank
            shown = row[f"{name}.threshold"]
            assert (float(shown) if shown else None) == lever["threshold"]
            assert row[f"{name}.feasible"] == ("true" if lever["feasible"] else "false")
    # A CSV body, as /predict/batch takes it.
    body = "id,preset,contact.angle\na,meehan2020,0\nb,meehan2020,0.16\n"
    from_csv = await client.post(
        "/mitigate/batch",
        content=body,
        headers={"content-type": "text/csv", "accept": "application/json"},
        params={"target_spl": 100},
    )
    assert from_csv.json()["results"] == batch["results"][:2]


async def test_bad_cases_and_targets_are_problems(client: httpx.AsyncClient) -> None:
    bad = {"cases": [{"preset": "meehan2020"}, {"preset": "meehan2020", "wheel": {"mass": -1}}]}
    failed = await _post(client, "/mitigate/batch", bad)
    assert failed.status_code == 422
    assert failed.headers["content-type"] == "application/problem+json"
    assert "cases.1.wheel.mass" in failed.json()["detail"]
    reported = (await _post(client, "/mitigate/batch", bad, on_error="report")).json()
    first, second = reported["results"]
    assert first["squeal"] and "levers" in first
    MitigationBatchResponse.model_validate(reported)
    assert second["error"]["errors"][0]["field"] == "cases.1.wheel.mass"
    for target in (-1, 201, "nan"):
        problem = await _post(client, "/mitigate", {"preset": "meehan2020"}, target_spl=target)
        assert problem.status_code == 422
        assert problem.headers["content-type"] == "application/problem+json"
        body = problem.json()
        assert body["errors"][0]["field"] == "query.target_spl"
        assert "dB" in body["detail"] and "[0, 200]" in body["detail"]


async def test_a_wheel_of_several_modes_answers_each_mode(client: httpx.AsyncClient) -> None:
    wheel = MEEHAN2020["wheel"]
    modes = [
        {"mass": wheel["mass"], "damping": wheel["damping"], "stiffness": wheel["stiffness"]},
        {"mass": 60.0, "damping": 300.0, "stiffness": 6.0e9, "label": "second"},
    ]
    case = {"preset": "meehan2020", "wheel": {"modes": modes}}
    answer = await _post(client, "/mitigate", case)
    assert answer.status_code == 200, answer.text
    result = answer.json()
    Mitigation.model_validate(result)
    assert len(result["wheel_modes"]) == 2
    for k, mode in enumerate(modes):
        own = {field: v for field, v in mode.items() if field != "label"}
        single = {"preset": "meehan2020", "wheel": own}
        alone = (await _post(client, "/mitigate", single)).json()
        got = result["wheel_modes"][k]
        assert got["index"] == k + 1
        assert got["growth_rate"] == pytest.approx(alone["growth_rate"], rel=1e-12)
        by_name = {lv["lever"]: lv for lv in alone["levers"]}
        for lever in got["levers"]:
            expected = by_name[lever["lever"]]
            if lever["lever"] == "wheel_damping":
                assert lever["field"] == f"wheel.modes.{k}.damping"
            assert (lever["threshold"] is None) == (expected["threshold"] is None)
            if lever["threshold"] is not None:
                assert lever["threshold"] == pytest.approx(expected["threshold"], rel=1e-12)
    dominant = result["wheel_mode"] - 1
    assert result["growth_rate"] == result["wheel_modes"][dominant]["growth_rate"]
    assert result["growth_rate"] == max(m["growth_rate"] for m in result["wheel_modes"])


async def test_a_wheel_of_several_modes_is_stopped_when_every_mode_is(
    client: httpx.AsyncClient,
) -> None:
    # The wheel's levers change the wheel's verdict, its modes' largest growth: each put back
    # (into every mode; the damper into the dominant mode) gives the other verdict there.
    case = _case(**{"contact.angle": 0.08})
    wheel = case["wheel"]
    case["wheel"] = {
        "position": wheel["position"],
        "modes": [
            {"mass": wheel["mass"], "damping": wheel["damping"], "stiffness": wheel["stiffness"]},
            {"mass": 74.5, "damping": 60.0, "stiffness": 3.0e9},
        ],
    }
    prediction = (await _post(client, "/predict", case)).json()
    answer = (await _post(client, "/mitigate", case)).json()
    assert answer["squeal"] and all(m["squeal"] for m in answer["wheel_modes"])
    dominant = answer["wheel_mode"] - 1
    checked = 0
    for lever in answer["levers"]:
        if not lever["feasible"]:
            continue
        if lever["lever"] == "wheel_damping":
            assert lever["field"] == f"wheel.modes.{dominant}.damping"
            moved = copy.deepcopy(case)
            moved["wheel"]["modes"][dominant]["damping"] = lever["threshold"]
        else:
            moved = _moved(case, lever["lever"], lever["threshold"], prediction["creep"])
        after = (await _post(client, "/predict", moved)).json()
        assert not after["squeal"], lever
        assert not any(m["squeal"] for m in after["wheel_modes"]), lever
        assert abs(after["growth_rate"]) <= 1e-7 * abs(prediction["growth_rate"]) + 1e-7, lever
        checked += 1
    assert checked >= 3
    # One mode's damper cannot quiet a wheel whose other mode squeals on.
    by_name = {lv["lever"]: lv for lv in answer["levers"]}
    assert not by_name["wheel_damping"]["feasible"]


async def test_a_batch_counts_every_wheel_mode_against_the_limit(
    client: httpx.AsyncClient, setting: Any
) -> None:
    # Each mode is searched and answered: 2 cases of 2 modes are 4 against a limit of 3.
    setting("max_batch_cases", "3")
    wheel = MEEHAN2020["wheel"]
    mode = {"mass": wheel["mass"], "damping": wheel["damping"], "stiffness": wheel["stiffness"]}
    case = {"preset": "meehan2020", "wheel": {"modes": [mode, mode]}}
    refused = await _post(client, "/mitigate/batch", {"cases": [case, case]})
    assert refused.status_code == 413
    assert refused.headers["content-type"] == "application/problem+json"
    assert "4 wheel modes" in refused.json()["detail"]
    accepted = await _post(client, "/mitigate/batch", {"cases": [case]})
    assert accepted.status_code == 200
