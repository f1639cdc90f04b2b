"""The HTTP side of a prediction stream: the request's chunks in, the answer out, both at
once, in memory that does not depend on the stream's length or on the client.

HTTP/1.1 clients (httpx, requests, curl's plain uploads) send the whole request body before
they read any of the response; a server that answered block by block straight into the
connection would then stall on a full socket buffer while the client stalls on its upload.
So the answer of each block goes to a :class:`Spool` of temporary files, which a second task
sends on as fast as the client reads: a client that reads while it sends keeps it empty, one
that reads only afterwards costs disk (its unread answer, up to ``SQUEAL_MAX_STREAM_UNREAD``,
and one file of 32 MB more), not memory. Beyond that bound the stream stops reading until the
client reads; a client that does not within ``SQUEAL_BODY_TIMEOUT`` has the rest of its
upload read and dropped, and its answer ended by a row saying so.
"""

from __future__ import annotations

import asyncio
import logging
import tempfile
from collections import deque
from collections.abc import AsyncIterator
from typing import Any

from fastapi import Request
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool
from starlette.requests import ClientDisconnect
from starlette.types import Receive, Scope, Send

from service.prediction_stream import PredictionStream
from service.problems import ProblemError
from service.settings import get_settings

_log = logging.getLogger("squeal.stream")

#: Most bytes sent at a time [B].
SEND_BYTES = 1 << 20


class SpoolFullError(Exception):
    """The client left more of the answer unread than the spool may hold."""


#: Bytes of one spool file: a file fully read is deleted, so the disk holds the unread
#: answer and at most one file more [B].
SEGMENT_BYTES = 32 << 20


class Spool:
    """Bytes between the task that makes them and the one that sends them, in temporary
    files of :data:`SEGMENT_BYTES` (each deleted once read), holding at most ``limit``
    unread bytes: beyond, the writer waits for the reader, for at most ``patience`` s.

    The files are read and written in the thread pool (a block's answer is megabytes), one
    operation at a time.
    """

    def __init__(self, limit: int, patience: float) -> None:
        self._files: deque[Any] = deque()  # the first is read, the last written
        self._read = 0  # offset in the first file
        self._written = 0  # offset in the last file
        self.unread = 0
        self._more = asyncio.Event()
        self._room = asyncio.Event()
        self._lock = asyncio.Lock()
        self.limit = limit
        self.patience = patience
        self.closed = False

    async def write(self, data: bytes, force: bool = False) -> None:
        """Append ``data`` once the unread bytes are below the limit (``force``: at once,
        for the row that ends a stream); SpoolFullError where the reader does not make room
        in time."""
        while not force and self.unread > self.limit:
            self._room.clear()
            try:
                async with asyncio.timeout(self.patience):
                    await self._room.wait()
            except TimeoutError:
                raise SpoolFullError from None
        async with self._lock:
            await run_in_threadpool(self._append, data)
        self._more.set()

    def _append(self, data: bytes) -> None:
        if not self._files or self._written >= SEGMENT_BYTES:
            self._files.append(tempfile.TemporaryFile())  # noqa: SIM115 (closed when read)
            self._written = 0
            if len(self._files) == 1:
                self._read = 0
        last = self._files[-1]
        last.seek(self._written)
        last.write(data)
        last.flush()
        self._written += len(data)
        self.unread += len(data)

    def _take(self) -> bytes:
        first = self._files[0]
        end = self._written if len(self._files) == 1 else first.seek(0, 2)
        first.seek(self._read)
        data: bytes = first.read(min(SEND_BYTES, end - self._read))
        self._read += len(data)
        self.unread -= len(data)
        if self._read == end:  # read to its end: delete it (the last one too: start afresh)
            self._files.popleft().close()
            self._read = 0
            if not self._files:
                self._written = 0
        return data

    def close(self) -> None:
        """No more bytes will come."""
        self.closed = True
        self._more.set()

    async def discard(self) -> None:
        """Delete the files (the answer is over, read or not)."""
        async with self._lock:
            while self._files:
                self._files.popleft().close()
            self.unread = 0

    async def chunks(self) -> AsyncIterator[bytes]:
        """The bytes, as they are written, until the spool is closed and read to its end."""
        while True:
            if self.unread:
                async with self._lock:
                    data = await run_in_threadpool(self._take)
                self._room.set()
                yield data
            elif self.closed:
                return
            else:
                self._more.clear()
                await self._more.wait()


