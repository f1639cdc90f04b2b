"""The least change that stops squeal, lever by lever, or the margin before it starts
(docs/MODEL.md §12).

Both endpoints answer bytes encoded from msgspec structs (a batch of 10,000 cases holds
70,000 lever answers, which pydantic would validate in longer than the thresholds take); a
test checks their answers against the response schema instead."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from service import mitigation_request
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import CASE_OPERATION, problem_responses, request_body
from service.responses import encode
from service.schemas import (
    QUANTITIES,
    TARGET_SPL_RANGE,
    BatchRequest,
    Mitigation,
    MitigationBatchResponse,
)
from service.settings import get_settings

router = APIRouter(prefix="/mitigate", tags=["mitigate"])

_TARGET = Query(
    None,
    ge=TARGET_SPL_RANGE[0],
    le=TARGET_SPL_RANGE[1],
    description=f"A target SPL [dB], in {QUANTITIES['query.target_spl'][1]}: each lever also "
    "answers `target`, the value nearest the case's at which the SPL falls to it.",
)
_ON_ERROR = Query(
    "fail",
    description="fail: a bad case is the request's 422 (naming it). report: 200 with every "
    "good case answered and each bad one in its place as {id, error: <problem>} (CSV: an "
    "error column holding the problem's detail).",
)


@router.post(
    "",
    operation_id="mitigate",
    response_model=Mitigation,
    response_model_exclude_unset=True,
    **CASE_OPERATION,
)
async def mitigate(request: Request, target_spl: float | None = _TARGET) -> Response:
    """For a squealing case, each lever's least change that stops the squeal (the value at
    which the verdict's growth rate reaches zero, the other fields held); for a quiet one,
    each lever's margin before squeal starts. Levers ranked by relative change, the
    closed-form optima of /stability beside them."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    answer = await run_in_threadpool(mitigation_request.mitigate, body, target_spl)
    return Response(encode(answer), media_type=JSON)


@router.post(
    "/batch",
    operation_id="mitigate_batch",
    response_model=MitigationBatchResponse,
    openapi_extra=request_body(BatchRequest, csv=True),
    responses={
        **problem_responses(400, 404, 413, 415, 422),
        200: {"content": {CSV: {"schema": {"type": "string"}}}},
    },
)
async def mitigate_batch(
    request: Request,
    target_spl: float | None = _TARGET,
    on_error: Literal["fail", "report"] = _ON_ERROR,
) -> Response:
    """Many cases in one domain call, each answered as by /mitigate; JSON or CSV (dotted
    columns) both ways. In CSV each lever's fields are columns under its name
    (``wheel_damping.threshold``) with its ``rank`` (1: the least change)."""
    settings = get_settings()
    kind = media_type(request, csv=True)
    out = wants(request, kind)
    body = await read_body(request, settings.max_body_bytes)
    answers = await run_in_threadpool(
        mitigation_request.mitigate_batch,
        body,
        kind == CSV,
        settings.max_batch_cases,
        on_error == "report",
        target_spl,
    )
    if out == CSV:
        return Response(mitigation_request.csv_answers(answers), media_type=CSV)
    return Response(encode({"results": answers}), media_type=JSON)
