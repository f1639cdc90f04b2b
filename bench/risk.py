"""Benchmark of /risk: 100,000 samples of 4 uncertain fields with Sobol indices, end to end
over loopback against a real `squeal serve`, beside the same analysis in process;
/risk/batch of 1,000 curves × 10,000 samples; and /mitigate/batch of 10,000 cases × 7
levers, beside the domain's thresholds alone on every core and on one.

Run: ``.venv/bin/python bench/risk.py [--only mitigate]``. Prints a Markdown table for the
README.
"""

from __future__ import annotations

import argparse
import http.client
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

from domain.mitigation import lever_thresholds  # noqa: E402
from service import mitigation_request, risk_request  # noqa: E402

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
#: 10,000 curves: Table 1 over a grid of contact angle, angle of attack, friction and
#: wheel damping (squealing and quiet ones, about half each).
MITIGATE_CASES = [
    {
        "id": f"curve-{k:05d}",
        "preset": "meehan2020",
        "contact": {"angle": 0.02 * (k % 10)},
        "operation": {"angle_of_attack": 0.004 + 0.001 * ((k // 10) % 10)},
        "creep": {"static_friction": 0.3 + 0.03 * ((k // 100) % 10)},
        "wheel": {"damping": 50.0 + 25.0 * ((k // 1000) % 10)},
    }
    for k in range(10_000)
]
GOAL_MITIGATE_RATE = 20_000.0


def mitigate() -> None:
    """/mitigate/batch of 10,000 cases end to end, and the domain's part alone."""
    body = orjson.dumps({"cases": MITIGATE_CASES})
    rows = mitigation_request.read_batch(body, False, 100_000, False)
    assert rows.batch is not None
    domain_times: dict[int | None, list[float]] = {None: [], 1: []}
    for workers in (None, 1, None, 1, None, 1):
        t = time.perf_counter()
        lever_thresholds(rows.batch, mitigation_request.BOUNDS, workers=workers)
        domain_times[workers].append(time.perf_counter() - t)
    headers = {"content-type": "application/json"}
    with serving(quiet=True) as server:
        # The stdlib client reads the 18 MB answer in one call; httpx's reading of it costs
        # about 0.2 s of this machine's two cores, measured beside it.
        connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
        times = []
        for k in range(6):
            t = time.perf_counter()
            connection.request("POST", "/mitigate/batch", body=body, headers=headers)
            response = connection.getresponse()
            answer = response.read()
            if k:  # the first warms the path
                times.append(time.perf_counter() - t)
            assert response.status == 200, answer[:300]
        connection.close()
        with httpx.Client(timeout=60) as client:
            url = f"http://127.0.0.1:{server.port}/mitigate/batch"
            httpx_times = []
            for _ in range(3):
                t = time.perf_counter()
                r = client.post(url, content=body, headers=headers)
                httpx_times.append(time.perf_counter() - t)
                assert r.status_code == 200, r.text[:300]
    results = orjson.loads(answer)["results"]
    squealing = sum(a["squeal"] for a in results) / len(results)
    n = len(MITIGATE_CASES)
    best, median = min(times), statistics.median(times)
    every, one = min(domain_times[None]), min(domain_times[1])
    print(
        f"| `/mitigate/batch`, 10,000 cases × 7 levers ({squealing:.0%} squealing), JSON "
        f"({len(answer) / 1e6:.1f} MB), end to end | {n / median:,.0f} cases/s median of 5 "
        f"({median:.3f} s; best {n / best:,.0f}; read by httpx "
        f"{n / statistics.median(httpx_times):,.0f}); the thresholds alone "
        f"{n / every:,.0f} cases/s on every core, {n / one:,.0f} on one "
        f"({one / every:.2f}×) | >= {GOAL_MITIGATE_RATE:,.0f} cases/s | "
        f"{'yes' if n / median >= GOAL_MITIGATE_RATE else '**no**'} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", choices=["mitigate"], help="run one measure only")
    only = parser.parse_args().only
    if only == "mitigate":
        print(f"Machine: {machine()}\n")
        print("| measure | result | goal | met |")
        print("|---|---|---|---|")
        mitigate()
        return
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
    mitigate()


if __name__ == "__main__":
    main()
