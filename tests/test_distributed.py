"""Past one machine, against the real servers: API replicas and worker processes apart, the
queue on Redis and the store on PostgreSQL (each test in a Redis database and a PostgreSQL
schema of its own: see tests/conftest.py). Skipped where SQUEAL_TEST_REDIS_URL and
SQUEAL_TEST_POSTGRES_URL are unset; .ci/run sets both."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest

from domain.batch import CaseBatch
from domain.parameters import MEEHAN2020, MEEHAN2020_STIFFNESS
from domain.simulation import simulate
from tests.cluster import Api, Worker, alive, children, wait_until

pytestmark = pytest.mark.slow  # real servers and simulations

#: Contact angles of the campaign's cases [rad], cycled.
ANGLES = (0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14)


@dataclass
class Cluster:
    apis: list[Api]
    workers: list[Worker]
    postgres_url: str
    redis_url: str

    def store(self) -> Any:
        from service.jobs.databases import PostgresDatabase
        from service.jobs.store import SqlJobStore

        return SqlJobStore(PostgresDatabase(self.postgres_url, pool_size=2))

    def succeeded_lines(self) -> dict[str, int]:
        """How many times the workers' logs say each job succeeded."""
        seen: dict[str, int] = {}
        for worker in self.workers:
            for line in worker.log_lines():
                words = line.get("message", "").split()
                if len(words) == 3 and words[0] == "job" and words[2] == "succeeded":
                    seen[words[1]] = seen.get(words[1], 0) + 1
        return seen


def start_cluster(
    parts: tuple[Path, str, str, list[Cluster]],
    lease: float,
    worker_nodes: tuple[str | None, str | None] = (None, None),
) -> Cluster:
    """Two API replicas and two workers, recorded for the fixture to stop (even if they
    never get ready), once both workers are ready."""
    tmp_path, postgres_url, redis_url, started = parts
    env = {
        "SQUEAL_QUEUE_URL": redis_url,
        "SQUEAL_STORE_URL": postgres_url,
        "SQUEAL_DATA_DIR": str(tmp_path / "data"),
        "SQUEAL_LEASE_DURATION": str(lease),
        "SQUEAL_LOG_FORMAT": "json",
    }
    apis = [Api(f"api-{i}", env, tmp_path) for i in (1, 2)]
    workers = [
        Worker(f"worker-{i}", {**env, **({"SQUEAL_NODE_NAME": node} if node else {})}, tmp_path)
        for i, node in zip((1, 2), worker_nodes, strict=True)
    ]
    cluster = Cluster(apis, workers, postgres_url, redis_url)
    started.append(cluster)
    for p in [*apis, *workers]:
        p.start()
    with apis[0].client() as c:

        def both_ready() -> bool:
            r = c.get("/ready")
            return r.status_code == 200 and r.json()["live_workers"] == 2

        wait_until(both_ready, "both workers ready", deadline=120)
    return cluster


@pytest.fixture
def cluster_parts(
    tmp_path: Path, postgres_url: str, redis_url: str
) -> Iterator[tuple[Path, str, str, list[Cluster]]]:
    started: list[Cluster] = []
    yield tmp_path, postgres_url, redis_url, started
    for cluster in started:
        for p in [*cluster.workers, *cluster.apis]:
            p.stop()


def clean(angle: float, duration: float) -> dict[str, float]:
    run = simulate(CaseBatch.from_case(MEEHAN2020, contact_angle=angle), duration=duration)
    assert run is not None
    return {"velocity_amplitude": run.velocity_amplitude, "spl": run.spl}


def counts(c: httpx.Client, campaign_id: str) -> dict[str, Any]:
    r = c.get(f"/campaigns/{campaign_id}")
    assert r.status_code == 200, r.text
    return dict(r.json())


