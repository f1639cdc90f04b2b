"""The job store: status, progress, leases and results of simulation jobs and campaigns.

A small interface (pygeoapi's job manager in spirit) with one implementation in SQL over
either database of :mod:`service.jobs.databases`: SQLite in the data directory (the embedded
default) or PostgreSQL (``SQUEAL_STORE_URL``). The store is the record: the queue only
carries job ids, and whatever the queue loses is queued again from the store
(:mod:`service.jobs.leases`).

A running job holds a lease, named by its holder (``host/pid``) and renewed by it; a job's
end is written only by the holder of its lease, so that a run whose lease was taken away
(its job queued again) can never overwrite the run that replaced it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import os
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any, Protocol

import orjson

from service.jobs.databases import Database, Session, open_database
from service.jobs.migrations import migrate
from service.jobs.status import FINISHED, JobStatus
from service.settings import get_settings

log = logging.getLogger("squeal.jobs")

#: The SQLite file of the job tables in the data directory.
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
    lease_holder: str | None = None  #: ``host/pid`` of the process running the job
    lease_expires: float | None = None  #: Unix time the lease ends unless renewed
    max_attempts: int = 3
    request_id: str | None = None  #: the X-Request-ID of the submission
    campaign_id: str | None = None
    #: As :meth:`JobStore.create` answers it: the job an Idempotency-Key made before (not
    #: queued again).
    replayed: bool = False


@dataclass(frozen=True)
class Campaign:
    id: str
    owner: str | None
    created_at: float
    total: int
    simulation: dict[str, Any]
    request_id: str | None
    cancel_requested: bool


@dataclass(frozen=True)
class CampaignCase:
    """One case of a campaign as its results list it."""

    index: int
    case_id: str | None
    job_id: str
    status: JobStatus
    summary: dict[str, Any] | None  #: the result without its history
    error: dict[str, Any] | None


@dataclass(frozen=True)
class Worker:
    """A worker supervisor (``squeal worker``, or the workers of ``squeal serve``)."""

    id: str
    host: str
    pid: int
    concurrency: int  #: its worker processes
    heartbeat_at: float
    ready_at: float | None  #: when the first of its processes had its kernel loaded


@dataclass(frozen=True)
class Renewal:
    """What a lease renewal found."""

    held: bool  #: the lease is still this holder's (else the run must stop, unwritten)
    cancel_requested: bool


@dataclass(frozen=True)
class Idempotency:
    """A submission's Idempotency-Key and the fingerprint of what it asked for."""

    key: str
    fingerprint: str

    @classmethod
    def of(cls, key: str, kind: str, request: Any) -> Idempotency:
        digest = hashlib.sha256(kind.encode() + orjson.dumps(request, option=orjson.OPT_SORT_KEYS))
        return cls(key, digest.hexdigest())


class QueueFullError(Exception):
    """No job was created: the unfinished jobs already reach a limit (``larger``: the
    submission alone is larger than the limit, and never fits)."""

    def __init__(self, scope: str, limit: int, larger: bool = False) -> None:
        super().__init__(f"{limit:,} unfinished jobs ({scope})")
        self.scope = scope  #: "service" or "caller"
        self.limit = limit
        self.larger = larger


class IdempotencyConflictError(Exception):
    """The Idempotency-Key was used before for a different submission."""

    def __init__(self, key: str, kind: str) -> None:
        super().__init__(f"Idempotency-Key {key!r} was used for a different {kind}")
        self.key = key
        self.kind = kind


def _dumps(value: Any) -> str:
    """JSON text of a stored value (orjson: a 4,000-point history in a fraction of a
    millisecond, where the standard library takes several)."""
    return orjson.dumps(value).decode()


