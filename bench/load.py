"""Load benchmark: /predict and /predict/batch under concurrency 1, 16 and 64.

Run: ``.venv/bin/python bench/load.py``. Starts a real `squeal serve` on a free loopback
port and drives it from this second process over keep-alive connections (asyncio, a minimal
HTTP/1.1 client), each level for a fixed time (bounded: about 40 s in all), then stops the
server. Prints a Markdown table for the
README: requests/s, cases/s and latency p50 / p99. Client and server share the machine's two
cores, so the figures are those of the pair.
"""

from __future__ import annotations

import asyncio
import json
import re
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.predict import machine, serving  # noqa: E402
from domain.parameters import MEEHAN2020  # noqa: E402

LEVELS = (1, 16, 64)
SECONDS = 5.0  # per level and endpoint
BATCH = 1_000  # cases in one /predict/batch body


async def _client(port: int, request: bytes, end: float, latencies: list[float]) -> None:
    """One keep-alive connection sending ``request`` until ``end``: a minimal HTTP/1.1
    client (one write a request, Content-Length framing), so that the client's own cost
    stays small beside the server's."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    try:
        while time.perf_counter() < end:
            started = time.perf_counter()
            writer.write(request)
            head = await reader.readuntil(b"\r\n\r\n")
            status = int(head.split(b" ", 2)[1])
            length = int(re.search(rb"(?i)content-length: *(\d+)", head).group(1))  # type: ignore[union-attr]
            body = await reader.readexactly(length)
            latencies.append(time.perf_counter() - started)
            if status != 200:
                raise RuntimeError(f"{status}: {body[:200]!r}")
    finally:
        writer.close()


async def _drive(port: int, path: str, body: bytes, concurrency: int) -> list[float]:
    """Latencies [s] of the requests ``concurrency`` connections answered in SECONDS."""
    request = (
        f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        f"Content-Length: {len(body)}\r\n\r\n"
    ).encode() + body
    latencies: list[float] = []
    end = time.perf_counter() + SECONDS
    await asyncio.gather(*(_client(port, request, end, latencies) for _ in range(concurrency)))
    return latencies


def main() -> None:
    with serving() as server:
        port = server.port
        one = json.dumps({"preset": "meehan2020", "contact": {"angle": 0.16}}).encode()
        batch = json.dumps({"cases": [MEEHAN2020] * BATCH}).encode()
        rows = []
        for name, path, body, cases in (
            ("/predict", "/predict", one, 1),
            (f"/predict/batch ({BATCH:,} cases)", "/predict/batch", batch, BATCH),
        ):
            asyncio.run(_drive(port, path, body, 1))  # warm-up
            for level in LEVELS:
                latencies = sorted(asyncio.run(_drive(port, path, body, level)))
                rate = len(latencies) / SECONDS
                p50 = 1000 * statistics.median(latencies)
                p99 = 1000 * latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))]
                rows.append((name, level, rate, rate * cases, p50, p99))
    print(f"Machine: {machine()}\n")
    print("| endpoint | concurrency | requests/s | cases/s | p50 | p99 |")
    print("|---|---|---|---|---|---|")
    for name, level, rate, case_rate, p50, p99 in rows:
        print(
            f"| `{name}` | {level} | {rate:,.0f} | {case_rate:,.0f} | {p50:.2f} ms | {p99:.2f} ms |"
        )


if __name__ == "__main__":
    main()
