"""Campaigns, Idempotency-Key, X-Request-ID and /metrics through the API in process (no
worker runs here: a test runs a job itself with :func:`service.jobs.runner.execute`)."""

from __future__ import annotations

import csv
import io
import json
import logging
from typing import Any

import httpx
import pytest

from service.jobs.huey_app import pending_ids
from service.jobs.runner import execute
from service.jobs.store import job_store
from tests.conftest import Setting

pytestmark = pytest.mark.anyio

JSON_BODY = {"content-type": "application/json"}
SHORT = {"duration": 0.05, "max_points": 50}


def campaign_body(n: int = 3, **simulation: Any) -> dict[str, Any]:
    return {
        "cases": [
            {"id": f"curve-{i}", "preset": "meehan2020", "contact": {"angle": 0.02 * i}}
            for i in range(n)
        ],
        "simulation": {**SHORT, **simulation},
    }


async def submit(client: httpx.AsyncClient, body: Any, **headers: str) -> httpx.Response:
    return await client.post(
        "/campaigns", content=json.dumps(body), headers={**JSON_BODY, **headers}
    )


async def test_a_campaign_queues_a_job_a_case_and_reads_as_one(client: httpx.AsyncClient) -> None:
    r = await submit(client, campaign_body(3))
    assert r.status_code == 202, r.text
    campaign = r.json()
    assert r.headers["location"] == f"/campaigns/{campaign['id']}"
    assert r.headers["retry-after"] == "1"
    assert campaign["status"] == "queued" and campaign["total"] == 3
    assert campaign["counts"] == {
        "queued": 3,
        "running": 0,
        "succeeded": 0,
        "failed": 0,
        "cancelled": 0,
    }
    assert campaign["progress"] == 0.0 and campaign["finished_at"] is None
    results = (await client.get(f"/campaigns/{campaign['id']}/results")).json()["results"]
    assert [row["id"] for row in results] == ["curve-0", "curve-1", "curve-2"]
    assert all(row["status"] == "queued" and row["spl"] is None for row in results)
    assert {row["job_id"] for row in results} <= pending_ids()  # each handed to the queue

    store = job_store()
    for row in results:
        execute(store, row["job_id"])  # as a worker would
    done = (await client.get(f"/campaigns/{campaign['id']}")).json()
    assert done["status"] == "succeeded" and done["progress"] == 1.0
    assert done["counts"]["succeeded"] == 3 and done["finished_at"] is not None
    table = (await client.get(f"/campaigns/{campaign['id']}/results")).json()
    for row in table["results"]:
        job = (await client.get(f"/simulate/{row['job_id']}")).json()
        assert job["status"] == "succeeded" and job["case_id"] == row["id"]
        assert job["campaign_id"] == campaign["id"]
        for measure in ("velocity_amplitude", "spl", "frequency", "growth_rate"):
            assert row[measure] == job["result"][measure]
    r = await client.get(f"/campaigns/{campaign['id']}/results", headers={"accept": "text/csv"})
    assert r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert [row["id"] for row in rows] == ["curve-0", "curve-1", "curve-2"]
    assert float(rows[1]["spl"]) == table["results"][1]["spl"]  # repr: every digit kept
    assert rows[0]["error.code"] == ""
    # A finished campaign cannot be cancelled.
    assert (await client.delete(f"/campaigns/{campaign['id']}")).status_code == 409


async def test_cancelling_a_campaign_ends_its_queued_jobs(client: httpx.AsyncClient) -> None:
    campaign = (await submit(client, campaign_body(4))).json()
    results = (await client.get(f"/campaigns/{campaign['id']}/results")).json()["results"]
    execute(job_store(), results[0]["job_id"])
    r = await client.delete(f"/campaigns/{campaign['id']}")
    assert r.status_code == 202
    cancelled = r.json()
    assert cancelled["status"] == "cancelled"
    assert cancelled["counts"]["succeeded"] == 1 and cancelled["counts"]["cancelled"] == 3
    job = (await client.get(f"/simulate/{results[1]['job_id']}")).json()
    assert job["status"] == "cancelled" and job["started_at"] is None
    execute(job_store(), results[1]["job_id"])  # its queue message finds it cancelled
    assert (await client.get(f"/simulate/{results[1]['job_id']}")).json()["started_at"] is None


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda b: b["cases"][1].pop("id"), "cases.1.id"),
        (lambda b: b["cases"][2].update(id="curve-0"), "cases.2.id"),
        (lambda b: b["cases"][1]["contact"].update(angle=7.0), "cases.1.contact.angle"),
        (lambda b: b["simulation"].update(duration=-1), "simulation.duration"),
        (lambda b: b.update(cases=[]), "cases"),
    ],
)
async def test_a_bad_case_refuses_the_campaign_naming_it(
    client: httpx.AsyncClient, change: Any, field: str
) -> None:
    before = job_store().unfinished()
    body = campaign_body(3)
    change(body)
    r = await submit(client, body)
    assert r.status_code == 422, r.text
    assert r.headers["content-type"] == "application/problem+json"
    assert field in [e["field"] for e in r.json()["errors"]]
    assert job_store().unfinished() == before  # nothing was queued


