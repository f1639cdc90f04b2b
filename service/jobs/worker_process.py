"""What the simulation workers need: each process dying with its parent and loading the
kernel before its first job, Huey's consumer whose every child does both, and the
supervisor thread of the consumer's process that beats in the store and reaps lapsed leases
and lost queue entries (:mod:`service.jobs.leases`)."""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np
from huey import Huey
from huey.consumer import Consumer

from service.jobs import leases
from service.jobs.store import job_store, run_by_workers
from service.settings import get_settings

log = logging.getLogger("squeal.jobs")

#: Seconds between two looks at the queue by an idle worker.
POLL_INTERVAL = 0.02


def die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (a killed service leaves no
    orphan worker behind to finish, or double, a job it will re-run)."""
    if not sys.platform.startswith("linux"):
        return
    name = ctypes.util.find_library("c")
    if name:
        pr_set_pdeathsig = 1
        ctypes.CDLL(name).prctl(pr_set_pdeathsig, signal.SIGKILL)


def load_kernels(engine: bool = True) -> float:
    """Load (or, the first time, compile and cache on disk) the compiled kernels: the
    analytical model's (/predict and /stability, one thread) and, with ``engine``, the
    engine's for one run and for a batch; the seconds it took.

    The batch kernel starts numba's thread pool, which a forked child cannot use: a process
    that forks workers afterwards loads the analytical kernels alone (one thread).
    """
    from domain.batch import CaseBatch
    from domain.mitigation import Lever, lever_thresholds
    from domain.parameters import MEEHAN2020
    from domain.prediction import predict
    from domain.simulation import simulate, simulate_batch
    from domain.stability import stability_analysis

    started = time.perf_counter()
    predict(CaseBatch.from_case(MEEHAN2020))
    stability_analysis(CaseBatch.from_case(MEEHAN2020))
    lever_thresholds(
        CaseBatch.from_case(MEEHAN2020), {Lever.WHEEL_DAMPING: (0.0, 1e6)}, target_spl=100.0
    )
    if engine:
        simulate(CaseBatch.from_case(MEEHAN2020), duration=1e-3)
        simulate_batch(CaseBatch.from_case(MEEHAN2020, contact_angle=[0.0, 0.1]), duration=1e-3)
        # The analytical loop over the cores, compiled here rather than by a first large
        # batch (a minute on a fresh cache).
        from domain.mitigation import PARALLEL_THRESHOLD as MITIGATION_THRESHOLD
        from domain.prediction import PARALLEL_THRESHOLD

        n = PARALLEL_THRESHOLD
        predict(CaseBatch.from_case(MEEHAN2020, contact_angle=np.linspace(0.0, 0.3, n)))
        n = MITIGATION_THRESHOLD
        angles = np.linspace(0.0, 0.3, n)
        lever_thresholds(
            CaseBatch.from_case(MEEHAN2020, contact_angle=angles), {Lever.WHEEL_DAMPING: (0, 1e6)}
        )
    return time.perf_counter() - started


def warm_up() -> None:
    """A worker's start: its kernels loaded and a short job's whole path run once (its
    imports, validators and kernel specialisations), then ready."""
    from service import allocator
    from service.jobs.runner import run_request
    from service.simulation_request import prepare

    took = load_kernels()
    run_request(prepare(b'{"preset": "meehan2020", "simulation": {"duration": 0.001}}'))
    # As the API does: the collector never walks what start-up made (numba's, pydantic's).
    allocator.tune_garbage_collector()
    if SUPERVISOR.id is not None:
        job_store().worker_ready(SUPERVISOR.id)
    log.info("simulation kernel ready in %.2f s", took)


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


class Supervisor:
    """The consumer's process in the store: its row in ``workers``, beaten every third of a
    lease by a thread that also reaps (:func:`service.jobs.leases.reap`)."""

    def __init__(self) -> None:
        self.id: str | None = None  #: set before the workers fork: they mark it ready
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self, concurrency: int) -> None:
        host = leases.node()
        self.id = f"{host}/{os.getpid()}/{uuid.uuid4().hex[:8]}"
        job_store().register_worker(self.id, host, os.getpid(), concurrency)
        self._thread = threading.Thread(target=self._beat, name="squeal-supervisor", daemon=True)
        self._thread.start()

    def _beat(self) -> None:
        interval = get_settings().lease_duration / 3
        while not self._stop.wait(interval):
            assert self.id is not None
            try:
                store = job_store()
                store.heartbeat(self.id)
                leases.reap(store)
            except Exception:  # the store away for a while: beat again next time
                log.exception("worker supervisor: the store did not answer")

    def stop(self) -> None:
        self._stop.set()
        if self.id is not None:
            try:
                job_store().remove_worker(self.id)
            except Exception:
                log.exception("worker supervisor: could not remove its row")


#: This process's supervisor (the consumer's process only has one started).
SUPERVISOR = Supervisor()


def run_consumer(huey: Huey, workers: int, tied_to_parent: bool = True) -> None:
    """The Huey consumer with ``workers`` process workers and its supervisor: the workers'
    child process of ``squeal serve`` (``tied_to_parent``: it dies with the API) or the
    body of ``squeal worker``."""
    from service import logs

    if tied_to_parent:
        die_with_parent()
    logs.configure(get_settings().log_format)
    run_by_workers()
    SUPERVISOR.start(workers)
    consumer = _Consumer(
        huey,
        workers=workers,
        worker_type="process",
        periodic=False,
        # A constant short poll instead of Huey's back-off to 0.5 s: a job submitted to idle
        # workers starts within POLL_INTERVAL (measured: about 0.4 % of a core, idle).
        initial_delay=POLL_INTERVAL,
        backoff=1.0,
        max_delay=POLL_INTERVAL,
    )
    try:
        consumer.run()
    finally:
        SUPERVISOR.stop()
