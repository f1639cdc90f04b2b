"""The body of a simulation job, independent of the queue that delivers it."""

from __future__ import annotations

import logging
import time
from typing import Any

from service.jobs.store import JobStore

log = logging.getLogger("squeal.jobs")

#: Least wall time between two progress writes [s].
PROGRESS_INTERVAL = 0.25


def execute(store: JobStore, job_id: str) -> None:
    job = store.claim(job_id)
    if job is None:
        return  # cancelled while queued, finished, or claimed by another worker
    from service.simulation import run_request

    last = [0.0]

    def progress(fraction: float) -> None:
        now = time.monotonic()
        if now - last[0] >= PROGRESS_INTERVAL:
            last[0] = now
            store.progress(job_id, fraction)

    try:
        result = run_request(job.request, progress, lambda: store.cancel_requested(job_id))
    except Exception as exc:  # the job fails; the worker lives on
        log.exception("job %s failed", job_id)
        error: dict[str, Any] = {
            "type": "about:blank",
            "title": "Simulation failed",
            "status": 500,
            "detail": f"{type(exc).__name__}: {exc}",
        }
        store.finish(job_id, "failed", error=error)
        return
    if result is None:
        store.finish(job_id, "cancelled")
    else:
        store.finish(job_id, "succeeded", result=result)
