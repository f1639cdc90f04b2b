"""Analytical prediction: one case or a batch.

Both endpoints answer raw bytes encoded from msgspec structs rather than a model FastAPI
serialises: they are the measured hot path (bench/predict.py), where pydantic's response
validation would cost more than the prediction. A test checks their answers against the
response schema instead.
"""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from domain.prediction import predict
from service import case_input
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import CASE_OPERATION, problem_responses, request_body
from service.responses import encode, prediction_records, records_csv, require_computed
from service.schemas import BatchRequest, BatchResponse, Prediction
from service.settings import get_settings

router = APIRouter(prefix="/predict", tags=["predict"])


def _predict_one(body: bytes) -> bytes:
    prediction = predict(case_input.case_from_json(body))
    require_computed(prediction, "")
    return encode(prediction_records(prediction)[0])


def _predict_batch(body: bytes, kind: str, out: str, limit: int) -> Response:
    read = case_input.batch_from_csv if kind == CSV else case_input.batch_from_json
    prediction = predict(read(body, limit))
    require_computed(prediction, "cases.")
    records = prediction_records(prediction)
    if out == CSV:
        return Response(records_csv(records), media_type=CSV)
    return Response(encode({"results": records}), media_type=JSON)


@router.post(
    "",
    operation_id="predict",
    response_model=Prediction,
    **CASE_OPERATION,
)
async def predict_case(request: Request) -> Response:
    """Squeal occurrence, amplitude, SPL and mechanism of one case (docs/MODEL.md §§2–7)."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    return Response(await run_in_threadpool(_predict_one, body), media_type=JSON)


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
async def predict_batch(request: Request) -> Response:
    """Many cases in one call, answered in order; JSON or CSV (dotted column names) both ways.

    The response format follows Accept, else the request's Content-Type."""
    settings = get_settings()
    kind = media_type(request, csv=True)
    out = wants(request, kind)
    body = await read_body(request, settings.max_body_bytes)
    return await run_in_threadpool(_predict_batch, body, kind, out, settings.max_batch_cases)
