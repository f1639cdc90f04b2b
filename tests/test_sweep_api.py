"""POST /sweep: every grid point answers as /predict/batch (and /stability) answer the same
case, in the grid's shape and order; its CSV is the long form of the same numbers; its plots
parse and name their axes; bad axes are problems naming the field, its unit and range."""

from __future__ import annotations

import csv
import io
import itertools
import json
import struct
import threading
import xml.etree.ElementTree as ET
from typing import Any

import httpx
import numpy as np
import pytest

from service.schemas import SWEEP_PREDICTION_OUTPUTS, SWEEP_STABILITY_OUTPUTS

pytestmark = pytest.mark.anyio

SVG_NS = "{http://www.w3.org/2000/svg}"


async def post(client: httpx.AsyncClient, url: str, body: Any, **headers: str) -> httpx.Response:
    return await client.post(
        url, content=json.dumps(body), headers={"content-type": "application/json", **headers}
    )


def leaf(record: dict[str, Any], path: str) -> Any:
    node: Any = record
    for key in path.split("."):
        node = node[int(key)] if isinstance(node, list) else node[key]
    return node


def with_leaf(case: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = json.loads(json.dumps(case))
    node = out
    *heads, last = path.split(".")
    for head in heads:
        node = node.setdefault(head, {})
    node[last] = value
    return out


def warning_codes(record: dict[str, Any]) -> list[str]:
    return [w["code"] for w in record["scope"]["warnings"]]


async def batch_records(client: httpx.AsyncClient, cases: list[dict[str, Any]]) -> list[Any]:
    r = await post(client, "/predict/batch", {"cases": cases})
    assert r.status_code == 200, r.text
    return list(r.json()["results"])


def assert_same_as_batch(results: dict[str, Any], records: list[Any], shape: tuple[int, ...]):
    for name in SWEEP_PREDICTION_OUTPUTS:
        grid = np.array(results[name], dtype=object)
        assert grid.shape[: len(shape)] == shape, name
        flat = (
            list(itertools.chain.from_iterable(results[name])) if len(shape) == 2 else results[name]
        )
        for got, record in zip(flat, records, strict=True):
            want = warning_codes(record) if name == "scope.warnings" else leaf(record, name)
            # The same value and the same JSON type (1 is not 1.0, [] is not null).
            assert got == want and type(got) is type(want), (name, got, want)


async def test_a_contact_angle_sweep_is_the_same_cases_through_predict_batch(
    client: httpx.AsyncClient,
) -> None:
    angles = np.linspace(0.0, 0.3, 31).tolist()
    case = {"preset": "meehan2020"}
    r = await post(
        client,
        "/sweep",
        {
            "case": case,
            "axes": [{"field": "contact.angle", "start": 0.0, "stop": 0.3, "num": 31}],
            "outputs": [*SWEEP_PREDICTION_OUTPUTS, "unpredictable"],
        },
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["axes"] == [
        {"field": "contact.angle", "values": angles, "relative": False, "unit": "rad"}
    ]
    records = await batch_records(client, [with_leaf(case, "contact.angle", a) for a in angles])
    assert_same_as_batch(body["results"], records, (31,))
    assert body["results"]["unpredictable"] == [None] * 31
    # Meehan (2020) Fig. 5 / docs/MODEL.md §8: the level peaks near 0.16 rad, about 5 dB up.
    spl = np.array(body["results"]["spl"])
    assert angles[int(np.argmax(spl))] == pytest.approx(0.16, abs=0.011)
    assert spl.max() - spl[0] == pytest.approx(5.3, abs=0.3)


async def test_a_two_axis_sweep_has_the_grid_shape_first_axis_as_rows(
    client: httpx.AsyncClient,
) -> None:
    angles, attacks = [0.0, 0.08, 0.16], [0.004, 0.008, 0.012, 0.02]
    case = {"preset": "meehan2020-viscous", "id": "curve 7"}
    r = await post(
        client,
        "/sweep",
        {
            "case": case,
            "axes": [
                {"field": "contact.angle", "values": angles},
                {"field": "operation.angle_of_attack", "values": attacks},
            ],
            "outputs": list(SWEEP_PREDICTION_OUTPUTS),
        },
    )
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    assert np.array(results["spl"], dtype=float).shape == (3, 4)
    cases = [
        with_leaf(with_leaf(case, "contact.angle", a), "operation.angle_of_attack", t)
        for a in angles
        for t in attacks
    ]
    assert_same_as_batch(results, await batch_records(client, cases), (3, 4))


async def test_stability_outputs_are_those_of_stability(client: httpx.AsyncClient) -> None:
    angles = [0.0, 0.1, 0.16]
    r = await post(
        client,
        "/sweep",
        {
            "case": {"preset": "meehan2020-stiffness"},
            "axes": [{"field": "contact.angle", "values": angles}],
            "outputs": list(SWEEP_STABILITY_OUTPUTS),
        },
    )
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    for i, a in enumerate(angles):
        s = await post(
            client, "/stability", {"preset": "meehan2020-stiffness", "contact": {"angle": a}}
        )
        answer = s.json()
        for name in SWEEP_STABILITY_OUTPUTS:
            head, *rest = name.split(".")
            if head in ("exact", "operating_point"):
                k, field = int(rest[0]), rest[1]
                plural = {"frequency": "frequencies", "growth_rate": "growth_rates"}[field]
                want = answer[head][plural][k]
            else:
                want = leaf(answer, name)
            assert results[name][i] == want, (name, a)


async def test_a_wheel_of_several_modes_answers_with_its_dominant_mode(
    client: httpx.AsyncClient,
) -> None:
    modes = [
        {"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9, "label": "n=2"},
        {"mass": 60.0, "damping": 80.0, "stiffness": 9.0e9, "label": "n=3"},
    ]
    case = {"preset": "meehan2020", "wheel": {"modes": modes}}
    body = {
        "case": case,
        "axes": [
            {"field": "contact.angle", "values": [0.0, 0.1, 0.2]},
            {"field": "wheel.damping", "values": [0.5, 1.0, 4.0], "relative": True},
        ],
        "outputs": [*SWEEP_PREDICTION_OUTPUTS, "wheel_mode"],
    }
    r = await post(client, "/sweep", body)
    assert r.status_code == 200, r.text
    cases = []
    for a in (0.0, 0.1, 0.2):
        for f in (0.5, 1.0, 4.0):
            scaled = [{**m, "damping": m["damping"] * f} for m in modes]
            cases.append(with_leaf(with_leaf(case, "contact.angle", a), "wheel.modes", scaled))
    records = await batch_records(client, cases)
    assert_same_as_batch(r.json()["results"], records, (3, 3))
    modes_of = list(itertools.chain.from_iterable(r.json()["results"]["wheel_mode"]))
    assert modes_of == [record["wheel_mode"] for record in records]
    assert len(set(modes_of)) == 2  # the dominant mode changes over the grid
    # An absolute value of a field each mode has its own of is refused.
    body["axes"][1]["relative"] = False
    r = await post(client, "/sweep", body)
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "axes.1.field"


async def test_curve_radius_sweeps_through_the_curving_estimate(client: httpx.AsyncClient) -> None:
    case = {
        "preset": "meehan2020",
        "operation": {"curve_radius": 200.0, "wheelbase": 2.5, "rolling_speed": 17.8},
    }
    radii = [100.0, 150.0, 300.0, 600.0]
    r = await post(
        client,
        "/sweep",
        {
            "case": case,
            "axes": [{"field": "operation.curve_radius", "values": radii, "scale": "log"}],
            "outputs": list(SWEEP_PREDICTION_OUTPUTS),
        },
    )
    assert r.status_code == 200, r.text
    cases = [with_leaf(case, "operation.curve_radius", x) for x in radii]
    assert_same_as_batch(r.json()["results"], await batch_records(client, cases), (4,))
    # A radius whose angle of attack b/2R passes the model's 0.1 rad is refused.
    r = await post(
        client,
        "/sweep",
        {"case": case, "axes": [{"field": "operation.curve_radius", "values": [10.0, 100.0]}]},
    )
    assert r.status_code == 422 and "0.125 rad" in r.json()["detail"], r.text


async def test_log_axes_and_the_csv_long_format(client: httpx.AsyncClient) -> None:
    body = {
        "case": {"preset": "meehan2020"},
        "axes": [
            {
                "field": "rail.vertical.damping",
                "start": 0.1,
                "stop": 10,
                "num": 3,
                "scale": "log",
                "relative": True,
            },
            {"field": "contact.angle", "values": [0.0, 0.16]},
        ],
        "outputs": ["squeal", "spl", "regime", "scope.warnings"],
    }
    data = (await post(client, "/sweep", body)).json()
    assert data["axes"][0]["values"] == pytest.approx([0.1, 1.0, 10.0], rel=1e-12)
    r = await post(client, "/sweep", body, accept="text/csv")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(r.text)))
    assert rows[0] == [
        "rail.vertical.damping.factor",
        "contact.angle",
        "squeal",
        "spl",
        "regime",
        "scope.warnings",
    ]
    assert len(rows) == 1 + 6
    for line, (i, j) in zip(rows[1:], itertools.product(range(3), range(2)), strict=True):
        assert float(line[0]) == data["axes"][0]["values"][i]
        assert float(line[1]) == data["axes"][1]["values"][j]
        assert line[2] == str(data["results"]["squeal"][i][j]).lower()
        spl = data["results"]["spl"][i][j]
        assert (line[3] == "" and spl is None) or float(line[3]) == spl
        assert line[4] == data["results"]["regime"][i][j]
        codes = data["results"]["scope.warnings"][i][j]
        assert line[5] == (";".join(codes) if codes else "")


def _svg_texts(svg: bytes) -> list[str]:
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG_NS}svg"
    return ["".join(t.itertext()) for t in root.iter(f"{SVG_NS}text")]


