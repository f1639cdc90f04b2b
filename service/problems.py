"""RFC 9457 problem details for every error the service answers."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from http import HTTPStatus
from typing import Any

import orjson
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import Response
from pydantic import ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

PROBLEM_JSON = "application/problem+json"
#: The service's own titles; any other status has its HTTP reason phrase.
_TITLES = {
    400: "Malformed request",
    409: "Conflict with the job's state",
    413: "Content too large",
    422: "Invalid input",
    500: "Internal error",
}


def status_title(status: int) -> str:
    """The problem title of a status."""
    try:
        return _TITLES.get(status) or HTTPStatus(status).phrase
    except ValueError:
        return "Error"


class ProblemError(Exception):
    """An error answered as application/problem+json."""

    def __init__(
        self,
        status: int,
        detail: str,
        errors: Sequence[dict[str, str]] | None = None,
        title: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(detail)
        self.status = status
        self.detail = detail
        self.errors = list(errors) if errors else None
        self.title = title or status_title(status)
        self.headers = headers

    def body(self, instance: str | None = None) -> dict[str, Any]:
        """The problem document (RFC 9457 members, and ``errors`` where fields are named)."""
        document: dict[str, Any] = {
            "type": "about:blank",
            "title": self.title,
            "status": self.status,
            "detail": self.detail,
        }
        if instance is not None:
            document["instance"] = instance
        if self.errors:
            document["errors"] = self.errors
        return document

    def response(self, instance: str | None = None) -> Response:
        """The problem as an application/problem+json response."""
        return Response(
            orjson.dumps(self.body(instance)),
            status_code=self.status,
            media_type=PROBLEM_JSON,
            headers=self.headers,
        )


def field_path(loc: Iterable[Any], prefix: Sequence[Any] = ()) -> str:
    """Dotted path of a validation location, without FastAPI's 'body' head."""
    parts = [str(p) for p in (*prefix, *loc)]
    if parts and parts[0] == "body":
        parts = parts[1:]
    return ".".join(parts) or "(body)"


_RANGE_ERRORS = frozenset(
    {"greater_than", "greater_than_equal", "less_than", "less_than_equal", "finite_number"}
)


def _message(field: str, error: Any) -> str:
    """pydantic's message, or for a number out of range one that states the unit and the
    allowed interval (and, for an angle, the degrees a radian value was likely meant as)."""
    from service.schemas import QUANTITIES

    key = field.split(".", 2)[2] if field.startswith("cases.") and field.count(".") >= 2 else field
    # An item of a list (wheel.modes.3.damping) has the quantity of every item (wheel.modes.*).
    key = ".".join("*" if part.isdigit() else part for part in key.split("."))
    quantity = QUANTITIES.get(key)
    value = error.get("input")
    if quantity is None or error.get("type") not in _RANGE_ERRORS:
        return str(error.get("msg", ""))
    unit, allowed = quantity
    shown = "" if unit == "-" else f" {unit}"
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):  # not a number, or an int beyond floats
        return f"{error.get('msg', '')}; allowed {allowed}{shown}"
    if isinstance(value, bool):
        return f"{error.get('msg', '')}; allowed {allowed}{shown}"
    if not math.isfinite(number):  # NaN, ±Infinity, or a number beyond floats
        return f"not a finite number; allowed {allowed}{shown}"
    if unit == "rad":
        degrees = math.degrees(number)
        return f"angles are in radians: {number:g} rad is {degrees:.1f}°, outside {allowed} rad"
    return f"{number:g}{shown} is outside the allowed {allowed}{shown}"


#: Errors listed in one problem; validation stops once it has found this many.
MAX_REPORTED_ERRORS = 50


def from_validation_errors(errors: Sequence[Any], prefix: Sequence[Any] = ()) -> ProblemError:
    """Map pydantic errors to a problem: 400 for malformed JSON, 422 otherwise, each offending
    field named by its dotted path, a number out of range with its unit and allowed range."""
    items = []
    for e in errors:
        field = field_path(e.get("loc", ()), prefix)
        items.append({"field": field, "message": _message(field, e), "type": e.get("type", "")})
    kinds = {i["type"] for i in items}
    if "json_invalid" in kinds or "json_type" in kinds:
        msg = next(i["message"] for i in items if i["type"] in ("json_invalid", "json_type"))
        return ProblemError(400, f"The body is not valid JSON: {msg}")
    first = items[0] if items else {"field": "(body)", "message": "invalid"}
    return ProblemError(422, f"{first['field']}: {first['message']}", items[:MAX_REPORTED_ERRORS])


_METHODS = ("DELETE", "GET", "HEAD", "OPTIONS", "PATCH", "POST", "PUT")


def _allowed(app: FastAPI, request: Request) -> str:
    """The methods some route of the request's path answers: each asked of the router as
    Starlette matches a request (routes of one path are separate routes, so no single one
    knows them all)."""
    allowed = []
    for method in _METHODS:
        scope = {**request.scope, "method": method}
        if any(route.matches(scope)[0] is Match.FULL for route in app.router.routes):
            allowed.append(method)
    return ", ".join(allowed)


def install(app: FastAPI) -> None:
    """Register the handlers that turn every error into a problem document."""

    @app.exception_handler(ProblemError)
    async def _problem(request: Request, exc: ProblemError) -> Response:
        return exc.response(request.url.path)

    @app.exception_handler(RequestValidationError)
    async def _request_validation(request: Request, exc: RequestValidationError) -> Response:
        return from_validation_errors(exc.errors()).response(request.url.path)

    @app.exception_handler(ValidationError)
    async def _validation(request: Request, exc: ValidationError) -> Response:
        return from_validation_errors(exc.errors()).response(request.url.path)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> Response:
        detail = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
        # Starlette's headers carry what the status needs, such as Allow on a 405 (of the
        # first route of the path only: each method here is a route of its own).
        headers = dict(exc.headers) if exc.headers else None
        if exc.status_code == 405:
            headers = {**(headers or {}), "Allow": _allowed(app, request)}
        return ProblemError(exc.status_code, detail, headers=headers).response(request.url.path)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> Response:
        return unexpected(exc).response(request.url.path)


def unexpected(exc: Exception) -> ProblemError:
    """The problem of an exception nothing else answered: 503 with Retry-After where the job
    store or queue could not be reached (the request may be sent again), else 500."""
    if _unreachable(exc):
        return ProblemError(
            503,
            "The job store or queue cannot be reached just now; send the request again.",
            headers={"Retry-After": "5"},
        )
    return ProblemError(500, "The service failed on this request.")


def _unreachable(exc: BaseException) -> bool:
    import sqlite3

    import psycopg
    import psycopg_pool
    import redis

    return isinstance(
        exc,
        (
            sqlite3.OperationalError,
            psycopg.OperationalError,
            psycopg_pool.PoolTimeout,
            redis.exceptions.ConnectionError,
            redis.exceptions.TimeoutError,
            ConnectionError,
            TimeoutError,
        ),
    )
