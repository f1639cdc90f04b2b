"""The job store: status, progress and results of simulation jobs.

A small interface (pygeoapi's job manager in spirit) with one implementation on SQLite, in the
same database file as Huey's SQLite queue. The store is the source of truth: the queue only
carries job ids, and a restart rebuilds the queue from the store.
"""

from __future__ import annotations

import sqlite3
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any, Protocol

import orjson

from service.jobs.status import JobStatus
from service.settings import get_settings

#: The SQLite file of the job table (and of Huey's embedded queue) in the data directory.
DATABASE = "squeal.db"


@dataclass(frozen=True)
class Job:
    id: str
    status: JobStatus
    progress: float
    created_at: float
    started_at: float | None
    finished_at: float | None
    request: dict[str, Any]
    result: dict[str, Any] | None
    error: dict[str, Any] | None
    cancel_requested: bool
    attempts: int
    owner: str | None = None
    worker: int | None = None  #: process id of the worker running the job


class QueueFullError(Exception):
    """No job was created: the unfinished jobs already reach a limit."""

    def __init__(self, scope: str, limit: int) -> None:
        super().__init__(f"{limit:,} unfinished jobs ({scope})")
        self.scope = scope  #: "service" or "caller"
        self.limit = limit


def _dumps(value: Any) -> str:
    """JSON text of a stored value (orjson: a 4,000-point history in a fraction of a
    millisecond, where the standard library takes several)."""
    return orjson.dumps(value).decode()


def _result(text: str | None) -> dict[str, Any] | None:
    if not text:
        return None
    result: dict[str, Any] = orjson.loads(text)
    if "cpu_time" in result:  # stored before the field was named for what it is
        result["wall_time"] = result.pop("cpu_time")
    return result


def iso(timestamp: float | None) -> str | None:
    if timestamp is None:
        return None
    return datetime.fromtimestamp(timestamp, UTC).isoformat(timespec="milliseconds")


class JobStore(Protocol):
    """What the service and the tasks need of a job store."""

    def create(
        self,
        request: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
    ) -> Job:
        """A queued job; ``owner`` is the caller's identity where API keys are in force.

        Raises :class:`QueueFullError`, creating nothing, where the queued and running jobs
        already number ``limit``, or ``owner_limit`` of the owner's (counted and inserted in
        one transaction, so concurrent submissions never overshoot)."""

    def get(self, job_id: str) -> Job | None: ...

    def list_jobs(self, limit: int, offset: int, owner: str | None = None) -> tuple[list[Job], int]:
        """The newest jobs and how many there are (of ``owner`` only, where given)."""

    def claim(self, job_id: str, worker: int | None = None) -> Job | None:
        """queued -> running, atomically, by process ``worker``; None if the job is not
        queued any more."""

    def progress(self, job_id: str, fraction: float) -> None: ...

    def succeed(self, job_id: str, result: dict[str, Any]) -> None:
        """The job ends succeeded with its result."""

    def fail(self, job_id: str, error: dict[str, Any]) -> None:
        """The job ends failed with a problem document."""

    def stopped(self, job_id: str) -> None:
        """A running job stopped on request: it ends cancelled."""

    def cancel(self, job_id: str) -> Job | None:
        """A queued job ends cancelled now; a running one is asked to stop."""

    def cancel_requested(self, job_id: str) -> bool: ...

    def unfinished(self) -> int:
        """How many jobs are queued or running."""

    def purge_finished(self, before: float) -> int:
        """Delete the jobs that finished before ``before`` (a Unix time); how many."""

    def requeue_interrupted(self) -> list[str]:
        """Running jobs (their process died) go back to queued; returns all queued ids."""

    def fail_lost(self, alive: Callable[[int], bool], error: dict[str, Any]) -> list[str]:
        """Running jobs whose worker process is not ``alive`` end failed with ``error``;
        their ids."""


