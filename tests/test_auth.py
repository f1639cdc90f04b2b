"""Optional API keys: who may call, and whose jobs a caller sees."""

from __future__ import annotations

import httpx
import pytest

from conftest import Setting

pytestmark = pytest.mark.anyio

CASE = {"preset": "meehan2020", "simulation": {"duration": 0.1}}


@pytest.fixture
def keys(setting: Setting) -> None:
    setting("api_keys", "alpha-key, beta-key")


def _as(key: str, header: str = "bearer") -> dict[str, str]:
    return {"authorization": f"Bearer {key}"} if header == "bearer" else {"x-api-key": key}


async def test_without_keys_the_service_is_open(client: httpx.AsyncClient) -> None:
    assert (await client.post("/predict", json={"preset": "meehan2020"})).status_code == 200


async def test_every_endpoint_but_the_probes_needs_a_key(
    client: httpx.AsyncClient, keys: None
) -> None:
    for method, url in (("POST", "/predict"), ("GET", "/presets"), ("GET", "/simulate")):
        r = await client.request(method, url, json={"preset": "meehan2020"})
        assert r.status_code == 401 and r.headers["content-type"] == "application/problem+json"
        assert r.headers["www-authenticate"].startswith("Bearer")
        wrong = await client.request(method, url, headers=_as("gamma-key"))
        assert wrong.status_code == 401
    assert (await client.get("/health")).status_code == 200
    assert (await client.get("/ready")).status_code == 503  # not ready, but no key needed
    for header in ("bearer", "x-api-key"):
        r = await client.post(
            "/predict", json={"preset": "meehan2020"}, headers=_as("beta-key", header)
        )
        assert r.status_code == 200


async def test_a_caller_sees_only_its_own_jobs(client: httpx.AsyncClient, keys: None) -> None:
    alpha, beta = _as("alpha-key"), _as("beta-key", "x-api-key")
    job = (await client.post("/simulate", json=CASE, headers=alpha)).json()
    assert (await client.get(f"/simulate/{job['id']}", headers=alpha)).status_code == 200
    # To another caller the job does not exist: not shown, not listed, not cancellable.
    assert (await client.get(f"/simulate/{job['id']}", headers=beta)).status_code == 404
    assert (await client.delete(f"/simulate/{job['id']}", headers=beta)).status_code == 404
    listed = (await client.get("/simulate", headers=beta)).json()
    assert job["id"] not in [j["id"] for j in listed["jobs"]]
    mine = (await client.get("/simulate", headers=alpha)).json()
    assert job["id"] in [j["id"] for j in mine["jobs"]]
    assert (await client.delete(f"/simulate/{job['id']}", headers=alpha)).status_code == 202


async def test_a_key_of_any_bytes_is_refused_not_a_500(
    client: httpx.AsyncClient, keys: None
) -> None:
    for headers in ({"x-api-key": "é"}, {"authorization": "Bearer \xe9\xff"}):
        encoded = {k: v.encode("latin-1") for k, v in headers.items()}
        r = await client.get("/presets", headers=encoded)
        assert r.status_code == 401, r.text


async def test_one_caller_cannot_fill_the_queue(
    client: httpx.AsyncClient, keys: None, setting: Setting
) -> None:
    from service.auth import owner_of
    from service.jobs.store import job_store

    alpha, beta = _as("alpha-key"), _as("beta-key")
    # In process no worker runs the jobs: they stay queued.
    jobs, _ = job_store().list_jobs(200, 0, owner_of(b"alpha-key"))
    held = sum(j.status in ("queued", "running") for j in jobs)
    setting("max_queued_jobs_per_caller", str(held + 1))
    assert (await client.post("/simulate", json=CASE, headers=alpha)).status_code == 202
    r = await client.post("/simulate", json=CASE, headers=alpha)
    assert r.status_code == 429 and r.headers["retry-after"] == "10"
    assert "SQUEAL_MAX_QUEUED_JOBS_PER_CALLER" in r.json()["detail"]
    # Another caller is not held back by alpha's jobs.
    assert (await client.post("/simulate", json=CASE, headers=beta)).status_code == 202
