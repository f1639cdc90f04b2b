"""What a simulation worker process needs: dying with its parent, the kernel loaded before
the first job, and Huey's consumer whose every child does both."""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

from huey import Huey
from huey.consumer import Consumer

from service.jobs.readiness import mark_ready

log = logging.getLogger("squeal.jobs")


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (a killed service leaves no
    orphan worker behind to finish, or double, a job it will re-run)."""
    if not sys.platform.startswith("linux"):
        return
    name = ctypes.util.find_library("c")
    if name:
        pr_set_pdeathsig = 1
        ctypes.CDLL(name).prctl(pr_set_pdeathsig, signal.SIGKILL)


def warm_up() -> None:
    """Load (or, the first time, compile and cache on disk) the simulation kernel."""
    from domain.batch import CaseBatch
    from domain.parameters import MEEHAN2020
    from domain.simulation import simulate

    started = time.perf_counter()
    simulate(CaseBatch.from_case(MEEHAN2020), duration=1e-3)
    mark_ready()
    log.info("simulation kernel ready in %.2f s", time.perf_counter() - started)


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


def run_consumer(huey: Huey, workers: int) -> None:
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
