"""The body of a simulation job, independent of the queue that delivers it."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from domain.simulation import simulate
from service.jobs.store import JobStore
from service.settings import get_settings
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
    settings = get_settings()
    result = simulate(
        request_case(request),
        duration=sim["duration"],
        initial_velocity=sim["initial_velocity"],
        sample_rate=sim["sample_rate"],
        progress=progress,
        should_stop=should_stop,
        max_steps=settings.max_job_steps,
        max_wall_time=settings.max_job_seconds,
    )
    if result is None:
        return None
    reached = float(result.time[-1]) if result.time.size else 0.0
    if result.status != "ok":
        raise RunIncompleteError(result.status, f"{_ENDINGS[result.status]} at t = {reached:.6g} s")
    if not np.isfinite(result.history).all():
        raise RunIncompleteError("non_finite", "the integration produced a non-finite state")
    return outcome(result, sim["sample_rate"], sim["max_points"])


#: Why a run ended early, by the engine's status.
_ENDINGS = {
    "step_too_small": "the step size fell below the resolution of time (a stiff case)",
    "non_finite": "the integration diverged (a non-finite state)",
    "step_budget": "the run spent its step budget (SQUEAL_MAX_JOB_STEPS)",
    "time_budget": "the run spent its wall-clock budget (SQUEAL_MAX_JOB_SECONDS)",
}


class RunIncompleteError(Exception):
    """A run that could not be completed for its case, with a code for the job's problem."""

    def __init__(self, code: str, detail: str) -> None:
        super().__init__(detail)
        self.code = code
        self.detail = detail


def _problem(status: int, title: str, detail: str, code: str) -> dict[str, Any]:
    return {"type": "about:blank", "title": title, "status": status, "detail": detail, "code": code}


def execute(store: JobStore, job_id: str) -> None:
    """Claim a job, run it, store how it ended."""
    job = store.claim(job_id, os.getpid())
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
    except RunIncompleteError as exc:  # the case's own: a coded problem, no traceback in the log
        log.info("job %s failed: %s", job_id, exc.detail)
        store.fail(job_id, _problem(422, "Simulation could not be completed", exc.detail, exc.code))
        return
    except Exception as exc:  # the job fails; the worker lives on
        log.exception("job %s failed", job_id)
        detail = f"{type(exc).__name__}: {exc}"
        store.fail(job_id, _problem(500, "Simulation failed", detail, "internal"))
        return
    if result is None:
        store.stopped(job_id)
    else:
        store.succeed(job_id, result)
