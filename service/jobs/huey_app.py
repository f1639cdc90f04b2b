"""The job queue: Huey, built on first use, carrying job ids to the workers.

``SQUEAL_QUEUE_URL`` names its storage: absent or ``sqlite:`` for SqliteHuey in
``SQUEAL_DATA_DIR/queue.db`` (the embedded default, no server), ``redis://host:port/db``
for RedisHuey.
A task takes a job id and nothing else; everything about the job is in the store of record
(:mod:`service.jobs.store`), so a queue that loses its messages loses no job
(:func:`service.jobs.leases.requeue_strays`). Nothing happens at import: the data directory
and the queue's database appear when the queue is first asked for.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from huey import Huey, SqliteHuey

from service.jobs.store import job_store
from service.settings import get_settings

#: The SQLite file of the embedded queue in the data directory.
QUEUE_DATABASE = "queue.db"


@dataclass(frozen=True)
class JobQueue:
    """The Huey instance and its registered task."""

    huey: Huey
    run_simulation: Any  #: Huey's task wrapper: calling it with a job id enqueues the job


def _run_simulation(job_id: str) -> None:
    """Run one job: claim it, integrate in chunks (progress, lease, cancellation), store the
    end."""
    from service.jobs.runner import execute

    execute(job_store(), job_id)


def _warm_up() -> None:
    from service.jobs.worker_process import warm_up

    warm_up()


def queue_storage(url: str | None) -> str:
    """ "sqlite" or "redis" for a queue URL; ValueError for anything else."""
    if not url or url == "sqlite:":
        return "sqlite"
    if url.startswith(("redis://", "rediss://", "unix://")):
        return "redis"
    raise ValueError(
        f"SQUEAL_QUEUE_URL {url.split(':', 1)[0]}: is not a queue; give sqlite: or "
        "redis://host:port/db"
    )


class _NoRevocation:
    """Cancellation is the store's (a job's ``cancel_requested``), never Huey's revocation:
    not asking for it saves a round trip to the queue's storage a task."""

    def is_revoked(self, task: Any, timestamp: Any = None, peek: bool = True) -> bool:
        return False


class _SqliteQueue(_NoRevocation, SqliteHuey):
    pass


@cache
def job_queue() -> JobQueue:
    """The configured queue, built once per process (forked workers inherit it)."""
    url = get_settings().queue_url
    huey: Huey
    if queue_storage(url) == "redis":
        from huey import RedisHuey

        class _RedisQueue(_NoRevocation, RedisHuey):
            pass

        # Results are the store's: Huey keeps none.
        huey = _RedisQueue("squeal", url=url, results=False)
    else:
        # A file of its own: the queue's writes and the store's then never wait on one lock.
        path = Path(get_settings().data_dir) / QUEUE_DATABASE
        path.parent.mkdir(parents=True, exist_ok=True)
        huey = _SqliteQueue("squeal", filename=str(path), results=False)
    # Workers compile or load the simulation kernel before their first job.
    huey.on_startup(name="warm_up")(_warm_up)
    return JobQueue(huey, huey.task(name="run_simulation")(_run_simulation))


def enqueue(job_id: str) -> None:
    """Hand a stored job to the workers."""
    job_queue().run_simulation(job_id)


def enqueue_many(job_ids: Iterable[str]) -> None:
    """Hand stored jobs to the workers, in order."""
    task = job_queue().run_simulation
    for job_id in job_ids:
        task(job_id)


def queue_depth() -> int:
    """Messages waiting in the queue."""
    return int(job_queue().huey.pending_count())


def pending_ids() -> set[str]:
    """The job ids of the messages waiting in the queue."""
    return {task.args[0] for task in job_queue().huey.pending() if task.args}


def _forget_inherited_queue() -> None:
    # A forked child opens its own connections (SQLite's must not cross a fork).
    job_queue.cache_clear()


os.register_at_fork(after_in_child=_forget_inherited_queue)
