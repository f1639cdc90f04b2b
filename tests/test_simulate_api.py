"""POST /simulate validates at once, before any job exists."""

from __future__ import annotations

import json
import os
from typing import Any

import httpx
import pytest

from conftest import Setting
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
        (  # statically divergent: /predict refuses it, and so does /simulate
            {
                "preset": "meehan2020",
                "wheel": {"stiffness": 1e3},
                "contact": {"stiffness": 1e11, "angle": 0.16},
            },
            "(body)",
        ),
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


async def test_a_run_beyond_the_step_budget_is_refused_before_any_job(
    client: httpx.AsyncClient, setting: Setting
) -> None:

    before = job_store().list_jobs(1, 0)[1]
    # A stiff rail mode at 225 kHz for 60 s: about 1.4e9 steps, far past the default budget
    # (the wheel's output rate alone would not show it).
    body = {
        "preset": "meehan2020",
        "rail": {"mass": 0.5, "damping": 1e3, "stiffness": 1e12},
        "simulation": {"duration": 60},
    }
    r = await client.post(
        "/simulate", content=json.dumps(body), headers={"content-type": "application/json"}
    )
    assert r.status_code == 422, r.text
    assert r.json()["errors"][0]["field"] == "simulation.duration"
    assert "steps" in r.json()["detail"] and "at most" in r.json()["detail"]
    assert job_store().list_jobs(1, 0)[1] == before
    # Accepted under a budget that allows it.
    setting("max_job_steps", str(10**10))
    from service.simulation_request import prepare

    assert prepare(json.dumps(body).encode())["simulation"]["duration"] == 60


@pytest.mark.slow
def test_a_job_past_its_wall_clock_budget_fails_with_a_code(
    tmp_path: Any, setting: Setting
) -> None:
    from service.jobs.databases import SqliteDatabase
    from service.jobs.runner import execute
    from service.jobs.store import SqlJobStore
    from service.simulation_request import prepare

    store = SqlJobStore(SqliteDatabase(tmp_path / "jobs.db"))
    job = store.create(prepare(b'{"preset": "meehan2020", "simulation": {"duration": 2}}'))
    setting("max_job_seconds", "0.001")
    execute(store, job.id)
    done = store.get(job.id)
    assert done is not None and done.status == "failed" and done.result is None
    assert done.error is not None
    assert (done.error["code"], done.error["status"]) == ("time_budget", 422)
    assert "SQUEAL_MAX_JOB_SECONDS" in done.error["detail"]


async def test_a_full_queue_answers_429_with_retry_after(
    client: httpx.AsyncClient, setting: Setting
) -> None:

    body = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.1}})
    headers = {"content-type": "application/json"}
    unfinished = job_store().unfinished()  # in process nothing runs them
    setting("max_queued_jobs", str(unfinished + 1))
    assert (await client.post("/simulate", content=body, headers=headers)).status_code == 202
    r = await client.post("/simulate", content=body, headers=headers)
    assert r.status_code == 429 and r.headers["retry-after"] == "10"
    assert r.headers["content-type"] == "application/problem+json"
    assert "SQUEAL_MAX_QUEUED_JOBS" in r.json()["detail"]


async def test_finished_jobs_expire(client: httpx.AsyncClient, setting: Setting) -> None:

    store = job_store()
    job = store.create({"case": {}, "simulation": {}})
    problem = {"type": "about:blank", "title": "t", "status": 422, "detail": "d", "code": "x"}
    store.claim(job.id, "test/1", lease=60)
    store.fail(job.id, "test/1", problem)
    shown = (await client.get(f"/simulate/{job.id}")).json()
    finished = store.get(job.id)
    assert finished is not None and finished.finished_at is not None
    # expires_at is finished_at plus the retention (7 days by default).
    from datetime import datetime

    expires = datetime.fromisoformat(shown["expires_at"]).timestamp()
    assert expires - finished.finished_at == pytest.approx(7 * 24 * 3600, abs=0.01)
    setting("job_retention", "1e-6")
    body = json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.1}})
    r = await client.post("/simulate", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 202
    assert (await client.get(f"/simulate/{job.id}")).status_code == 404


async def test_not_ready_without_workers(client: httpx.AsyncClient) -> None:
    # In process no worker runs: the API is alive but not ready for jobs.
    assert (await client.get("/health")).status_code == 200
    r = await client.get("/ready")
    assert r.status_code == 503 and r.headers["retry-after"] == "1"
    assert r.headers["content-type"] == "application/problem+json"


async def test_an_expired_job_is_gone_at_once(client: httpx.AsyncClient, setting: Setting) -> None:
    store = job_store()
    job = store.create({"case": {}, "simulation": {}})
    problem = {"type": "about:blank", "title": "t", "status": 422, "detail": "d", "code": "x"}
    store.claim(job.id, "test/1", lease=60)
    store.fail(job.id, "test/1", problem)
    assert (await client.get(f"/simulate/{job.id}")).status_code == 200
    setting("job_retention", "1e-6")  # no submission since: the row is still in the store
    assert (await client.get(f"/simulate/{job.id}")).status_code == 404


async def test_a_job_whose_worker_died_is_queued_again_until_its_attempts_run_out(
    client: httpx.AsyncClient,
) -> None:
    import socket
    import subprocess
    import sys

    from service.jobs.huey_app import pending_ids

    store = job_store()
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, check=True
    )
    host = socket.gethostname()
    lost, alive = (store.create({"case": {}, "simulation": {}}) for _ in range(2))
    assert store.claim(lost.id, f"{host}/{int(gone.stdout)}", lease=600) is not None
    assert store.claim(alive.id, f"{host}/{os.getpid()}", lease=600) is not None
    # Its lease has time left, but its holder on this host is gone: queued again at once.
    shown = (await client.get(f"/simulate/{lost.id}")).json()
    assert shown["status"] == "queued" and shown["attempts"] == 1
    assert lost.id in pending_ids()
    # A job whose worker lives runs on, listed or not.
    await client.get("/simulate")
    still = store.get(alive.id)
    assert still is not None and still.status == "running"
    # The last attempt's lease lapsing ends the job: failed, worker_lost.
    for _ in range(2):
        assert store.claim(lost.id, f"{host}/{int(gone.stdout)}", lease=600) is not None
        shown = (await client.get(f"/simulate/{lost.id}")).json()
    assert shown["status"] == "failed" and shown["attempts"] == 3
    assert (shown["error"]["code"], shown["error"]["status"]) == ("worker_lost", 500)
    store.stopped(alive.id, f"{host}/{os.getpid()}")


async def test_the_plot_of_a_job_without_a_result_is_409(client: httpx.AsyncClient) -> None:
    # In process no worker runs: the job stays queued.
    r = await client.post(
        "/simulate",
        content=json.dumps({"preset": "meehan2020", "simulation": {"duration": 0.1}}),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 202, r.text
    plot = await client.get(f"/simulate/{r.json()['id']}/plot")
    assert plot.status_code == 409 and "queued" in plot.json()["detail"]
    # A browser's navigation takes anything: the plot (here: not yet), not a 406.
    navigation = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"
    plot = await client.get(f"/simulate/{r.json()['id']}/plot", headers={"accept": navigation})
    assert plot.status_code == 409
    assert (await client.get("/simulate/0123/plot")).status_code == 404
