"""Log lines and request ids: every request gets an id (its ``X-Request-ID``, or a new one),
echoed in the response, carried by every log line it causes and stored with the jobs it
submits, whose workers log under the same id.

``SQUEAL_LOG_FORMAT=json`` (the default) writes each line as one JSON object: ``time``,
``level``, ``logger``, ``message``, ``request_id`` where there is one, and any ``extra``
fields; ``text`` writes plain lines.
"""

from __future__ import annotations

import logging
import logging.config
import re
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from datetime import UTC, datetime
from typing import Any

import orjson
from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: The request id of the request (or job) this code runs for.
current_request_id: ContextVar[str | None] = ContextVar("request_id", default=None)

#: A client's id is kept if it is printable and short; else the service makes one.
_ACCEPTABLE = re.compile(rb"[\x21-\x7e]{1,128}")

#: The attributes every LogRecord has: the rest are a caller's ``extra``.
_STANDARD = frozenset(logging.makeLogRecord({}).__dict__) | {
    "message",
    "asctime",
    "request_id",
    "color_message",  # uvicorn's coloured copy of the message
}


_make_record = logging.getLogRecordFactory()


def _record_with_request_id(*args: Any, **kwargs: Any) -> logging.LogRecord:
    # Taken when the line is logged, not when it is written: a handler that formats later
    # (a queue, a test's capture) still has it.
    record = _make_record(*args, **kwargs)
    record.request_id = current_request_id.get()
    return record


logging.setLogRecordFactory(_record_with_request_id)


@contextmanager
def request_context(request_id: str | None) -> Iterator[None]:
    """Code run for ``request_id`` (a job run for the request that submitted it)."""
    token = current_request_id.set(request_id)
    try:
        yield
    finally:
        current_request_id.reset(token)


class JsonFormatter(logging.Formatter):
    """One JSON object a line."""

    def format(self, record: logging.LogRecord) -> str:
        line: dict[str, Any] = {
            "time": datetime.fromtimestamp(record.created, UTC).isoformat(timespec="milliseconds"),
            "level": record.levelname.lower(),
            "logger": record.name,
            "message": record.getMessage(),
        }
        request_id = getattr(record, "request_id", None)
        if request_id is not None:
            line["request_id"] = request_id
        for key, value in record.__dict__.items():
            if key not in _STANDARD and not key.startswith("_"):
                line[key] = value
        if record.exc_info:
            line["exception"] = self.formatException(record.exc_info)
        return orjson.dumps(line, default=str).decode()


class _RequestIdText(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        request_id = getattr(record, "request_id", None)
        return f"{text} [{request_id}]" if request_id else text


def configure(fmt: str, level: str = "info") -> dict[str, Any]:
    """Log lines of the service's loggers and uvicorn's in ``fmt`` ("json" or "text") at
    ``level``; the dictConfig applied (uvicorn's ``log_config`` takes it)."""
    formatter: dict[str, Any] = (
        {"()": JsonFormatter}
        if fmt == "json"
        else {"()": _RequestIdText, "fmt": "%(asctime)s %(levelname)s %(name)s %(message)s"}
    )
    level_name = level.upper()
    config: dict[str, Any] = {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {"squeal": formatter},
        "handlers": {
            "stderr": {
                "class": "logging.StreamHandler",
                "formatter": "squeal",
                "stream": "ext://sys.stderr",
            }
        },
        "loggers": {
            name: {"handlers": ["stderr"], "level": level_name, "propagate": False}
            for name in ("squeal", "uvicorn", "uvicorn.error", "uvicorn.access")
        }
        # Huey's two lines a task repeat the service's own ("job … started/succeeded").
        | {"huey": {"handlers": ["stderr"], "level": "WARNING", "propagate": False}},
    }
    logging.config.dictConfig(config)
    return config


def _request_id(scope: Scope) -> str:
    for name, value in scope.get("headers") or ():
        if name == b"x-request-id" and _ACCEPTABLE.fullmatch(value):
            return str(value.decode())
    return uuid.uuid4().hex


class RequestIds:
    """ASGI middleware: the request's id in ``state.request_id``, in the log context and in
    the response's ``X-Request-ID``."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        request_id = _request_id(scope)
        scope.setdefault("state", {})["request_id"] = request_id
        header = (b"x-request-id", request_id.encode())

        async def send_with_id(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", ()), header]
            await send(message)

        started = [False]

        async def send_tracked(message: Message) -> None:
            if message["type"] == "http.response.start":
                started[0] = True
            await send_with_id(message)

        token = current_request_id.set(request_id)
        try:
            await self.app(scope, receive, send_tracked)
        except Exception as exc:
            # Answered here rather than by Starlette's outermost error middleware, so that
            # a failure's answer and its log line carry the request's id too.
            logging.getLogger("squeal.requests").exception("request failed")
            if started[0]:
                raise
            from service.problems import unexpected

            await unexpected(exc).response(scope["path"])(scope, receive, send_with_id)
        finally:
            current_request_id.reset(token)
