"""Analytical prediction: one case or a batch.

Both endpoints answer raw bytes encoded from msgspec structs rather than a model FastAPI
serialises: they are the measured hot path (bench/predict.py), where pydantic's response
validation would cost more than the prediction. A test checks their answers against the
response schema instead.
"""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from service import batch_rows
from service.batch_answers import Level, answer_one, answered
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.http_stream import stream_response
from service.openapi_spec import CASE_OPERATION, problem_responses, request_body
from service.prediction_stream import NDJSON, PredictionStream
from service.problems import ProblemError
from service.responses import encode
from service.schemas import BatchRequest, BatchResponse, Prediction
from service.settings import get_settings

router = APIRouter(prefix="/predict", tags=["predict"])


Include = Literal["inputs"]
OnError = Literal["fail", "report"]
_INCLUDE = Query(
    None,
    description="inputs: each result gains `inputs`, the case it was computed from, fully "
    "resolved (preset merged, rail as vertical and lateral modes, angle of attack filled in "
    "from any curve geometry); in CSV the columns inputs.<field> before the results.",
)
_ON_ERROR = Query(
    "fail",
    description="fail: a bad case is the request's 422 (naming it; a CSV body's by line and "
    "column). report: 200 with every good case computed and each bad one in its place as "
    "{id, error: <problem>} (CSV: an error column holding the problem's detail).",
)
_LEVEL = Query(
    "energy_balance",
    description="Where a squealing case gets its level: energy_balance, (23) where it applies; "
    "simulate, in addition the nonlinear simulation where (23) gives none or one beyond the "
    "creep model (at most SQUEAL_MAX_SIMULATED_CASES cases of a request; amplitude_source "
    "names the source of each level).",
)


def _predict_one(body: bytes, level: Level, include: Include | None) -> bytes:
    return encode(answer_one(body, level, include == "inputs"))


def _predict_batch(
    body: bytes,
    csv: bool,
    out: str,
    limit: int,
    level: Level,
    report: bool,
    include: Include | None,
) -> Response:
    rows = batch_rows.read_batch(body, csv, limit, report)
    answers = answered(rows, level, report, include == "inputs")
    if out == CSV:
        return Response(answers.csv(errors=report), media_type=CSV)
    return Response(encode({"results": answers.json()}), media_type=JSON)


@router.post(
    "",
    operation_id="predict",
    response_model=Prediction,
    **CASE_OPERATION,
)
async def predict_case(
    request: Request, amplitude: Level = _LEVEL, include: Include | None = _INCLUDE
) -> Response:
    """Squeal occurrence, amplitude, SPL and mechanism of one case (docs/MODEL.md §§2–7)."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    answer = await run_in_threadpool(_predict_one, body, amplitude, include)
    return Response(answer, media_type=JSON)


@router.post(
    "/batch",
    operation_id="predict_batch",
    response_model=BatchResponse,
    openapi_extra=request_body(BatchRequest, csv=True),
    responses={
        **problem_responses(400, 404, 413, 415, 422),
        200: {"content": {"text/csv": {"schema": {"type": "string"}}}},
    },
)
async def predict_batch(
    request: Request,
    amplitude: Level = _LEVEL,
    include: Include | None = _INCLUDE,
    on_error: OnError = _ON_ERROR,
) -> Response:
    """Many cases in one call, answered in order; JSON or CSV (dotted column names) both ways.

    The response format follows Accept, else the request's Content-Type. Each case may carry
    an ``id``, echoed first in its result (CSV: the first column, where any case has one)."""
    settings = get_settings()
    kind = media_type(request, csv=True)
    out = wants(request, kind)
    body = await read_body(request, settings.max_body_bytes)
    return await run_in_threadpool(
        _predict_batch,
        body,
        kind == CSV,
        out,
        settings.max_batch_cases,
        amplitude,
        on_error == "report",
        include,
    )


_STREAM_TYPES = {CSV: CSV, "application/csv": CSV, NDJSON: NDJSON, "application/jsonl": NDJSON}


@router.post(
    "/stream",
    operation_id="predict_stream",
    openapi_extra={
        "requestBody": {
            "required": True,
            "content": {
                CSV: {"schema": {"type": "string"}},
                NDJSON: {"schema": {"type": "string"}},
            },
        }
    },
    responses={
        **problem_responses(400, 408, 415, 422),
        200: {
            "content": {
                CSV: {"schema": {"type": "string"}},
                NDJSON: {"schema": {"type": "string"}},
            }
        },
    },
    response_class=Response,
)
async def predict_stream(request: Request, include: Include | None = _INCLUDE) -> Response:
    """A network's cases as one stream of any length: CSV (dotted columns, as /predict/batch)
    or NDJSON (application/x-ndjson, one case per line), answered in the same format row for
    row, chunked, block by block in constant memory.

    Every bad row is answered in its place, as with ``?on_error=report``: NDJSON
    ``{id, error}``, CSV an ``error`` column; its problem names it ``cases.N`` (N its row in
    the stream, from 0) and by its line. The analytical level only (no ?amplitude=simulate).
    A stream whose header or first block is refused is the request's problem; one that
    breaks later (a stalled sender, a row of more than 1 MB) ends with a row holding it."""
    raw = request.headers.get("content-type", "").split(";")[0].strip().lower()
    kind = _STREAM_TYPES.get(raw)
    if kind is None:
        raise ProblemError(415, f"Content-Type {raw!r} is not accepted; send {CSV} or {NDJSON}.")
    stream = PredictionStream(kind == CSV, include == "inputs")
    response: Response = await stream_response(request, stream, kind)
    return response
