"""Optional API keys (``SQUEAL_API_KEYS``): who may call, and whose jobs a caller sees.

Without keys the service is open, as a tool on one engineer's machine. With keys, every
endpoint but the liveness and readiness probes and the explorer's static page needs one, as
``Authorization: Bearer <key>`` or ``X-API-Key: <key>``; the caller's identity is a digest of
its key, so that a job records its owner without storing the key.
"""

from __future__ import annotations

import hashlib
import hmac
from typing import Any

from starlette.types import ASGIApp, Receive, Scope, Send

from service.problems import ProblemError
from service.settings import get_settings

#: Paths open to anyone: the probes a load balancer or orchestrator calls, and the explorer's
#: page and assets (static files holding no data: the page asks for a key where one is needed).
OPEN_PATHS = frozenset(
    {"/health", "/ready", "/", "/explorer/explorer.js", "/explorer/explorer.css"}
)


def _digest(key: bytes) -> bytes:
    return hashlib.sha256(key).digest()


def owner_of(key: bytes) -> str:
    """The identity recorded for a key's jobs."""
    return _digest(key).hex()[:32]


def _presented(scope: Scope) -> bytes | None:
    """The key as sent, raw bytes (any byte a client may put in a header)."""
    headers: dict[bytes, bytes] = dict(scope.get("headers") or [])
    bearer = headers.get(b"authorization", b"")
    if bearer[:7].lower() == b"bearer ":
        return bearer[7:].strip()
    key = headers.get(b"x-api-key")
    return key.strip() if key else None


def _known(key: bytes, keys: tuple[str, ...]) -> bool:
    # Digests of equal length, every key compared: no early exit, no length to time.
    presented = _digest(key)
    return any([hmac.compare_digest(presented, _digest(k.encode())) for k in keys])


class ApiKeys:
    """ASGI middleware: 401 without a known key; the caller's identity in ``state.owner``."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        keys = get_settings().api_key_list
        state: dict[str, Any] = scope.setdefault("state", {})
        state["owner"] = None
        if keys and scope["path"] not in OPEN_PATHS:
            key = _presented(scope)
            if key is None or not _known(key, keys):
                problem = ProblemError(
                    401,
                    "An API key is required: send it as 'Authorization: Bearer <key>' or "
                    "'X-API-Key: <key>'.",
                    headers={"WWW-Authenticate": 'Bearer realm="squeal"'},
                )
                await problem.response(scope["path"])(scope, receive, send)
                return
            state["owner"] = owner_of(key)
        await self.app(scope, receive, send)
