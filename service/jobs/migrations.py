"""The job store's schema, as numbered migrations the service applies itself at start.

Each migration is SQL that SQLite and PostgreSQL both run; the versions applied are rows of
``schema_migrations``. They run in one transaction under a lock (SQLite's write lock,
PostgreSQL's advisory lock), so that replicas starting together apply each exactly once.
A store written before migrations existed (one ``jobs`` table, SQLite) is adopted as version
1 after its missing columns are added.
"""

from __future__ import annotations

import time

from service.jobs.databases import Database, Session

#: The advisory lock PostgreSQL sessions take while migrating (any constant of the service's).
_LOCK = 5_117_202_005

#: (version, what it does, statements).
MIGRATIONS: tuple[tuple[int, str, tuple[str, ...]], ...] = (
    (
        1,
        "simulation jobs",
        (
            "create table jobs (id text primary key, status text not null, "
            "progress double precision not null default 0, created_at double precision not null, "
            "started_at double precision, finished_at double precision, request text not null, "
            "result text, error text, cancel_requested integer not null default 0, "
            "attempts integer not null default 0, owner text, worker integer)",
            "create index jobs_created on jobs (created_at desc)",
            "create index jobs_status on jobs (status)",
            "create index jobs_finished on jobs (finished_at)",
        ),
    ),
    (
        2,
        "leases, campaigns, idempotency keys, worker heartbeats, request ids",
        (
            # A process id meant something on one machine only; a lease names its holder.
            "alter table jobs drop column worker",
            "alter table jobs add column lease_holder text",
            "alter table jobs add column lease_expires double precision",
            "alter table jobs add column max_attempts integer not null default 3",
            "alter table jobs add column enqueued_at double precision",
            # Jobs queued before: found by the reapers as lost if the queue no longer has them
            # (the embedded queue moved to a file of its own, queue.db).
            "update jobs set enqueued_at = created_at",
            "alter table jobs add column request_id text",
            "alter table jobs add column campaign_id text",
            "alter table jobs add column case_index integer",
            "alter table jobs add column case_id text",
            "alter table jobs add column summary text",
            "create index jobs_campaign on jobs (campaign_id, case_index)",
            "create index jobs_lease on jobs (status, lease_expires)",
            # Its leading column serves what jobs_status did: one index less to write at
            # every change of state.
            "drop index jobs_status",
            "create table campaigns (id text primary key, owner text, "
            "created_at double precision not null, total integer not null, "
            "simulation text not null, request_id text, "
            "cancel_requested integer not null default 0)",
            "create index campaigns_created on campaigns (created_at desc)",
            "create table idempotency_keys (owner text not null, key text not null, "
            "fingerprint text not null, kind text not null, target text not null, "
            "created_at double precision not null, primary key (owner, key))",
            "create table workers (id text primary key, host text not null, "
            "pid integer not null, concurrency integer not null, "
            "started_at double precision not null, heartbeat_at double precision not null, "
            "ready_at double precision)",
        ),
    ),
)

#: The newest schema version.
LATEST = MIGRATIONS[-1][0]


def _tables(session: Session, dialect: str) -> set[str]:
    if dialect == "sqlite":
        rows = session.execute("select name from sqlite_master where type = 'table'").fetchall()
    else:
        rows = session.execute(
            "select table_name as name from information_schema.tables "
            "where table_schema = current_schema()"
        ).fetchall()
    return {row["name"] for row in rows}


def _adopt_unversioned(session: Session) -> None:
    """A SQLite store from before migrations: its jobs table brought to version 1's shape."""
    names = {row["name"] for row in session.execute("pragma table_info(jobs)").fetchall()}
    for column, kind in (("owner", "text"), ("worker", "integer")):
        if column not in names:
            session.execute(f"alter table jobs add column {column} {kind}")
    # Version 1's indexes, which the earliest stores lacked (the only "if not exists": what
    # an unversioned store holds is not known otherwise).
    for statement in MIGRATIONS[0][2][1:]:
        session.execute(statement.replace("create index", "create index if not exists", 1))
    session.execute("insert into schema_migrations values (1, ?)", (time.time(),))


def migrate(database: Database) -> list[int]:
    """Bring the store's schema to :data:`LATEST`; the versions applied now."""
    applied_now: list[int] = []
    with database.session(transaction=True) as session:
        if database.dialect == "postgresql":
            session.execute("select pg_advisory_xact_lock(?)", (_LOCK,))
        tables = _tables(session, database.dialect)
        if "schema_migrations" not in tables:
            session.execute(
                "create table schema_migrations (version integer primary key, "
                "applied_at double precision not null)"
            )
            if "jobs" in tables:
                _adopt_unversioned(session)
        done = {row["version"] for row in session.execute("select version from schema_migrations")}
        for version, _, statements in MIGRATIONS:
            if version in done:
                continue
            for statement in statements:
                session.execute(statement)
            session.execute("insert into schema_migrations values (?, ?)", (version, time.time()))
            applied_now.append(version)
    return applied_now


def schema_version(database: Database) -> int:
    """The newest version applied (0 for an empty store)."""
    with database.session() as session:
        if "schema_migrations" not in _tables(session, database.dialect):
            return 0
        row = session.execute("select max(version) as version from schema_migrations").fetchone()
    return int(row["version"] or 0)
