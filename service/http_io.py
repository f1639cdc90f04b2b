"""Reading request bodies within the size limit, and choosing the formats of both ways."""

from __future__ import annotations

import asyncio

from fastapi import Request

from service.problems import ProblemError
from service.settings import get_settings

JSON = "application/json"
CSV = "text/csv"


async def read_body(request: Request, limit: int) -> bytes:
    """The whole body, refusing (413) anything larger than ``limit`` bytes before reading it
    when Content-Length tells, and while streaming when it does not; 408 for a body that
    takes longer than the settings' ``body_timeout`` to arrive (a stalled or slow sender)."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise ProblemError(413, f"The body of {declared} bytes exceeds the limit of {limit}.")
    chunks: list[bytes] = []
    size = 0
    seconds = get_settings().body_timeout
    try:
        async with asyncio.timeout(seconds):
            async for chunk in request.stream():
                size += len(chunk)
                if size > limit:
                    raise ProblemError(413, f"The body exceeds the limit of {limit} bytes.")
                chunks.append(chunk)
    except TimeoutError:
        raise ProblemError(
            408, f"The body did not arrive within {seconds:g} s (SQUEAL_BODY_TIMEOUT)."
        ) from None
    body = b"".join(chunks)
    if not body:
        raise ProblemError(400, "The request has no body.")
    return body


def media_type(request: Request, csv: bool = False) -> str:
    """JSON, or CSV where the endpoint takes it (``csv``), from Content-Type (absent: JSON);
    415 for anything else."""
    raw = request.headers.get("content-type", JSON).split(";")[0].strip().lower()
    if raw in (JSON, "application/problem+json", "") or raw.endswith("+json"):
        return JSON
    if csv and raw in (CSV, "application/csv"):
        return CSV
    # The batch of the same answers where there is one, else /predict/batch.
    path = request.url.path.rstrip("/")
    batch = f"{path}/batch" if path in ("/predict", "/mitigate") else "/predict/batch"
    accepted = f"{JSON} or {CSV}" if csv else f"{JSON} (one case; CSV goes to {batch})"
    raise ProblemError(415, f"Content-Type {raw!r} is not accepted; send {accepted}.")


def wants(request: Request, default: str) -> str:
    """The response format: what Accept names, else ``default``."""
    accept = request.headers.get("accept", "").lower()
    if CSV in accept and JSON not in accept:
        return CSV
    if JSON in accept and CSV not in accept:
        return JSON
    return default
