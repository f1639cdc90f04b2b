"""Simulation jobs: submit, poll, list, cancel."""

from __future__ import annotations

import csv
import io
import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fastapi import APIRouter, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from service import simulation_request
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.jobs.huey_app import enqueue
from service.jobs.leases import lease_lapsed, reap, reap_now_and_then
from service.jobs.status import FINISHED, JobStatus
from service.jobs.store import (
    Idempotency,
    IdempotencyConflictError,
    Job,
    QueueFullError,
    iso,
    job_store,
    purge_now_and_then,
)
from service.openapi_spec import problem_responses, request_body
from service.plots.rendering import PNG, SVG, image_type, render, takes_any
from service.plots.simulation_plot import job_plot
from service.problems import ProblemError
from service.schemas import History, JobList, JobSummary, SimulationRequest
from service.schemas import Job as JobModel
from service.settings import get_settings

router = APIRouter(prefix="/simulate", tags=["simulate"])
log = logging.getLogger("squeal.jobs")

#: Seconds a client should wait before polling again.
RETRY_AFTER = "1"
#: Seconds a client should wait before submitting again to a full queue.
QUEUE_FULL_RETRY_AFTER = "10"


def _times(job: Job) -> dict[str, Any]:
    return {
        "id": job.id,
        "status": job.status,
        "progress": job.progress,
        "created_at": iso(job.created_at),
        "started_at": iso(job.started_at),
        "finished_at": iso(job.finished_at),
    }


def job_model(job: Job, history: bool = True) -> JobModel:
    result = job.result
    if result is not None and not history:
        result = {k: v for k, v in result.items() if k != "history"}
    retention = get_settings().job_retention
    expires = None if job.finished_at is None else iso(job.finished_at + retention)
    return JobModel.model_validate(
        {
            **_times(job),
            "case_id": job.request.get("case_id"),
            "wheel_mode": job.request.get("wheel_mode"),
            "result": result,
            "error": job.error,
            "expires_at": expires,
            "attempts": job.attempts,
            "campaign_id": job.campaign_id,
            "request_id": job.request_id,
        }
    )


def _owner(request: Request) -> str | None:
    """The caller's identity where API keys are in force (see :mod:`service.auth`)."""
    owner: str | None = getattr(request.state, "owner", None)
    return owner


def _request_id(request: Request) -> str | None:
    """The request's id (see :mod:`service.logs`)."""
    request_id: str | None = getattr(request.state, "request_id", None)
    return request_id


def idempotency_key(request: Request) -> str | None:
    """The Idempotency-Key header: 1 to 255 printable characters, else 400."""
    key = request.headers.get("idempotency-key")
    if key is None:
        return None
    if not 1 <= len(key) <= 255 or not key.isprintable():
        raise ProblemError(
            400, "Idempotency-Key: give 1 to 255 printable characters (a UUID, for instance)."
        )
    return key


def _get(job_id: str, owner: str | None) -> Job:
    store = job_store()
    job = store.get(job_id)
    if (
        job is not None
        and job.status is JobStatus.RUNNING
        and lease_lapsed(job.lease_holder, job.lease_expires, time.time())
    ):
        reap(store)
        job = store.get(job_id)
    # Another caller's job is as absent as one that never was, and so is an expired one
    # (deleted at the next submission or start).
    expired = (
        job is not None
        and job.finished_at is not None
        and job.finished_at + get_settings().job_retention < time.time()
    )
    if job is None or expired or (owner is not None and job.owner != owner):
        raise ProblemError(404, f"No simulation job {job_id!r}.")
    return job


def _list(limit: int, offset: int, owner: str | None) -> tuple[list[Job], int]:
    store = job_store()
    reap_now_and_then(store)
    return store.list_jobs(limit, offset, owner)


def _queue_full(full: QueueFullError) -> ProblemError:
    """The 429 of a submission the queue's limits refuse now; the 422 of one larger than a
    limit, which no wait would let in."""
    whose, variable = _QUEUE_LIMITS[full.scope]
    if full.larger:
        return ProblemError(
            422,
            f"cases: more cases than the {full.limit:,} jobs {whose} limit lets be queued or "
            f"running at once ({variable}); submit them as smaller campaigns.",
            [{"field": "cases", "message": f"at most {full.limit:,}", "type": "too_long"}],
        )
    return ProblemError(
        429,
        f"{full.limit:,} jobs are queued or running, {whose} limit ({variable}); "
        "submit again later.",
        headers={"Retry-After": QUEUE_FULL_RETRY_AFTER},
    )


def _idempotency_conflict(conflict: IdempotencyConflictError) -> ProblemError:
    """The 422 of an Idempotency-Key used before for another submission."""
    return ProblemError(
        422,
        f"Idempotency-Key {conflict.key!r} was used before for a different {conflict.kind} "
        "request; send a new key for a new request.",
    )


@contextmanager
def admission_problems() -> Iterator[None]:
    """The store's refusals to admit a submission (of a job or a campaign) as problems: the
    queue's limits (429, or 422 for a submission larger than a limit) and an
    Idempotency-Key used before for another request (422)."""
    try:
        yield
    except QueueFullError as full:
        raise _queue_full(full) from None
    except IdempotencyConflictError as conflict:
        raise _idempotency_conflict(conflict) from None


