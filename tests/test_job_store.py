"""The job store on both databases: migrations, leases, idempotency keys, campaigns.

Each test runs on SQLite (a file of its own) and on PostgreSQL (a schema of its own, where
SQUEAL_TEST_POSTGRES_URL is set; skipped with that reason elsewhere).
"""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from service.jobs.databases import Database, PostgresDatabase, SqliteDatabase, open_database
from service.jobs.leases import gone_from_this_host, node
from service.jobs.migrations import LATEST, MIGRATIONS, migrate, schema_version
from service.jobs.status import JobStatus
from service.jobs.store import (
    Idempotency,
    IdempotencyConflictError,
    QueueFullError,
    SqlJobStore,
)

REQUEST: dict[str, Any] = {"case": {}, "simulation": {}}
PROBLEM = {"type": "about:blank", "title": "t", "status": 422, "detail": "d", "code": "x"}


@pytest.fixture(params=["sqlite", "postgresql"])
def database(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Database]:
    db: Database
    if request.param == "sqlite":
        db = SqliteDatabase(tmp_path / "squeal.db")
    else:
        db = PostgresDatabase(request.getfixturevalue("postgres_url"), pool_size=8)
    yield db
    db.close()


@pytest.fixture
def store(database: Database) -> SqlJobStore:
    return SqlJobStore(database, max_attempts=2)


def dead_pid() -> int:
    """The id of a process of this machine that has ended."""
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, check=True
    )
    return int(gone.stdout)


# ------------------------------------------------------------------ migrations


def test_a_new_store_is_at_the_latest_version_and_migrating_again_does_nothing(
    database: Database,
) -> None:
    assert schema_version(database) == 0
    assert migrate(database) == list(range(1, LATEST + 1))
    assert schema_version(database) == LATEST
    assert migrate(database) == []


def test_replicas_starting_together_apply_each_migration_once(database: Database) -> None:
    with ThreadPoolExecutor(4) as pool:
        applied = list(pool.map(lambda _: migrate(database), range(4)))
    assert sorted(v for a in applied for v in a) == list(range(1, LATEST + 1))


def test_a_store_from_before_migrations_is_adopted_with_its_jobs(tmp_path: Path) -> None:
    # The table as releases without migrations wrote it (no owner or worker column yet).
    path = tmp_path / "squeal.db"
    with sqlite3.connect(path) as db:
        db.execute(
            "create table jobs (id text primary key, status text not null, progress real not "
            "null default 0, created_at real not null, started_at real, finished_at real, "
            "request text not null, result text, error text, cancel_requested integer not "
            "null default 0, attempts integer not null default 0)"
        )
        db.execute(
            "insert into jobs (id, status, created_at, finished_at, request, result) values "
            "('old', 'succeeded', 1.0, 2.0, '{}', '{\"cpu_time\": 0.5}')"
        )
    store = SqlJobStore(SqliteDatabase(path))
    assert schema_version(store.database) == LATEST
    old = store.get("old")
    assert old is not None and old.status is JobStatus.SUCCEEDED
    assert old.result == {"wall_time": 0.5} and old.owner is None


def test_store_urls() -> None:
    assert isinstance(open_database(None, Path("x.db")), SqliteDatabase)
    assert isinstance(open_database("sqlite:", Path("x.db")), SqliteDatabase)
    other = open_database("sqlite:///tmp/elsewhere.db", Path("x.db"))
    assert isinstance(other, SqliteDatabase) and other.path == Path("/tmp/elsewhere.db")
    with pytest.raises(ValueError, match="mysql: is not a store"):
        open_database("mysql://secret@host/db", Path("x.db"))


# ---------------------------------------------------------------------- leases