async def test_a_campaign_of_more_than_10000_cases_is_refused(client: httpx.AsyncClient) -> None:
    body = {"cases": [{"id": str(i), "preset": "meehan2020"} for i in range(10_001)]}
    r = await submit(client, body)
    assert r.status_code == 422 and "10000" in r.text.replace(",", "")


async def test_a_campaign_beyond_the_queue_cap_answers_429(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    job_store().create({"case": {}, "simulation": {}})  # one job waits: three fit alone, not now
    setting("max_queued_jobs", str(job_store().unfinished() + 2))
    r = await submit(client, campaign_body(3))
    assert r.status_code == 429 and "SQUEAL_MAX_QUEUED_JOBS" in r.json()["detail"]


async def test_an_unknown_campaign_is_404(client: httpx.AsyncClient) -> None:
    for path in ("/campaigns/nope", "/campaigns/nope/results"):
        r = await client.get(path)
        assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"


# ------------------------------------------------------------------ idempotency


async def test_the_same_key_and_body_answer_the_same_job(client: httpx.AsyncClient) -> None:
    body = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.1}})
    headers = {**JSON_BODY, "idempotency-key": "curve-17-run-1"}
    first = await client.post("/simulate", content=body, headers=headers)
    again = await client.post("/simulate", content=body, headers=headers)
    assert first.status_code == again.status_code == 202
    assert first.json()["id"] == again.json()["id"]
    assert sum(1 for i in pending_ids() if i == first.json()["id"]) == 1
    other = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.2}})
    r = await client.post("/simulate", content=other, headers=headers)
    assert r.status_code == 422 and "curve-17-run-1" in r.json()["detail"]
    # The same body with another key (or none) is another job.
    fresh = await client.post("/simulate", content=body, headers=JSON_BODY)
    assert fresh.json()["id"] != first.json()["id"]


async def test_a_campaign_key_answers_the_first_campaign(client: httpx.AsyncClient) -> None:
    first = await submit(client, campaign_body(2), **{"idempotency-key": "network-2026-12"})
    again = await submit(client, campaign_body(2), **{"idempotency-key": "network-2026-12"})
    assert first.json()["id"] == again.json()["id"] and again.json()["total"] == 2
    r = await submit(client, campaign_body(3), **{"idempotency-key": "network-2026-12"})
    assert r.status_code == 422


@pytest.mark.parametrize("key", ["", "x" * 256, "tab\there"])
async def test_an_unusable_key_is_400(client: httpx.AsyncClient, key: str) -> None:
    body = json.dumps({"preset": "meehan2020"})
    r = await client.post("/simulate", content=body, headers={**JSON_BODY, "idempotency-key": key})
    assert r.status_code == 400 and "Idempotency-Key" in r.json()["detail"]


# ------------------------------------------------------------- request ids, metrics


async def test_a_request_id_is_echoed_stored_and_logged(
    client: httpx.AsyncClient, caplog: pytest.LogCaptureFixture
) -> None:
    from service.logs import JsonFormatter

    body = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.05}})
    r = await client.post(
        "/simulate", content=body, headers={**JSON_BODY, "x-request-id": "trace-abc-1"}
    )
    assert r.headers["x-request-id"] == "trace-abc-1"
    job = r.json()
    assert job["request_id"] == "trace-abc-1"
    with caplog.at_level(logging.INFO, logger="squeal.jobs"):
        execute(job_store(), job["id"])  # the worker logs under the submission's id
    lines = [json.loads(JsonFormatter().format(rec)) for rec in caplog.records]
    assert lines and all(line["request_id"] == "trace-abc-1" for line in lines)
    assert any(f"job {job['id']} succeeded" in line["message"] for line in lines)
    made = await client.get("/health")
    assert len(made.headers["x-request-id"]) == 32  # made where none was sent
    unusable = await client.get("/health", headers={"x-request-id": "a b"})
    assert unusable.headers["x-request-id"] != "a b"


