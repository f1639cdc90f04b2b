"""Benchmark of the analytical path: domain throughput, /predict latency, /predict/batch,
a network through /predict/stream.

Run: ``make bench`` (or ``.venv/bin/python bench/predict.py``; ``--network`` for the network
run alone). Starts a real uvicorn
(``squeal serve``) on a free loopback port for the HTTP figures and stops it afterwards.
Prints a Markdown table for the README.
"""

from __future__ import annotations

import os
import platform
import socket
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, fields
from pathlib import Path

import httpx
import numpy as np
import orjson

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from domain.batch import CaseBatch  # noqa: E402
from domain.parameters import MEEHAN2020  # noqa: E402
from domain.prediction import predict  # noqa: E402
from service.allocator import tune_memory_allocator  # noqa: E402

GOALS = {"domain": 1_000_000, "batch": 50_000, "p50_ms": 5.0, "network": 50_000}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"
    )


def sweep(n: int, seed: int = 0) -> CaseBatch:
    """Table 1 swept over contact angle, angle of attack, wheel, damping and load."""
    rng = np.random.default_rng(seed)
    base = CaseBatch.from_case(MEEHAN2020)
    values = {f.name: np.repeat(getattr(base, f.name), n) for f in fields(base)}
    values["contact_angle"] = values["mode_angle"] = rng.uniform(0.0, 0.5, n)
    values["angle_of_attack"] = rng.uniform(0.002, 0.03, n)
    values["sliding_direction"] = rng.choice([-1.0, 1.0], n)
    values["rail_vertical_damping"] *= rng.uniform(0.05, 2.0, n)
    values["normal_load"] *= rng.uniform(0.5, 20.0, n)
    return CaseBatch.from_arrays(**values)


def best_time(fn, repeat: int = 7) -> float:  # type: ignore[no-untyped-def]
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def domain_figures() -> dict[str, float]:
    batch = sweep(100_000)
    default = 100_000 / best_time(lambda: predict(batch))
    tuned_ok = tune_memory_allocator()
    tuned = 100_000 / best_time(lambda: predict(batch))
    single = 100_000 / best_time(lambda: predict(batch, workers=1))
    ones = [
        CaseBatch.from_arrays(**{f.name: getattr(batch, f.name)[i : i + 1] for f in fields(batch)})
        for i in range(2000)
    ]
    loop = 2000 / best_time(lambda: [predict(c) for c in ones], repeat=3)
    return {
        "default": default,
        "tuned": tuned,
        "single_thread": single,
        "loop": loop,
        "tuned_ok": float(tuned_ok),
    }


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass(frozen=True)
class Running:
    """A started service: its port and process id."""

    port: int
    pid: int