def test_a_result_is_written_once_and_only_by_the_lease_holder(store: SqlJobStore) -> None:
    job = store.create(REQUEST)
    claimed = store.claim(job.id, "host-a/1", lease=30)
    assert claimed is not None and claimed.lease_holder == "host-a/1" and claimed.attempts == 1
    assert store.claim(job.id, "host-b/2", lease=30) is None  # one claim only
    assert not store.succeed(job.id, "host-b/2", {"spl": 1.0})  # not its lease
    assert store.succeed(job.id, "host-a/1", {"spl": 2.0, "history": {"time": [0.0]}})
    assert not store.succeed(job.id, "host-a/1", {"spl": 3.0})  # the second write refused
    assert not store.fail(job.id, "host-a/1", PROBLEM)
    done = store.get(job.id)
    assert done is not None and done.status is JobStatus.SUCCEEDED
    assert done.result == {"spl": 2.0, "history": {"time": [0.0]}}


def test_an_expired_lease_is_queued_again_and_its_late_run_is_refused(
    store: SqlJobStore,
) -> None:
    job = store.create(REQUEST)
    store.claim(job.id, "host-a/1", lease=0.05)
    time.sleep(0.1)  # the lease runs out: nothing to poll, the clock is the condition
    assert store.expire_leases(time.time(), lambda holder: False) == [job.id]
    again = store.get(job.id)
    assert again is not None and again.status is JobStatus.QUEUED and again.lease_holder is None
    renewal = store.renew(job.id, "host-a/1", lease=30, progress=0.5)
    assert not renewal.held  # the cut-off worker learns it at its next renewal
    assert store.claim(job.id, "host-b/2", lease=30) is not None
    assert not store.succeed(job.id, "host-a/1", {"spl": 1.0})
    assert store.succeed(job.id, "host-b/2", {"spl": 2.0})
    done = store.get(job.id)
    assert done is not None and done.result == {"spl": 2.0} and done.attempts == 2


def test_only_lapsed_leases_are_queued_again(store: SqlJobStore) -> None:
    renewed, lapsed, lost = (store.create(REQUEST) for _ in range(3))
    store.claim(renewed.id, "host-a/1", lease=0.05)
    store.claim(lapsed.id, "host-b/2", lease=0.05)
    store.claim(lost.id, "host-c/3", lease=30)
    time.sleep(0.1)
    renewal = store.renew(renewed.id, "host-a/1", lease=30, progress=0.25)
    assert renewal.held and not renewal.cancel_requested
    requeued = store.expire_leases(time.time(), lambda holder: holder == "host-c/3")
    assert sorted(requeued) == sorted([lapsed.id, lost.id])
    kept = store.get(renewed.id)
    assert kept is not None and kept.status is JobStatus.RUNNING and kept.progress == 0.25


def test_attempts_run_out_then_the_job_fails_worker_lost(store: SqlJobStore) -> None:
    job = store.create(REQUEST)  # max_attempts=2 (the fixture)
    for attempt in (1, 2):
        assert store.claim(job.id, f"host/{attempt}", lease=30) is not None
        store.expire_leases(time.time(), lambda holder: True)
    failed = store.get(job.id)
    assert failed is not None and failed.status is JobStatus.FAILED and failed.attempts == 2
    assert failed.error is not None and failed.error["code"] == "worker_lost"
    assert "2 attempt" in failed.error["detail"]


def test_a_lapsed_job_asked_to_stop_ends_cancelled(store: SqlJobStore) -> None:
    job = store.create(REQUEST)
    store.claim(job.id, "host/1", lease=30)
    store.cancel(job.id)
    assert store.renew(job.id, "host/1", 30, 0.1).cancel_requested
    assert store.expire_leases(time.time(), lambda holder: True) == []
    ended = store.get(job.id)
    assert ended is not None and ended.status is JobStatus.CANCELLED


def test_holders_of_this_host_whose_process_ended_are_gone() -> None:
    assert gone_from_this_host(f"{node()}/{dead_pid()}")
    assert not gone_from_this_host(f"{node()}/{os.getpid()}")
    assert not gone_from_this_host(f"another-host/{dead_pid()}")  # not ours to judge


