"""Benchmark of job start-up: readiness after a start, and a warm 0.1 s job from POST to
``succeeded`` after idleness and back to back, with the idle cost of the workers' polling.

Run: ``.venv/bin/python bench/jobs.py``. Starts a real ``squeal serve`` (2 workers) on a free
loopback port in a temporary data directory; polls the job every 2 ms, so the figures carry
at most that much of the client's own wait.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.predict import serving  # noqa: E402

JOB = {"preset": "meehan2020", "simulation": {"duration": 0.1}}


def _cpu_seconds(pids: list[int]) -> float:
    total = 0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except FileNotFoundError:
            continue
        total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError):
                continue
            if parent == pid:
                found.append(int(entry.name))
                found += _children(int(entry.name))
    return found


def _job(client: httpx.Client) -> float:
    started = time.perf_counter()
    job = client.post("/simulate", json=JOB).json()
    while client.get(f"/simulate/{job['id']}").json()["status"] not in ("succeeded", "failed"):
        time.sleep(0.002)
    return time.perf_counter() - started


def main() -> None:
    env = {"SQUEAL_DATA_DIR": tempfile.mkdtemp(), "SQUEAL_WORKERS": "2"}
    started = time.perf_counter()
    with serving(env, poll=0.01, quiet=True) as server:
        ready = time.perf_counter() - started
        client = httpx.Client(base_url=f"http://127.0.0.1:{server.port}", timeout=30)
        first = _job(client)
        workers = _children(server.pid)
        time.sleep(3)
        before = _cpu_seconds(workers)
        time.sleep(10)
        idle = (_cpu_seconds(workers) - before) / 10
        after_idle = []
        for _ in range(10):
            time.sleep(3)  # idle: the workers are waiting on the queue
            after_idle.append(_job(client))
        back_to_back = [_job(client) for _ in range(20)]
    ms = 1e3
    print("| measure | result |")
    print("|---|---|")
    print(f"| `/ready` after the start | {ready:.2f} s |")
    print(f"| first 0.1 s job after `/ready`, POST to succeeded | {first * ms:.0f} ms |")
    print(
        f"| 0.1 s job after 3 s idle, median / max of 10 | "
        f"{statistics.median(after_idle) * ms:.0f} / {max(after_idle) * ms:.0f} ms |"
    )
    print(
        f"| 0.1 s jobs back to back, median of 20 | {statistics.median(back_to_back) * ms:.0f} ms |"
    )
    print(f"| idle CPU of the consumer and its workers | {idle * 100:.1f} % of a core |")


if __name__ == "__main__":
    main()