@contextmanager
def serving(
    env: dict[str, str] | None = None, poll: float = 0.1, quiet: bool = False
) -> Iterator[Running]:
    """A real `squeal serve` on a free loopback port, once ready (``/ready`` asked every
    ``poll`` s); ``env`` is added to the environment, ``quiet`` silences its output.

    Ready, not merely up: workers compiling the simulation kernel on a fresh checkout (about
    20 s of both cores) would otherwise share the machine with the figures measured here."""
    port = free_port()
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "service.cli",
            "serve",
            "--port",
            str(port),
            "--log-level",
            "warning",
        ],
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        stdout=subprocess.DEVNULL if quiet else None,
        stderr=subprocess.DEVNULL if quiet else None,
    )
    try:
        deadline = time.monotonic() + 180
        while True:
            try:
                if httpx.get(f"http://127.0.0.1:{port}/ready", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("the service did not become ready")
            time.sleep(poll)
        yield Running(port, server.pid)
    finally:
        server.terminate()
        server.wait(10)


@contextmanager
def trivial_server() -> Iterator[int]:
    """bench/trivial_app.py on the service's server stack, on a free port; yields the port."""
    port = free_port()
    code = (
        "import uvicorn; from service.http_server import http_protocol; "
        f"uvicorn.run('bench.trivial_app:app', port={port}, log_level='warning', "
        "http=http_protocol(10.0), timeout_keep_alive=5)"
    )
    server = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                httpx.post(f"http://127.0.0.1:{port}/trivial", timeout=1)
                break
            except httpx.TransportError:
                if time.monotonic() > deadline:
                    raise RuntimeError("the trivial server did not start") from None
                time.sleep(0.1)
        yield port
    finally:
        server.terminate()
        server.wait(10)


def against_trivial() -> dict[str, float]:
    """p50 of /predict and of the trivial endpoint, in alternate blocks of 100 requests
    (1,000 each), so that both see the same minutes of the machine."""
    one = orjson.dumps({"preset": "meehan2020", "contact": {"angle": 0.16}})
    headers = {"content-type": "application/json"}
    with (
        serving() as server,
        trivial_server() as trivial,
        httpx.Client(base_url=f"http://127.0.0.1:{server.port}", timeout=60) as service,
        httpx.Client(base_url=f"http://127.0.0.1:{trivial}", timeout=60) as baseline,
    ):
        timings: dict[str, list[float]] = {"predict": [], "trivial": []}
        targets = (("predict", service, "/predict"), ("trivial", baseline, "/trivial"))
        for _name, client, path in targets:
            for _ in range(50):
                client.post(path, content=one, headers=headers)
        for _ in range(10):
            for name, client, path in targets:
                for _ in range(100):
                    t = time.perf_counter()
                    client.post(path, content=one, headers=headers)
                    timings[name].append(time.perf_counter() - t)
    return {name: statistics.median(v) * 1e3 for name, v in timings.items()}


def http_figures() -> dict[str, float]:
    with (
        serving() as server,
        httpx.Client(base_url=f"http://127.0.0.1:{server.port}", timeout=60) as client,
    ):
        one = orjson.dumps({"preset": "meehan2020", "contact": {"angle": 0.16}})
        headers = {"content-type": "application/json"}
        for _ in range(50):
            client.post("/predict", content=one, headers=headers)
        latencies = []
        for _ in range(1000):
            t = time.perf_counter()
            r = client.post("/predict", content=one, headers=headers)
            latencies.append(time.perf_counter() - t)
            assert r.status_code == 200
        latencies.sort()
        full = MEEHAN2020
        rng = np.random.default_rng(1)
        items = []
        for angle, attack in zip(
            rng.uniform(0, 0.5, 10_000), rng.uniform(0.002, 0.03, 10_000), strict=True
        ):
            item = orjson.loads(orjson.dumps(full))
            item["contact"]["angle"] = float(angle)
            item["operation"]["angle_of_attack"] = float(attack)
            items.append(item)
        body = orjson.dumps({"cases": items})
        text = "preset,contact.angle,operation.angle_of_attack\n" + "".join(
            f"meehan2020,{i['contact']['angle']!r},{i['operation']['angle_of_attack']!r}\n"
            for i in items
        )

        def batch(content: bytes | str, kind: str) -> float:
            times = []
            for _ in range(12):
                t = time.perf_counter()
                r = client.post("/predict/batch", content=content, headers={"content-type": kind})
                times.append(time.perf_counter() - t)
                assert r.status_code == 200, r.text[:300]
            return 10_000 / statistics.median(times[2:])

        return {
            "p50_ms": 1000 * latencies[len(latencies) // 2],
            "p99_ms": 1000 * latencies[int(len(latencies) * 0.99)],
            "batch_json": batch(body, "application/json"),
            "batch_csv": batch(text, "text/csv"),
            "body_mb": len(body) / 1e6,
        }


#: Wheel modes of the network's curves: Table 1's (0,2,0) and two stiffer ones.
NETWORK_MODES = "74.5,103,3.57e9,60,50,8e9,55,400,1.6e10"


def network_csv(n: int, seed: int = 0) -> bytes:
    """A network of ``n`` curves as an asset system holds them: an id, the curve's radius
    (60 m to 2 km) and its bogie's wheelbase, three wheel modes each."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(60, 2000, n)
    wheelbase = rng.choice([1.8, 2.5, 2.6], n)
    head = "id,preset,operation.curve_radius,operation.wheelbase," + ",".join(
        f"wheel.modes.{k}.{f}" for k in range(3) for f in ("mass", "damping", "stiffness")
    )
    rows = "".join(
        f"curve-{i:06d},meehan2020,{r:.1f},{b},{NETWORK_MODES}\n"
        for i, (r, b) in enumerate(zip(radius, wheelbase, strict=True))
    )
    return (head + "\n" + rows).encode()


def _status(pid: int, key: str) -> int:
    """A /proc/<pid>/status size [B] (VmRSS: resident now, VmHWM: the peak so far)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no {key}")


def network_figures() -> dict[str, float]:
    """A network through /predict/stream as CSV over loopback: curves/s of the whole
    exchange (send, answer, receive every byte), best of 3 alternate runs beside the same
    curves as ten /predict/batch requests; the server's resident memory after a first block
    and its peak after 100,000 and then 300,000 curves (before any batch request)."""
    small, large = network_csv(100_000), network_csv(300_000, seed=1)
    head = small[: small.index(b"\n") + 1]
    lines = small[len(head) :].splitlines(keepends=True)
    batches = [head + b"".join(lines[k : k + 10_000]) for k in range(0, 100_000, 10_000)]
    csv_type = {"content-type": "text/csv"}
    with (
        serving(quiet=True) as server,
        httpx.Client(base_url=f"http://127.0.0.1:{server.port}", timeout=600) as client,
    ):

        def streamed(body: bytes) -> tuple[float, int]:
            t = time.perf_counter()
            size = 0
            with client.stream("POST", "/predict/stream", content=body, headers=csv_type) as r:
                assert r.status_code == 200
                for chunk in r.iter_bytes():
                    size += len(chunk)
            return time.perf_counter() - t, size

        def batched() -> float:
            t = time.perf_counter()
            for body in batches:
                r = client.post("/predict/batch", content=body, headers=csv_type)
                assert r.status_code == 200, r.text[:300]
            return time.perf_counter() - t

        streamed(network_csv(5_000, seed=2))  # warm: one block
        before = _status(server.pid, "VmRSS")
        streamed(small)
        peak_small = _status(server.pid, "VmHWM")
        large_seconds, _ = streamed(large)
        peak_large = _status(server.pid, "VmHWM")
        batched()  # warm
        stream_times, batch_times = [], []
        for _ in range(3):
            seconds, size = streamed(small)
            stream_times.append(seconds)
            batch_times.append(batched())
    return {
        "stream": 100_000 / min(stream_times),
        "batches": 100_000 / min(batch_times),
        "answer_mb": size / 1e6,
        "body_mb": len(small) / 1e6,
        "large": 300_000 / large_seconds,
        "rss_before_mb": before / 1e6,
        "growth_small_mb": (peak_small - before) / 1e6,
        "growth_large_mb": (peak_large - before) / 1e6,
    }


def network_table(n: dict[str, float]) -> None:
    ok = lambda good: "yes" if good else "**no**"  # noqa: E731
    print(
        f"| network: 100,000 curves (curve geometry, 3 wheel modes) through `/predict/stream` "
        f"as CSV over loopback ({n['body_mb']:.0f} MB in, {n['answer_mb']:.0f} MB out), best of "
        f"3 | {n['stream']:,.0f} curves/s (the same curves as ten 10,000-row `/predict/batch` "
        f"requests, alternating: {n['batches']:,.0f} curves/s) | >= 50,000 | "
        f"{ok(n['stream'] >= GOALS['network'])} |"
    )
    print(
        f"| network: server RSS growth over its {n['rss_before_mb']:.0f} MB at rest, peak "
        f"after 100,000 / after 300,000 curves ({n['large']:,.0f} curves/s) | "
        f"{n['growth_small_mb']:.0f} MB / {n['growth_large_mb']:.0f} MB | < 200 MB whatever "
        f"the length | {ok(max(n['growth_small_mb'], n['growth_large_mb']) < 200)} |"
    )


def main() -> None:
    if "--network" in sys.argv[1:]:
        print(f"Machine: {machine()}\n")
        print("| measure | result | goal | met |")
        print("|---|---|---|---|")
        network_table(network_figures())
        return
    d = domain_figures()
    h = http_figures()
    ok = lambda good: "yes" if good else "**no**"  # noqa: E731
    print(f"Machine: {machine()}\n")
    print("| measure | result | goal | met |")
    print("|---|---|---|---|")
    print(
        f"| domain, 100,000-case batch (service allocator setting) | "
        f"{d['tuned']:,.0f} cases/s | >= 1,000,000 | {ok(d['tuned'] >= GOALS['domain'])} |"
    )
    print(f"| domain, same batch, default glibc allocator | {d['default']:,.0f} cases/s | | |")
    print(f"| domain, same batch, one thread | {d['single_thread']:,.0f} cases/s | | |")
    print(
        f"| domain, per-case loop | {d['loop']:,.0f} cases/s "
        f"(batch is {d['tuned'] / d['loop']:,.0f}x faster) | | |"
    )
    print(
        f"| `/predict` latency p50 / p99 (1,000 sequential, keep-alive) | "
        f"{h['p50_ms']:.2f} ms / {h['p99_ms']:.2f} ms | p50 <= 5 ms | "
        f"{ok(h['p50_ms'] <= GOALS['p50_ms'])} |"
    )
    t = against_trivial()
    ratio = t["trivial"] / t["predict"]
    print(
        f"| `/predict` against a trivial endpoint, p50 (concurrency 1, alternate blocks) | "
        f"{t['predict']:.2f} ms against {t['trivial']:.2f} ms: {ratio:.0%} of its throughput | "
        f">= 50 % | {ok(ratio >= 0.5)} |"
    )
    print(
        f"| `/predict/batch`, 10,000 full JSON cases ({h['body_mb']:.1f} MB) | "
        f"{h['batch_json']:,.0f} cases/s | >= 50,000 | "
        f"{ok(h['batch_json'] >= GOALS['batch'])} |"
    )
    print(
        f"| `/predict/batch`, 10,000 CSV rows (preset + 2 columns) | "
        f"{h['batch_csv']:,.0f} cases/s | | |"
    )
    network_table(network_figures())


if __name__ == "__main__":
    main()
