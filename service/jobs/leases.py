"""Leases and reaping: who holds a running job, which workers live, and what any live process
does about the jobs of those that died.

A worker process claims a job under a lease of ``SQUEAL_LEASE_DURATION`` seconds and renews
it between the integration's chunks (:mod:`service.jobs.runner`); a worker supervisor
(``squeal worker``, or the workers of ``squeal serve``) beats in the store's ``workers``
table. :func:`reap` is run by every supervisor at each beat and by the API when it meets a
job whose lease has run out. It

1. queues again each running job whose lease ran out (its worker died, hung or was cut off
   from the store), while it has attempts left, else ends it ``failed`` (``worker_lost``);
   a holder on this host whose process is gone counts as expired at once;
2. queues again the queued jobs the queue lost (a Redis restarted empty, or flushed): the
   store is the record, and a job queued twice runs once (its claim is atomic).
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from service.jobs import huey_app
from service.jobs.status import JobStatus
from service.jobs.store import JobStore, Worker
from service.settings import get_settings

log = logging.getLogger("squeal.jobs")


#: Seconds a queued job may be missing from the queue after it was handed to it before it
#: counts as lost (a worker takes a job off the queue and claims it within milliseconds).
STRAY_GRACE = 2.0

_PROC = Path("/proc/self/stat").exists()


def node() -> str:
    """This machine's name, as leases and worker rows give it (``SQUEAL_NODE_NAME``, else
    the host name)."""
    return get_settings().node_name or socket.gethostname()


def holder() -> str:
    """This process's name on the leases it holds: ``node/pid``."""
    return f"{node()}/{os.getpid()}"


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` of this machine runs (a zombie, dead but not yet reaped,
    does not)."""
    if _PROC:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except (FileNotFoundError, ProcessLookupError):
            return False
        # The state follows the parenthesised command name, which may itself hold spaces.
        return stat.rsplit(")", 1)[1].split()[0] != "Z"
    try:  # no /proc: ask the kernel (zombies then count as alive until reaped)
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def gone_from_this_host(name: str) -> bool:
    """A lease holder (``host/pid``) of this machine whose process no longer runs."""
    host, _, pid = name.rpartition("/")
    return host == node() and pid.isdigit() and not process_alive(int(pid))


def lease_lapsed(lease_holder: str | None, lease_expires: float | None, now: float) -> bool:
    """Whether a running job's lease is over: run out, or its holder gone from this host."""
    return (lease_expires or 0.0) < now or bool(lease_holder and gone_from_this_host(lease_holder))


@dataclass(frozen=True)
class Reaped:
    requeued: list[str]  #: running jobs whose lease ran out, queued again
    strays: list[str]  #: queued jobs the queue had lost, handed to it again


#: Queued jobs this process found missing from the queue at its last look, and when.
_missing: dict[str, float] = {}
_missing_lock = threading.Lock()

#: Least time between the two looks that find a job missing before it counts as lost [s]:
#: a job a worker has just taken off the queue is claimed (no longer queued) within it.
SECOND_LOOK = 0.5


def requeue_strays(store: JobStore, now: float) -> list[str]:
    """Queued jobs missing from the queue (its storage lost or flushed) handed to it again.

    A job counts as lost when two looks at least :data:`SECOND_LOOK` apart both find it
    queued in the store, handed to the queue more than :data:`STRAY_GRACE` ago, and not in
    the queue: a job between a worker's taking it and its claim is missing from one look
    only. Each look reads the queue before the store, so that no job taken off the queue
    after it was read can seem lost."""
    depth = huey_app.queue_depth()
    queued = store.counts()[JobStatus.QUEUED]
    with _missing_lock:
        if queued <= depth:  # nothing can be missing (messages of jobs since ended aside)
            _missing.clear()
            return []
        in_queue = huey_app.pending_ids()
        missing = [j for j in store.stray(now - STRAY_GRACE) if j not in in_queue]
        lost = [j for j in missing if now - _missing.get(j, now) >= SECOND_LOOK]
        seen = {j: _missing.get(j, now) for j in missing if j not in set(lost)}
        _missing.clear()
        _missing.update(seen)
    huey_app.enqueue_many(lost)
    store.mark_enqueued(lost, now)
    return lost


def reap(store: JobStore) -> Reaped:
    """Lapsed leases queued again (or ended), then lost queue entries restored."""
    now = time.time()
    requeued = store.expire_leases(now, gone_from_this_host)
    huey_app.enqueue_many(requeued)
    strays = requeue_strays(store, now)
    if requeued or strays:
        log.warning(
            "queued again: %d job(s) whose lease ran out, %d the queue had lost",
            len(requeued),
            len(strays),
            extra={"requeued": requeued[:20], "strays": strays[:20]},
        )
    return Reaped(requeued, strays)


_last_reap = [0.0]
_reap_lock = threading.Lock()


def reap_now_and_then(store: JobStore, every: float = 1.0) -> None:
    """:func:`reap`, at most once a second in this process (the API calls it on the way)."""
    with _reap_lock:
        now = time.monotonic()
        if now - _last_reap[0] < every:
            return
        _last_reap[0] = now
    reap(store)


def live(workers: list[Worker], now: float) -> list[Worker]:
    """The supervisors that beat within a lease and, on this host, still run."""
    since = now - get_settings().lease_duration
    here = node()
    return [
        w
        for w in workers
        if w.heartbeat_at >= since and not (w.host == here and not process_alive(w.pid))
    ]
