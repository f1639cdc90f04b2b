"""Squeal risk under uncertainty (issue 11, point 1), each figure against an independent
oracle: the probability against the squealing interval found by a root finder, the Sobol
indices against what the model's structure implies, the truncation against scipy's own
truncated distributions."""

from __future__ import annotations

import json
import math
from typing import Any

import httpx
import numpy as np
import pytest
from scipy import optimize, stats

from domain.batch import CaseBatch
from domain.parameters import MEEHAN2020
from domain.prediction import predict
from domain.risk import Distribution, probability_interval

pytestmark = pytest.mark.anyio

TABLE1 = "meehan2020"


async def risk(client: httpx.AsyncClient, body: dict[str, Any]) -> httpx.Response:
    return await client.post(
        "/risk", content=json.dumps(body), headers={"content-type": "application/json"}
    )


def _growth(angle: float) -> float:
    return float(predict(CaseBatch.from_case(MEEHAN2020, angle_of_attack=angle)).growth_rate[0])


async def test_probability_is_the_squealing_interval(client: httpx.AsyncClient) -> None:
    # Table 1 squeals above the angle of attack where the creep curve's slope turns
    # negative enough: found here by brentq on the verdict's growth rate.
    low, high = 0.002, 0.02
    onset = optimize.brentq(_growth, low, high, xtol=1e-12)
    expected = (high - onset) / (high - low)
    body = {
        "preset": TABLE1,
        "uncertainty": {"operation.angle_of_attack": {"kind": "uniform", "low": low, "high": high}},
        "samples": 65536,
    }
    answer = (await risk(client, body)).json()
    assert answer["probability"] == pytest.approx(expected, abs=2e-4)  # Sobol: error ~1/n
    lo, hi = answer["probability_interval"]
    assert lo < expected < hi
    # One uncertain field explains all of the indicator's variance.
    s = answer["sensitivity"]["operation.angle_of_attack"]["squeal"]
    assert s["first_order"] == pytest.approx(1, abs=0.02)
    assert s["total"] == pytest.approx(1, abs=0.02)


async def test_a_field_that_cannot_change_the_verdict_has_no_index(
    client: httpx.AsyncClient,
) -> None:
    body = {
        "preset": TABLE1,
        "uncertainty": {
            "operation.angle_of_attack": {"kind": "uniform", "low": 0.004, "high": 0.02},
            "acoustics.spl_offset": {"kind": "uniform", "low": 120, "high": 140},
        },
        "samples": 8192,
    }
    answer = (await risk(client, body)).json()
    offset = answer["sensitivity"]["acoustics.spl_offset"]
    # (9) adds the offset to the level: it never moves the verdict, and moves the level.
    assert offset["squeal"]["total"] == 0.0 and offset["squeal"]["first_order"] == 0.0
    assert offset["spl"]["total"] > 0.1
    assert answer["sensitivity"]["operation.angle_of_attack"]["squeal"]["total"] > 0.9


async def test_the_same_seed_gives_the_same_answer(client: httpx.AsyncClient) -> None:
    body = {
        "preset": TABLE1,
        "uncertainty": {
            "creep.static_friction": {"kind": "normal", "mean": 0.45, "sd": 0.1},
            "contact.angle": {"kind": "triangular", "low": 0, "mode": 0.1, "high": 0.3},
        },
        "samples": 4096,
        "method": "random",
        "seed": 7,
    }
    a, b = (await risk(client, body)).json(), (await risk(client, body)).json()
    assert a == b
    c = (await risk(client, {**body, "seed": 8})).json()
    assert c != a and c["probability"] == pytest.approx(a["probability"], abs=0.05)


async def test_relative_spreads_are_factors_of_the_case(client: httpx.AsyncClient) -> None:
    damping = MEEHAN2020["wheel"]["damping"]
    relative = {"wheel.damping": {"kind": "uniform", "low": 0.5, "high": 4, "relative": True}}
    absolute = {"wheel.damping": {"kind": "uniform", "low": 0.5 * damping, "high": 4 * damping}}
    base = {"preset": TABLE1, "samples": 2048, "contact": {"angle": 0.16}}
    a = (await risk(client, {**base, "uncertainty": relative})).json()
    b = (await risk(client, {**base, "uncertainty": absolute})).json()
    assert a["probability"] == pytest.approx(b["probability"], abs=1e-12)
    assert a["spl"] == pytest.approx(b["spl"])


def test_samples_are_drawn_inside_the_field_truncated_as_scipy_truncates() -> None:
    # A friction coefficient of 0.1 ± 0.1, truncated to (0, 2]: scipy's truncnorm is the
    # oracle of the truncated distribution's mean and quantiles.
    d = Distribution("normal", (0.1, 0.1), low=math.nextafter(0, 1), high=2.0)
    u = (np.arange(20_000) + 0.5) / 20_000
    x = d.quantile(u)
    assert x.min() > 0 and x.max() <= 2
    oracle = stats.truncnorm((0 - 0.1) / 0.1, (2 - 0.1) / 0.1, loc=0.1, scale=0.1)
    assert x.mean() == pytest.approx(oracle.mean(), rel=1e-3)
    assert np.quantile(x, [0.05, 0.5, 0.95]) == pytest.approx(
        oracle.ppf([0.05, 0.5, 0.95]), rel=1e-3
    )


