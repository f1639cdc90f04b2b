"""The job store's databases, named by storage: SQLite (the embedded default, a file in the
data directory) and PostgreSQL (psycopg 3 with a connection pool), behind one small interface.

The store writes its SQL once, with ``?`` placeholders and the SQL both dialects share
(``on conflict``, ``returning``); :class:`PostgresDatabase` turns the placeholders into
psycopg's ``%s``. Rows are read by column name on both.
"""

from __future__ import annotations

import os
import sqlite3
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Protocol


class Cursor(Protocol):
    """What the store reads of an executed statement."""

    @property
    def rowcount(self) -> int: ...

    def fetchone(self) -> Any: ...

    def fetchall(self) -> list[Any]: ...


class Session(Protocol):
    """Statements run on one connection, in one transaction where opened as one."""

    def execute(self, sql: str, args: Sequence[Any] = ()) -> Cursor: ...

    def executemany(self, sql: str, rows: Sequence[Sequence[Any]]) -> None: ...


class Database(Protocol):
    """A place the job store keeps its tables."""

    #: "sqlite" or "postgresql"
    dialect: str

    def session(self, transaction: bool = False) -> Any:
        """A context manager yielding a :class:`Session`; with ``transaction`` its statements
        commit together (or none does), holding the write lock from the start on SQLite."""

    def exclusive(self, session: Session) -> None:
        """Inside a transaction: hold the lock that makes a count of rows and the insert it
        admits one step (two submissions never both pass a limit)."""

    def close(self) -> None: ...


#: Connections a forked child inherited from its parent (see SqliteDatabase._connection).
_INHERITED: list[sqlite3.Connection] = []


class SqliteDatabase:
    """SQLite in WAL mode, a connection per thread of each process, kept open: safe across
    the API's threads and the worker processes of one machine.

    Kept open, because closing a WAL database's last connection checkpoints it (about 0.8 ms
    a session, measured); a forked child opens its own (a connection must not cross a fork).
    """

    dialect = "sqlite"

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._local = threading.local()

    def _connection(self) -> sqlite3.Connection:
        held: tuple[int, sqlite3.Connection] | None = getattr(self._local, "held", None)
        if held is not None:
            if held[0] == os.getpid():
                return held[1]
            # A parent's, inherited by a fork: kept, never used nor closed (closing it here
            # could checkpoint or unlink the parent's write-ahead log).
            _INHERITED.append(held[1])
        db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        db.execute("pragma journal_mode=wal")
        db.execute("pragma synchronous=normal")
        db.row_factory = sqlite3.Row
        self._local.held = (os.getpid(), db)
        return db

    @contextmanager
    def session(self, transaction: bool = False) -> Iterator[Session]:
        db = self._connection()
        if not transaction:
            yield db  # type: ignore[misc]  # sqlite3's cursor has what Session names
            return
        db.execute("begin immediate")  # the write lock first: no read goes stale
        try:
            yield db  # type: ignore[misc]
        except BaseException:
            db.execute("rollback")
            raise
        db.execute("commit")

    def exclusive(self, session: Session) -> None:
        """A transaction holds SQLite's write lock from its start (``begin immediate``)."""

    def close(self) -> None:
        """This thread's connection closed (the others' close with their threads)."""
        held = getattr(self._local, "held", None)
        if held is not None and held[0] == os.getpid():
            held[1].close()
        self._local.held = None


class _PostgresSession:
    def __init__(self, connection: Any) -> None:
        self._connection = connection

    def execute(self, sql: str, args: Sequence[Any] = ()) -> Cursor:
        cursor: Cursor = self._connection.execute(sql.replace("?", "%s"), args)
        return cursor

    def executemany(self, sql: str, rows: Sequence[Sequence[Any]]) -> None:
        with self._connection.cursor() as cursor:
            cursor.executemany(sql.replace("?", "%s"), rows)


#: The advisory lock PostgreSQL transactions take to admit jobs (any constant of the
#: service's; the migrations take another).
ADMISSION_LOCK = 5_117_202_006


class PostgresDatabase:
    """PostgreSQL through a psycopg 3 connection pool (opened at first use, its size
    ``pool_size``). The URL is libpq's, so a schema is chosen with
    ``?options=-csearch_path%3Dname``.

    Without ``wait_for_flush`` a commit returns before the server has flushed it to disk
    (``synchronous_commit = off``: about 1–2 ms less a write, measured): a server crash may
    then lose the last few commits, never corrupt the rest. The workers write so (see
    :func:`service.jobs.store.job_store`)."""

    dialect = "postgresql"

    def __init__(self, url: str, pool_size: int = 10, wait_for_flush: bool = True) -> None:
        from psycopg.rows import dict_row
        from psycopg_pool import ConnectionPool

        self.url = url

        def configure(connection: Any) -> None:
            # A session setting, not the URL's options: those may choose the schema already.
            connection.execute("set synchronous_commit = off")

        self._pool = ConnectionPool(
            url,
            min_size=1,
            max_size=pool_size,
            kwargs={"autocommit": True, "row_factory": dict_row},
            configure=None if wait_for_flush else configure,
            open=True,
            name="squeal-store",
        )
        self._pool.wait(timeout=30)  # an unreachable server is an error at start, not later

    @contextmanager
    def session(self, transaction: bool = False) -> Iterator[Session]:
        with self._pool.connection() as connection:
            if transaction:
                with connection.transaction():
                    yield _PostgresSession(connection)
            else:
                yield _PostgresSession(connection)

    def exclusive(self, session: Session) -> None:
        # READ COMMITTED lets two transactions count the same rows: one lock of the service's
        # own, released at commit, orders the admissions.
        session.execute("select pg_advisory_xact_lock(?)", (ADMISSION_LOCK,))

    def close(self) -> None:
        self._pool.close()


def open_database(
    url: str | None, sqlite_path: Path, pool_size: int = 10, wait_for_flush: bool = True
) -> Database:
    """The database a store URL names: absent or ``sqlite:`` for ``sqlite_path``,
    ``sqlite:///path`` for another file, ``postgresql://…`` (or ``postgres://``) for a server.

    Raises ValueError for any other scheme."""
    if not url or url == "sqlite:":
        return SqliteDatabase(sqlite_path)
    if url.startswith("sqlite:///"):
        return SqliteDatabase(Path(url.removeprefix("sqlite://")))
    if url.startswith(("postgresql://", "postgres://")):
        return PostgresDatabase(url, pool_size, wait_for_flush)
    raise ValueError(
        f"SQUEAL_STORE_URL {url.split(':', 1)[0]}: is not a store; give sqlite: or "
        "postgresql://host:port/database"
    )
