"""Mode coupling regime, modal damping and the exact eigenvalue cross-check."""

from __future__ import annotations

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from domain.stability import stability_analysis
from service import batch_rows
from service.http_io import media_type, read_body
from service.openapi_spec import CASE_OPERATION
from service.responses import require_computed, wheel_stability
from service.schemas import WheelStability
from service.settings import get_settings

router = APIRouter(prefix="/stability", tags=["stability"])


def _stability(body: bytes) -> WheelStability:
    rows = batch_rows.read_case(body)
    assert rows.batch is not None and rows.merged is not None  # one case: good or a problem
    analysis = stability_analysis(rows.batch)
    require_computed(analysis, "", rows.merged.wheels)
    return wheel_stability(analysis, rows.merged.wheels)


@router.post(
    "",
    operation_id="stability",
    response_model=WheelStability,
    response_model_exclude_unset=True,  # a wheel of one mode answers without wheel_mode(s)
    **CASE_OPERATION,
)
async def stability(request: Request) -> WheelStability:
    """Regime (uncoupled, viscous or stiffness coupling), modal damping of both modes and the
    exact complex eigenvalues of the linearised system; for a wheel given as wheel.modes,
    those of its dominant mode and of every mode."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    return await run_in_threadpool(_stability, body)