_SCHEMA = """
create table if not exists jobs (
    id text primary key,
    status text not null,
    progress real not null default 0,
    created_at real not null,
    started_at real,
    finished_at real,
    request text not null,
    result text,
    error text,
    cancel_requested integer not null default 0,
    attempts integer not null default 0,
    owner text,
    worker integer
);
create index if not exists jobs_created on jobs (created_at desc);
create index if not exists jobs_status on jobs (status);
create index if not exists jobs_finished on jobs (finished_at);
"""


class SqliteJobStore:
    """:class:`JobStore` on SQLite (WAL mode, one connection per call: safe across the API's
    threads and the worker processes)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._db() as db:
            db.executescript(_SCHEMA)
            # Stores written before jobs had owners gain the column (their jobs have none).
            names = {r["name"] for r in db.execute("pragma table_info(jobs)")}
            for column, kind in (("owner", "text"), ("worker", "integer")):
                if column not in names:
                    db.execute(f"alter table jobs add column {column} {kind}")

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        db.execute("pragma journal_mode=wal")
        db.execute("pragma synchronous=normal")
        db.row_factory = sqlite3.Row
        return db

    @contextmanager
    def _db(self) -> Iterator[sqlite3.Connection]:
        """A connection for one operation, closed after it (autocommit mode)."""
        db = self._connect()
        try:
            yield db
        finally:
            db.close()

    def _run(self, sql: str, args: tuple[Any, ...] = ()) -> sqlite3.Cursor:
        with self._db() as db:
            return db.execute(sql, args)

    @staticmethod
    def _job(row: sqlite3.Row) -> Job:
        return Job(
            id=row["id"],
            status=JobStatus(row["status"]),
            progress=row["progress"],
            created_at=row["created_at"],
            started_at=row["started_at"],
            finished_at=row["finished_at"],
            request=orjson.loads(row["request"]),
            result=_result(row["result"]),
            error=orjson.loads(row["error"]) if row["error"] else None,
            cancel_requested=bool(row["cancel_requested"]),
            attempts=row["attempts"],
            owner=row["owner"],
            worker=row["worker"],
        )

    def create(
        self,
        request: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
    ) -> Job:
        job_id = uuid.uuid4().hex
        unfinished = "select count(*) from jobs where status in ('queued', 'running')"
        with self._db() as db:
            db.execute("begin immediate")  # the write lock first: no count goes stale
            try:
                if limit is not None and db.execute(unfinished).fetchone()[0] >= limit:
                    raise QueueFullError("service", limit)
                if (
                    owner is not None
                    and owner_limit is not None
                    and db.execute(f"{unfinished} and owner = ?", (owner,)).fetchone()[0]
                    >= owner_limit
                ):
                    raise QueueFullError("caller", owner_limit)
                db.execute(
                    "insert into jobs (id, status, created_at, request, owner) "
                    "values (?, 'queued', ?, ?, ?)",
                    (job_id, time.time(), _dumps(request), owner),
                )
            except BaseException:
                db.execute("rollback")
                raise
            db.execute("commit")
        job = self.get(job_id)
        assert job is not None
        return job

    def get(self, job_id: str) -> Job | None:
        with self._db() as db:
            row = db.execute("select * from jobs where id = ?", (job_id,)).fetchone()
        return self._job(row) if row else None

    def list_jobs(self, limit: int, offset: int, owner: str | None = None) -> tuple[list[Job], int]:
        mine = "where owner = ?" if owner is not None else ""
        args: tuple[Any, ...] = (owner,) if owner is not None else ()
        with self._db() as db:
            rows = db.execute(
                f"select * from jobs {mine} order by created_at desc, id limit ? offset ?",
                (*args, limit, offset),
            ).fetchall()
            total = db.execute(f"select count(*) from jobs {mine}", args).fetchone()[0]
        return [self._job(r) for r in rows], int(total)

    def claim(self, job_id: str, worker: int | None = None) -> Job | None:
        cur = self._run(
            "update jobs set status = 'running', started_at = ?, progress = 0, worker = ?, "
            "attempts = attempts + 1 where id = ? and status = 'queued' and cancel_requested = 0",
            (time.time(), worker, job_id),
        )
        return self.get(job_id) if cur.rowcount == 1 else None

    def progress(self, job_id: str, fraction: float) -> None:
        self._run(
            "update jobs set progress = ? where id = ? and status = 'running'",
            (min(max(fraction, 0.0), 1.0), job_id),
        )

    def succeed(self, job_id: str, result: dict[str, Any]) -> None:
        self._run(
            "update jobs set status = ?, finished_at = ?, result = ?, progress = 1 where id = ?",
            (JobStatus.SUCCEEDED, time.time(), _dumps(result), job_id),
        )

    def fail(self, job_id: str, error: dict[str, Any]) -> None:
        self._run(
            "update jobs set status = ?, finished_at = ?, error = ? where id = ?",
            (JobStatus.FAILED, time.time(), _dumps(error), job_id),
        )

    def stopped(self, job_id: str) -> None:
        self._run(
            "update jobs set status = ?, finished_at = ? where id = ?",
            (JobStatus.CANCELLED, time.time(), job_id),
        )

    def cancel(self, job_id: str) -> Job | None:
        now = time.time()
        with self._db() as db:
            db.execute("begin immediate")
            db.execute(
                "update jobs set status = 'cancelled', finished_at = ?, "
                "cancel_requested = 1 where id = ? and status = 'queued'",
                (now, job_id),
            )
            db.execute(
                "update jobs set cancel_requested = 1 where id = ? and status = 'running'",
                (job_id,),
            )
            db.execute("commit")
        return self.get(job_id)

    def cancel_requested(self, job_id: str) -> bool:
        with self._db() as db:
            row = db.execute("select cancel_requested from jobs where id = ?", (job_id,)).fetchone()
        return bool(row and row[0])

    def unfinished(self) -> int:
        with self._db() as db:
            row = db.execute(
                "select count(*) from jobs where status in ('queued', 'running')"
            ).fetchone()
        return int(row[0])

    def purge_finished(self, before: float) -> int:
        cur = self._run(
            "delete from jobs where finished_at is not null and finished_at < ?", (before,)
        )
        return int(cur.rowcount)

    def requeue_interrupted(self) -> list[str]:
        with self._db() as db:
            db.execute("begin immediate")
            # A running job whose cancellation was asked for ends cancelled, not re-run.
            db.execute(
                "update jobs set status = 'cancelled', finished_at = ? where "
                "status = 'running' and cancel_requested = 1",
                (time.time(),),
            )
            db.execute(
                "update jobs set status = 'queued', started_at = null, progress = 0, worker = null "
                "where status = 'running'"
            )
            ids = [
                r[0]
                for r in db.execute(
                    "select id from jobs where status = 'queued' order by created_at, id"
                )
            ]
            db.execute("commit")
        return ids

    def fail_lost(self, alive: Callable[[int], bool], error: dict[str, Any]) -> list[str]:
        with self._db() as db:
            running = db.execute(
                "select id, worker from jobs where status = 'running' and worker is not null"
            ).fetchall()
        lost = [(r["id"], r["worker"]) for r in running if not alive(r["worker"])]
        failed = []
        for job_id, worker in lost:
            # Only if still running under that worker: a job that ended meanwhile keeps its end.
            cur = self._run(
                "update jobs set status = ?, finished_at = ?, error = ? "
                "where id = ? and status = 'running' and worker = ?",
                (JobStatus.FAILED, time.time(), _dumps(error), job_id, worker),
            )
            if cur.rowcount == 1:
                failed.append(job_id)
        return failed


def database_path() -> Path:
    """The SQLite file of the configured data directory."""
    return Path(get_settings().data_dir) / DATABASE


@cache
def job_store() -> JobStore:
    """The process's job store (the store of record), opened on first use."""
    return SqliteJobStore(database_path())