def test_a_campaign_survives_a_killed_worker_and_a_flushed_redis(
    cluster_parts: tuple[Path, str, str, list[Cluster]],
) -> None:
    import redis

    cluster = start_cluster(cluster_parts, lease=3.0)
    n = 400
    body = {
        "cases": [
            {"id": f"c{i}", "preset": "meehan2020", "contact": {"angle": ANGLES[i % len(ANGLES)]}}
            for i in range(n)
        ],
        "simulation": {"duration": 1.0, "max_points": 50},
    }
    submit_to, poll_on = (api.client() for api in cluster.apis)
    with submit_to, poll_on:
        r = submit_to.post("/campaigns", json=body)
        assert r.status_code == 202, r.text
        campaign = r.json()["id"]
        # Polled on the other replica: any replica answers any campaign.
        wait_until(lambda: counts(poll_on, campaign)["counts"]["succeeded"] >= 80, "80 done")
        killed = cluster.workers[0]
        killed.kill()  # SIGKILL: its job processes die with it (PR_SET_PDEATHSIG)
        wait_until(lambda: counts(poll_on, campaign)["counts"]["succeeded"] >= 200, "200 done")
        flushed = redis.Redis.from_url(cluster.redis_url)
        waiting = counts(poll_on, campaign)["counts"]["queued"]
        assert waiting > 50 and flushed.dbsize() > 0
        flushed.flushdb()  # the queue's messages are gone; the store still has the jobs
        flushed.close()
        done = wait_until(
            lambda: (s := counts(poll_on, campaign))["status"] not in ("queued", "running") and s,
            "the campaign finished",
            deadline=180,
        )
        assert done["status"] == "succeeded", done
        assert done["counts"]["succeeded"] == n and done["progress"] == 1.0
        results = poll_on.get(f"/campaigns/{campaign}/results").json()["results"]
    assert [row["id"] for row in results] == [f"c{i}" for i in range(n)]
    # Every case has the result of a clean, uninterrupted run of its own case.
    reference = {a: clean(a, 1.0) for a in ANGLES}
    for i, row in enumerate(results):
        expected = reference[ANGLES[i % len(ANGLES)]]
        assert row["status"] == "succeeded"
        assert row["velocity_amplitude"] == expected["velocity_amplitude"], row
        assert row["spl"] == expected["spl"], row
    # Exactly once: no job's run ended succeeded twice (a queue message restored while its
    # job ran, or a second run, is refused at its claim).
    once = cluster.succeeded_lines()
    assert sorted(once) == sorted(row["job_id"] for row in results)
    assert set(once.values()) == {1}
    # The queue's loss was made good from the store, by a reaper of some process.
    restored = [
        int(line["message"].split(", ")[1].split()[0])
        for p in [*cluster.apis, *cluster.workers]
        for line in p.log_lines()
        if line.get("message", "").startswith("queued again:")
    ]
    assert sum(restored) >= waiting - 2  # (a job or two taken off the queue just before)
    store = cluster.store()
    attempts = [store.get(row["job_id"]).attempts for row in results]
    # The killed worker held one job at most (one process): run again once, the rest once.
    assert attempts.count(1) >= n - 1 and max(attempts) <= 2


def test_lease_expiry_requeues_only_the_dead_workers_jobs(
    cluster_parts: tuple[Path, str, str, list[Cluster]],
) -> None:
    # The workers name themselves as two machines: no process can see the other's die, so
    # only the lease running out tells.
    lease = 2.0
    cluster = start_cluster(cluster_parts, lease, ("node-a", "node-b"))
    store = cluster.store()
    body = {"preset": "meehan2020-stiffness", "simulation": {"duration": 25, "max_points": 50}}
    with cluster.apis[0].client() as c:
        ids = [c.post("/simulate", json=body).json()["id"] for _ in range(2)]

        def both_running() -> list[Any]:
            jobs = [store.get(i) for i in ids]
            return jobs if all(j.lease_holder for j in jobs) else []

        holders = wait_until(both_running, "both jobs running")
        by_node = {j.lease_holder.split("/")[0]: j for j in holders}
        assert set(by_node) == {"node-a", "node-b"}
        dead, live = by_node["node-a"], by_node["node-b"]
        cluster.workers[0].kill()
        lease_end = store.get(dead.id).lease_expires  # its last renewal's
        assert lease_end is not None
        ended = {
            i: wait_until(
                lambda i=i: (
                    (j := c.get(f"/simulate/{i}").json())["status"] not in ("queued", "running")
                    and j
                ),
                f"job {i} finished",
                deadline=120,
            )
            for i in ids
        }
    assert ended[dead.id]["status"] == ended[live.id]["status"] == "succeeded"
    assert ended[live.id]["attempts"] == 1  # its worker lived: never queued again
    assert ended[dead.id]["attempts"] == 2
    # Queued again only once its lease had run out.
    rerun = store.get(dead.id)
    assert rerun.started_at >= lease_end
    reference = simulate(CaseBatch.from_case(MEEHAN2020_STIFFNESS), duration=25)
    assert reference is not None
    assert ended[dead.id]["result"]["velocity_amplitude"] == reference.velocity_amplitude