class _DuplexStreamingResponse(StreamingResponse):
    """A streaming response sent while the request's body still arrives.

    Starlette's StreamingResponse listens for a disconnect by reading the request's
    messages, which here are the stream's rows; this one leaves them to the task that reads
    the stream (a disconnect ends it, and then the answer).
    """

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await self.stream_response(send)


async def _next(chunks: AsyncIterator[bytes], seconds: float) -> bytes | None:
    """The request's next chunk (None at its end); 408 where none arrives in ``seconds``."""
    try:
        async with asyncio.timeout(seconds):
            return await anext(chunks)
    except StopAsyncIteration:
        return None
    except TimeoutError:
        raise ProblemError(
            408, f"No data arrived for {seconds:g} s (SQUEAL_BODY_TIMEOUT)."
        ) from None


async def _answers(
    chunks: AsyncIterator[bytes], stream: PredictionStream, seconds: float
) -> AsyncIterator[bytes]:
    """The answer of each block of the request's stream as soon as the block is whole."""
    while (chunk := await _next(chunks, seconds)) is not None:
        for block in stream.splitter.feed(chunk):
            yield await run_in_threadpool(stream.answer, block)
    for block in stream.splitter.close():
        yield await run_in_threadpool(stream.answer, block)


async def _produce(
    answers: AsyncIterator[bytes],
    chunks: AsyncIterator[bytes],
    stream: PredictionStream,
    spool: Spool,
    seconds: float,
) -> None:
    """Every answer into the spool; a stream that breaks once the answer has begun (the
    status is sent) ends with a row holding its problem."""
    problem = None
    try:
        async for part in answers:
            await spool.write(part)
    except ProblemError as exc:
        problem = exc
    except SpoolFullError:
        problem = ProblemError(
            413,
            f"More than {spool.limit:,} bytes of the answer were left unread for "
            f"{spool.patience:g} s (SQUEAL_MAX_STREAM_UNREAD): read the answer while sending "
            "the stream, or send it in parts.",
        )
        # A client that sends all before it reads must finish its upload to read this:
        # the rest of the stream is read and dropped.
        try:
            while await _next(chunks, seconds) is not None:
                pass
        except (ProblemError, ClientDisconnect):
            pass
    except ClientDisconnect:
        pass  # nobody reads the answer any more
    except Exception:
        # A fault after the status was sent: the log has it, and the answer ends with a row
        # that says so rather than merely stopping.
        _log.exception("prediction stream failed after its first block")
        problem = ProblemError(500, "The stream's answer could not be completed.")
    try:
        if problem is not None:
            await spool.write(stream.problem_row(problem), force=True)
    finally:
        spool.close()


async def _sent(spool: Spool, producer: asyncio.Task[None]) -> AsyncIterator[bytes]:
    try:
        async for chunk in spool.chunks():
            yield chunk
    finally:
        if not producer.done():  # the client went away: stop reading and answering
            producer.cancel()
        await asyncio.gather(producer, return_exceptions=True)
        await spool.discard()  # after the producer: no write of it is under way


async def stream_response(request: Request, stream: PredictionStream, media_type: str) -> Any:
    """The response of a prediction stream. Its first block is answered before the response
    begins, so that a refused header or first block is the request's problem."""
    settings = get_settings()
    seconds = settings.body_timeout
    chunks = request.stream().__aiter__()
    answers = _answers(chunks, stream, seconds)
    try:
        first = await anext(answers)
    except StopAsyncIteration:
        raise ProblemError(
            422,
            "cases: the stream holds no case.",
            [{"field": "cases", "message": "empty", "type": "too_short"}],
        ) from None
    spool = Spool(settings.max_stream_unread, seconds)
    await spool.write(first)
    producer = asyncio.create_task(_produce(answers, chunks, stream, spool, seconds))
    return _DuplexStreamingResponse(_sent(spool, producer), media_type=media_type)
