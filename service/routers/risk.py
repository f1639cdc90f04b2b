"""Squeal risk under uncertainty: the probability, the spread of the level and what drives
them (docs/MODEL.md §11)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from service import risk_request
from service.flat_rows import flat_csv
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import problem_responses, request_body
from service.schemas import Risk, RiskBatchRequest, RiskBatchResponse, RiskRequest
from service.settings import get_settings

router = APIRouter(prefix="/risk", tags=["risk"])

#: Largest /risk body [bytes]: a case and 32 distributions are a few kB.
MAX_RISK_BODY = 1 << 20
_SENSITIVITY = Query(
    False,
    description="Sobol indices of each uncertain field for every case (cases × samples × "
    "(fields + 2) evaluations); without, cases × samples.",
)


@router.post(
    "",
    operation_id="risk",
    response_model=Risk,
    response_model_exclude_unset=True,
    openapi_extra=request_body(RiskRequest),
    responses=problem_responses(400, 404, 413, 415, 422),
)
async def risk(request: Request) -> Any:
    """The chance that a case squeals when some of its fields are uncertain, the spread of
    its level and frequency, and the Sobol indices of each uncertain field."""
    media_type(request)
    body = await read_body(request, MAX_RISK_BODY)
    return await run_in_threadpool(risk_request.risk, body)


@router.post(
    "/batch",
    operation_id="risk_batch",
    response_model=RiskBatchResponse,
    response_model_exclude_unset=True,
    openapi_extra=request_body(RiskBatchRequest),
    responses={
        **problem_responses(400, 404, 413, 415, 422),
        200: {"content": {CSV: {"schema": {"type": "string"}}}},
    },
)
async def risk_batch(request: Request, sensitivity: bool = _SENSITIVITY) -> Any:
    """Cases (with ids) sharing one uncertainty specification, each answered as by /risk,
    on the same unit samples; JSON, or CSV (``Accept: text/csv``; nested fields dotted)."""
    media_type(request)
    settings = get_settings()
    body = await read_body(request, settings.max_body_bytes)
    answers = await run_in_threadpool(
        risk_request.risk_batch, body, sensitivity, settings.max_batch_cases
    )
    if wants(request, JSON) == CSV:
        return Response(flat_csv(answers), media_type=CSV)
    return {"results": answers}
