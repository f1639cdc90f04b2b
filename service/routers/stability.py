"""Mode coupling regime, modal damping and the exact eigenvalue cross-check."""

from __future__ import annotations

from fastapi import APIRouter, Request
from starlette.concurrency import run_in_threadpool

from domain.stability import stability_analysis
from service import case_input
from service.http_io import media_type, read_body
from service.openapi_spec import CASE_OPERATION
from service.responses import require_computed, stability_model
from service.schemas import Stability
from service.settings import get_settings

router = APIRouter(prefix="/stability", tags=["stability"])


def _stability(body: bytes) -> Stability:
    analysis = stability_analysis(case_input.case_from_json(body))
    require_computed(analysis, "")
    return stability_model(analysis)


@router.post(
    "",
    operation_id="stability",
    response_model=Stability,
    **CASE_OPERATION,
)
async def stability(request: Request) -> Stability:
    """Regime (uncoupled, viscous or stiffness coupling), modal damping of both modes and the
    exact complex eigenvalues of the linearised system."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    return await run_in_threadpool(_stability, body)