def test_jobs_missing_from_the_queue_are_found_by_age(store: SqlJobStore) -> None:
    job = store.create(REQUEST)
    assert store.stray(time.time() - 60) == []
    assert store.stray(time.time() + 1) == [job.id]
    store.mark_enqueued([job.id], time.time() + 10)
    assert store.stray(time.time() + 1) == []


# ------------------------------------------------------------------ idempotency


def test_an_idempotency_key_answers_its_first_job(store: SqlJobStore) -> None:
    key = Idempotency.of("k-1", "simulation", REQUEST)
    first = store.create(REQUEST, idempotency=key)
    again = store.create(REQUEST, idempotency=key)
    assert again.id == first.id and again.replayed and not first.replayed
    assert store.unfinished() == 1
    other = Idempotency.of("k-1", "simulation", {**REQUEST, "case_id": "x"})
    with pytest.raises(IdempotencyConflictError):
        store.create(REQUEST, idempotency=other)
    # Keys are the caller's: another caller's k-1 is another key.
    assert store.create(REQUEST, "someone-else", idempotency=other).id != first.id


def test_concurrent_submissions_with_one_key_make_one_job(store: SqlJobStore) -> None:
    key = Idempotency.of("same", "simulation", REQUEST)
    barrier = threading.Barrier(6)

    def submit(_: int) -> str:
        barrier.wait()
        return store.create(REQUEST, idempotency=key).id

    with ThreadPoolExecutor(6) as pool:
        ids = set(pool.map(submit, range(6)))
    assert len(ids) == 1 and store.unfinished() == 1


def test_concurrent_submissions_never_overshoot_the_queue_cap(store: SqlJobStore) -> None:
    limit, attempts = 25, 8 * 20

    def submit(i: int) -> bool:
        try:
            store.create(REQUEST, limit=limit)
        except QueueFullError:
            return False
        return True

    with ThreadPoolExecutor(8) as pool:
        created = sum(pool.map(submit, range(attempts)))
    assert created == limit == store.unfinished()


# ---------------------------------------------------------------------- campaigns


def test_a_campaign_counts_reads_and_cancels_its_jobs(store: SqlJobStore) -> None:
    requests = [{**REQUEST, "case_id": f"c{i}"} for i in range(5)]
    campaign, ids = store.create_campaign(requests, {"duration": 1.0})
    assert campaign.total == 5 and len(ids) == 5
    counts, progress, finished = store.campaign_counts(campaign.id)
    assert counts[JobStatus.QUEUED] == 5 and progress == 0.0 and finished is None
    store.claim(ids[0], "h/1", 30)
    store.succeed(ids[0], "h/1", {"spl": 110.0, "history": {"time": [0.0, 1.0]}})
    store.claim(ids[1], "h/1", 30)
    store.renew(ids[1], "h/1", 30, 0.5)
    store.cancel_campaign(campaign.id)
    counts, progress, finished = store.campaign_counts(campaign.id)
    assert counts[JobStatus.SUCCEEDED] == 1 and counts[JobStatus.RUNNING] == 1
    assert counts[JobStatus.CANCELLED] == 3
    assert progress == pytest.approx((1 + 0.5 + 3) / 5)
    cases = store.campaign_cases(campaign.id)
    assert [c.case_id for c in cases] == [f"c{i}" for i in range(5)]
    assert cases[0].summary == {"spl": 110.0}  # without its history
    assert store.renew(ids[1], "h/1", 30, 0.6).cancel_requested


def test_a_campaign_beyond_the_queue_cap_creates_nothing(store: SqlJobStore) -> None:
    store.create(REQUEST)
    with pytest.raises(QueueFullError):
        store.create_campaign([REQUEST] * 5, {}, limit=5)
    assert store.unfinished() == 1


