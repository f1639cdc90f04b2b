"""The baseline of ``bench/predict.py``: an endpoint that does nothing, on the service's
server stack (FastAPI, uvicorn with the service's HTTP protocol), so that ``/predict``'s
latency reads as a ratio to the stack's own."""

from __future__ import annotations

from fastapi import FastAPI, Request, Response

app = FastAPI()


@app.post("/trivial")
async def trivial(request: Request) -> Response:
    await request.body()  # read the body, as /predict does
    return Response(b"{}", media_type="application/json")
