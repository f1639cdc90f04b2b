"""Benchmark of /risk: 100,000 samples of 4 uncertain fields with Sobol indices, end to end
over loopback against a real `squeal serve`, beside the same analysis in process; and
/risk/batch of 1,000 curves × 10,000 samples.

Run: ``.venv/bin/python bench/risk.py``. Prints a Markdown table for the README.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import httpx
import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from predict import machine, serving  # noqa: E402

from service import risk_request  # noqa: E402

BODY = {
    "preset": "meehan2020",
    "uncertainty": {
        "creep.static_friction": {"kind": "uniform", "low": 0.3, "high": 0.6},
        "operation.angle_of_attack": {"kind": "normal", "mean": 0.012, "sd": 0.004},
        "contact.angle": {"kind": "uniform", "low": 0.0, "high": 0.3},
        "wheel.damping": {"kind": "lognormal", "median": 1.0, "sigma": 0.5, "relative": True},
    },
    "samples": 100_000,
}
GOAL_SECONDS = 0.5
#: 1,000 curves of an asset system, each its radius, under one uncertainty specification.
BATCH = {
    "cases": [
        {
            "id": f"curve-{k:04d}",
            "preset": "meehan2020",
            "operation": {"curve_radius": 60.0 + 2.0 * k, "wheelbase": 2.5},
        }
        for k in range(1000)
    ],
    "uncertainty": {
        "creep.static_friction": {"kind": "uniform", "low": 0.3, "high": 0.6},
        "operation.curve_radius": {"kind": "normal", "mean": 1.0, "sd": 0.1, "relative": True},
    },
    "samples": 10_000,
}
GOAL_BATCH_SECONDS = 10.0


def main() -> None:
    body = orjson.dumps(BODY)
    risk_request.risk(body)  # warm
    in_process = []
    for _ in range(5):
        t = time.perf_counter()
        risk_request.risk(body)
        in_process.append(time.perf_counter() - t)
    with serving(quiet=True) as server, httpx.Client(timeout=60) as client:
        url = f"http://127.0.0.1:{server.port}/risk"
        client.post(url, content=body, headers={"content-type": "application/json"})
        over_http = []
        for _ in range(7):
            t = time.perf_counter()
            r = client.post(url, content=body, headers={"content-type": "application/json"})
            over_http.append(time.perf_counter() - t)
            assert r.status_code == 200, r.text[:300]
        batch = orjson.dumps(BATCH)
        batch_times = []
        for _ in range(3):
            t = time.perf_counter()
            r = client.post(
                f"http://127.0.0.1:{server.port}/risk/batch",
                content=batch,
                headers={"content-type": "application/json"},
            )
            batch_times.append(time.perf_counter() - t)
            assert r.status_code == 200, r.text[:300]
    best, median = min(over_http), statistics.median(over_http)
    print(f"Machine: {machine()}\n")
    print("| measure | result | goal | met |")
    print("|---|---|---|---|")
    print(
        f"| `/risk`, 100,000 samples × 4 fields with Sobol indices (600,000 evaluations), "
        f"end to end | {best:.3f} s best, {median:.3f} s median of 7 (in process "
        f"{min(in_process):.3f} s) | <= {GOAL_SECONDS} s | "
        f"{'yes' if median <= GOAL_SECONDS else '**no**'} |"
    )
    batch_median = statistics.median(batch_times)
    print(
        f"| `/risk/batch`, 1,000 curves × 10,000 samples of 2 fields, no indices (10 million "
        f"evaluations) | {min(batch_times):.2f} s best of 3, {batch_median:.2f} s median | "
        f"<= {GOAL_BATCH_SECONDS:g} s | {'yes' if batch_median <= GOAL_BATCH_SECONDS else 'no'} |"
    )


if __name__ == "__main__":
    main()