def _submit(body: bytes, owner: str | None, key: str | None, request_id: str | None) -> Job:
    settings = get_settings()
    store = job_store()
    request = simulation_request.prepare(body)  # 422 before any job exists
    purge_now_and_then(store)
    reap_now_and_then(store)  # lapsed jobs hold no worker and no place in the queue
    with admission_problems():
        job = store.create(
            request,
            owner,
            limit=settings.max_queued_jobs,
            owner_limit=settings.max_queued_jobs_per_caller,
            idempotency=Idempotency.of(key, "simulation", request) if key else None,
            request_id=request_id,
        )
    if not job.replayed:  # a replayed key's job was queued by its first request
        try:
            enqueue(job.id)
        except Exception:  # the job exists: the reapers hand it to the queue once it is back
            log.warning("job %s stored but not queued now", job.id, exc_info=True)
    return job


_QUEUE_LIMITS = {
    "service": ("the service's", "SQUEAL_MAX_QUEUED_JOBS"),
    "caller": ("this API key's", "SQUEAL_MAX_QUEUED_JOBS_PER_CALLER"),
}


@router.post(
    "",
    operation_id="submit_simulation",
    status_code=202,
    response_model=JobModel,
    openapi_extra=request_body(SimulationRequest),
    responses=problem_responses(400, 404, 413, 415, 422, 429),
)
async def submit(request: Request, response: Response) -> JobModel:
    """Queue a nonlinear time-domain simulation of a case; poll the Location it answers.

    With an ``Idempotency-Key`` header, a request repeated with the same key and body
    answers the job the first one made (nothing new is queued); the same key with another
    body is a 422."""
    media_type(request)
    key = idempotency_key(request)
    body = await read_body(request, get_settings().max_body_bytes)
    job = await run_in_threadpool(_submit, body, _owner(request), key, _request_id(request))
    response.headers["Location"] = f"/simulate/{job.id}"
    response.headers["Retry-After"] = RETRY_AFTER
    return job_model(job)


@router.get("", operation_id="list_simulations", response_model=JobList)
async def list_jobs(
    request: Request,
    limit: int = Query(20, ge=1, le=200, description="Jobs per page."),
    offset: int = Query(
        0, ge=0, le=2**31 - 1, description="Jobs to skip, newest first (at most 2^31 − 1)."
    ),
) -> JobList:
    """Recent jobs, newest first, without their results."""
    jobs, total = await run_in_threadpool(_list, limit, offset, _owner(request))
    return JobList(
        jobs=[JobSummary.model_validate(_times(j)) for j in jobs],
        total=total,
        limit=limit,
        offset=offset,
    )


@router.get(
    "/{job_id}",
    operation_id="get_simulation",
    response_model=JobModel,
    responses=problem_responses(404),
)
async def get_job(
    job_id: str,
    request: Request,
    response: Response,
    history: bool = Query(True, description="Include the result's history (false: leave it out)."),
) -> JobModel:
    """A job's status, progress and, once finished, its result or error."""
    job = await run_in_threadpool(_get, job_id, _owner(request))
    if job.status not in FINISHED:
        response.headers["Retry-After"] = RETRY_AFTER
    return job_model(job, history)


@router.get(
    "/{job_id}/history",
    operation_id="get_simulation_history",
    response_model=History,
    responses={
        **problem_responses(404, 409),
        200: {"content": {CSV: {"schema": {"type": "string"}}}},
    },
)
async def get_history(job_id: str, request: Request) -> Any:
    """The decimated history of a succeeded job alone: JSON, or CSV by Accept (a column a
    channel, SI units)."""
    job = await run_in_threadpool(_get, job_id, _owner(request))
    if job.result is None:
        raise ProblemError(409, f"Job {job_id} has no result ({job.status.value}).")
    history = History.model_validate(job.result["history"])
    if wants(request, JSON) != CSV:
        return history
    return Response(_history_csv(history), media_type=CSV)


@router.get(
    "/{job_id}/plot",
    operation_id="get_simulation_plot",
    response_class=Response,
    responses={
        **problem_responses(404, 406, 409),
        200: {
            "description": "The plot",
            "content": {
                SVG: {"schema": {"type": "string"}},
                PNG: {"schema": {"type": "string", "format": "binary"}},
            },
        },
    },
)
async def get_plot(job_id: str, request: Request) -> Response:
    """The plot of a succeeded job (``Accept: image/svg+xml``, the default, or
    ``image/png``): the wheel velocity with its envelope beside the analytical amplitude (23)
    and growth, the creepage against time, and the operating loop on the creep curve."""
    media = image_type(request) or (SVG if takes_any(request) else None)
    if media is None:
        accept = request.headers.get("accept", "")
        raise ProblemError(406, f"Accept {accept!r}: the plot is {SVG} or {PNG}.")
    job = await run_in_threadpool(_get, job_id, _owner(request))
    if job.result is None:
        raise ProblemError(409, f"Job {job_id} has no result ({job.status.value}).")

    def draw() -> bytes:
        return render(job_plot(job), media)

    return Response(await run_in_threadpool(draw), media_type=media)


def _history_csv(history: History) -> bytes:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    names = list(History.model_fields)
    writer.writerow(names)
    writer.writerows(zip(*(getattr(history, n) for n in names), strict=True))
    return out.getvalue().encode()


@router.delete(
    "/{job_id}",
    operation_id="cancel_simulation",
    response_model=JobModel,
    status_code=202,
    responses=problem_responses(404, 409),
)
async def cancel(job_id: str, request: Request) -> JobModel:
    """Cancel a job: a queued one never runs; a running one stops within a second."""
    owner = _owner(request)

    def _cancel() -> Job:
        job = _get(job_id, owner)
        if job.status in FINISHED:
            raise ProblemError(409, f"Job {job_id} has already finished ({job.status.value}).")
        cancelled = job_store().cancel(job_id)
        assert cancelled is not None
        return cancelled

    return job_model(await run_in_threadpool(_cancel))
