"""Squeal risk under uncertainty: the probability, the spread of the level and what drives
them (docs/MODEL.md §11)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from service import risk_request
from service.http_io import media_type, read_body
from service.openapi_spec import problem_responses, request_body
from service.schemas import Risk, RiskRequest

router = APIRouter(prefix="/risk", tags=["risk"])

#: Largest /risk body [bytes]: a case and 32 distributions are a few kB.
MAX_RISK_BODY = 1 << 20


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
