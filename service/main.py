"""The ASGI app: ``service.main:app``."""

from __future__ import annotations

import time

from fastapi import FastAPI, Response
from fastapi_offline import FastAPIOffline
from starlette.concurrency import run_in_threadpool

from service import allocator, auth, logs, metrics, openapi_spec, problems
from service.jobs.leases import live
from service.jobs.store import iso, job_store
from service.openapi_spec import problem_responses
from service.problems import ProblemError
from service.routers import (
    campaigns,
    explorer,
    mitigate,
    predict,
    presets,
    risk,
    simulate,
    stability,
    sweep,
)
from service.schemas import Readiness

TAGS = [
    {"name": "predict", "description": "Analytical squeal prediction (Meehan 2020)."},
    {"name": "stability", "description": "Mode coupling regime and modal damping."},
    {"name": "risk", "description": "Squeal risk under uncertain inputs."},
    {"name": "sweep", "description": "A case over one or two of its fields, as data or a plot."},
    {"name": "simulate", "description": "Nonlinear time-domain simulation jobs."},
    {"name": "campaigns", "description": "Many simulations submitted, followed and read as one."},
    {"name": "presets", "description": "Published parameter sets."},
    {"name": "meta", "description": "Service health."},
]


def create_app() -> FastAPI:
    allocator.tune_memory_allocator()
    # /docs and /redoc served from assets installed with the package: they render offline,
    # where track-asset systems usually live.
    app = FastAPIOffline(
        title="Wheel squeal prediction",
        version="0.1.0",
        description="Railway wheel squeal under mode coupling: P. A. Meehan, J. Sound Vib. "
        "465 (2020) 115025. SI units throughout; angles in radians. Errors are RFC 9457 "
        "application/problem+json.",
        openapi_tags=TAGS,
    )
    problems.install(app)
    app.add_middleware(auth.ApiKeys)
    # Added last, so run first: every answer, a 401 included, is counted and has its id.
    app.add_middleware(metrics.RequestMetrics)
    app.add_middleware(logs.RequestIds)
    app.include_router(predict.router)
    app.include_router(stability.router)
    app.include_router(risk.router)
    app.include_router(sweep.router)
    app.include_router(mitigate.router)
    app.include_router(simulate.router)
    app.include_router(campaigns.router)
    app.include_router(presets.router)
    app.include_router(explorer.router)

    @app.get("/health", tags=["meta"], operation_id="health")
    async def health() -> dict[str, str]:
        """Liveness: the API answers."""
        return {"status": "ok"}

    @app.get(
        "/ready",
        tags=["meta"],
        operation_id="ready",
        response_model=Readiness,
        responses=problem_responses(503),
    )
    async def ready() -> Readiness:
        """Readiness: a live simulation worker (on any host) has loaded its kernel (on the
        first start after an install, compiling it takes minutes), so a job starts at once."""
        workers = live(await run_in_threadpool(lambda: job_store().workers()), time.time())
        loaded = [w.ready_at for w in workers if w.ready_at is not None]
        if not loaded:
            raise ProblemError(
                503,
                "No simulation worker has its kernel loaded yet"
                + (" (they are loading it)." if workers else " (none is running)."),
                headers={"Retry-After": "1"},
            )
        return Readiness(
            status="ready",
            workers_ready_at=iso(min(loaded)) or "",
            live_workers=sum(w.concurrency for w in workers),
        )

    @app.get(
        "/metrics",
        tags=["meta"],
        operation_id="metrics",
        response_class=Response,
        responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}}},
    )
    async def metrics_text() -> Response:
        """Prometheus text format: requests by route and status with latency histograms
        (this replica's), jobs by state, queue depth, live workers and job run times (the
        store's, the same on every replica)."""
        body, media = await run_in_threadpool(metrics.exposition)
        return Response(body, media_type=media)

    openapi_spec.install(app)
    allocator.tune_garbage_collector()  # last: the app's own objects are start-up's too
    return app


app = create_app()
