"""The Huey instance and the simulation task.

The embedded default is SqliteHuey in ``SQUEAL_DATA_DIR`` (no server needed). The task only
takes a job id and talks to the job store, so the same task runs unchanged on another Huey
storage (``SQUEAL_QUEUE_URL=redis://…`` selects RedisHuey; several machines would also need a
shared job store behind the same :class:`service.jobs.store.JobStore` interface).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import signal
import sys
import time
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

from huey import Huey, SqliteHuey
from huey.consumer import Consumer

from service.jobs.store import SqliteJobStore
from service.settings import Settings, get_settings

log = logging.getLogger("squeal.jobs")

DATABASE = "squeal.db"


def database_path(settings: Settings) -> Path:
    return Path(settings.data_dir) / DATABASE


def make_huey(settings: Settings) -> Huey:
    url = settings.queue_url
    if url and url.startswith(("redis://", "rediss://", "unix://")):
        from huey import RedisHuey

        return RedisHuey("squeal", url=url)
    path = database_path(settings)
    path.parent.mkdir(parents=True, exist_ok=True)
    return SqliteHuey("squeal", filename=str(path))


huey = make_huey(get_settings())


@cache
def job_store() -> SqliteJobStore:
    return SqliteJobStore(database_path(get_settings()))


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (a killed service leaves no
    orphan worker behind to finish, or double, a job it will re-run)."""
    if not sys.platform.startswith("linux"):
        return
    name = ctypes.util.find_library("c")
    if name:
        pr_set_pdeathsig = 1
        ctypes.CDLL(name).prctl(pr_set_pdeathsig, signal.SIGKILL)


@huey.on_startup()
def _worker_startup() -> None:
    warm_up()


def warm_up() -> None:
    """Load (or, the first time, compile and cache on disk) the simulation kernel."""
    from domain.parameters import MEEHAN2020
    from service import cases
    from service.schemas import Case

    started = time.perf_counter()
    from domain.simulation import simulate

    simulate(cases.resolve([Case.model_validate(MEEHAN2020)]), duration=1e-3)
    log.info("simulation kernel ready in %.2f s", time.perf_counter() - started)


@huey.task()
def run_simulation(job_id: str) -> None:
    """Run one job: claim it, integrate in chunks (progress, cancellation), store the end."""
    from service.jobs.runner import execute

    execute(job_store(), job_id)


def recover() -> int:
    """At start: interrupted jobs back to queued, and the queue rebuilt from the store."""
    ids = job_store().requeue_interrupted()
    huey.flush()
    for job_id in ids:
        run_simulation(job_id)
    return len(ids)


class _Consumer(Consumer):
    """Huey's consumer whose every child process (workers and scheduler) dies with it."""

    def get_environment(self, worker_type: str) -> Any:
        environment = super().get_environment(worker_type)
        create = environment.create_process

        def create_process(runnable: Callable[[], None], name: str) -> Any:
            def target() -> None:
                die_with_parent()  # PR_SET_PDEATHSIG is not inherited across fork
                runnable()

            return create(target, name)

        environment.create_process = create_process
        return environment


def run_consumer(workers: int) -> None:
    """The Huey consumer with process workers (the body of a child process of `serve`)."""
    die_with_parent()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    consumer = _Consumer(
        huey,
        workers=workers,
        worker_type="process",
        periodic=False,
        initial_delay=0.05,
        max_delay=0.5,
    )
    consumer.run()
