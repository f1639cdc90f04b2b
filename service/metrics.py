"""``/metrics`` in the Prometheus text format (prometheus-client).

Two kinds of figures:

- this process's requests, counted by the :class:`RequestMetrics` middleware: requests by
  route template, method and status, and their latency histogram;
- the jobs', read from the store of record at each scrape, so that every API replica answers
  the same: jobs by state, queue depth, live worker processes, and the histogram of the run
  times of succeeded jobs.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from prometheus_client import CONTENT_TYPE_LATEST, CollectorRegistry, Counter, Histogram
from prometheus_client.core import GaugeMetricFamily, HistogramMetricFamily, Metric
from prometheus_client.exposition import generate_latest
from prometheus_client.registry import Collector
from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: Bounds of the job run time histogram [s].
RUN_TIME_BOUNDS = (0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 300.0, 600.0)

REGISTRY = CollectorRegistry(auto_describe=True)

REQUESTS = Counter(
    "squeal_http_requests",
    "HTTP requests answered, by route template, method and status.",
    ("route", "method", "status"),
    registry=REGISTRY,
)
LATENCY = Histogram(
    "squeal_http_request_duration_seconds",
    "Time from a request's arrival to the end of its answer [s], by route template.",
    ("route", "method"),
    buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0),
    registry=REGISTRY,
)


class StoreCollector(Collector):
    """The jobs' figures, read from the store at each scrape."""

    def describe(self) -> list[Metric]:
        # Nothing to describe ahead: registering must not open the store (it would, to
        # collect, without this).
        return []

    def collect(self) -> Iterator[Metric]:
        from service.jobs import huey_app
        from service.jobs.leases import live
        from service.jobs.store import job_store

        up = GaugeMetricFamily("squeal_store_up", "1 if the job store answered this scrape.")
        try:
            store = job_store()
            counts = store.counts()
            workers = live(store.workers(), time.time())
            bounds, total, count = store.run_times(RUN_TIME_BOUNDS)
        except Exception:  # a scrape reports the store down rather than failing
            up.add_metric([], 0)
            yield up
            return
        up.add_metric([], 1)
        yield up
        jobs = GaugeMetricFamily("squeal_jobs", "Jobs in the store, by state.", labels=["status"])
        for status, n in counts.items():
            jobs.add_metric([status.value], n)
        yield jobs
        depth = GaugeMetricFamily("squeal_queue_depth", "Messages waiting in the job queue.")
        try:
            depth.add_metric([], huey_app.queue_depth())
            yield depth
        except Exception:  # the queue unreachable: no depth, the rest still reported
            pass
        yield GaugeMetricFamily(
            "squeal_live_workers",
            "Worker processes whose supervisor beat within a lease.",
            value=sum(w.concurrency for w in workers),
        )
        buckets = [(f"{b:g}", n) for b, n in zip(RUN_TIME_BOUNDS, bounds, strict=True)]
        yield HistogramMetricFamily(
            "squeal_job_run_seconds",
            "Run time of the succeeded jobs in the store, start to end [s].",
            buckets=[*buckets, ("+Inf", count)],
            sum_value=total,
        )


REGISTRY.register(StoreCollector())


def exposition() -> tuple[bytes, str]:
    """The registry's text and its media type."""
    return generate_latest(REGISTRY), CONTENT_TYPE_LATEST


class RequestMetrics:
    """ASGI middleware counting each request by its route template (not its path: a job id
    is not a label) and timing it."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status = [500]

        async def send_counted(message: Message) -> None:
            if message["type"] == "http.response.start":
                status[0] = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, send_counted)
        finally:
            route: Any = scope.get("route")
            template = getattr(route, "path", None) or "unmatched"
            method = scope["method"]
            REQUESTS.labels(template, method, str(status[0])).inc()
            LATENCY.labels(template, method).observe(time.perf_counter() - started)
