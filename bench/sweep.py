"""Benchmark of /sweep: a million-point two-axis sweep end to end over loopback against a
real `squeal serve` (JSON, CSV and an SVG map), beside the domain's prediction of the same
million cases alone, run alternately.

Run: ``.venv/bin/python bench/sweep.py``. Prints a Markdown table for the README.
"""

from __future__ import annotations

import http.client
import statistics
import sys
import time
from pathlib import Path

import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from predict import machine, serving  # noqa: E402

from domain.sweep import predict_sweep  # noqa: E402
from service.sweep_request import read_sweep  # noqa: E402

#: Table 1 over 1,000 contact angles × 1,000 angles of attack.
BODY = {
    "case": {"preset": "meehan2020"},
    "axes": [
        {"field": "contact.angle", "start": 0.0, "stop": 0.3, "num": 1000},
        {"field": "operation.angle_of_attack", "start": 0.001, "stop": 0.03, "num": 1000},
    ],
}
#: The heaviest plot: both coupled modes (the stability analysis) over a million points.
MODES_LINE = {
    "case": {"preset": "meehan2020"},
    "axes": [{"field": "contact.angle", "start": 0.0, "stop": 0.6, "num": 1_000_000}],
}
GOAL_SECONDS = 5.0
ROUNDS = 3


def _post(
    connection: http.client.HTTPConnection, body: bytes, accept: str, url: str = "/sweep"
) -> tuple[float, int]:
    t = time.perf_counter()
    connection.request(
        "POST", url, body=body, headers={"content-type": "application/json", "accept": accept}
    )
    response = connection.getresponse()
    answer = response.read()
    elapsed = time.perf_counter() - t
    assert response.status == 200, answer[:300]
    return elapsed, len(answer)


def main() -> None:
    body = orjson.dumps(BODY)
    grid = read_sweep(body).grid
    predict_sweep(grid)  # warm: the thread pool and the pages
    modes = orjson.dumps(MODES_LINE)
    #: name → (body, Accept, URL)
    kinds = {
        "1,000 × 1,000 points, JSON": (body, "application/json", "/sweep"),
        "1,000 × 1,000 points, CSV": (body, "text/csv", "/sweep"),
        "1,000 × 1,000 points, SVG map": (body, "image/svg+xml", "/sweep"),
        "1,000,000 points, SVG of both modes": (modes, "image/svg+xml", "/sweep?plot=modes"),
    }
    times: dict[str, list[float]] = {k: [] for k in (*kinds, "domain")}
    sizes: dict[str, int] = {}
    with serving(quiet=True) as server:
        connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=120)
        for sent, accept, url in kinds.values():  # warm the server's paths
            _post(connection, sent, accept, url)
        for _ in range(ROUNDS):
            for name, (sent, accept, url) in kinds.items():
                elapsed, sizes[name] = _post(connection, sent, accept, url)
                times[name].append(elapsed)
            t = time.perf_counter()
            predict_sweep(grid)
            times["domain"].append(time.perf_counter() - t)
        connection.close()
    domain = statistics.median(times["domain"])
    print(f"Machine: {machine()}\n")
    print("| measure | result | goal | met |")
    print("|---|---|---|---|")
    for name in kinds:
        median = statistics.median(times[name])
        print(
            f"| `/sweep`, {name} ({sizes[name] / 1e6:.1f} MB), end to "
            f"end | {median:.2f} s median of {ROUNDS} (best {min(times[name]):.2f}); "
            f"{median / domain:.1f}× the domain's prediction of the million cases alone "
            f"({domain:.2f} s) | < {GOAL_SECONDS:g} s | "
            f"{'yes' if median < GOAL_SECONDS else '**no**'} |"
        )


if __name__ == "__main__":
    main()