def _loads(text: str | None) -> Any:
    return orjson.loads(text) if text else None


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
    """What the service, the workers and the reapers need of a job store."""

    def create(
        self,
        request: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
        idempotency: Idempotency | None = None,
        request_id: str | None = None,
    ) -> Job:
        """A queued job; ``owner`` is the caller's identity where API keys are in force.

        Raises :class:`QueueFullError`, creating nothing, where the queued and running jobs
        already number ``limit``, or ``owner_limit`` of the owner's (counted and inserted in
        one transaction, so concurrent submissions never overshoot). With ``idempotency``, a
        key used before for the same request answers the job it made then, and one used for
        another request raises :class:`IdempotencyConflictError`."""

    def get(self, job_id: str) -> Job | None: ...

    def list_jobs(self, limit: int, offset: int, owner: str | None = None) -> tuple[list[Job], int]:
        """The newest jobs and how many there are (of ``owner`` only, where given)."""

    def claim(self, job_id: str, holder: str, lease: float) -> Job | None:
        """queued -> running, atomically, under a lease of ``lease`` seconds held by
        ``holder``; None if the job is not queued any more."""

    def renew(self, job_id: str, holder: str, lease: float, progress: float) -> Renewal:
        """Extend ``holder``'s lease by ``lease`` seconds from now and record the progress."""

    def succeed(self, job_id: str, holder: str, result: dict[str, Any]) -> bool:
        """The job ends succeeded with its result, if ``holder`` still holds its lease;
        whether it was written (a second write is refused)."""

    def fail(self, job_id: str, holder: str, error: dict[str, Any]) -> bool:
        """The job ends failed with a problem document, if ``holder`` still holds its lease."""

    def stopped(self, job_id: str, holder: str) -> bool:
        """A running job stopped on request: it ends cancelled."""

    def cancel(self, job_id: str) -> Job | None:
        """A queued job ends cancelled now; a running one is asked to stop."""

    def unfinished(self) -> int:
        """How many jobs are queued or running."""

    def counts(self) -> dict[JobStatus, int]:
        """How many jobs are in each state."""

    def run_times(self, bounds: Sequence[float]) -> tuple[list[int], float, int]:
        """Of the succeeded jobs: how many ran at most each bound [s] (cumulative), the sum
        of their run times [s] and their number."""

    def purge_finished(self, before: float) -> int:
        """Delete the jobs and campaigns that finished before ``before`` (a Unix time)."""

    def expire_leases(self, now: float, lost: Callable[[str], bool]) -> list[str]:
        """Running jobs whose lease ended before ``now``, or whose holder is ``lost``, go
        back to queued while they have attempts left (else end failed, code
        ``worker_lost``); the ids queued again."""

    def stray(self, before: float) -> list[str]:
        """Queued jobs last handed to the queue before ``before``, oldest first."""

    def mark_enqueued(self, job_ids: Sequence[str], when: float) -> None: ...

    def mark_campaign_enqueued(self, campaign_id: str, when: float) -> None:
        """Its queued jobs were handed to the queue at ``when``."""

    def register_worker(self, worker_id: str, host: str, pid: int, concurrency: int) -> None: ...

    def heartbeat(self, worker_id: str) -> None: ...

    def worker_ready(self, worker_id: str) -> None: ...

    def remove_worker(self, worker_id: str) -> None: ...

    def workers(self) -> list[Worker]:
        """The registered worker supervisors (rows an hour past their last beat deleted)."""

    def create_campaign(
        self,
        requests: Sequence[dict[str, Any]],
        simulation: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
        idempotency: Idempotency | None = None,
        request_id: str | None = None,
    ) -> tuple[Campaign, list[str]]:
        """A campaign and one queued job per request, in one transaction; the campaign and
        its job ids (none for a replayed Idempotency-Key: they were queued then)."""

    def get_campaign(self, campaign_id: str) -> Campaign | None: ...

    def campaign_counts(self, campaign_id: str) -> tuple[dict[JobStatus, int], float, float | None]:
        """The campaign's jobs by state, their mean progress and when the last one ended."""

    def campaign_cases(self, campaign_id: str) -> list[CampaignCase]: ...

    def cancel_campaign(self, campaign_id: str) -> None:
        """Its queued jobs end cancelled; its running ones are asked to stop."""


