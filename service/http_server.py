"""The HTTP protocol `squeal serve` speaks: uvicorn's h11 with a deadline for each request's
line and headers.

uvicorn times out an idle keep-alive connection only after a response, and cancels that
timer at the first byte that arrives: a connection that sends nothing, or a request whose
headers trickle in a byte at a time, is otherwise held for ever. Here every request's head
(from its first byte, or from the connection's opening) must be complete within
``SQUEAL_HEADER_TIMEOUT``, or the connection is closed. Bodies have their own deadline
(:func:`service.http_io.read_body`, 408).
"""

from __future__ import annotations

import asyncio
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol


class _HeadDeadlineH11(H11Protocol):
    """H11Protocol closing a connection whose request head is late."""

    head_timeout: float = 10.0
    _head_deadline: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def data_received(self, data: bytes) -> None:
        if self._awaiting_head() and self._head_deadline is None:
            self._arm()  # the first bytes of the next request on a kept-alive connection
        super().data_received(data)
        if not self._awaiting_head():
            self._disarm()  # the head is in: the application has the request

    def on_response_complete(self) -> None:
        super().on_response_complete()
        # A pipelined request whose head is partly in already has its deadline from now.
        if self._awaiting_head() and self.conn.trailing_data[0] and not self.transport.is_closing():
            self._arm()

    def _awaiting_head(self) -> bool:
        """Between requests, the next head not yet complete (not a body still arriving)."""
        return self.conn.their_state is h11.IDLE and (
            self.cycle is None or self.cycle.response_complete
        )

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def _arm(self) -> None:
        self._disarm()
        self._head_deadline = self.loop.call_later(self.head_timeout, self._late)

    def _disarm(self) -> None:
        if self._head_deadline is not None:
            self._head_deadline.cancel()
            self._head_deadline = None

    def _late(self) -> None:
        self._head_deadline = None
        if not self.transport.is_closing():
            self.transport.close()


def http_protocol(head_timeout: float) -> Any:
    """The protocol class for ``uvicorn.Config(http=...)`` with this head deadline [s]."""
    return type("HeadDeadlineH11", (_HeadDeadlineH11,), {"head_timeout": head_timeout})