def test_a_cut_off_worker_cannot_overwrite_the_run_that_replaced_it(
    cluster_parts: tuple[Path, str, str, list[Cluster]],
) -> None:
    cluster = start_cluster(cluster_parts, 1.5, ("node-a", "node-b"))
    store = cluster.store()
    body = {"preset": "meehan2020-stiffness", "simulation": {"duration": 10, "max_points": 50}}
    with cluster.apis[1].client() as c:
        job_id = c.post("/simulate", json=body).json()["id"]
        first = wait_until(lambda: (j := store.get(job_id)).lease_holder and j, "running")
        node, pid = first.lease_holder.split("/")
        process = int(pid)
        owner = cluster.workers[0] if node == "node-a" else cluster.workers[1]
        assert process in children(owner.pid)
        os.kill(process, signal.SIGSTOP)  # hung, or cut off from the store: no renewals
        try:
            done = wait_until(
                lambda: (j := c.get(f"/simulate/{job_id}").json())["status"] == "succeeded" and j,
                "the other worker's run",
                deadline=120,
            )
        finally:
            os.kill(process, signal.SIGCONT)  # it wakes and finds its lease gone
        assert done["attempts"] == 2
        wait_until(
            lambda: any("dropped" in line.get("message", "") for line in owner.log_lines()),
            "the woken run dropped",
            deadline=60,
        )
        assert alive(process)  # it dropped the run and lives on as a worker
        after = c.get(f"/simulate/{job_id}").json()
    assert after["result"] == done["result"] and after["finished_at"] == done["finished_at"]
    assert cluster.succeeded_lines() == {job_id: 1}


def test_idempotency_and_metrics_across_replicas(
    cluster_parts: tuple[Path, str, str, list[Cluster]],
) -> None:
    from prometheus_client.parser import text_string_to_metric_families

    cluster = start_cluster(cluster_parts, lease=5.0)
    body = {"preset": "meehan2020", "simulation": {"duration": 0.5}}
    one, two = (api.client() for api in cluster.apis)
    with one, two:
        key = {"idempotency-key": "curve-88/run-1", "x-request-id": "req-88"}
        first = one.post("/simulate", json=body, headers=key)
        again = two.post("/simulate", json=body, headers=key)
        assert first.status_code == again.status_code == 202
        assert first.json()["id"] == again.json()["id"]
        assert first.headers["x-request-id"] == "req-88"
        other = two.post("/simulate", json={**body, "id": "x"}, headers=key)
        assert other.status_code == 422
        job = wait_until(
            lambda: (
                (j := two.get(f"/simulate/{first.json()['id']}").json())["status"] == "succeeded"
                and j
            ),
            "the job ran",
        )
        assert job["request_id"] == "req-88" and job["attempts"] == 1
        worker_lines = [
            line for w in cluster.workers for line in w.log_lines() if job["id"] in line["message"]
        ]
        assert worker_lines and all(line["request_id"] == "req-88" for line in worker_lines)
        api_lines = [ln for ln in cluster.apis[0].log_lines() if ln.get("request_id") == "req-88"]
        assert api_lines  # the access log line of the submission
        scraped = []
        for c in (one, two):
            families = {f.name: f for f in text_string_to_metric_families(c.get("/metrics").text)}
            jobs = {s.labels["status"]: s.value for s in families["squeal_jobs"].samples}
            scraped.append((jobs, families["squeal_live_workers"].samples[0].value))
        # The store's figures are the same on every replica.
        assert scraped[0] == scraped[1]
        assert scraped[0][0]["succeeded"] == 1 and scraped[0][1] == 2
