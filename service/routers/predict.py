"""Analytical prediction: one case or a batch.

Both endpoints answer raw bytes encoded from msgspec structs rather than a model FastAPI
serialises: they are the measured hot path (bench/predict.py), where pydantic's response
validation would cost more than the prediction. A test checks their answers against the
response schema instead.
"""

from __future__ import annotations

import threading
from typing import Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from domain.batch import CaseBatch
from domain.prediction import SquealPrediction, predict
from domain.simulated_level import with_simulated_levels
from service import case_input
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import CASE_OPERATION, problem_responses, request_body
from service.responses import encode, prediction_records, records_csv, require_computed
from service.schemas import BatchRequest, BatchResponse, Prediction
from service.settings import get_settings

router = APIRouter(prefix="/predict", tags=["predict"])


Level = Literal["energy_balance", "simulate"]
_SIMULATING = threading.Lock()
_LEVEL = Query(
    "energy_balance",
    description="Where a squealing case gets its level: energy_balance, (23) where it applies; "
    "simulate, in addition the nonlinear simulation where (23) gives none or one beyond the "
    "creep model (at most SQUEAL_MAX_SIMULATED_CASES cases of a request; amplitude_source "
    "names the source of each level).",
)


def _prediction(batch: CaseBatch, level: Level, prefix: str) -> SquealPrediction:
    prediction = predict(batch)
    require_computed(prediction, prefix)
    if level == "simulate":
        settings = get_settings()
        # One request's runs at a time: they use every core, and their histories are what
        # bounds their memory.
        with _SIMULATING:
            prediction = with_simulated_levels(
                prediction,
                batch,
                settings.max_simulated_cases,
                settings.max_simulated_duration,
                settings.max_simulated_seconds,
            )
    return prediction


def _predict_one(body: bytes, level: Level) -> bytes:
    prediction = _prediction(case_input.case_from_json(body), level, "")
    return encode(prediction_records(prediction)[0])


def _predict_batch(body: bytes, kind: str, out: str, limit: int, level: Level) -> Response:
    read = case_input.batch_from_csv if kind == CSV else case_input.batch_from_json
    records = prediction_records(_prediction(read(body, limit), level, "cases."))
    if out == CSV:
        return Response(records_csv(records), media_type=CSV)
    return Response(encode({"results": records}), media_type=JSON)


@router.post(
    "",
    operation_id="predict",
    response_model=Prediction,
    **CASE_OPERATION,
)
async def predict_case(request: Request, amplitude: Level = _LEVEL) -> Response:
    """Squeal occurrence, amplitude, SPL and mechanism of one case (docs/MODEL.md §§2–7)."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    return Response(await run_in_threadpool(_predict_one, body, amplitude), media_type=JSON)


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
async def predict_batch(request: Request, amplitude: Level = _LEVEL) -> Response:
    """Many cases in one call, answered in order; JSON or CSV (dotted column names) both ways.

    The response format follows Accept, else the request's Content-Type."""
    settings = get_settings()
    kind = media_type(request, csv=True)
    out = wants(request, kind)
    body = await read_body(request, settings.max_body_bytes)
    return await run_in_threadpool(
        _predict_batch, body, kind, out, settings.max_batch_cases, amplitude
    )
