"""A case over one or two of its fields: the answers as arrays of the grid, CSV, or a plot."""

from __future__ import annotations

import dataclasses
from functools import cache
from typing import Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response
from starlette.concurrency import run_in_threadpool

from service import sweep_answers, sweep_request
from service.admission import WeightedLimiter
from service.http_io import CSV, JSON, media_type, read_body, wants
from service.openapi_spec import problem_responses, request_body
from service.plots.rendering import PNG, SVG, image_type, render
from service.plots.sweep_plots import LEVEL_OUTPUTS, MODES_OUTPUTS, level_plot, modes_plot
from service.schemas import SweepRequest, SweepResponse
from service.settings import get_settings
from service.sweep_request import Sweep

router = APIRouter(prefix="/sweep", tags=["sweep"])

#: Largest /sweep body [bytes]: two axes of 100,000 listed values and a case.
MAX_SWEEP_BODY = 8 << 20
Plot = Literal["level", "modes"]
_PLOT = Query(
    "level",
    description="What an image answer draws. level: the SPL with the squeal-free stretches "
    "and regime changes against one field, or a map of the SPL with the squeal and regime "
    "boundaries over two; modes: the growth rate and frequency of both coupled modes "
    "(closed form and exact) against one field, or the larger growth rate over two. "
    "An image draws what its plot needs, whatever `outputs` asks.",
)


@cache
def _in_flight() -> WeightedLimiter:
    return WeightedLimiter(get_settings().max_sweep_rows_in_flight)


def _read(body: bytes, out: str, plot: Plot) -> Sweep:
    sweep = sweep_request.read_sweep(body)
    if out in (SVG, PNG):
        drawn = LEVEL_OUTPUTS if plot == "level" else MODES_OUTPUTS
        sweep = dataclasses.replace(sweep, outputs=drawn)
    return sweep


def _answer(sweep: Sweep, out: str, plot: Plot) -> Response:
    answer = sweep_answers.answer(sweep)
    if out in (SVG, PNG):
        figure = level_plot(answer) if plot == "level" else modes_plot(answer)
        return Response(render(figure, out), media_type=out)
    if out == CSV:
        return Response(answer.csv(), media_type=CSV)
    return Response(answer.json(), media_type=JSON)


@router.post(
    "",
    operation_id="sweep",
    response_model=SweepResponse,
    openapi_extra=request_body(SweepRequest),
    responses={
        **problem_responses(400, 404, 413, 415, 422, 503),
        200: {
            "content": {
                CSV: {"schema": {"type": "string"}},
                SVG: {"schema": {"type": "string"}},
                PNG: {"schema": {"type": "string", "format": "binary"}},
            }
        },
    },
)
async def sweep(request: Request, plot: Plot = _PLOT) -> Response:
    """A case over one field (a line) or two (a map) of up to 1,000,000 grid points, every
    point evaluated as /predict (and /stability, for its outputs) evaluates a case, in one
    call. JSON: each output as nested arrays of the grid's shape; ``Accept: text/csv``: a
    line per point, the axis columns then the outputs; ``Accept: image/svg+xml`` or
    ``image/png``: a plot (``plot``). A sweep waits for room among the others a replica is
    evaluating (SQUEAL_MAX_SWEEP_ROWS_IN_FLIGHT cases), else 503 after SQUEAL_SWEEP_WAIT."""
    media_type(request)
    out = image_type(request) or wants(request, JSON)
    body = await read_body(request, MAX_SWEEP_BODY)
    sweep = await run_in_threadpool(_read, body, out, plot)
    settings = get_settings()
    # Evaluated, encoded and drawn while holding its room: all three hold its arrays.
    async with _in_flight().hold(sweep.grid.rows, settings.sweep_wait, "/sweep"):
        return await run_in_threadpool(_answer, sweep, out, plot)
