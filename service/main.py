"""The ASGI app: ``service.main:app``."""

from __future__ import annotations

from fastapi import FastAPI
from fastapi_offline import FastAPIOffline

from service import allocator, auth, openapi_spec, problems
from service.jobs import readiness
from service.jobs.store import iso
from service.openapi_spec import problem_responses
from service.problems import ProblemError
from service.routers import mitigate, predict, presets, risk, simulate, stability
from service.schemas import Readiness

TAGS = [
    {"name": "predict", "description": "Analytical squeal prediction (Meehan 2020)."},
    {"name": "stability", "description": "Mode coupling regime and modal damping."},
    {"name": "risk", "description": "Squeal risk under uncertain inputs."},
    {"name": "simulate", "description": "Nonlinear time-domain simulation jobs."},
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
    app.include_router(predict.router)
    app.include_router(stability.router)
    app.include_router(risk.router)
    app.include_router(mitigate.router)
    app.include_router(simulate.router)
    app.include_router(presets.router)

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
        """Readiness: the simulation workers have loaded their kernel (on the first start after
        an install, compiling it takes about 20 s), so a job starts at once."""
        since = readiness.ready_since()
        if since is None:
            raise ProblemError(
                503,
                "The simulation workers are still loading their kernel.",
                headers={"Retry-After": "1"},
            )
        return Readiness(status="ready", workers_ready_at=iso(since) or "")

    openapi_spec.install(app)
    allocator.tune_garbage_collector()  # last: the app's own objects are start-up's too
    return app


app = create_app()
