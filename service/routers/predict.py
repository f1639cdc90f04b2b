"""Analytical prediction: one case or a batch.

Both endpoints answer raw bytes encoded from msgspec structs rather than a model FastAPI
serialises: they are the measured hot path (bench/predict.py), where pydantic's response
validation would cost more than the prediction. A test checks their answers against the
response schema instead.
"""

from __future__ import annotations

import threading
from typing import Any, Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from domain.batch import CaseBatch
from domain.prediction import SquealPrediction, predict
from domain.simulated_level import with_simulated_levels
from service import batch_rows
from service.batch_rows import CaseRows
from service.case_input import input_columns
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import CASE_OPERATION, problem_responses, request_body
from service.responses import encode, prediction_records, records_csv, require_computed
from service.schemas import BatchRequest, BatchResponse, Prediction
from service.settings import get_settings

router = APIRouter(prefix="/predict", tags=["predict"])


Level = Literal["energy_balance", "simulate"]
Include = Literal["inputs"]
OnError = Literal["fail", "report"]
_SIMULATING = threading.Lock()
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


def _prediction(batch: CaseBatch, level: Level, prefix: str | None) -> SquealPrediction:
    """The prediction of a batch (its unpredictable cases a 422 unless ``prefix`` is None:
    then the caller deals with them), with simulated levels where asked for."""
    prediction = predict(batch)
    if prefix is not None:
        require_computed(prediction, prefix)
    return _levels(prediction, batch, level)


def _levels(prediction: SquealPrediction, batch: CaseBatch, level: Level) -> SquealPrediction:
    if level != "simulate":
        return prediction
    settings = get_settings()
    # One request's runs at a time: they use every core, and their histories are what
    # bounds their memory.
    with _SIMULATING:
        return with_simulated_levels(
            prediction,
            batch,
            settings.max_simulated_cases,
            settings.max_simulated_duration,
            settings.max_simulated_seconds,
        )


def _inputs(rows: CaseRows, include: Include | None) -> list[dict[str, Any]] | None:
    if include != "inputs" or rows.merged is None:
        return None
    return [rows.merged.case(j) for j in range(len(rows.rows))]


def _predict_one(body: bytes, level: Level, include: Include | None) -> bytes:
    rows = batch_rows.read_case(body)
    assert rows.batch is not None  # a single case is good or a problem
    prediction = _prediction(rows.batch, level, "")
    return encode(prediction_records(prediction, rows.ids, _inputs(rows, include))[0])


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
    records: list[Any] = []
    if rows.batch is not None:
        prediction = predict(rows.batch)
        rows, again = rows.computed(prediction, report)
        if again and rows.batch is not None:
            prediction = predict(rows.batch)
    given = _inputs(rows, include)  # of the good rows, once for the records and the CSV
    if rows.batch is not None:
        prediction = _levels(prediction, rows.batch, level)
        ids = [rows.ids[i] for i in rows.rows]
        records = prediction_records(prediction, ids, given)
    # Each row in its place: its result, or (report) its problem.
    placed: list[Any] = [None] * rows.size
    for i, record in zip(rows.rows, records, strict=True):
        placed[i] = record
    if out == CSV:
        given_ids = rows.ids if any(v is not None for v in rows.ids) else None
        inputs: list[dict[str, Any] | None] | None = None
        if include == "inputs":
            inputs = [None] * rows.size
            for i, case in zip(rows.rows, given or [], strict=True):
                inputs[i] = case
        errors = None
        if report:
            errors = [
                rows.errors[i]["detail"] if i in rows.errors else None for i in range(rows.size)
            ]
        columns = input_columns(rows.merged is not None and rows.merged.curving is not None)
        return Response(records_csv(placed, given_ids, inputs, columns, errors), media_type=CSV)
    for i, problem in rows.errors.items():
        placed[i] = {"id": rows.ids[i], "error": problem}
    return Response(encode({"results": placed}), media_type=JSON)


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
