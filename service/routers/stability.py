"""Mode coupling regime, modal damping and the exact eigenvalue cross-check."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from domain.coupling import non_proportionality
from domain.prediction import linearise
from service import cases
from service.body import json_response, media_type, read_body
from service.openapi_spec import problem_responses, request_body
from service.results import stability_record
from service.schemas import Case, Stability
from service.settings import get_settings

router = APIRouter(prefix="/stability", tags=["stability"])


def _stability(body: bytes) -> dict[str, Any]:
    squeal_case = cases.case_from_json(body)
    lin = linearise(squeal_case)
    f_np = non_proportionality(
        squeal_case.wheel_mass,
        squeal_case.wheel_damping,
        lin.rail_mass,
        lin.rail_damping,
        squeal_case.mode_angle,
        lin.modes.s,
    )
    return stability_record(lin, float(f_np[0]))


@router.post(
    "",
    operation_id="stability",
    response_model=Stability,
    openapi_extra=request_body(Case),
    responses=problem_responses(400, 404, 413, 415, 422),
)
async def stability(request: Request) -> Response:
    """Regime (uncoupled, viscous or stiffness coupling), modal damping of both modes and the
    exact complex eigenvalues of the linearised system."""
    media_type(request)
    body = await read_body(request, get_settings().max_body_bytes)
    return json_response(await run_in_threadpool(_stability, body))