def test_a_campaign_key_answers_the_first_campaign(store: SqlJobStore) -> None:
    key = Idempotency.of("batch-7", "campaign", [REQUEST] * 3)
    first, ids = store.create_campaign([REQUEST] * 3, {}, idempotency=key)
    again, none = store.create_campaign([REQUEST] * 3, {}, idempotency=key)
    assert again.id == first.id and len(ids) == 3 and none == []
    assert store.unfinished() == 3
    with pytest.raises(IdempotencyConflictError):  # a simulation's key is not a campaign's
        store.create(REQUEST, idempotency=Idempotency.of("batch-7", "simulation", REQUEST))


def test_finished_jobs_expire_with_their_keys_and_campaigns(store: SqlJobStore) -> None:
    key = Idempotency.of("k", "simulation", REQUEST)
    job = store.create(REQUEST, idempotency=key)
    campaign, ids = store.create_campaign([REQUEST], {})
    for job_id in (job.id, ids[0]):
        store.claim(job_id, "h/1", 30)
        store.fail(job_id, "h/1", PROBLEM)
    assert store.purge_finished(time.time() + 1) == 2
    assert store.get_campaign(campaign.id) is None
    assert not store.create(REQUEST, idempotency=key).replayed  # the key went with its job


def test_workers_register_beat_and_leave(store: SqlJobStore) -> None:
    store.register_worker("h/1/a", "h", 1, 2)
    store.heartbeat("h/1/a")
    store.worker_ready("h/1/a")
    (worker,) = store.workers()
    assert worker.concurrency == 2 and worker.ready_at is not None
    store.remove_worker("h/1/a")
    assert store.workers() == []


def test_jobs_queued_before_the_migration_are_found_when_the_queue_lost_them(
    tmp_path: Path,
) -> None:
    path = tmp_path / "squeal.db"
    database = SqliteDatabase(path)
    with database.session(transaction=True) as session:
        session.execute(
            "create table schema_migrations (version integer primary key, "
            "applied_at double precision not null)"
        )
        for statement in MIGRATIONS[0][2]:
            session.execute(statement)
        session.execute("insert into schema_migrations values (1, 0)")
        session.execute(
            "insert into jobs (id, status, created_at, request) values ('q', 'queued', 1.0, '{}')"
        )
    store = SqlJobStore(database)
    assert store.stray(time.time()) == ["q"]


def test_a_workers_postgresql_store_skips_the_flush_wait_in_its_own_schema(
    postgres_url: str,
) -> None:
    schema = postgres_url.rsplit("%3D", 1)[1]
    for wait, expected in ((True, "on"), (False, "off")):
        db = PostgresDatabase(postgres_url, pool_size=1, wait_for_flush=wait)
        with db.session() as session:
            row = session.execute(
                "select current_schema() as schema, current_setting('synchronous_commit') as s"
            ).fetchone()
        db.close()
        assert (row["schema"], row["s"]) == (schema, expected)


def test_a_job_the_queue_lost_is_handed_back_on_the_second_look_only(
    store: SqlJobStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    from service.jobs import huey_app, leases

    queue: list[str] = []
    monkeypatch.setattr(huey_app, "queue_depth", lambda: len(queue))
    monkeypatch.setattr(huey_app, "pending_ids", lambda: set(queue))
    monkeypatch.setattr(huey_app, "enqueue_many", queue.extend)
    monkeypatch.setattr(leases, "_missing", {})
    kept, lost, taken = (store.create(REQUEST) for _ in range(3))
    queue.append(kept.id)  # lost's message is gone; taken's a worker took, not yet claimed
    t = time.time() + leases.STRAY_GRACE + 1
    assert leases.requeue_strays(store, t) == []  # first look: both only missing
    store.claim(taken.id, "h/1", 30)  # the worker's claim lands
    assert leases.requeue_strays(store, t + 0.1) == []  # too soon for a second look
    assert leases.requeue_strays(store, t + leases.SECOND_LOOK) == [lost.id]
    assert queue == [kept.id, lost.id]
    assert leases.requeue_strays(store, t + 5) == []  # queued again: in the queue now