@pytest.mark.parametrize(("hits", "samples"), [(80, 400), (0, 50), (50, 50), (7, 10_000)])
def test_wilson_interval_is_scipys(hits: int, samples: int) -> None:
    oracle = stats.binomtest(hits, samples).proportion_ci(0.95, method="wilson")
    assert probability_interval(hits, samples) == pytest.approx((oracle.low, oracle.high))


async def test_a_wheel_of_modes_squeals_when_any_mode_does(client: httpx.AsyncClient) -> None:
    modes = [
        {"mass": 60.0, "damping": 5000.0, "stiffness": 8e9},  # heavily damped: never squeals
        {"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9},
    ]
    uncertain = {"operation.angle_of_attack": {"kind": "uniform", "low": 0.002, "high": 0.02}}
    one = {"preset": TABLE1, "uncertainty": uncertain, "samples": 4096}
    both = {**one, "wheel": {"modes": modes}}
    a, b = (await risk(client, one)).json(), (await risk(client, both)).json()
    assert b["probability"] == a["probability"]
    assert b["frequency"] == a["frequency"]


@pytest.mark.parametrize(
    ("uncertainty", "field"),
    [
        ({"wheel.colour": {"kind": "uniform", "low": 0, "high": 1}}, "uncertainty.wheel.colour"),
        (
            {"creep.static_friction": {"kind": "uniform", "low": 3, "high": 4}},
            "uncertainty.creep.static_friction",
        ),
        (
            {"operation.curve_radius": {"kind": "uniform", "low": 100, "high": 200}},
            "uncertainty.operation.curve_radius",
        ),
        (
            {"creep.static_friction": {"kind": "uniform", "low": 0.6, "high": 0.3}},
            "uncertainty.creep.static_friction.uniform",
        ),
    ],
    ids=["unknown", "outside-range", "no-geometry", "unordered"],
)
async def test_bad_uncertainty_names_the_field(
    client: httpx.AsyncClient, uncertainty: dict[str, Any], field: str
) -> None:
    r = await risk(client, {"preset": TABLE1, "uncertainty": uncertainty, "samples": 64})
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    assert any(e["field"].startswith(field) for e in r.json()["errors"]), r.json()


async def test_curve_geometry_can_be_uncertain(client: httpx.AsyncClient) -> None:
    # The radius sampled and the angle estimated from it: the same as the angle sampled
    # over the interval it maps to (θ = b/2R is monotonic; uniform R is not uniform θ, so
    # the oracle is the root find in R).
    b = 2.5
    onset = optimize.brentq(lambda r: _growth(b / (2 * r)), 62.5, 625, xtol=1e-9)
    body = {
        "preset": TABLE1,
        "operation": {"curve_radius": 300.0, "wheelbase": b},
        "uncertainty": {"operation.curve_radius": {"kind": "uniform", "low": 62.5, "high": 625}},
        "samples": 16384,
    }
    answer = (await risk(client, body)).json()
    assert answer["probability"] == pytest.approx((onset - 62.5) / (625 - 62.5), abs=1e-3)


async def test_a_batch_answers_each_case_as_risk_does(client: httpx.AsyncClient) -> None:
    uncertainty = {
        "creep.static_friction": {"kind": "uniform", "low": 0.3, "high": 0.6},
        "operation.curve_radius": {"kind": "normal", "mean": 1, "sd": 0.2, "relative": True},
    }
    cases = [
        {"id": f"curve-{r}", "preset": TABLE1, "operation": {"curve_radius": r, "wheelbase": 2.5}}
        for r in (90.0, 150.0, 400.0)
    ]
    settings = {"uncertainty": uncertainty, "samples": 2048, "seed": 3}
    r = await client.post(
        "/risk/batch?sensitivity=true",
        content=json.dumps({"cases": cases, **settings}),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    assert [x["id"] for x in results] == [c["id"] for c in cases]
    for case, result in zip(cases, results, strict=True):
        alone = (await risk(client, {**case, **settings})).json()
        assert result == alone  # the same unit samples: the same answer
    assert results[0]["probability"] > results[2]["probability"]  # tighter curve, more risk
    csv_answer = await client.post(
        "/risk/batch",
        content=json.dumps({"cases": cases, **settings}),
        headers={"content-type": "application/json", "accept": "text/csv"},
    )
    lines = csv_answer.text.splitlines()
    assert lines[0].startswith("id,samples,probability,probability_interval.0")
    assert [line.split(",")[0] for line in lines[1:]] == [c["id"] for c in cases]
    assert "sensitivity" not in lines[0]  # not asked for
    assert float(lines[1].split(",")[2]) == results[0]["probability"]


async def test_a_bad_case_of_a_batch_is_named(client: httpx.AsyncClient) -> None:
    body = {
        "cases": [{"preset": TABLE1}, {"preset": TABLE1}],
        "uncertainty": {"operation.curve_radius": {"kind": "uniform", "low": 100, "high": 200}},
        "samples": 64,
    }
    r = await client.post(
        "/risk/batch", content=json.dumps(body), headers={"content-type": "application/json"}
    )
    assert r.status_code == 422
    assert r.json()["errors"][0]["field"] == "uncertainty.operation.curve_radius"
    assert r.json()["detail"].startswith("cases.0: uncertainty.operation.curve_radius:")


def test_sobol_indices_of_the_ishigami_function() -> None:
    # Ishigami (a = 7, b = 0.1) on [-π, π]³: S = (0.3139, 0.4424, 0), S_T = (0.5576,
    # 0.4424, 0.2437) analytically (Saltelli et al. 2008, §4.9); x₃ acts only with x₁.
    from domain.risk import RiskDesign, sobol_indices, unit_design

    ua, ub = unit_design(2**15, 3, 0, "sobol")
    design = RiskDesign(np.pi * (2 * ua - 1), np.pi * (2 * ub - 1))

    def f(x: np.ndarray) -> np.ndarray:
        return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])

    y = f(design.rows(True)).reshape(5, -1)
    s = sobol_indices(y[0], y[1], y[2:])
    assert s.first_order == pytest.approx([0.3139, 0.4424, 0.0], abs=0.01)
    assert s.total == pytest.approx([0.5576, 0.4424, 0.2437], abs=0.01)
    for value, (lo, hi) in zip(s.total, s.total_interval, strict=True):
        assert lo <= value <= hi


