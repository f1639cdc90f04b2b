"""The ASGI app: ``service.main:app``."""

from __future__ import annotations

from fastapi import FastAPI

from service import allocator, openapi_spec, problems
from service.routers import predict, presets, simulate, stability

TAGS = [
    {"name": "predict", "description": "Analytical squeal prediction (Meehan 2020)."},
    {"name": "stability", "description": "Mode coupling regime and modal damping."},
    {"name": "simulate", "description": "Nonlinear time-domain simulation jobs."},
    {"name": "presets", "description": "Published parameter sets."},
    {"name": "meta", "description": "Service health."},
]


def create_app() -> FastAPI:
    allocator.tune_memory_allocator()
    app = FastAPI(
        title="Wheel squeal prediction",
        version="0.1.0",
        description="Railway wheel squeal under mode coupling: P. A. Meehan, J. Sound Vib. "
        "465 (2020) 115025. SI units throughout; angles in radians. Errors are RFC 9457 "
        "application/problem+json.",
        openapi_tags=TAGS,
    )
    problems.install(app)
    app.include_router(predict.router)
    app.include_router(stability.router)
    app.include_router(simulate.router)
    app.include_router(presets.router)

    @app.get("/health", tags=["meta"], operation_id="health")
    async def health() -> dict[str, str]:
        """Liveness."""
        return {"status": "ok"}

    openapi_spec.install(app)
    return app


app = create_app()
