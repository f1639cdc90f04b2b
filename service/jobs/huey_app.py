"""The job queue: Huey, built on first use, carrying job ids to the workers.

The embedded default is SqliteHuey in ``SQUEAL_DATA_DIR`` (no server needed). The task only
takes a job id and talks to the job store, so the same task runs unchanged on another Huey
storage (``SQUEAL_QUEUE_URL=redis://…`` selects RedisHuey; several machines would also need
a shared job store behind the same :class:`service.jobs.store.JobStore` interface).
Nothing happens at import: the data directory and the queue's database appear when the
queue is first asked for.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cache
from typing import Any

from huey import Huey, SqliteHuey

from service.jobs.store import database_path, job_store
from service.settings import get_settings


@dataclass(frozen=True)
class JobQueue:
    """The Huey instance and its registered task."""

    huey: Huey
    run_simulation: Any  #: Huey's task wrapper: calling it with a job id enqueues the job


def _run_simulation(job_id: str) -> None:
    """Run one job: claim it, integrate in chunks (progress, cancellation), store the end."""
    from service.jobs.runner import execute

    execute(job_store(), job_id)


def _warm_up() -> None:
    from service.jobs.worker_process import warm_up

    warm_up()


@cache
def job_queue() -> JobQueue:
    """The configured queue, built once per process (forked workers inherit it)."""
    url = get_settings().queue_url
    huey: Huey
    if url and url.startswith(("redis://", "rediss://", "unix://")):
        from huey import RedisHuey

        huey = RedisHuey("squeal", url=url)
    else:
        path = database_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        huey = SqliteHuey("squeal", filename=str(path))
    # Workers compile or load the simulation kernel before their first job.
    huey.on_startup(name="warm_up")(_warm_up)
    return JobQueue(huey, huey.task(name="run_simulation")(_run_simulation))


def enqueue(job_id: str) -> None:
    """Hand a stored job to the workers."""
    job_queue().run_simulation(job_id)


def recover() -> int:
    """At start: expired jobs deleted, interrupted jobs back to queued, and the queue rebuilt
    from the store."""
    job_store().purge_finished(time.time() - get_settings().job_retention)
    ids = job_store().requeue_interrupted()
    queue = job_queue()
    queue.huey.flush()
    for job_id in ids:
        queue.run_simulation(job_id)
    return len(ids)