async def test_metrics_in_the_prometheus_text_format(client: httpx.AsyncClient) -> None:
    from prometheus_client.parser import text_string_to_metric_families

    await client.get("/simulate/nope")
    r = await client.get("/metrics")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/plain")
    families = {f.name: f for f in text_string_to_metric_families(r.text)}
    requests = {
        (s.labels["route"], s.labels["status"]): s.value
        for s in families["squeal_http_requests"].samples
        if s.name.endswith("_total")
    }
    assert requests[("/simulate/{job_id}", "404")] >= 1  # the template, not the path
    latency = families["squeal_http_request_duration_seconds"]
    assert any(s.labels.get("route") == "/simulate/{job_id}" for s in latency.samples)
    jobs = {s.labels["status"]: s.value for s in families["squeal_jobs"].samples}
    assert set(jobs) == {"queued", "running", "succeeded", "failed", "cancelled"}
    assert jobs["queued"] == job_store().unfinished() - jobs["running"]
    from service.jobs.huey_app import queue_depth

    assert families["squeal_queue_depth"].samples[0].value == queue_depth()
    assert families["squeal_live_workers"].samples[0].value == 0  # none runs in process
    assert families["squeal_store_up"].samples[0].value == 1
    runs = families["squeal_job_run_seconds"].samples
    count = next(s.value for s in runs if s.name.endswith("_count"))
    assert count == job_store().counts()["succeeded"]  # type: ignore[index]


async def test_a_campaign_stores_what_simulate_would_for_each_case(
    client: httpx.AsyncClient,
) -> None:
    # The cases checked together give each the job request /simulate makes of it alone:
    # a wheel of two modes runs its dominant mode, the others their own case.
    two_modes = {
        "id": "modes",
        "preset": "meehan2020",
        "contact": {"angle": 0.08},
        "wheel": {
            "position": "leading_outer",
            "modes": [
                {"mass": 74.5, "damping": 60.0, "stiffness": 3.0e9},
                {"mass": 74.5, "damping": 103.0, "stiffness": 3.57e9},
            ],
        },
    }
    cases = [
        {"id": "plain", "preset": "meehan2020-viscous"},
        two_modes,
        {"id": "angle", "preset": "meehan2020", "contact": {"angle": 0.12}},
    ]
    campaign = (await submit(client, {"cases": cases, "simulation": SHORT})).json()
    rows = (await client.get(f"/campaigns/{campaign['id']}/results")).json()["results"]
    store = job_store()
    for case, row in zip(cases, rows, strict=True):
        alone = await client.post(
            "/simulate", content=json.dumps({**case, "simulation": SHORT}), headers=JSON_BODY
        )
        mine, theirs = store.get(row["job_id"]), store.get(alone.json()["id"])
        assert mine is not None and theirs is not None
        assert mine.request == theirs.request, case["id"]
    assert store.get(rows[1]["job_id"]).request["wheel_mode"] in (1, 2)  # type: ignore[union-attr]
    await client.delete(f"/campaigns/{campaign['id']}")


async def test_a_case_over_the_step_budget_is_named_in_the_campaign(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    # Table 1 needs about 1.3e5 step attempts a second; a wheel ten times stiffer, about
    # 3.2 times as many (its mode the fastest).
    setting("max_job_steps", "200000")
    body = campaign_body(3, duration=1.0)
    body["cases"][2]["wheel"] = {"stiffness": 3.57e10}
    r = await submit(client, body)
    assert r.status_code == 422, r.text
    error = r.json()["errors"][0]
    assert error["field"] == "simulation.duration" and error["message"].startswith("cases.2:")
    del body["cases"][2]["wheel"]
    assert (await submit(client, body)).status_code == 202


async def test_a_key_whose_job_expired_makes_a_new_job(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    import time as clock

    body = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.05}})
    headers = {**JSON_BODY, "idempotency-key": "expiring-key"}
    first = (await client.post("/simulate", content=body, headers=headers)).json()
    execute(job_store(), first["id"])
    job_store().purge_finished(clock.time() + 1)  # the job expired
    again = await client.post("/simulate", content=body, headers=headers)
    assert again.status_code == 202 and again.json()["id"] != first["id"]
    campaign = (await submit(client, campaign_body(1), **{"idempotency-key": "c-exp"})).json()
    job_store().cancel_campaign(campaign["id"])
    job_store().purge_finished(clock.time() + 1)
    fresh = await submit(client, campaign_body(1), **{"idempotency-key": "c-exp"})
    assert fresh.status_code == 202 and fresh.json()["id"] != campaign["id"]


async def test_a_campaign_larger_than_a_limit_is_422_not_429(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    setting("max_queued_jobs", "2")
    r = await submit(client, campaign_body(3))
    assert r.status_code == 422 and "SQUEAL_MAX_QUEUED_JOBS" in r.json()["detail"]
    assert "retry-after" not in r.headers


async def test_an_unreachable_store_is_503_with_the_request_id(
    client: httpx.AsyncClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sqlite3

    class Down:
        def get(self, job_id: str) -> None:
            raise sqlite3.OperationalError("unable to open database file")

    monkeypatch.setattr("service.routers.simulate.job_store", lambda: Down())
    r = await client.get("/simulate/x", headers={"x-request-id": "down-1"})
    assert r.status_code == 503 and r.headers["retry-after"] == "5"
    assert r.headers["content-type"] == "application/problem+json"
    assert r.headers["x-request-id"] == "down-1"
