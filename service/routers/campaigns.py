"""Campaigns: many simulations submitted as one, followed by their counts, read as one table,
cancelled as one. Each case is a job of its own (GET /simulate/{job_id}), so the cases fan out
over every worker of every host."""

from __future__ import annotations

import csv
import io
import logging
import time
from typing import Any

from fastapi import APIRouter, Request, Response
from starlette.concurrency import run_in_threadpool

from service import campaign_request
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.jobs import huey_app
from service.jobs.leases import reap_now_and_then
from service.jobs.status import JobStatus
from service.jobs.store import (
    Campaign,
    Idempotency,
    iso,
    job_store,
    purge_now_and_then,
)
from service.openapi_spec import problem_responses, request_body
from service.problems import ProblemError
from service.routers.simulate import RETRY_AFTER, admission_problems, idempotency_key
from service.schemas import Campaign as CampaignModel
from service.schemas import (
    CampaignCounts,
    CampaignRequest,
    CampaignResult,
    CampaignResults,
    CampaignStatus,
)
from service.settings import get_settings

router = APIRouter(prefix="/campaigns", tags=["campaigns"])
log = logging.getLogger("squeal.jobs")

#: The measures of a result listed per case, in the CSV's order.
MEASURES = ("velocity_amplitude", "spl", "frequency", "growth_rate", "time_to_steady")


def _status(counts: dict[JobStatus, int]) -> CampaignStatus:
    unfinished = counts[JobStatus.QUEUED] + counts[JobStatus.RUNNING]
    if unfinished:
        started = sum(counts.values()) - counts[JobStatus.QUEUED]
        return CampaignStatus.RUNNING if started else CampaignStatus.QUEUED
    if counts[JobStatus.FAILED]:
        return CampaignStatus.FAILED
    if counts[JobStatus.CANCELLED]:
        return CampaignStatus.CANCELLED
    return CampaignStatus.SUCCEEDED


def _model(campaign: Campaign) -> CampaignModel:
    counts, progress, finished_at = job_store().campaign_counts(campaign.id)
    status = _status(counts)
    return CampaignModel(
        id=campaign.id,
        status=status,
        total=campaign.total,
        counts=CampaignCounts(**{s.value: n for s, n in counts.items()}),
        progress=progress,
        created_at=iso(campaign.created_at) or "",
        finished_at=None
        if status in (CampaignStatus.QUEUED, CampaignStatus.RUNNING)
        else iso(finished_at),
        results=f"/campaigns/{campaign.id}/results",
    )


def _get(campaign_id: str, owner: str | None) -> Campaign:
    store = job_store()
    reap_now_and_then(store)
    campaign = store.get_campaign(campaign_id)
    if campaign is None or (owner is not None and campaign.owner != owner):
        raise ProblemError(404, f"No campaign {campaign_id!r}.")
    return campaign


def _submit(
    body: bytes, owner: str | None, key: str | None, request_id: str | None
) -> CampaignModel:
    settings = get_settings()
    store = job_store()
    requests, simulation = campaign_request.prepare(body)  # 422 before any job exists
    purge_now_and_then(store)
    reap_now_and_then(store)
    with admission_problems():
        campaign, job_ids = store.create_campaign(
            requests,
            simulation,
            owner,
            limit=settings.max_queued_jobs,
            owner_limit=settings.max_queued_jobs_per_caller,
            idempotency=Idempotency.of(key, "campaign", requests) if key else None,
            request_id=request_id,
        )
    try:
        huey_app.enqueue_many(job_ids)  # none for a replayed key: its first request queued them
        store.mark_campaign_enqueued(campaign.id, time.time())  # its last handed over now
    except Exception:  # the jobs exist: the reapers hand them to the queue once it is back
        log.warning("campaign %s stored but not all queued now", campaign.id, exc_info=True)
    return _model(campaign)