def test_cases_in_chunks_evaluate_as_they_do_whole() -> None:
    # Cases of 1, 3 and 2 wheel modes, cut into chunks of 7 evaluations or evaluated whole:
    # the same answers, each case's in order.
    from dataclasses import fields as dataclass_fields

    from domain.risk import Input, UncertainCase, design, evaluate_cases

    one = CaseBatch.from_case(MEEHAN2020)
    base = {
        f.name: np.atleast_1d(getattr(one, f.name)).astype(float) for f in dataclass_fields(one)
    }

    def wheel(masses: list[float]) -> dict[str, np.ndarray]:
        out = {k: np.repeat(v, len(masses)) for k, v in base.items()}
        out["wheel_mass"] = np.array(masses)
        return out

    spread = [Input("angle_of_attack", Distribution("uniform", (0.002, 0.02), 0.0, 0.1))]
    cases = [UncertainCase(wheel(m), spread) for m in ([74.5], [74.5, 60, 50], [40, 74.5])]
    found = design([i.distribution for i in spread], 25, 1, "random")

    def rows(_: int, k: int, n: int) -> np.ndarray:
        return found.between(k, k + n)

    sizes = [found.evaluated(True)] * 3
    small = list(evaluate_cases(cases, rows, sizes, chunk=7))
    whole = list(evaluate_cases(cases, rows, sizes, chunk=10**6))
    assert [c for c, _ in small] == [c for c, _ in whole] == [0, 1, 2]
    for (_, a), (_, b) in zip(small, whole, strict=True):
        assert np.array_equal(a.squeal, b.squeal) and np.allclose(a.spl, b.spl, equal_nan=True)
    # A wheel squeals where its loudest-growing mode does: the one-mode case is the first
    # mode of the second.
    alone = evaluate_cases([UncertainCase(wheel([60]), spread)], rows, sizes[:1])
    assert np.all(whole[1][1].squeal >= next(iter(alone))[1].squeal)


async def test_a_case_that_never_squeals_has_no_level_index(client: httpx.AsyncClient) -> None:
    body = {
        "preset": TABLE1,
        "wheel": {"damping": 5000.0},
        "uncertainty": {"creep.static_friction": {"kind": "uniform", "low": 0.3, "high": 0.6}},
        "samples": 512,
    }
    answer = (await risk(client, body)).json()
    assert answer["probability"] == 0 and answer["spl"] is None
    spl = answer["sensitivity"]["creep.static_friction"]["spl"]
    assert spl["first_order"] is None and spl["total"] is None
    assert answer["sensitivity"]["creep.static_friction"]["squeal"]["total"] == 0


async def test_per_mode_fields_of_a_wheel_of_modes_are_relative(client: httpx.AsyncClient) -> None:
    body = {
        "preset": TABLE1,
        "wheel": {"modes": [{"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9}]},
        "uncertainty": {"wheel.damping": {"kind": "uniform", "low": 50, "high": 150}},
        "samples": 64,
    }
    r = await risk(client, body)
    assert r.status_code == 422 and "relative" in r.json()["detail"]
    body["uncertainty"]["wheel.damping"] = {
        "kind": "uniform",
        "low": 0.5,
        "high": 1.5,
        "relative": True,
    }
    assert (await risk(client, body)).status_code == 200