def _png_size(png: bytes) -> tuple[int, int]:
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    return width, height


async def test_plots_parse_and_name_their_axes(client: httpx.AsyncClient) -> None:
    line = {
        "case": {"preset": "meehan2020", "id": "curve 12"},
        "axes": [{"field": "contact.angle", "start": 0, "stop": 0.3, "num": 61}],
    }
    r = await post(client, "/sweep", line, accept="image/svg+xml")
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    texts = _svg_texts(r.content)
    assert "Contact angle θ_c [rad]" in texts and "SPL [dB]" in texts
    assert any(t.startswith("curve 12: squeal level against") for t in texts)
    assert "no squeal" in texts and "regime change" in texts
    r = await post(client, "/sweep?plot=modes", line, accept="image/svg+xml")
    texts = _svg_texts(r.content)
    assert "Growth rate σ [1/s]" in texts and "Frequency [Hz]" in texts
    assert "mode 1 (19)" in texts and "mode 2 (19)" in texts
    grid = {
        "case": {"preset": "meehan2020"},
        "axes": [
            {"field": "contact.angle", "start": 0, "stop": 0.3, "num": 40},
            {"field": "operation.angle_of_attack", "start": 0.002, "stop": 0.03, "num": 50},
        ],
    }
    r = await post(client, "/sweep", grid, accept="image/png")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert _png_size(r.content) == (800, 640)
    r = await post(client, "/sweep", grid, accept="image/svg+xml")
    texts = _svg_texts(r.content)
    assert "Angle of attack θ_A [rad]" in texts and "Contact angle θ_c [rad]" in texts
    assert "squeal boundary (Re s = 0)" in texts
    assert any(t.startswith("regime boundary") for t in texts)
    assert "SPL [dB] (blank: no squeal)" in texts


