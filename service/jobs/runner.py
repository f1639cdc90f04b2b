"""The body of a simulation job, independent of the queue that delivers it."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from domain.simulation import simulate
from service.jobs.store import JobStore
from service.simulation_output import outcome
from service.simulation_request import request_case

log = logging.getLogger("squeal.jobs")

#: Least wall time between two progress writes [s].
PROGRESS_INTERVAL = 0.25


def run_request(
    request: dict[str, Any],
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, Any] | None:
    """Run a stored job request; its result, or None when stopped."""
    sim = request["simulation"]
    result = simulate(
        request_case(request),
        duration=sim["duration"],
        initial_velocity=sim["initial_velocity"],
        sample_rate=sim["sample_rate"],
        progress=progress,
        should_stop=should_stop,
    )
    if result is None:
        return None
    if result.status != "ok":
        raise RuntimeError(
            f"the integration stopped early ({result.status}) at "
            f"t = {result.time[-1] if result.time.size else 0.0:.6g} s"
        )
    return outcome(result, sim["sample_rate"], sim["max_points"])


def execute(store: JobStore, job_id: str) -> None:
    """Claim a job, run it, store how it ended."""
    job = store.claim(job_id)
    if job is None:
        return  # cancelled while queued, finished, or claimed by another worker
    last = [0.0]

    def progress(fraction: float) -> None:
        now = time.monotonic()
        if now - last[0] >= PROGRESS_INTERVAL:
            last[0] = now
            store.progress(job_id, fraction)

    try:
        result = run_request(job.request, progress, lambda: store.cancel_requested(job_id))
    except Exception as exc:  # the job fails; the worker lives on
        log.exception("job %s failed", job_id)
        error: dict[str, Any] = {
            "type": "about:blank",
            "title": "Simulation failed",
            "status": 500,
            "detail": f"{type(exc).__name__}: {exc}",
        }
        store.fail(job_id, error)
        return
    if result is None:
        store.stopped(job_id)
    else:
        store.succeed(job_id, result)
