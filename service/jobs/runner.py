"""The body of a simulation job, independent of the queue that delivers it."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from domain.simulation import simulate
from service.jobs.leases import holder
from service.jobs.store import JobStore
from service.logs import request_context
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
    """Claim a job under a lease, run it renewing the lease, store how it ended.

    The lease is renewed (with the progress) between the integration's chunks, at most every
    :data:`PROGRESS_INTERVAL` and at least three times a lease. A renewal that finds the
    lease gone (it ran out and the job was queued again) stops the run unwritten, and a
    renewal that finds a cancellation stops it as cancelled.
    """
    settings = get_settings()
    me = holder()
    lease = settings.lease_duration
    job = store.claim(job_id, me, lease)
    if job is None:
        return  # cancelled while queued, finished, or claimed by another worker
    with request_context(job.request_id):
        _run(store, job_id, me, lease, job.request)


def _run(store: JobStore, job_id: str, me: str, lease: float, request: dict[str, Any]) -> None:
    interval = min(PROGRESS_INTERVAL, lease / 3)
    state = {"next": time.monotonic() + interval, "progress": 0.0, "held": True}

    def progress(fraction: float) -> None:
        state["progress"] = fraction

    def should_stop() -> bool:
        now = time.monotonic()
        if now < state["next"]:
            return False
        state["next"] = now + interval
        try:
            renewal = store.renew(job_id, me, lease, float(state["progress"]))
        except Exception:  # the store away for a moment: run on, the lease decides
            log.warning("job %s: its lease could not be renewed now", job_id, exc_info=True)
            return False
        state["held"] = renewal.held
        return not renewal.held or renewal.cancel_requested

    log.info("job %s started", job_id)
    try:
        result = run_request(request, progress, should_stop)
    except RunIncompleteError as exc:  # the case's own: a coded problem, no traceback in the log
        log.info("job %s failed: %s", job_id, exc.detail)
        problem = _problem(422, "Simulation could not be completed", exc.detail, exc.code)
        store.fail(job_id, me, problem)
        return
    except Exception as exc:  # the job fails; the worker lives on
        log.exception("job %s failed", job_id)
        detail = f"{type(exc).__name__}: {exc}"
        store.fail(job_id, me, _problem(500, "Simulation failed", detail, "internal"))
        return
    if not state["held"]:
        log.warning(
            "job %s: its lease ran out and it was queued again; this run is dropped", job_id
        )
    elif result is None:
        store.stopped(job_id, me)
        log.info("job %s cancelled", job_id)
    elif store.succeed(job_id, me, result):
        log.info("job %s succeeded", job_id)
    else:  # the lease ran out between the last renewal and the end
        log.warning("job %s: its result was refused (the job was queued again)", job_id)
