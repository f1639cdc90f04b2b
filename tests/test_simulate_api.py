"""POST /simulate validates at once, before any job exists."""

from __future__ import annotations

import json

import httpx
import pytest

from service.jobs.store import job_store

pytestmark = pytest.mark.anyio


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"preset": "meehan2020", "simulation": {"duration": 61}}, "simulation.duration"),
        ({"preset": "meehan2020", "simulation": {"duration": 0}}, "simulation.duration"),
        ({"preset": "meehan2020", "simulation": {"sample_rate": -1}}, "simulation.sample_rate"),
        ({"preset": "meehan2020", "simulation": {"sample_rate": 100}}, "simulation.sample_rate"),
        (
            {"preset": "meehan2020", "simulation": {"duration": 60, "sample_rate": 1e6}},
            "simulation.sample_rate",
        ),
        ({"preset": "meehan2020", "simulation": {"max_points": 1}}, "simulation.max_points"),
        ({"preset": "meehan2020", "simulation": {"steps": 1}}, "simulation.steps"),
        ({"preset": "meehan2020", "contact": {"angle": 1.5707963267948966}}, "contact.angle"),
        ({"preset": "meehan2020", "wheel": {"mass": -1}}, "wheel.mass"),
        ({"wheel": {"mass": 74.5}}, "wheel.damping"),
    ],
)
async def test_bad_simulation_input_is_422_and_creates_no_job(
    client: httpx.AsyncClient, body: dict, field: str
) -> None:
    before = job_store().list_jobs(1, 0)[1]
    r = await client.post(
        "/simulate", content=json.dumps(body), headers={"content-type": "application/json"}
    )
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    assert field in [e["field"] for e in r.json()["errors"]]
    assert job_store().list_jobs(1, 0)[1] == before


async def test_unknown_job_is_404(client: httpx.AsyncClient) -> None:
    for r in (await client.get("/simulate/0123"), await client.delete("/simulate/0123")):
        assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"


async def test_nan_and_malformed(client: httpx.AsyncClient) -> None:
    r = await client.post(
        "/simulate",
        content='{"preset":"meehan2020","simulation":{"initial_velocity":NaN}}',
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422
    r = await client.post("/simulate", content="{", headers={"content-type": "application/json"})
    assert r.status_code == 400