@pytest.mark.slow  # 5 s of drawing
def test_plots_drawn_at_once_in_threads_are_those_drawn_alone() -> None:
    """matplotlib's object API, a figure per request: concurrent drawings share nothing."""
    from service.plots.rendering import PNG, SVG, render
    from service.plots.sweep_plots import LEVEL_OUTPUTS, level_plot
    from service.sweep_answers import answer
    from service.sweep_request import read_sweep

    def draw(k: int, media: str) -> bytes:
        body = {
            "case": {"preset": "meehan2020"},
            "axes": [{"field": "contact.angle", "start": 0, "stop": 0.05 * (k + 1), "num": 80}],
            "outputs": list(LEVEL_OUTPUTS),
        }
        return render(level_plot(answer(read_sweep(json.dumps(body).encode()))), media)

    jobs = [(k, media) for k in range(4) for media in (SVG, PNG)]
    alone = {job: draw(*job) for job in jobs}
    together: dict[tuple[int, str], bytes] = {}

    def run(job: tuple[int, str]) -> None:
        for _ in range(3):
            together[job] = draw(*job)
            assert together[job] == alone[job]

    threads = [threading.Thread(target=run, args=(job,)) for job in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert together == alone


@pytest.mark.parametrize(
    ("axes", "field", "words"),
    [
        (
            [{"field": "contact.anglee", "values": [0.1]}],
            "axes.0.field",
            ["'contact.angle'", "'operation.curve_radius'"],
        ),
        (
            [{"field": "contact.angle", "values": [0.1, 2.0]}],
            "axes.0.values.1",
            ["2 rad", "[0, 1.5708] rad"],
        ),
        (
            [{"field": "creep.static_friction", "start": 0.0, "stop": 1.0, "num": 5}],
            "axes.0.start",
            ["0 -", "(0, 2]"],
        ),
        (
            [{"field": "contact.angle", "start": 0.0, "stop": 0.3, "num": 5, "scale": "log"}],
            "axes.0",
            ["log scale"],
        ),
        ([{"field": "contact.angle", "values": [0.1], "start": 0.0}], "axes.0", ["not both"]),
        (
            [{"field": "contact.angle", "start": 0.0, "stop": 0.1}],
            "axes.0",
            ["start, stop and num"],
        ),
        (
            [
                {"field": "contact.angle", "values": [0.1]},
                {"field": "contact.angle", "values": [0.2]},
            ],
            "axes.1.field",
            ["axes.0 already"],
        ),
        (
            [
                {"field": "contact.angle", "start": 0, "stop": 0.3, "num": 1001},
                {"field": "wheel.damping", "start": 1, "stop": 300, "num": 1000},
            ],
            "axes",
            ["1,001,000 grid points", "1,000,000"],
        ),
        (
            [{"field": "operation.curve_radius", "values": [100.0]}],
            "axes.0.field",
            ["angle of attack"],
        ),
        (
            [{"field": "wheel.mode_angle", "values": [0.5, 2.0], "relative": True}],
            "axes.0.relative",
            ["no non-zero", "derived", "[0, 1.5708] rad"],
        ),
        (
            [{"field": "wheel.damping", "values": [1.0, 2e4], "relative": True}],
            "axes.0.values",
            ["factors 1 to 20000", "[0, 1e+06] N·s/m"],
        ),
        (
            [{"field": "creep.static_friction", "start": 0.5, "stop": 3.0, "num": 5}],
            "axes.0.stop",
            ["3 -", "(0, 2]"],
        ),
        (
            [{"field": "contact.angle", "values": [0.1, 0.0], "scale": "log"}],
            "axes.0",
            ["values of one sign"],
        ),
        ([], "axes", ["at least 1"]),
    ],
)
async def test_bad_axes_are_problems_naming_the_field(
    client: httpx.AsyncClient, axes: list[Any], field: str, words: list[str]
) -> None:
    r = await post(client, "/sweep", {"case": {"preset": "meehan2020"}, "axes": axes})
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    problem = r.json()
    assert problem["errors"][0]["field"] == field, problem
    for w in words:
        assert w in problem["detail"], (w, problem["detail"])


async def test_a_bad_case_or_output_is_named_under_case_and_outputs(
    client: httpx.AsyncClient,
) -> None:
    axes = [{"field": "contact.angle", "values": [0.1]}]
    r = await post(
        client, "/sweep", {"case": {"preset": "meehan2020", "wheel": {"mass": -1}}, "axes": axes}
    )
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "case.wheel.mass", r.text
    r = await post(client, "/sweep", {"case": {"wheel": {"mass": 74.5}}, "axes": axes})
    assert r.status_code == 422 and r.json()["errors"][0]["field"].startswith("case."), r.text
    r = await post(client, "/sweep", {"case": {"preset": "nope"}, "axes": axes})
    assert r.status_code == 404, r.text
    r = await post(
        client, "/sweep", {"case": {"preset": "meehan2020"}, "axes": axes, "outputs": ["sp"]}
    )
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "outputs.0", r.text


async def test_a_point_without_an_answer_is_null_with_its_reason(client: httpx.AsyncClient) -> None:
    # A wheel too soft for the contact's friction stiffness diverges statically (/predict
    # refuses it alone); in a sweep it is a point without an answer, its neighbours answered.
    r = await post(
        client,
        "/sweep",
        {
            "case": {"preset": "meehan2020", "contact": {"stiffness": 1e11, "angle": 0.16}},
            "axes": [{"field": "wheel.stiffness", "values": [1e3, 3.57e9]}],
            "outputs": ["squeal", "spl", "regime", "unpredictable"],
        },
    )
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    assert results["unpredictable"] == ["statically_divergent", None]
    assert results["squeal"][0] is None and results["spl"][0] is None
    assert results["regime"][0] is None and results["squeal"][1] is not None


async def test_csv_of_points_without_an_answer_and_of_ints(client: httpx.AsyncClient) -> None:
    body = {
        "case": {"preset": "meehan2020", "contact": {"stiffness": 1e11, "angle": 0.16}},
        "axes": [{"field": "wheel.stiffness", "values": [1e3, 3.57e9]}],
        "outputs": ["squeal", "mode", "spl", "regime", "scope.warnings", "unpredictable"],
    }
    data = (await post(client, "/sweep", body)).json()["results"]
    assert data["mode"][0] is None and isinstance(data["mode"][1], int)
    r = await post(client, "/sweep", body, accept="text/csv")
    assert r.status_code == 200, r.text
    rows = list(csv.reader(io.StringIO(r.text)))
    assert rows[1] == ["1000.0", "", "", "", "", "", "statically_divergent"]
    assert rows[2][1:3] == [str(data["squeal"][1]).lower(), str(data["mode"][1])]


async def test_sweeps_the_case_form_allows(client: httpx.AsyncClient) -> None:
    """An axis overrides the case's field in whatever form the case gives it."""
    flat_rail = {
        "preset": "meehan2020",
        "rail": {"mass": 57.6, "damping": 2.21e4, "stiffness": 2.754e9},
    }
    one_mode = {
        "preset": "meehan2020",
        "wheel": {"modes": [{"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9}]},
    }
    for case, field, values in (
        (flat_rail, "rail.vertical.mass", [40.0, 80.0]),
        (one_mode, "wheel.mass", [60.0, 90.0]),
    ):
        r = await post(
            client,
            "/sweep",
            {
                "case": case,
                "axes": [{"field": field, "values": values}],
                "outputs": ["spl", "growth_rate"],
            },
        )
        assert r.status_code == 200, r.text
        if field == "wheel.mass":
            cases = [
                {**case, "wheel": {"modes": [{**case["wheel"]["modes"][0], "mass": v}]}}
                for v in values
            ]
        else:
            rail = case["rail"]
            cases = [
                {
                    "preset": "meehan2020",
                    "rail": {
                        "vertical": {
                            "mass": v,
                            "damping": rail["damping"],
                            "stiffness": rail["stiffness"],
                        },
                        "lateral": {k: rail[k] for k in ("mass", "damping", "stiffness")},
                    },
                }
                for v in values
            ]
        records = await batch_records(client, cases)
        assert r.json()["results"]["spl"] == [rec["spl"] for rec in records], field
    curving = {"preset": "meehan2020", "operation": {"curve_radius": 200.0, "wheelbase": 2.5}}
    r = await post(
        client,
        "/sweep",
        {"case": curving, "axes": [{"field": "operation.angle_of_attack", "values": [0.01]}]},
    )
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "axes.0.field", r.text
    assert "curve geometry" in r.json()["detail"]


async def test_too_many_values_are_refused_naming_the_outputs(client: httpx.AsyncClient) -> None:
    every = [*SWEEP_PREDICTION_OUTPUTS, *SWEEP_STABILITY_OUTPUTS]
    r = await post(
        client,
        "/sweep",
        {
            "case": {"preset": "meehan2020"},
            "axes": [{"field": "contact.angle", "start": 0, "stop": 0.3, "num": 500_000}],
            "outputs": every,
        },
    )
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "outputs", r.text
    assert "12,000,000" in r.json()["detail"]


async def test_a_case_id_is_text_in_a_title_never_mathtext(client: httpx.AsyncClient) -> None:
    for name in ("$\\\\foo$", "costs $5 and $6", "a $x^$ b"):
        line = {
            "case": {"preset": "meehan2020", "id": name},
            "axes": [{"field": "contact.angle", "values": [0.0, 0.1]}],
        }
        r = await post(client, "/sweep", line, accept="image/svg+xml")
        assert r.status_code == 200, r.text
        assert any(t.startswith(f"{name}: squeal level") for t in _svg_texts(r.content))


async def test_listed_values_in_any_order_draw_the_sorted_plot(client: httpx.AsyncClient) -> None:
    def line(values: list[float]) -> dict[str, Any]:
        return {
            "case": {"preset": "meehan2020"},
            "axes": [{"field": "contact.angle", "values": values}],
        }

    shuffled = [0.2, 0.0, 0.35, 0.1, 0.05, 0.3]
    for plot in ("level", "modes"):
        drawn = [
            (await post(client, f"/sweep?plot={plot}", line(v), accept="image/svg+xml")).content
            for v in (shuffled, sorted(shuffled))
        ]
        assert drawn[0] == drawn[1], plot


async def test_a_sweep_waits_for_room_then_is_503() -> None:
    from service.admission import WeightedLimiter
    from service.problems import ProblemError

    room = WeightedLimiter(10)
    async with room.hold(8, 1.0, "/sweep"):
        with pytest.raises(ProblemError) as refused:
            async with room.hold(5, 0.05, "/sweep"):
                pass
        assert refused.value.status == 503 and refused.value.headers == {"Retry-After": "5"}
        async with room.hold(2, 0.05, "/sweep"):  # what fits goes at once
            assert room.used == 10
    async with room.hold(50, 0.05, "/sweep"):  # a weight above the capacity takes it all
        assert room.used == 10
    assert room.used == 0


async def test_the_shaded_quiet_stretch_starts_where_predict_stops_squealing(
    client: httpx.AsyncClient,
) -> None:
    """The line plot's "no squeal" shading, read off the figure, against /predict/batch."""
    from matplotlib.collections import PolyCollection

    from service.plots.sweep_plots import LEVEL_OUTPUTS, level_plot
    from service.sweep_answers import answer
    from service.sweep_request import read_sweep

    angles = np.linspace(0.0, 0.6, 61)
    body = {
        "case": {"preset": "meehan2020"},
        "axes": [{"field": "contact.angle", "values": angles.tolist()}],
        "outputs": list(LEVEL_OUTPUTS),
    }
    figure = level_plot(answer(read_sweep(json.dumps(body).encode())))
    top = figure.axes[0]
    spans = [
        path.vertices[:, 0]
        for c in top.collections
        if isinstance(c, PolyCollection) and c.get_facecolor()[0][3] > 0
        for path in c.get_paths()
    ]
    assert len(spans) == 1  # Table 1 squeals up to an angle and is quiet beyond it
    records = await batch_records(
        client, [{"preset": "meehan2020", "contact": {"angle": a}} for a in angles.tolist()]
    )
    squeals = np.array([r["squeal"] for r in records])
    last = int(np.flatnonzero(squeals)[-1])
    assert not squeals[last + 1 :].any()
    assert spans[0].min() == pytest.approx((angles[last] + angles[last + 1]) / 2)
    assert spans[0].max() == pytest.approx(angles[-1])


async def test_a_rail_field_of_a_wheel_of_several_modes_sharing_the_case_rail(
    client: httpx.AsyncClient,
) -> None:
    modes = [
        {"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9},
        {"mass": 60.0, "damping": 80.0, "stiffness": 9.0e9},
    ]
    case = {"preset": "meehan2020", "wheel": {"modes": modes}}
    axes = [{"field": "rail.vertical.damping", "values": [1e4, 4e4]}]
    r = await post(client, "/sweep", {"case": case, "axes": axes, "outputs": ["spl"]})
    assert r.status_code == 200, r.text
    cases = [with_leaf(case, "rail.vertical.damping", v) for v in (1e4, 4e4)]
    assert r.json()["results"]["spl"] == [rec["spl"] for rec in await batch_records(client, cases)]
    own = {**modes[1], "rail": {"mass": 50.0, "damping": 2e4, "stiffness": 3e9}}
    case = {"preset": "meehan2020", "wheel": {"modes": [modes[0], own]}}
    r = await post(client, "/sweep", {"case": case, "axes": axes})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "axes.0.field", r.text
