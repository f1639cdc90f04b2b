"""httpx contract tests of the HTTP API, pinned to docs/MODEL.md §8."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import AsyncIterator
from typing import Any

import httpx
import pytest

from conftest import Setting
from service.schemas import Prediction, Stability
from service.settings import get_settings

pytestmark = pytest.mark.anyio


async def post(client: httpx.AsyncClient, url: str, body: Any, **kw: Any) -> httpx.Response:
    content = body if isinstance(body, (bytes, str)) else json.dumps(body)
    headers = {"content-type": "application/json", **kw.pop("headers", {})}
    return await client.post(url, content=content, headers=headers, **kw)


# ------------------------------------------------------------------ contract


async def test_predict_table1(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict", {"preset": "meehan2020"})
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    body = r.json()
    # Source: Table 1 / docs/MODEL.md §8: k_z1 0.380, k_z2 -0.030 (reading 0.3801, -0.0301),
    # c_s1 = c_w = 103 N·s/m at θ_c = 0.
    assert body["creep"]["slip_slope"] == pytest.approx(0.3801, abs=5e-5)
    assert body["creep"]["sliding_slope"] == pytest.approx(-0.0301, abs=5e-5)
    assert body["modal_damping"] == pytest.approx(103.0)
    assert body["regime"] == "uncoupled" and body["coupling_effect"] == "none"
    assert body["squeal"] is True and body["mode"] == 1
    assert body["scope"]["amplitude_status"] == "solved"
    assert body["scope"]["within_creep_model"] is True


@pytest.mark.parametrize(
    ("attack", "simulated", "closed_form"),
    [(0.012, 1.859, 1.327), (0.0281, -0.019, 0.259)],
    ids=["12-mrad", "28.1-mrad"],
)
async def test_predict_growth_is_the_simulated_growth(
    client: httpx.AsyncClient, attack: float, simulated: float, closed_form: float
) -> None:
    # Source: docs/MODEL.md §4a, Table 1 at θ_c = 0: the nonlinear simulation grows at
    # 1.859/s at 12 mrad and decays at 0.019/s at 28.1 mrad, where the closed form (19)
    # gives 1.327/s and +0.259/s (and calls squeal). Tolerance 1 % (12 mrad), 0.003/s.
    body = {"preset": "meehan2020", "operation": {"angle_of_attack": attack}}
    r = (await post(client, "/predict", body)).json()
    assert r["growth_rate"] == pytest.approx(simulated, rel=0.01, abs=0.003)
    assert r["squeal"] is (simulated > 0)
    assert r["closed_form"]["growth_rate"] == pytest.approx(closed_form, abs=0.001)
    assert r["closed_form"]["squeal"] is True
    codes = {w["code"] for w in r["scope"]["warnings"]}
    assert ("closed_form_disagrees" in codes) is (simulated < 0)
    if simulated < 0:
        assert r["scope"]["amplitude_status"] == "no_squeal" and r["velocity_amplitude"] == 0
    stability = (await post(client, "/stability", body)).json()
    op = stability["operating_point"]
    assert op["squeal"] is r["squeal"] and max(op["growth_rates"]) == r["growth_rate"]
    assert stability["closed_form"] == r["closed_form"]


async def test_predict_viscous_coupling(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict", {"preset": "meehan2020", "contact": {"angle": 0.16}})
    body = r.json()
    # Source: paper c_s1 = -490.3, reading -484.7 N·s/m (tolerance 0.1); squeal at 1102 Hz
    # (tolerance 1 Hz).
    assert body["modal_damping"] == pytest.approx(-484.7, abs=0.1)
    assert body["frequency"] == pytest.approx(1102, abs=1.0)
    assert body["regime"] == "viscous_coupling" and body["coupling_effect"] == "amplifying"
    base = (await post(client, "/predict", {"preset": "meehan2020"})).json()
    assert 4.0 < body["spl"] - base["spl"] < 6.0  # "up to about 5 dB"


async def test_predict_inner_wheel_suppressed(client: httpx.AsyncClient) -> None:
    r = await post(
        client, "/predict", {"preset": "meehan2020-viscous", "wheel": {"position": "leading_inner"}}
    )
    body = r.json()
    assert body["squeal"] is False and body["velocity_amplitude"] == 0.0 and body["spl"] is None
    assert body["coupling_effect"] == "decaying"


async def test_predict_stiffness_case_is_out_of_scope(client: httpx.AsyncClient) -> None:
    body = (await post(client, "/predict", {"preset": "meehan2020-stiffness"})).json()
    assert body["regime"] == "stiffness_coupling" and body["squeal"] is True
    assert body["velocity_amplitude"] is None and body["spl"] is None
    assert body["scope"]["amplitude_status"] == "unbounded"
    codes = {w["code"] for w in body["scope"]["warnings"]}
    assert {"unbounded", "stiffness_coupling"} <= codes
    # Source: paper c_s1- = -3.05e4, reading -3.04e4 N·s/m; tolerance 0.5 %.
    assert body["modal_damping"] == pytest.approx(-3.04e4, rel=5e-3)


async def test_stability_viscous(client: httpx.AsyncClient) -> None:
    body = (await post(client, "/stability", {"preset": "meehan2020-viscous"})).json()
    # Source: Meehan (2020) §3.1: 1097 Hz and 1309 Hz (docs/MODEL.md §8 reading 1097.1, 1308.9).
    assert body["uncoupled_frequencies"]["wheel"] == pytest.approx(1097.1, abs=0.05)
    assert body["uncoupled_frequencies"]["rail"] == pytest.approx(1308.9, abs=0.05)
    assert body["regime"] == "viscous_coupling" and body["discriminant"] > 0
    assert [m["index"] for m in body["modes"]] == [1, 2]
    mode1 = body["modes"][0]
    assert mode1["modal_damping"] == pytest.approx(-484.7, abs=0.1)
    assert mode1["modal_damping_pair"] is None and mode1["forcing_factor"] == 1.0
    # The closed-form growth agrees with the exact eigenvalue analysis to 2 %.
    assert mode1["growth_rate"] == pytest.approx(max(body["exact"]["growth_rates"]), rel=0.02)
    assert body["exact"]["frequencies"][0] == pytest.approx(mode1["frequency"], rel=1e-3)


async def test_stability_stiffness(client: httpx.AsyncClient) -> None:
    body = (await post(client, "/stability", {"preset": "meehan2020-stiffness"})).json()
    assert body["regime"] == "stiffness_coupling" and body["discriminant"] < 0
    mode1 = body["modes"][0]
    minus, plus = mode1["modal_damping_pair"]
    assert minus == pytest.approx(-3.04e4, rel=5e-3) and plus > 0
    assert mode1["modal_damping"] == minus
    grow, decay = mode1["growth_rate_pair"]
    exact = sorted(body["exact"]["growth_rates"])
    assert grow == pytest.approx(exact[1], rel=5e-3)
    assert decay == pytest.approx(exact[0], rel=0.02)
    # Source: docs/MODEL.md §8: (30) gives 52.3 kN·s/m (paper 52.4); tolerance 0.5 %.
    assert body["optimum"]["max_stiffness_coupling_damping"] == pytest.approx(52.3e3, rel=5e-3)


async def test_stability_optimum_angle(client: httpx.AsyncClient) -> None:
    body = (await post(client, "/stability", {"preset": "meehan2020"})).json()
    # Source: docs/MODEL.md §8: q = ½ atan μ ≈ 9.15° for maximum viscous amplification.
    assert math.degrees(body["optimum"]["mode_angle"]) == pytest.approx(9.15, abs=0.01)
    assert body["optimum"]["decay_mode_angle"] == pytest.approx(math.pi / 2)
    assert body["non_proportionality"] == 0.0
    inner = (
        await post(
            client, "/stability", {"preset": "meehan2020", "wheel": {"position": "leading_inner"}}
        )
    ).json()
    assert inner["optimum"]["mode_angle"] is None


async def test_presets(client: httpx.AsyncClient) -> None:
    listed = (await client.get("/presets")).json()["presets"]
    names = {p["name"] for p in listed}
    assert {"meehan2020", "meehan2020-stiffness"} <= names
    one = (await client.get("/presets/meehan2020-stiffness")).json()
    rail = one["case"]["rail"]
    assert rail["vertical"]["mass"] == pytest.approx(57.6 * 1.35)
    assert rail["lateral"]["damping"] == pytest.approx(1.547e4 * 0.05)
    table = (await client.get("/presets/meehan2020")).json()["case"]
    assert table["contact"]["angle"] == 0.0 and table["wheel"]["mass"] == 74.5
    # A preset body predicts the same as the preset name.
    by_name = (await post(client, "/predict", {"preset": "meehan2020"})).json()
    by_body = (await post(client, "/predict", table)).json()
    assert by_name == by_body


async def test_flat_rail_and_mode_angle(client: httpx.AsyncClient) -> None:
    # A rail in the contact direction equals the rotated one at the same values.
    rotated = (await post(client, "/stability", {"preset": "meehan2020-viscous"})).json()
    m_r = 57.6 * math.cos(0.16) ** 2 + 14.4 * math.sin(0.16) ** 2
    c_r = 2.21e4 * math.cos(0.16) ** 2 + 1.547e4 * math.sin(0.16) ** 2
    k_r = 2.754e9 * math.cos(0.16) ** 2 + 6.885e8 * math.sin(0.16) ** 2
    flat = (
        await post(
            client,
            "/stability",
            {
                "preset": "meehan2020-viscous",
                "rail": {"mass": m_r, "damping": c_r, "stiffness": k_r},
            },
        )
    ).json()
    assert flat["modes"][0]["modal_damping"] == pytest.approx(
        rotated["modes"][0]["modal_damping"], rel=1e-12
    )
    # A non-axial wheel mode at θ_c = 0 (the paper's q = 2.5° case) couples the modes.
    skew = (
        await post(
            client, "/predict", {"preset": "meehan2020", "wheel": {"mode_angle": math.radians(2.5)}}
        )
    ).json()
    assert skew["regime"] == "viscous_coupling" and skew["coupling_effect"] == "amplifying"


async def test_batch_json_in_order(client: httpx.AsyncClient) -> None:
    angles = [0.0, 0.16, 0.05, 0.4]
    cases = [{"preset": "meehan2020", "contact": {"angle": a}} for a in angles]
    r = await post(client, "/predict/batch", {"cases": cases})
    results = r.json()["results"]
    assert len(results) == 4
    for angle, result in zip(angles, results, strict=True):
        single = (
            await post(client, "/predict", {"preset": "meehan2020", "contact": {"angle": angle}})
        ).json()
        assert result == single


async def test_batch_mixed_presets_and_full_cases(client: httpx.AsyncClient) -> None:
    full = (await client.get("/presets/meehan2020")).json()["case"]
    cases = [
        full,
        {"preset": "meehan2020-stiffness"},
        {**full, "contact": {**full["contact"], "angle": 0.16}},
    ]
    results = (await post(client, "/predict/batch", {"cases": cases})).json()["results"]
    assert [r["regime"] for r in results] == ["uncoupled", "stiffness_coupling", "viscous_coupling"]


async def test_batch_csv_both_ways(client: httpx.AsyncClient) -> None:
    text = "preset,contact.angle,wheel.position\nmeehan2020,0,\nmeehan2020,0.16,leading_inner\n"
    r = await client.post("/predict/batch", content=text, headers={"content-type": "text/csv"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert [row["regime"] for row in rows] == ["uncoupled", "viscous_coupling"]
    assert rows[1]["squeal"] == "false" and rows[1]["spl"] == ""
    # JSON in, CSV out by Accept; CSV in, JSON out by Accept.
    r = await post(
        client,
        "/predict/batch",
        {"cases": [{"preset": "meehan2020"}]},
        headers={"accept": "text/csv"},
    )
    assert r.headers["content-type"].startswith("text/csv")
    r = await client.post(
        "/predict/batch",
        content=text,
        headers={"content-type": "text/csv", "accept": "application/json"},
    )
    assert r.json()["results"][1]["regime"] == "viscous_coupling"


async def test_openapi_operation_ids(client: httpx.AsyncClient) -> None:
    spec = (await client.get("/openapi.json")).json()
    ids = {op["operationId"] for path in spec["paths"].values() for op in path.values()}
    assert {"predict", "predict_batch", "stability", "list_presets", "get_preset"} <= ids
    assert "Case" in spec["components"]["schemas"]


# ------------------------------------------------------------------ bad input

BAD_422 = [
    ('{"preset":"meehan2020","wheel":{"mass":NaN}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"mass":Infinity}}', "wheel.mass"),
    ('{"preset":"meehan2020","contact":{"normal_load":-Infinity}}', "contact.normal_load"),
    ('{"preset":"meehan2020","wheel":{"mass":1e400}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"mass":0}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"mass":-74.5}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"stiffness":0}}', "wheel.stiffness"),
    ('{"preset":"meehan2020","contact":{"stiffness":-1}}', "contact.stiffness"),
    ('{"preset":"meehan2020","contact":{"normal_load":0}}', "contact.normal_load"),
    ('{"preset":"meehan2020","operation":{"rolling_speed":0}}', "operation.rolling_speed"),
    ('{"preset":"meehan2020","wheel":{"damping":-1}}', "wheel.damping"),
    ('{"preset":"meehan2020","rail":{"vertical":{"damping":-5}}}', "rail.vertical.damping"),
    ('{"preset":"meehan2020","rail":{"mass":-5,"damping":1,"stiffness":1}}', "rail.mass"),
    ('{"preset":"meehan2020","contact":{"angle":-0.1}}', "contact.angle"),
    ('{"preset":"meehan2020","contact":{"angle":1.6}}', "contact.angle"),
    ('{"preset":"meehan2020","wheel":{"mode_angle":2}}', "wheel.mode_angle"),
    ('{"preset":"meehan2020","operation":{"angle_of_attack":-0.01}}', "operation.angle_of_attack"),
    ('{"preset":"meehan2020","wheel":{"mas":74.5}}', "wheel.mas"),
    ('{"preset":"meehan2020","colour":"red"}', "colour"),
    ('{"preset":"meehan2020","wheel":{"mass":"74.5"}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"mass":true}}', "wheel.mass"),
    ('{"preset":"meehan2020","wheel":{"position":"leading_middle"}}', "wheel.position"),
    ('{"preset":"meehan2020","wheel":[1,2]}', "wheel"),
    ('{"preset":"meehan2020","rail":{"mass":50,"vertical":{"mass":50}}}', "rail"),
    ('{"wheel":{"mass":74.5}}', "wheel.damping"),
    ('{"preset":"meehan2020","rail":{"mass":50}}', "rail.damping"),
    ("[1,2]", "(body)"),
]


@pytest.mark.parametrize("url", ["/predict", "/stability"])
@pytest.mark.parametrize(("body", "field"), BAD_422)
async def test_invalid_input_is_a_422_problem(
    client: httpx.AsyncClient, url: str, body: str, field: str
) -> None:
    r = await post(client, url, body)
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    problem = r.json()
    assert problem["status"] == 422 and problem["title"]
    assert field in [e["field"] for e in problem["errors"]]
    assert field in problem["detail"]


@pytest.mark.parametrize(("body", "field"), BAD_422[:-1])
async def test_batch_errors_name_the_case(client: httpx.AsyncClient, body: str, field: str) -> None:
    text = '{"cases":[{"preset":"meehan2020"},' + body + "]}"
    r = await post(client, "/predict/batch", text)
    assert r.status_code == 422, r.text
    assert f"cases.1.{field}" in [e["field"] for e in r.json()["errors"]]


async def test_malformed_json_is_400(client: httpx.AsyncClient) -> None:
    for body in ('{"preset": "meehan2020"', "not json", '{"a":}'):
        r = await post(client, "/predict", body)
        assert r.status_code == 400 and r.headers["content-type"] == "application/problem+json"
        r = await post(client, "/predict/batch", body)
        assert r.status_code == 400


async def test_unknown_preset_is_404(client: httpx.AsyncClient) -> None:
    for r in (
        await post(client, "/predict", {"preset": "nope"}),
        await post(client, "/predict/batch", {"cases": [{"preset": "nope"}]}),
        await client.get("/presets/nope"),
    ):
        assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"
        assert "nope" in r.json()["detail"]


async def test_batch_over_the_limit_is_413(client: httpx.AsyncClient) -> None:
    limit = get_settings().max_batch_cases
    cases = [{"preset": "meehan2020"}] * (limit + 1)
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 413 and str(limit) in r.json()["detail"]
    header = "preset\n" + "meehan2020\n" * (limit + 1)
    r = await client.post("/predict/batch", content=header, headers={"content-type": "text/csv"})
    assert r.status_code == 413


async def test_body_over_the_size_limit_is_413(client: httpx.AsyncClient, setting: Setting) -> None:
    setting("max_body_bytes", "2048")
    big = {"cases": [{"preset": "meehan2020"}] * 200}
    r = await post(client, "/predict/batch", big)
    assert r.status_code == 413
    # Without Content-Length (chunked upload) the limit holds while streaming.

    async def chunks() -> AsyncIterator[bytes]:
        data = json.dumps(big).encode()
        for i in range(0, len(data), 512):
            yield data[i : i + 512]

    r = await client.post(
        "/predict/batch", content=chunks(), headers={"content-type": "application/json"}
    )
    assert r.status_code == 413


async def test_other_bad_requests(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict/batch", {"cases": []})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "cases"
    r = await post(
        client, "/predict", {"preset": "meehan2020"}, headers={"content-type": "application/xml"}
    )
    assert r.status_code == 415
    r = await client.post(
        "/predict/batch", content="preset\nmeehan2020,extra\n", headers={"content-type": "text/csv"}
    )
    assert r.status_code == 400
    r = await client.post(
        "/predict/batch", content="wheel.mass\nheavy\n", headers={"content-type": "text/csv"}
    )
    # A CSV body's errors name the line (the header is line 1) and the column.
    error = r.json()["errors"][0]
    assert r.status_code == 422 and (error["line"], error["column"]) == ("2", "wheel.mass")
    assert r.json()["detail"].startswith("CSV line 2, column wheel.mass: ")
    r = await client.get("/predict")
    assert r.status_code == 405 and r.headers["content-type"] == "application/problem+json"
    r = await client.get("/nowhere")
    assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"
    r = await post(client, "/predict", b"")
    assert r.status_code == 400


@pytest.mark.parametrize(
    "case",
    [
        {
            "preset": "meehan2020",
            "contact": {"angle": math.pi / 2},
            "wheel": {"damping": 0},
            "rail": {"vertical": {"damping": 0}},
        },
        {"preset": "meehan2020", "wheel": {"mode_angle": 0.0}, "contact": {"angle": 0.3}},
        {"preset": "meehan2020-stiffness", "operation": {"angle_of_attack": 0.005}},
    ],
    ids=["right-angle-undamped", "one-way-coupling", "stiffness-slip"],
)
async def test_extreme_answers_match_the_response_schema(
    client: httpx.AsyncClient, case: dict[str, Any]
) -> None:
    # The hot paths encode without FastAPI's response check: their answers must still be
    # what the schema promises (a non-nullable number is never null, nor NaN).
    for url, model in (("/predict", Prediction), ("/stability", Stability)):
        r = await post(client, url, case)
        assert r.status_code == 200, r.text
        model.model_validate_json(r.content)
        assert "NaN" not in r.text and "Infinity" not in r.text


@pytest.mark.parametrize(
    ("url", "batch"),
    [
        ("/predict", "/predict/batch"),
        ("/stability", "/predict/batch"),
        ("/simulate", "/predict/batch"),
        ("/mitigate", "/mitigate/batch"),
    ],
)
async def test_csv_on_a_single_case_endpoint_is_415(
    client: httpx.AsyncClient, url: str, batch: str
) -> None:
    r = await client.post(url, content="preset\nmeehan2020\n", headers={"content-type": "text/csv"})
    assert r.status_code == 415 and r.headers["content-type"] == "application/problem+json"
    assert batch in r.json()["detail"]


async def test_405_says_what_is_allowed(client: httpx.AsyncClient) -> None:
    for method, url, allowed in (
        ("GET", "/predict", "POST"),
        ("PUT", "/simulate/x", "DELETE, GET"),
        ("POST", "/docs", "GET"),
        ("DELETE", "/openapi.json", "GET, HEAD"),
    ):
        r = await client.request(method, url)
        assert r.status_code == 405 and r.headers["content-type"] == "application/problem+json"
        assert r.headers["allow"] == allowed
        assert r.json()["title"] == "Method Not Allowed"


def test_every_status_has_a_title() -> None:
    from service.problems import ProblemError

    for status in (400, 401, 404, 405, 406, 409, 413, 415, 422, 429, 500, 503):
        assert ProblemError(status, "x").title not in ("", "Error")


async def test_every_error_answer_is_declared_as_a_problem(client: httpx.AsyncClient) -> None:
    spec = (await client.get("/openapi.json")).json()
    problem = {"$ref": "#/components/schemas/Problem"}
    for path, operations in spec["paths"].items():
        for method, operation in operations.items():
            for code, response in operation["responses"].items():
                if code[0] in "45":
                    assert response["content"] == {
                        "application/problem+json": {"schema": problem}
                    }, (path, method, code)
    assert "HTTPValidationError" not in spec["components"]["schemas"]


async def test_edges_that_used_to_fail_with_500(client: httpx.AsyncClient) -> None:
    # A CSV cell beyond the csv module's field limit is the caller's malformed CSV.
    body = "preset,wheel.mass\nmeehan2020," + "1" * 200_000 + "\n"
    r = await client.post("/predict/batch", content=body, headers={"content-type": "text/csv"})
    assert r.status_code == 400 and "CSV line 2" in r.json()["detail"]
    # An offset beyond SQLite's integers is a 422 naming the parameter, not an overflow.
    r = await client.get("/simulate", params={"offset": 9223372036854775808})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    assert "offset" in r.json()["detail"]


@pytest.mark.parametrize(
    ("url", "case", "field", "words"),
    [
        ("/stability", {"wheel": {"mass": 1e-300}}, "wheel.mass", "kg"),
        ("/predict", {"wheel": {"stiffness": 1e200}}, "wheel.stiffness", "N/m"),
        ("/predict", {"contact": {"stiffness": 1e300, "angle": 0.16}}, "contact.stiffness", "N/m"),
        ("/predict", {"wheel": {"mass": 1e-20}}, "wheel.mass", "[0.1, 10000] kg"),
        ("/predict", {"wheel": {"mass": 1e308}}, "wheel.mass", "kg"),
        ("/predict", {"operation": {"angle_of_attack": 0.9}}, "operation.angle_of_attack", "51.6°"),
        ("/simulate", {"creep": {"static_friction": 1e16}}, "creep.static_friction", "(0, 2]"),
        ("/simulate", {"wheel": {"stiffness": 5e-324}}, "wheel.stiffness", "N/m"),
        (
            "/simulate",
            {"simulation": {"initial_velocity": -1e308}},
            "simulation.initial_velocity",
            "m/s",
        ),
        (
            "/simulate",
            {"simulation": {"initial_velocity": 1e300}},
            "simulation.initial_velocity",
            "[-10, 10] m/s",
        ),
    ],
)
async def test_out_of_range_numbers_are_422_with_unit_and_range(
    client: httpx.AsyncClient, url: str, case: dict[str, Any], field: str, words: str
) -> None:
    # Each of these used to answer a 500, a "no squeal" that was never computed, or a job
    # that ran forever or failed in the worker; the bounds are physically wide.
    r = await post(client, url, {"preset": "meehan2020", **case})
    assert r.status_code == 422, r.text
    problem = r.json()
    assert problem["errors"][0]["field"] == field
    assert problem["detail"].startswith(f"{field}: ") and words in problem["detail"]


@pytest.mark.parametrize(
    ("case", "code"),
    [
        ({"operation": {"rolling_speed": 70.0}}, "high_speed"),
        ({"creep": {"static_friction": 1.5}}, "high_friction"),
        ({"wheel": {"stiffness": 1e6}}, "wheel_frequency"),  # 18 Hz
        ({"rail": {"mass": 50.0, "damping": 2e4, "stiffness": 1e12}}, "rail_frequency"),
    ],
)
async def test_legal_but_unusual_values_are_flagged(
    client: httpx.AsyncClient, case: dict[str, Any], code: str
) -> None:
    body = (await post(client, "/predict", {"preset": "meehan2020", **case})).json()
    assert code in {w["code"] for w in body["scope"]["warnings"]}
    plain = (await post(client, "/predict", {"preset": "meehan2020"})).json()
    assert plain["scope"]["warnings"] == []


async def test_the_spec_request_examples_are_accepted(client: httpx.AsyncClient) -> None:
    spec = (await client.get("/openapi.json")).json()
    tried = 0
    for path, operations in spec["paths"].items():
        for method, operation in operations.items():
            content = operation.get("requestBody", {}).get("content", {})
            for example in content.get("application/json", {}).get("examples", {}).values():
                r = await client.request(method, path, json=example["value"])
                assert r.status_code in (200, 202), (path, r.text)
                tried += 1
    assert tried >= 13  # four for each single-case operation, one batch


async def test_the_docs_load_nothing_from_another_host(client: httpx.AsyncClient) -> None:
    import re

    for page in ("/docs", "/redoc"):
        r = await client.get(page)
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
        sources = re.findall(r'(?:src|href)="([^"]+)"', r.text)
        assert sources and not [s for s in sources if "://" in s], sources
        for source in sources:
            asset = await client.get(source)
            assert asset.status_code == 200 and len(asset.content) > 1000, source


async def test_a_body_that_does_not_arrive_in_time_is_408(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    import asyncio

    setting("body_timeout", "0.2")

    async def stalled() -> AsyncIterator[bytes]:
        yield b'{"preset": '
        await asyncio.sleep(1.0)  # a sender that stalls past the timeout
        yield b'"meehan2020"}'

    r = await client.post(
        "/predict", content=stalled(), headers={"content-type": "application/json"}
    )
    assert r.status_code == 408 and r.headers["content-type"] == "application/problem+json"
    assert "SQUEAL_BODY_TIMEOUT" in r.json()["detail"]


DIVERGENT = {
    "preset": "meehan2020",
    "wheel": {"stiffness": 1e3},
    "contact": {"stiffness": 1e11, "angle": 0.16},
}


@pytest.mark.parametrize("url", ["/predict", "/stability"])
async def test_a_statically_divergent_structure_has_no_prediction(
    client: httpx.AsyncClient, url: str
) -> None:
    # Every field inside its range, but k_H f = 1e11 × (−0.027) swamps k_w = 1e3 N/m: the
    # wheel mode has no frequency (the previous release answered squeal at 0 Hz).
    r = await post(client, url, DIVERGENT)
    assert r.status_code == 422, r.text
    [error] = r.json()["errors"]
    assert error["field"] == "(body)" and error["type"] == "statically_divergent"
    assert "wheel.stiffness" in error["message"]


@pytest.mark.parametrize(
    ("case", "kind"),
    [
        (  # the creep's negative damping beyond the wheel mode's critical damping
            {
                "preset": "meehan2020",
                "wheel": {"stiffness": 1e8, "mass": 10},
                "contact": {"normal_load": 1e5},
                "creep": {"contact_parameter": 3e7},
                "operation": {"rolling_speed": 4.3},
            },
            "non_oscillatory_growth",
        ),
        (  # (15) extrapolated past zero friction at ξ_o
            {
                "preset": "meehan2020",
                "creep": {"slip_slope": 0.38, "sliding_slope": -0.5, "critical_creep": 0.002},
            },
            "negative_friction",
        ),
    ],
    ids=["non-oscillatory", "negative-friction"],
)
@pytest.mark.parametrize("url", ["/predict", "/stability"])
async def test_cases_without_a_tonal_squeal_to_predict_are_refused(
    client: httpx.AsyncClient, url: str, case: dict, kind: str
) -> None:
    # The previous release answered the first with squeal at 0 Hz and a level of 103 dB.
    r = await post(client, url, case)
    assert r.status_code == 422, r.text
    assert [e["type"] for e in r.json()["errors"]] == [kind]


async def test_a_soft_wheel_the_rail_still_holds_is_predicted(client: httpx.AsyncClient) -> None:
    # ω_w² < 0 (k_H f outweighs k_w) yet both eigenvalues of K φ = λ M φ are positive: the
    # structure vibrates, so it is predicted; only the uncoupled wheel frequency is absent.
    case = {
        "preset": "meehan2020",
        "wheel": {"stiffness": 1e9, "mode_angle": 0.3},
        "rail": {"mass": 56.5, "damping": 2.2e4, "stiffness": 0},
        "contact": {"stiffness": 1e11},
        "creep": {"static_friction": 2},
    }
    assert (await post(client, "/predict", case)).status_code == 200
    r = await post(client, "/stability", case)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["uncoupled_frequencies"]["wheel"] is None
    assert body["optimum"]["max_stiffness_coupling_damping"] is None


async def test_a_batch_names_the_cases_without_a_prediction(client: httpx.AsyncClient) -> None:
    body = {"cases": [{"preset": "meehan2020"}, DIVERGENT, {"preset": "meehan2020"}, DIVERGENT]}
    r = await post(client, "/predict/batch", body)
    assert r.status_code == 422
    assert [e["field"] for e in r.json()["errors"]] == ["cases.1", "cases.3"]


def test_a_non_finite_output_is_never_an_answer() -> None:
    # No case inside the bounds is known to produce one (50,000 random corner cases did
    # not); the guard stands for the case nobody found.
    import numpy as np

    from domain.batch import CaseBatch
    from domain.parameters import MEEHAN2020
    from domain.prediction import predict
    from service.problems import ProblemError
    from service.responses import require_computed

    p = predict(CaseBatch.from_case(MEEHAN2020, contact_angle=[0.0, 0.16, 0.3]))
    require_computed(p, "cases.")
    # A load the schema would refuse (NaN) stands for the case nobody found: the compiled
    # loop flags its non-finite outputs.
    broken = predict(
        CaseBatch.from_case(
            MEEHAN2020, contact_angle=[0.0, 0.16, 0.3], normal_load=[1e3, np.nan, 1e3]
        )
    )
    assert np.isnan(broken.growth_rate[1]) or np.isnan(broken.friction[1])
    with pytest.raises(ProblemError) as caught:
        require_computed(broken, "cases.")
    assert caught.value.status == 422
    [error] = caught.value.errors or []
    assert error["field"] == "cases.1" and error["type"] == "not_computed"
    assert "no finite answer" in error["message"]


@pytest.mark.slow  # the simulation engine
async def test_amplitude_simulate_gives_the_stiffness_case_a_level(
    client: httpx.AsyncClient,
) -> None:
    case = {"preset": "meehan2020-stiffness"}
    plain = (await post(client, "/predict", case)).json()
    assert plain["amplitude_source"] is None and plain["velocity_amplitude"] is None
    r = await post(client, "/predict?amplitude=simulate", case)
    assert r.status_code == 200, r.text
    body = r.json()
    # Source: Meehan (2020) §3.2, Fig. 8: the simulated amplitude approaches 0.4 m/s.
    assert body["amplitude_source"] == "simulation"
    assert body["velocity_amplitude"] == pytest.approx(0.4, rel=0.05)
    assert body["spl"] == pytest.approx(20 * math.log10(body["velocity_amplitude"]) + 130)
    assert body["scope"]["amplitude_status"] == "unbounded"  # the analytical status stays
    # A case (23) answers keeps its energy-balance level.
    table1 = (await post(client, "/predict?amplitude=simulate", {"preset": "meehan2020"})).json()
    assert table1["amplitude_source"] == "energy_balance"


@pytest.mark.slow  # the simulation engine
async def test_simulated_levels_are_bounded_per_request(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    setting("max_simulated_cases", "1")
    stiff = {"preset": "meehan2020-stiffness"}
    body = {"cases": [stiff, {"preset": "meehan2020"}, stiff]}
    r = await post(client, "/predict/batch?amplitude=simulate", body)
    assert r.status_code == 200, r.text
    first, table1, last = r.json()["results"]
    assert first["amplitude_source"] == "simulation"
    assert table1["amplitude_source"] == "energy_balance"
    assert last["amplitude_source"] is None and last["velocity_amplitude"] is None
    assert "level_not_simulated" in {w["code"] for w in last["scope"]["warnings"]}


@pytest.mark.parametrize(
    ("case", "code"),
    [
        (  # the engine integrates the de Beer curve, not the case's bilinear law
            {
                "preset": "meehan2020-stiffness",
                "creep": {"slip_slope": 0.38, "sliding_slope": -0.05},
            },
            "simulation_refused",
        ),
        (  # cos q = 0 divides the creepage (6)
            {
                "preset": "meehan2020",
                "wheel": {"mode_angle": 1.5707963267948966, "damping": 0},
                "rail": {"mass": 50, "damping": 0, "stiffness": 1e9},
                "creep": {"critical_creep": 0.05},
            },
            "simulation_refused",
        ),
        (  # 12 kHz growing at 0.07/s: no run settles within 10 s, so none is started
            {
                "preset": "meehan2020",
                "wheel": {"stiffness": 4.235e11, "damping": 240},
                "creep": {"critical_creep": 0.05},
            },
            "simulation_unsettled",
        ),
    ],
    ids=["bilinear", "right-angle", "too-slow"],
)
async def test_cases_the_engine_cannot_settle_keep_no_simulated_level(
    client: httpx.AsyncClient, case: dict, code: str
) -> None:
    r = await post(client, "/predict?amplitude=simulate", case)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["squeal"] is True and body["amplitude_source"] != "simulation"
    assert code in {w["code"] for w in body["scope"]["warnings"]}


async def test_an_unknown_amplitude_source_is_a_422(client: httpx.AsyncClient) -> None:
    r = await post(client, "/predict?amplitude=guess", {"preset": "meehan2020"})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    assert r.json()["errors"][0]["field"] == "query.amplitude"
