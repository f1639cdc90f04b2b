"""Benchmark of campaigns: 1,000 one-second simulations submitted as one campaign to an API
replica (``squeal serve --workers 0``) and run by ``squeal worker`` with 1 and with 2
worker processes, end to end (POST to the last result), on the embedded SQLite queue and
store and on Redis + PostgreSQL; and the per-job overhead of each path against the same
runs in process.

Run: ``.venv/bin/python bench/campaign.py [--jobs N] [--rounds R]``, with a Redis and a
PostgreSQL on loopback (``--redis URL``, ``--postgres URL``). Prints a Markdown table for
the README. Configurations alternate within each round, so that the machine's drift falls
on all of them alike.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from predict import free_port, machine  # noqa: E402

#: Contact angles of the cases [rad]: Table 1 from 0 to 0.2 rad.
ANGLE_SPAN = 0.2


def cases(n: int) -> list[dict[str, Any]]:
    return [
        {"id": f"c{i}", "preset": "meehan2020", "contact": {"angle": ANGLE_SPAN * i / n}}
        for i in range(n)
    ]


def in_process_seconds(n: int, duration: float) -> float:
    """The same runs, one after another in this process, with the same request path as a job
    (prepare, run, outcome): what a job costs without its queue and store."""
    import orjson

    from service.jobs.runner import run_request
    from service.schemas import Case, SimulationSettings
    from service.simulation_request import prepare_case

    settings = SimulationSettings(duration=duration, max_points=50)
    requests = [prepare_case(Case.model_validate(c), settings) for c in cases(n)]
    run_request(requests[0])
    started = time.perf_counter()
    for request in requests:
        orjson.dumps(run_request(request))
    return time.perf_counter() - started


@contextmanager
def processes(env: dict[str, str], workers: int) -> Iterator[str]:
    """An API replica and a ``squeal worker --concurrency workers``, both ready; the API's
    URL."""
    port = free_port()
    common = {**os.environ, **env, "SQUEAL_LOG_FORMAT": "text"}
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    api = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "serve", "--workers", "0", "--port", str(port)],
        cwd=ROOT,
        env=common,
        **quiet,  # type: ignore[call-overload]
    )
    worker = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "worker", "--concurrency", str(workers)],
        cwd=ROOT,
        env=common,
        **quiet,  # type: ignore[call-overload]
    )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 180
        while True:
            try:
                r = httpx.get(f"{url}/ready", timeout=1)
                if r.status_code == 200 and r.json()["live_workers"] == workers:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("the API and workers did not get ready")
            time.sleep(0.1)
        yield url
    finally:
        for p in (worker, api):
            p.terminate()
        for p in (worker, api):
            p.wait(30)


def campaign_seconds(url: str, n: int, duration: float) -> tuple[float, float]:
    """Wall time from the POST of a campaign of ``n`` runs to its end, and of the POST alone."""
    body = {"cases": cases(n), "simulation": {"duration": duration, "max_points": 50}}
    with httpx.Client(base_url=url, timeout=120) as c:
        started = time.perf_counter()
        r = c.post("/campaigns", json=body)
        submitted = time.perf_counter() - started
        assert r.status_code == 202, r.text
        campaign = r.json()["id"]
        while True:
            state = c.get(f"/campaigns/{campaign}").json()
            if state["status"] not in ("queued", "running"):
                break
            time.sleep(0.1)  # a tenth of what Retry-After asks
        took = time.perf_counter() - started
    assert state["status"] == "succeeded", state
    return took, submitted


def postgres_schema(url: str) -> tuple[str, str]:
    """A fresh schema: its name and the URL of it."""
    import psycopg

    schema = f"squeal_bench_{uuid.uuid4().hex[:8]}"
    with psycopg.connect(url, autocommit=True) as db:
        db.execute(f"create schema {schema}")
    return schema, f"{url}{'&' if '?' in url else '?'}options=-csearch_path%3D{schema}"


def drop_schema(url: str, schema: str) -> None:
    import psycopg

    with psycopg.connect(url, autocommit=True) as db:
        db.execute(f"drop schema {schema} cascade")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--jobs", type=int, default=1000)
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--redis", default="redis://127.0.0.1:6379/15")
    parser.add_argument("--postgres", default="postgresql://postgres@127.0.0.1:5432/test")
    args = parser.parse_args()
    import redis

    print(f"Machine: {machine()}\n")
    alone = in_process_seconds(args.jobs, args.duration)
    wall: dict[tuple[str, int], list[float]] = {}
    posts: dict[str, list[float]] = {}
    for _ in range(args.rounds):
        for backend in ("sqlite", "redis+postgresql"):
            for workers in (1, 2):
                with tempfile.TemporaryDirectory() as data:
                    env = {"SQUEAL_DATA_DIR": data}
                    schema = None
                    if backend != "sqlite":
                        redis.Redis.from_url(args.redis).flushdb()
                        schema, store = postgres_schema(args.postgres)
                        env |= {"SQUEAL_QUEUE_URL": args.redis, "SQUEAL_STORE_URL": store}
                    try:
                        with processes(env, workers) as url:
                            took, submitted = campaign_seconds(url, args.jobs, args.duration)
                    finally:
                        if schema is not None:
                            drop_schema(args.postgres, schema)
                wall.setdefault((backend, workers), []).append(took)
                posts.setdefault(backend, []).append(submitted)
                print(f"  {backend}, {workers} worker(s): {took:.2f} s", file=sys.stderr)
    n = args.jobs
    print(
        f"{n:,} runs of {args.duration:g} s (Table 1, contact angle 0–{ANGLE_SPAN} rad, 50 "
        f"history points), one after another in process: {alone:.2f} s "
        f"({alone / n * 1e3:.1f} ms a run)\n"
    )
    print(
        "| queue + store | 1 worker | 2 workers | ratio | POST of the campaign | per-job overhead |"
    )
    print("|---|---|---|---|---|---|")
    for backend in ("sqlite", "redis+postgresql"):
        one = statistics.median(wall[(backend, 1)])
        two = statistics.median(wall[(backend, 2)])
        ratios = [a / b for a, b in zip(wall[(backend, 1)], wall[(backend, 2)], strict=True)]
        overhead = (one - alone) / n * 1e3
        print(
            f"| {backend} | {one:.2f} s | {two:.2f} s (goal ≤ 10 s: "
            f"{'met' if two <= 10 else 'not met'}) | {statistics.median(ratios):.2f}× "
            f"({min(ratios):.2f}–{max(ratios):.2f}; goal ≥ 1.7×) | "
            f"{statistics.median(posts[backend]):.2f} s | {overhead:.1f} ms |"
        )
    print(
        f"\nMedians of {args.rounds} rounds; per-job overhead: (1 worker's wall time − the runs "
        "in process) / runs."
    )


if __name__ == "__main__":
    main()
