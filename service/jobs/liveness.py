"""Jobs whose worker process died: found and ended, so that no job stays ``running`` for ever.

A worker runs one job at a time and records its process id when it claims one
(:meth:`service.jobs.store.JobStore.claim`). Huey's consumer replaces a worker that dies (the
kernel's OOM killer, a signal, a crash in native code), but the job it held is lost with it;
the API looks for such jobs whenever it reads or admits jobs and ends them ``failed``. They
are not run again: a worker that died alone most likely died of its job. (When the whole
service dies, its restart re-queues the running jobs instead: see
:func:`service.jobs.huey_app.recover`.)

Process ids are of this machine: the data directory has one server (its lock), and its
workers are that server's children.
"""

from __future__ import annotations

import os
from pathlib import Path

from service.jobs.store import JobStore

#: The problem a job whose worker died ends with.
WORKER_LOST = {
    "type": "about:blank",
    "title": "Simulation failed",
    "status": 500,
    "detail": "the worker process running the job died (killed, or out of memory); the job "
    "was not retried",
    "code": "worker_lost",
}


_PROC = Path("/proc/self/stat").exists()


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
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


def end_lost_jobs(store: JobStore) -> list[str]:
    """End every running job whose worker process is gone; their ids."""
    return store.fail_lost(process_alive, WORKER_LOST)