@router.post(
    "",
    operation_id="submit_campaign",
    status_code=202,
    response_model=CampaignModel,
    openapi_extra=request_body(CampaignRequest),
    responses=problem_responses(400, 413, 415, 422, 429),
)
async def submit(request: Request, response: Response) -> CampaignModel:
    """Queue a simulation of each case (a job each, all with the same run settings); poll the
    Location it answers. Every case is checked before any job exists: one bad case refuses
    the campaign (422, naming ``cases.<i>.<field>``). With an ``Idempotency-Key`` header, a
    request repeated with the same key and body answers the campaign the first one made;
    the same key with another body is a 422."""
    media_type(request)
    key = idempotency_key(request)
    body = await read_body(request, get_settings().max_body_bytes)
    owner = getattr(request.state, "owner", None)
    request_id = getattr(request.state, "request_id", None)
    campaign = await run_in_threadpool(_submit, body, owner, key, request_id)
    response.headers["Location"] = f"/campaigns/{campaign.id}"
    response.headers["Retry-After"] = RETRY_AFTER
    return campaign


@router.get(
    "/{campaign_id}",
    operation_id="get_campaign",
    response_model=CampaignModel,
    responses=problem_responses(404),
)
async def get_campaign(campaign_id: str, request: Request, response: Response) -> CampaignModel:
    """A campaign's state: its jobs counted by state, its progress, when it ended."""
    owner = getattr(request.state, "owner", None)
    model = await run_in_threadpool(lambda: _model(_get(campaign_id, owner)))
    if model.status in (CampaignStatus.QUEUED, CampaignStatus.RUNNING):
        response.headers["Retry-After"] = RETRY_AFTER
    return model


def _results(campaign_id: str, owner: str | None) -> CampaignResults:
    campaign = _get(campaign_id, owner)
    rows = []
    for case in job_store().campaign_cases(campaign.id):
        summary = case.summary or {}
        rows.append(
            CampaignResult.model_validate(
                {
                    "id": case.case_id,
                    "job_id": case.job_id,
                    "status": case.status,
                    **{m: summary.get(m) for m in MEASURES},
                    "error": case.error,
                }
            )
        )
    return CampaignResults(campaign=_model(campaign), results=rows)


def _csv(results: CampaignResults) -> bytes:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["id", "job_id", "status", *MEASURES, "error.code", "error.detail"])
    for r in results.results:
        measures = ["" if getattr(r, m) is None else repr(getattr(r, m)) for m in MEASURES]
        error = [r.error.code or "", r.error.detail] if r.error else ["", ""]
        writer.writerow([r.id, r.job_id, r.status.value, *measures, *error])
    return out.getvalue().encode()


@router.get(
    "/{campaign_id}/results",
    operation_id="get_campaign_results",
    response_model=CampaignResults,
    responses={**problem_responses(404), 200: {"content": {CSV: {"schema": {"type": "string"}}}}},
)
async def get_results(campaign_id: str, request: Request) -> Any:
    """A row per case, in the order given: its job, its state and, once succeeded, the
    squeal measures of its run (SI units); JSON, or CSV by Accept (a row per case, the
    error's code and detail as columns). Rows of unfinished jobs have no measures yet."""
    owner = getattr(request.state, "owner", None)
    results = await run_in_threadpool(_results, campaign_id, owner)
    if wants(request, JSON) != CSV:
        return results
    return Response(_csv(results), media_type=CSV)


@router.delete(
    "/{campaign_id}",
    operation_id="cancel_campaign",
    status_code=202,
    response_model=CampaignModel,
    responses=problem_responses(404, 409),
)
async def cancel(campaign_id: str, request: Request) -> CampaignModel:
    """Cancel what has not finished: queued jobs never run, running ones stop within a
    second; finished ones keep their results."""
    owner = getattr(request.state, "owner", None)

    def _cancel() -> CampaignModel:
        campaign = _get(campaign_id, owner)
        if _model(campaign).status not in (CampaignStatus.QUEUED, CampaignStatus.RUNNING):
            raise ProblemError(409, f"Campaign {campaign_id} has already finished.")
        job_store().cancel_campaign(campaign.id)
        return _model(campaign)

    return await run_in_threadpool(_cancel)