class SqlJobStore:
    """:class:`JobStore` on a :class:`service.jobs.databases.Database`, its schema migrated
    when opened."""

    def __init__(self, database: Database, max_attempts: int = 3) -> None:
        self.database = database
        self.max_attempts = max_attempts
        migrate(database)

    # ----------------------------------------------------------------- jobs

    _UNFINISHED = "select count(*) as n from jobs where status in ('queued', 'running')"

    @staticmethod
    def _job(row: Any) -> Job:
        return Job(
            id=row["id"],
            status=JobStatus(row["status"]),
            progress=row["progress"],
            created_at=row["created_at"],
            started_at=row["started_at"],
            finished_at=row["finished_at"],
            request=orjson.loads(row["request"]),
            result=_result(row["result"]),
            error=_loads(row["error"]),
            cancel_requested=bool(row["cancel_requested"]),
            attempts=row["attempts"],
            owner=row["owner"],
            lease_holder=row["lease_holder"],
            lease_expires=row["lease_expires"],
            max_attempts=row["max_attempts"],
            request_id=row["request_id"],
            campaign_id=row["campaign_id"],
        )

    def _admit(
        self,
        session: Session,
        jobs: int,
        owner: str | None,
        limit: int | None,
        owner_limit: int | None,
    ) -> None:
        """Raise QueueFullError unless ``jobs`` more fit under the limits."""
        if limit is None and (owner is None or owner_limit is None):
            return
        if limit is not None and jobs > limit:
            raise QueueFullError("service", limit, larger=True)
        if owner is not None and owner_limit is not None and jobs > owner_limit:
            raise QueueFullError("caller", owner_limit, larger=True)
        self.database.exclusive(session)
        if limit is not None and session.execute(self._UNFINISHED).fetchone()["n"] + jobs > limit:
            raise QueueFullError("service", limit)
        if owner is not None and owner_limit is not None:
            mine = session.execute(f"{self._UNFINISHED} and owner = ?", (owner,)).fetchone()["n"]
            if mine + jobs > owner_limit:
                raise QueueFullError("caller", owner_limit)

    @staticmethod
    def _claim_key(
        session: Session, owner: str | None, idempotency: Idempotency, kind: str, target: str
    ) -> str | None:
        """Record the key for ``target``; the earlier target where the key was used before
        for the same request (IdempotencyConflictError for another)."""
        inserted = session.execute(
            "insert into idempotency_keys (owner, key, fingerprint, kind, target, created_at) "
            "values (?, ?, ?, ?, ?, ?) on conflict do nothing",
            (owner or "", idempotency.key, idempotency.fingerprint, kind, target, time.time()),
        )
        if inserted.rowcount == 1:
            return None
        row = session.execute(
            "select fingerprint, kind, target from idempotency_keys where owner = ? and key = ?",
            (owner or "", idempotency.key),
        ).fetchone()
        table = "jobs" if row["kind"] == "simulation" else "campaigns"
        if not session.execute(f"select 1 from {table} where id = ?", (row["target"],)).fetchone():
            # Its job or campaign expired (purged): the key is free again.
            session.execute(
                "update idempotency_keys set fingerprint = ?, kind = ?, target = ?, "
                "created_at = ? where owner = ? and key = ?",
                (idempotency.fingerprint, kind, target, time.time(), owner or "", idempotency.key),
            )
            return None
        if row["fingerprint"] != idempotency.fingerprint or row["kind"] != kind:
            raise IdempotencyConflictError(idempotency.key, kind)
        return str(row["target"])

    _INSERT_JOB = (
        "insert into jobs (id, status, created_at, enqueued_at, request, owner, max_attempts, "
        "request_id, campaign_id, case_index, case_id) "
        "values (?, 'queued', ?, ?, ?, ?, ?, ?, ?, ?, ?)"
    )

    def create(
        self,
        request: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
        idempotency: Idempotency | None = None,
        request_id: str | None = None,
    ) -> Job:
        job_id = uuid.uuid4().hex
        now = time.time()
        with self.database.session(transaction=True) as session:
            earlier = (
                self._claim_key(session, owner, idempotency, "simulation", job_id)
                if idempotency is not None
                else None
            )
            if earlier is None:
                self._admit(session, 1, owner, limit, owner_limit)
                session.execute(
                    self._INSERT_JOB,
                    (
                        job_id,
                        now,
                        now,
                        _dumps(request),
                        owner,
                        self.max_attempts,
                        request_id,
                        None,
                        None,
                        request.get("case_id"),
                    ),
                )
        job = self.get(earlier or job_id)
        assert job is not None  # an idempotency key lives as long as its job
        return dataclasses.replace(job, replayed=True) if earlier else job

    def get(self, job_id: str) -> Job | None:
        with self.database.session() as session:
            row = session.execute("select * from jobs where id = ?", (job_id,)).fetchone()
        return self._job(row) if row else None

    def list_jobs(self, limit: int, offset: int, owner: str | None = None) -> tuple[list[Job], int]:
        mine = "where owner = ?" if owner is not None else ""
        args: tuple[Any, ...] = (owner,) if owner is not None else ()
        with self.database.session() as session:
            rows = session.execute(
                f"select * from jobs {mine} order by created_at desc, id limit ? offset ?",
                (*args, limit, offset),
            ).fetchall()
            total = session.execute(f"select count(*) as n from jobs {mine}", args).fetchone()
        return [self._job(r) for r in rows], int(total["n"])

    def _write(self, sql: str, args: Sequence[Any]) -> int:
        with self.database.session() as session:
            return int(session.execute(sql, args).rowcount)

    def claim(self, job_id: str, holder: str, lease: float) -> Job | None:
        now = time.time()
        with self.database.session() as session:
            row = session.execute(
                "update jobs set status = 'running', started_at = ?, progress = 0, "
                "lease_holder = ?, lease_expires = ?, attempts = attempts + 1 "
                "where id = ? and status = 'queued' and cancel_requested = 0 returning *",
                (now, holder, now + lease, job_id),
            ).fetchone()
        return self._job(row) if row else None

    def renew(self, job_id: str, holder: str, lease: float, progress: float) -> Renewal:
        with self.database.session() as session:
            row = session.execute(
                "update jobs set lease_expires = ?, progress = ? "
                "where id = ? and status = 'running' and lease_holder = ? "
                "returning cancel_requested",
                (time.time() + lease, min(max(progress, 0.0), 1.0), job_id, holder),
            ).fetchone()
        if row is None:
            return Renewal(held=False, cancel_requested=False)
        return Renewal(held=True, cancel_requested=bool(row["cancel_requested"]))

    _HELD = "where id = ? and status = 'running' and lease_holder = ?"

    def succeed(self, job_id: str, holder: str, result: dict[str, Any]) -> bool:
        summary = {k: v for k, v in result.items() if k != "history"}
        return (
            self._write(
                f"update jobs set status = 'succeeded', finished_at = ?, result = ?, summary = ?, "
                f"progress = 1, lease_expires = null {self._HELD}",
                (time.time(), _dumps(result), _dumps(summary), job_id, holder),
            )
            == 1
        )

    def fail(self, job_id: str, holder: str, error: dict[str, Any]) -> bool:
        return (
            self._write(
                f"update jobs set status = 'failed', finished_at = ?, error = ?, "
                f"lease_expires = null {self._HELD}",
                (time.time(), _dumps(error), job_id, holder),
            )
            == 1
        )

    def stopped(self, job_id: str, holder: str) -> bool:
        return (
            self._write(
                f"update jobs set status = 'cancelled', finished_at = ?, lease_expires = null "
                f"{self._HELD}",
                (time.time(), job_id, holder),
            )
            == 1
        )

    def cancel(self, job_id: str) -> Job | None:
        with self.database.session(transaction=True) as session:
            session.execute(
                "update jobs set status = 'cancelled', finished_at = ?, "
                "cancel_requested = 1 where id = ? and status = 'queued'",
                (time.time(), job_id),
            )
            session.execute(
                "update jobs set cancel_requested = 1 where id = ? and status = 'running'",
                (job_id,),
            )
        return self.get(job_id)

    def unfinished(self) -> int:
        with self.database.session() as session:
            return int(session.execute(self._UNFINISHED).fetchone()["n"])

    def counts(self) -> dict[JobStatus, int]:
        with self.database.session() as session:
            rows = session.execute(
                "select status, count(*) as n from jobs group by status"
            ).fetchall()
        found = {JobStatus(r["status"]): int(r["n"]) for r in rows}
        return {status: found.get(status, 0) for status in JobStatus}

    def run_times(self, bounds: Sequence[float]) -> tuple[list[int], float, int]:
        run = "finished_at - started_at"
        columns = ", ".join(
            f"sum(case when {run} <= ? then 1 else 0 end) as b{i}" for i in range(len(bounds))
        )
        with self.database.session() as session:
            row = session.execute(
                f"select {columns + ', ' if columns else ''}count(*) as n, "
                f"coalesce(sum({run}), 0) as total from jobs "
                "where status = 'succeeded' and started_at is not null",
                tuple(bounds),
            ).fetchone()
        return (
            [int(row[f"b{i}"] or 0) for i in range(len(bounds))],
            float(row["total"]),
            int(row["n"]),
        )

    def purge_finished(self, before: float) -> int:
        with self.database.session(transaction=True) as session:
            # A campaign's jobs go together, once the last of them ended before ``before``:
            # its counts and results never lose a row while it is kept.
            gone = session.execute(
                "delete from jobs where finished_at is not null and finished_at < ? and "
                "(campaign_id is null or not exists (select 1 from jobs later where "
                "later.campaign_id = jobs.campaign_id and (later.finished_at is null or "
                "later.finished_at >= ?)))",
                (before, before),
            ).rowcount
            session.execute(
                "delete from campaigns where created_at < ? and not exists "
                "(select 1 from jobs where jobs.campaign_id = campaigns.id)",
                (before,),
            )
            # Keys go with what they made.
            session.execute(
                "delete from idempotency_keys where created_at < ? and not exists "
                "(select 1 from jobs where jobs.id = idempotency_keys.target) and not exists "
                "(select 1 from campaigns where campaigns.id = idempotency_keys.target)",
                (before,),
            )
        return int(gone)

    def expire_leases(self, now: float, lost: Callable[[str], bool]) -> list[str]:
        with self.database.session() as session:
            running = session.execute(
                "select id, lease_holder, lease_expires, attempts, max_attempts, "
                "cancel_requested from jobs where status = 'running'"
            ).fetchall()
        requeued = []
        for row in running:
            holder = row["lease_holder"]
            if (row["lease_expires"] or 0.0) >= now and not (holder and lost(holder)):
                continue
            # Each only if the same lease still holds it: a job renewed or ended since keeps
            # what its worker wrote.
            args: tuple[Any, ...]
            if row["cancel_requested"]:
                end, args = "status = 'cancelled', finished_at = ?", (time.time(),)
            elif row["attempts"] < row["max_attempts"]:
                end, args = (
                    "status = 'queued', started_at = null, progress = 0, enqueued_at = ?",
                    (time.time(),),
                )
            else:
                end, args = (
                    "status = 'failed', finished_at = ?, error = ?",
                    (time.time(), _dumps(worker_lost(row["attempts"]))),
                )
            changed = self._write(
                f"update jobs set {end}, lease_holder = null, lease_expires = null "
                "where id = ? and status = 'running' and lease_holder is not distinct from ? "
                "and lease_expires is not distinct from ?",
                (*args, row["id"], holder, row["lease_expires"]),
            )
            if changed == 1 and end.startswith("status = 'queued'"):
                requeued.append(row["id"])
        return requeued

    def stray(self, before: float) -> list[str]:
        with self.database.session() as session:
            rows = session.execute(
                "select id from jobs where status = 'queued' and cancel_requested = 0 "
                "and enqueued_at < ? order by created_at, id",
                (before,),
            ).fetchall()
        return [r["id"] for r in rows]

    def mark_enqueued(self, job_ids: Sequence[str], when: float) -> None:
        if not job_ids:
            return
        with self.database.session(transaction=True) as session:
            session.executemany(
                "update jobs set enqueued_at = ? where id = ?", [(when, i) for i in job_ids]
            )

    def mark_campaign_enqueued(self, campaign_id: str, when: float) -> None:
        self._write(
            "update jobs set enqueued_at = ? where campaign_id = ? and status = 'queued'",
            (when, campaign_id),
        )

    # -------------------------------------------------------------- workers

    def register_worker(self, worker_id: str, host: str, pid: int, concurrency: int) -> None:
        now = time.time()
        self._write(
            "insert into workers (id, host, pid, concurrency, started_at, heartbeat_at) "
            "values (?, ?, ?, ?, ?, ?)",
            (worker_id, host, pid, concurrency, now, now),
        )

    def heartbeat(self, worker_id: str) -> None:
        self._write("update workers set heartbeat_at = ? where id = ?", (time.time(), worker_id))

    def worker_ready(self, worker_id: str) -> None:
        self._write(
            "update workers set ready_at = coalesce(ready_at, ?) where id = ?",
            (time.time(), worker_id),
        )

    def remove_worker(self, worker_id: str) -> None:
        self._write("delete from workers where id = ?", (worker_id,))

    def workers(self) -> list[Worker]:
        with self.database.session() as session:
            # Rows of supervisors long gone (killed without a word) are cleared here.
            session.execute("delete from workers where heartbeat_at < ?", (time.time() - 3600,))
            rows = session.execute("select * from workers order by started_at").fetchall()
        return [
            Worker(
                id=r["id"],
                host=r["host"],
                pid=r["pid"],
                concurrency=r["concurrency"],
                heartbeat_at=r["heartbeat_at"],
                ready_at=r["ready_at"],
            )
            for r in rows
        ]

    # ------------------------------------------------------------ campaigns

    def create_campaign(
        self,
        requests: Sequence[dict[str, Any]],
        simulation: dict[str, Any],
        owner: str | None = None,
        *,
        limit: int | None = None,
        owner_limit: int | None = None,
        idempotency: Idempotency | None = None,
        request_id: str | None = None,
    ) -> tuple[Campaign, list[str]]:
        campaign_id = uuid.uuid4().hex
        now = time.time()
        ids = [uuid.uuid4().hex for _ in requests]
        with self.database.session(transaction=True) as session:
            earlier = (
                self._claim_key(session, owner, idempotency, "campaign", campaign_id)
                if idempotency is not None
                else None
            )
            if earlier is None:
                self._admit(session, len(requests), owner, limit, owner_limit)
                session.execute(
                    "insert into campaigns (id, owner, created_at, total, simulation, "
                    "request_id) values (?, ?, ?, ?, ?, ?)",
                    (campaign_id, owner, now, len(requests), _dumps(simulation), request_id),
                )
                session.executemany(
                    self._INSERT_JOB,
                    [
                        (
                            job_id,
                            now,
                            now,
                            _dumps(request),
                            owner,
                            self.max_attempts,
                            request_id,
                            campaign_id,
                            index,
                            request.get("case_id"),
                        )
                        for index, (job_id, request) in enumerate(zip(ids, requests, strict=True))
                    ],
                )
        campaign = self.get_campaign(earlier or campaign_id)
        assert campaign is not None
        return campaign, [] if earlier else ids

    def get_campaign(self, campaign_id: str) -> Campaign | None:
        with self.database.session() as session:
            row = session.execute("select * from campaigns where id = ?", (campaign_id,)).fetchone()
        if row is None:
            return None
        return Campaign(
            id=row["id"],
            owner=row["owner"],
            created_at=row["created_at"],
            total=row["total"],
            simulation=orjson.loads(row["simulation"]),
            request_id=row["request_id"],
            cancel_requested=bool(row["cancel_requested"]),
        )

    def campaign_counts(self, campaign_id: str) -> tuple[dict[JobStatus, int], float, float | None]:
        with self.database.session() as session:
            rows = session.execute(
                "select status, count(*) as n, sum(progress) as progress, "
                "max(finished_at) as finished from jobs where campaign_id = ? group by status",
                (campaign_id,),
            ).fetchall()
        counts = {status: 0 for status in JobStatus}
        progress, finished, total = 0.0, None, 0
        for r in rows:
            status = JobStatus(r["status"])
            counts[status] = int(r["n"])
            total += int(r["n"])
            # A finished job is done with, whatever its progress when it ended.
            progress += float(r["n"]) if status in FINISHED else float(r["progress"] or 0.0)
            if r["finished"] is not None:
                finished = max(finished or 0.0, float(r["finished"]))
        return counts, progress / total if total else 1.0, finished

    def campaign_cases(self, campaign_id: str) -> list[CampaignCase]:
        with self.database.session() as session:
            rows = session.execute(
                "select id, case_index, case_id, status, summary, error from jobs "
                "where campaign_id = ? order by case_index",
                (campaign_id,),
            ).fetchall()
        return [
            CampaignCase(
                index=r["case_index"],
                case_id=r["case_id"],
                job_id=r["id"],
                status=JobStatus(r["status"]),
                summary=_loads(r["summary"]),
                error=_loads(r["error"]),
            )
            for r in rows
        ]

    def cancel_campaign(self, campaign_id: str) -> None:
        with self.database.session(transaction=True) as session:
            session.execute(
                "update campaigns set cancel_requested = 1 where id = ?", (campaign_id,)
            )
            session.execute(
                "update jobs set status = 'cancelled', finished_at = ?, cancel_requested = 1 "
                "where campaign_id = ? and status = 'queued'",
                (time.time(), campaign_id),
            )
            session.execute(
                "update jobs set cancel_requested = 1 where campaign_id = ? and status = 'running'",
                (campaign_id,),
            )


