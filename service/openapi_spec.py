"""OpenAPI pieces: the bodies of endpoints that read them themselves (for speed and CSV), and
every error answer declared as the application/problem+json Problem the service sends."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from domain.parameters import PRESET_DESCRIPTIONS, PRESETS
from service.auth import OPEN_PATHS
from service.problems import PROBLEM_JSON, status_title
from service.schemas import (
    BatchRequest,
    CampaignRequest,
    Case,
    Problem,
    RiskBatchRequest,
    RiskRequest,
    SimulationRequest,
    SweepRequest,
)


def _examples(model: type[BaseModel]) -> dict[str, Any]:
    """Request examples: each built-in preset by name, and the first one written out."""
    one: dict[str, dict[str, Any]] = {
        n: {"summary": PRESET_DESCRIPTIONS[n], "value": {"preset": n}} for n in PRESETS
    }
    name = next(iter(PRESETS))
    one[f"{name}-written-out"] = {
        "summary": "The same case without a preset",
        "value": PRESETS[name],
    }
    if model is BatchRequest:
        return {
            "presets": {
                "summary": "One case of each preset",
                "value": {"cases": [{"preset": n} for n in PRESETS]},
            }
        }
    if model is CampaignRequest:
        return {
            "contact-angles": {
                "summary": "Table 1 at five contact angles, one second each",
                "value": {
                    "cases": [
                        {"id": f"angle-{a:.2f}", "preset": name, "contact": {"angle": a}}
                        for a in (0.0, 0.05, 0.1, 0.15, 0.2)
                    ],
                    "simulation": {"duration": 1.0, "max_points": 200},
                },
            }
        }
    if model is SweepRequest:
        return {
            "contact-angle": {
                "summary": "Table 1 over the contact angle",
                "value": {
                    "case": {"preset": name},
                    "axes": [{"field": "contact.angle", "start": 0.0, "stop": 0.3, "num": 31}],
                },
            },
            "map": {
                "summary": "Table 1 over the contact angle and the angle of attack",
                "value": {
                    "case": {"preset": name},
                    "axes": [
                        {"field": "contact.angle", "start": 0.0, "stop": 0.3, "num": 61},
                        {"field": "operation.angle_of_attack", "values": [0.005, 0.01, 0.02]},
                    ],
                    "outputs": ["squeal", "spl", "regime"],
                },
            },
        }
    if model is SimulationRequest:
        return {
            n: {**e, "value": {**e["value"], "simulation": {"duration": 1.0}}}
            for n, e in one.items()
        }
    uncertain = {
        "creep.static_friction": {"kind": "uniform", "low": 0.3, "high": 0.6},
        "operation.angle_of_attack": {"kind": "normal", "mean": 0.012, "sd": 0.004},
    }
    if model is RiskBatchRequest:
        return {
            "presets": {
                "summary": "One case of each preset under the same uncertainty",
                "value": {
                    "cases": [{"id": n, "preset": n} for n in PRESETS],
                    "uncertainty": uncertain,
                    "samples": 4096,
                },
            }
        }
    if model is RiskRequest:
        return {
            n: {**e, "value": {**e["value"], "uncertainty": uncertain, "samples": 4096}}
            for n, e in one.items()
        }
    return one


def request_body(model: type[BaseModel], csv: bool = False) -> dict[str, Any]:
    content: dict[str, Any] = {
        "application/json": {
            "schema": {"$ref": f"#/components/schemas/{model.__name__}"},
            "examples": _examples(model),
        }
    }
    if csv:
        content["text/csv"] = {
            "schema": {"type": "string"},
            "example": "preset,contact.angle\nmeehan2020,0\nmeehan2020,0.16\n",
        }
    return {"requestBody": {"required": True, "content": content}}


_PROBLEM = {PROBLEM_JSON: {"schema": {"$ref": "#/components/schemas/Problem"}}}


def problem_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """Error answers of an operation, each an application/problem+json Problem."""
    return {code: {"description": status_title(code), "content": _PROBLEM} for code in codes}


def _problems_everywhere(spec: dict[str, Any]) -> None:
    """Every 4xx/5xx answer as the Problem the service sends (FastAPI declares the 422 of
    operations with parameters as its own HTTPValidationError, which is never sent)."""
    for path, operations in spec.get("paths", {}).items():
        for operation in operations.values():
            responses = operation.setdefault("responses", {})
            if path not in OPEN_PATHS:
                # API keys are optional: with SQUEAL_API_KEYS set, these need one.
                responses.setdefault("401", {})
                operation["security"] = [{}, {"bearer": []}, {"apiKey": []}]
            if "requestBody" in operation:
                responses.setdefault("408", {})
            for code, response in responses.items():
                if str(code)[0] in "45":
                    response["content"] = _PROBLEM
                    response["description"] = status_title(int(code))
    components = spec.setdefault("components", {})
    components["securitySchemes"] = {
        "bearer": {"type": "http", "scheme": "bearer", "description": "A SQUEAL_API_KEYS key."},
        "apiKey": {"type": "apiKey", "in": "header", "name": "X-API-Key"},
    }
    schemas = components.get("schemas", {})
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)


#: The OpenAPI extras of an operation that reads one case body (/predict, /stability).
CASE_OPERATION: dict[str, Any] = {
    "openapi_extra": request_body(Case),
    "responses": problem_responses(400, 404, 413, 415, 422),
}


def install(app: FastAPI) -> None:
    """Add the self-read request bodies' schemas to the generated components."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        spec = get_openapi(
            title=app.title,
            version=app.version,
            description=app.description,
            routes=app.routes,
            tags=app.openapi_tags,
            separate_input_output_schemas=False,
        )
        _problems_everywhere(spec)
        _, defs = models_json_schema(
            [
                (Case, "validation"),
                (BatchRequest, "validation"),
                (SimulationRequest, "validation"),
                (RiskRequest, "validation"),
                (RiskBatchRequest, "validation"),
                (CampaignRequest, "validation"),
                (SweepRequest, "validation"),
                (Problem, "validation"),
            ],
            ref_template="#/components/schemas/{model}",
        )
        schemas = spec.setdefault("components", {}).setdefault("schemas", {})
        for name, schema in defs.get("$defs", {}).items():
            schemas.setdefault(name, schema)
        spec["components"]["schemas"] = dict(sorted(schemas.items()))
        app.openapi_schema = spec
        return spec

    app.openapi = openapi  # type: ignore[method-assign]