def worker_lost(attempts: int) -> dict[str, Any]:
    """The problem a job ends with when the lease of its last attempt expired."""
    return {
        "type": "about:blank",
        "title": "Simulation failed",
        "status": 500,
        "detail": f"the worker running the job stopped renewing its lease (it died, was killed "
        f"or was cut off from the store) on each of its {attempts} attempt(s) "
        "(SQUEAL_MAX_ATTEMPTS)",
        "code": "worker_lost",
    }


#: Least time between two purges of expired jobs by one process [s].
PURGE_INTERVAL = 60.0
_last_purge = [float("-inf")]


def purge_now_and_then(store: JobStore) -> None:
    """Expired jobs deleted, at most once a minute in this process (the API does it on the
    way of a submission: no timer to run); a failure only logged, the submission goes on."""
    now = time.monotonic()
    if now - _last_purge[0] < PURGE_INTERVAL:
        return
    _last_purge[0] = now
    try:
        store.purge_finished(time.time() - get_settings().job_retention)
    except Exception:
        log.warning("expired jobs could not be deleted now", exc_info=True)


def database_path() -> Path:
    """The SQLite file of the configured data directory."""
    return Path(get_settings().data_dir) / DATABASE


#: Stores a forked child inherited: kept, never used or closed (a pool's connections are its
#: parent's, and closing them from the child would end the parent's sessions).
_INHERITED: list[JobStore] = []


def _forget_inherited_store() -> None:
    if job_store.cache_info().currsize:
        _INHERITED.append(job_store())
    job_store.cache_clear()


#: Whether this process is a worker's (set by :func:`run_by_workers`, inherited by forks).
_IN_WORKERS = [False]


def run_by_workers() -> None:
    """This process and those it forks are workers: their writes to a PostgreSQL store do not
    wait for the server's disk. A write they could lose in a server crash is one the leases
    make good: a claim, renewal or end lost leaves the job running under a lease that runs
    out, and it is queued again; the submissions of the API, which a client was told of, do
    wait."""
    _IN_WORKERS[0] = True
    if job_store.cache_info().currsize:  # the one opened to migrate: closed, not forked
        opened = job_store()
        if isinstance(opened, SqlJobStore):
            opened.database.close()
    job_store.cache_clear()


@cache
def job_store() -> JobStore:
    """The process's job store (the store of record), opened and migrated on first use."""
    settings = get_settings()
    database = open_database(
        settings.store_url,
        database_path(),
        settings.store_pool_size,
        wait_for_flush=not _IN_WORKERS[0],
    )
    return SqlJobStore(database, settings.max_attempts)


os.register_at_fork(after_in_child=_forget_inherited_store)
