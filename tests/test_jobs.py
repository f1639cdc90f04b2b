"""The simulation job lifecycle against a real `squeal serve` (API + Huey workers)."""

from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from domain.batch import CaseBatch
from domain.parameters import MEEHAN2020_STIFFNESS, MEEHAN2020_VISCOUS
from domain.simulation import simulate

pytestmark = pytest.mark.slow  # real servers and simulations

ROOT = Path(__file__).resolve().parents[1]
#: A run long enough to be caught running: the stiffness case for 60 s takes a few seconds.
LONG = {"preset": "meehan2020-stiffness", "simulation": {"duration": 60, "max_points": 100}}
SHORT = {"preset": "meehan2020-viscous", "simulation": {"duration": 1.5}}


class Server:
    def __init__(self, data_dir: Path, env: dict[str, str] | None = None) -> None:
        self.data_dir = data_dir
        self.env = env or {}
        self.process: subprocess.Popen[bytes] | None = None
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"

    def start(self) -> None:
        env = {
            **os.environ,
            "SQUEAL_DATA_DIR": str(self.data_dir),
            "SQUEAL_WORKERS": "2",
            **self.env,
        }
        self.log = open(self.data_dir / f"serve-{time.time_ns()}.log", "wb")  # noqa: SIM115
        self.process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "service.cli",
                "serve",
                "--port",
                str(self.port),
                "--log-level",
                "warning",
            ],
            cwd=ROOT,
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{self.url}/health", timeout=1).status_code == 200:
                    return
            except httpx.TransportError:
                time.sleep(0.1)
        raise RuntimeError("squeal serve did not start")

    def stop(self, sig: int = signal.SIGTERM) -> None:
        if self.process is not None:
            self.process.send_signal(sig)
            self.process.wait(30)
            self.process = None
            self.log.close()

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30)


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Server]:
    s = Server(tmp_path)
    s.start()
    yield s
    s.stop()


def processes_of(server: Server) -> list[int]:
    """Pids whose command line is this server's (the service and every child it forked)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if b"service.cli" in cmdline and str(server.port).encode() in cmdline:
                found.append(int(entry.name))
    return found


def submit(c: httpx.Client, body: dict[str, Any]) -> dict[str, Any]:
    r = c.post("/simulate", json=body)
    assert r.status_code == 202, r.text
    assert r.headers["location"] == f"/simulate/{r.json()['id']}"
    assert r.headers["retry-after"] == "1"
    return r.json()


def wait(
    c: httpx.Client, job_id: str, until: tuple[str, ...], deadline: float = 120
) -> dict[str, Any]:
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        job = c.get(f"/simulate/{job_id}").json()
        if job["status"] in until:
            return job
        time.sleep(0.05)
    raise AssertionError(f"job {job_id} not {until} within {deadline} s: {job}")


def wait_until(condition: Any, what: str, deadline: float = 10) -> None:
    """Poll ``condition`` until it holds, failing after ``deadline`` seconds."""
    end = time.monotonic() + deadline
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"{what} within {deadline} s")
        time.sleep(0.05)


def clean_run(preset: dict[str, Any], duration: float) -> float:
    """The velocity amplitude of an uninterrupted in-process run of the same case."""
    run = simulate(CaseBatch.from_case(preset), duration=duration)
    assert run is not None
    return run.velocity_amplitude


def test_submit_poll_result(server: Server) -> None:
    with server.client() as c:
        job = submit(c, {**SHORT, "id": "curve-9"})
        assert job["status"] == "queued" and job["result"] is None
        done = wait(c, job["id"], ("succeeded", "failed"))
        assert done["status"] == "succeeded", done["error"]
        assert job["case_id"] == done["case_id"] == "curve-9"  # the case's id, echoed
        result = done["result"]
        # Source: Meehan (2020) §3.1, Fig. 6a: 1102 Hz; tolerance 1 Hz.
        assert result["frequency"] == pytest.approx(1102, abs=1.0)
        # The job answers what the engine computes for that case (the engine itself is
        # checked against SciPy in test_simulation.py).
        assert result["velocity_amplitude"] == clean_run(MEEHAN2020_VISCOUS, 1.5)
        assert result["settled"] is True and done["progress"] == 1.0
        history = result["history"]
        assert 3000 <= len(history["time"]) <= 4000
        assert set(history) >= {
            "time",
            "wheel_velocity",
            "wheel_displacement",
            "rail_velocity",
            "rail_displacement",
            "normal_force",
            "friction_force",
            "creepage",
        }
        # The min/max decimation keeps the envelope: the extremes are the run's.
        assert max(history["wheel_velocity"]) >= result["peak_velocity"] * 0.999
        # The history alone, or the job without it.
        light = c.get(f"/simulate/{job['id']}", params={"history": "false"}).json()
        assert light["result"]["history"] is None
        assert light["result"]["velocity_amplitude"] == result["velocity_amplitude"]
        assert c.get(f"/simulate/{job['id']}/history").json() == history
        table = c.get(f"/simulate/{job['id']}/history", headers={"accept": "text/csv"})
        assert table.headers["content-type"].startswith("text/csv")
        lines = table.text.splitlines()
        assert lines[0].split(",")[:2] == ["time", "wheel_displacement"]
        assert len(lines) == len(history["time"]) + 1
        listed = c.get("/simulate", params={"limit": 5}).json()
        assert listed["total"] == 1 and listed["jobs"][0]["id"] == job["id"]
        assert "result" not in listed["jobs"][0]
        assert c.get("/simulate/nope").status_code == 404
        # Its plot: an SVG (the default) naming the job, its case and its axes; a PNG.
        plot = c.get(f"/simulate/{job['id']}/plot")
        assert plot.status_code == 200 and plot.headers["content-type"] == "image/svg+xml"
        ns = "{http://www.w3.org/2000/svg}"
        texts = ["".join(t.itertext()) for t in ET.fromstring(plot.content).iter(f"{ns}text")]
        title = next(t for t in texts if t.startswith(f"job {job['id'][:8]}, case curve-9"))
        assert "analytical" in title and "dB" in title
        for label in ("Wheel velocity ẏ_w [m/s]", "Creepage ξ [-]", "Time t [s]"):
            assert label in texts
        assert "Friction coefficient μ [-]" in texts and "analytical amplitude (23)" in texts
        png = c.get(f"/simulate/{job['id']}/plot", headers={"accept": "image/png"})
        assert png.content[:8] == b"\x89PNG\r\n\x1a\n"
        assert struct.unpack(">II", png.content[16:24])[0] == 800
        refused = c.get(f"/simulate/{job['id']}/plot", headers={"accept": "text/csv"})
        assert refused.status_code == 406 and "image/svg+xml" in refused.json()["detail"]


def test_cancel_running_and_queued(server: Server) -> None:
    with server.client() as c:
        first, second = submit(c, LONG), submit(c, LONG)
        third = submit(c, SHORT)  # both workers busy: this one waits in the queue
        wait(c, first["id"], ("running",))
        wait(c, second["id"], ("running",))
        queued = c.delete(f"/simulate/{third['id']}")
        assert queued.status_code == 202 and queued.json()["status"] == "cancelled"
        asked = time.monotonic()
        assert c.delete(f"/simulate/{first['id']}").status_code == 202
        ended = wait(c, first["id"], ("cancelled", "succeeded", "failed"), deadline=5)
        assert ended["status"] == "cancelled"
        assert time.monotonic() - asked < 1.0
        c.delete(f"/simulate/{second['id']}")
        wait(c, second["id"], ("cancelled",), deadline=5)
        # The queue is first in, first out: once a job submitted after the cancelled one has
        # run, the workers have passed the cancelled one by.
        later = submit(c, SHORT)
        assert wait(c, later["id"], ("succeeded", "failed"))["status"] == "succeeded"
        never = c.get(f"/simulate/{third['id']}").json()
        assert never["status"] == "cancelled" and never["started_at"] is None
        assert c.delete(f"/simulate/{third['id']}").status_code == 409


def test_restart_keeps_jobs(server: Server) -> None:
    with server.client() as c:
        job = submit(c, SHORT)
        done = wait(c, job["id"], ("succeeded",))
    server.stop()
    server.start()
    with server.client() as c:
        again = c.get(f"/simulate/{job['id']}").json()
    assert again == done


def test_kill_9_mid_run_then_restart_completes(server: Server) -> None:
    with server.client() as c:
        job = submit(c, {**LONG, "simulation": {"duration": 20, "max_points": 100}})
        queued = submit(c, SHORT)
        running = wait(c, job["id"], ("running",))
        assert running["started_at"] is not None
        # Mid-run: some progress written, far from the end.
        wait_until(
            lambda: c.get(f"/simulate/{job['id']}").json()["progress"] > 0, "progress reported"
        )
    server.stop(signal.SIGKILL)
    # The workers die with their parent (PR_SET_PDEATHSIG).
    wait_until(lambda: not processes_of(server), "no worker outlives the killed service")
    server.start()
    with server.client() as c:
        done = wait(c, job["id"], ("succeeded", "failed"), deadline=180)
        assert done["status"] == "succeeded", done["error"]
        # The re-run from the start gives the result of a clean, uninterrupted run.
        assert done["result"]["velocity_amplitude"] == clean_run(MEEHAN2020_STIFFNESS, 20)
        other = wait(c, queued["id"], ("succeeded", "failed"), deadline=60)
        assert other["status"] == "succeeded"


def test_stop_leaves_no_process(server: Server) -> None:
    assert len(processes_of(server)) >= 4  # API, consumer, scheduler, 2 workers
    server.stop()
    wait_until(lambda: not processes_of(server), "every process of the service ends")
    server.start()


def test_cli_simulate(
    server: Server, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import io
    import json

    from service.cli import main

    monkeypatch.setattr("sys.stdin", io.StringIO(""))
    args = ["simulate", "--preset", "meehan2020-viscous", "--url", server.url, "--duration", "0.5"]
    assert main(args) == 0
    job = json.loads(capsys.readouterr().out)
    assert job["status"] == "succeeded" and "history" not in job["result"]
    assert job["result"]["frequency"] == pytest.approx(1102, abs=1.0)
    assert main([*args, "--no-wait"]) == 0
    job_id = capsys.readouterr().out.strip()
    with server.client() as c:
        assert wait(c, job_id, ("succeeded",))["id"] == job_id


def _serve_once(data_dir: Path, port: int) -> subprocess.CompletedProcess[bytes]:
    env = {**os.environ, "SQUEAL_DATA_DIR": str(data_dir), "SQUEAL_WORKERS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "service.cli", "serve", "--port", str(port)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        timeout=60,
    )


def test_a_second_server_on_a_served_data_directory_refuses_and_touches_nothing(
    server: Server,
) -> None:
    with server.client() as c:
        job = submit(c, LONG)
        running = wait(c, job["id"], ("running",))
        second = _serve_once(server.data_dir, Server(server.data_dir).port)
        assert second.returncode == 4
        assert b"already served" in second.stderr and b"Traceback" not in second.stderr
        # The first server's running job was not queued again by the second's recovery.
        now = c.get(f"/simulate/{job['id']}").json()
        assert now["status"] == "running" and now["started_at"] == running["started_at"]
        c.delete(f"/simulate/{job['id']}")
        wait(c, job["id"], ("cancelled",), deadline=5)


def test_a_start_that_cannot_listen_runs_no_recovery(tmp_path: Path) -> None:
    from service.jobs.databases import SqliteDatabase
    from service.jobs.leases import node
    from service.jobs.store import SqlJobStore

    store = SqlJobStore(SqliteDatabase(tmp_path / "squeal.db"))
    job = store.create({"case": {}, "simulation": {}})
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True
    )
    # As if its server had been killed mid-run: its holder's process is gone.
    assert store.claim(job.id, f"{node()}/{int(gone.stdout)}", lease=600) is not None
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        result = _serve_once(tmp_path, busy.getsockname()[1])
    assert result.returncode == 4 and b"cannot listen" in result.stderr
    after = store.get(job.id)
    assert after is not None and after.status == "running"  # recovery did not run


def test_ready_once_the_workers_have_their_kernel(server: Server) -> None:
    with server.client() as c:
        wait_until(lambda: c.get("/ready").status_code == 200, "the workers ready", deadline=60)
        body = c.get("/ready").json()
        assert body["status"] == "ready" and body["workers_ready_at"]


def test_a_worker_killed_mid_job_is_run_again_and_the_service_runs_on(server: Server) -> None:
    from service.jobs.databases import SqliteDatabase
    from service.jobs.store import SqlJobStore

    store = SqlJobStore(SqliteDatabase(server.data_dir / "squeal.db"))
    body = {**LONG, "simulation": {"duration": 5, "max_points": 100}}
    with server.client() as c:
        job = submit(c, body)
        wait(c, job["id"], ("running",))
        stored = store.get(job["id"])
        assert stored is not None and stored.lease_holder is not None
        pid = int(stored.lease_holder.rsplit("/", 1)[1])
        assert pid in processes_of(server)
        os.kill(pid, signal.SIGKILL)  # as the kernel's OOM killer would
        # Its lease is not yet out, but its holder is gone from this host: run again at once
        # by the worker Huey's consumer puts in its place.
        ended = wait(c, job["id"], ("succeeded", "failed", "cancelled"), deadline=120)
        assert ended["status"] == "succeeded" and ended["attempts"] == 2, ended
        assert ended["result"]["velocity_amplitude"] == clean_run(MEEHAN2020_STIFFNESS, 5)
        after = submit(c, SHORT)
        assert wait(c, after["id"], ("succeeded", "failed"))["status"] == "succeeded"


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def test_only_the_api_holds_the_listening_socket(server: Server) -> None:
    port = f"{server.port:04X}"
    listening = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[1].endswith(f":{port}") and fields[3] == "0A":  # 0A: LISTEN
                listening.add(fields[9])
    assert listening
    assert server.process is not None
    api = server.process.pid
    assert listening <= _socket_inodes(api)
    others = [pid for pid in processes_of(server) if pid != api]
    assert len(others) >= 3  # consumer, scheduler, workers
    for pid in others:
        assert not listening & _socket_inodes(pid), f"process {pid} holds the API's socket"


def _closed_within(sock: socket.socket, deadline: float) -> float:
    """Seconds until the server closes ``sock`` (reading whatever it sends first)."""
    started = time.monotonic()
    sock.settimeout(deadline)
    while sock.recv(4096):
        pass
    return time.monotonic() - started


def _response(sock: socket.socket) -> bytes:
    """One whole HTTP response (head and Content-Length body) read from ``sock``."""
    sock.settimeout(5)
    data = b""
    while b"\r\n\r\n" not in data:
        data += sock.recv(4096)
    head, _, body = data.partition(b"\r\n\r\n")
    length = next(
        int(line.split(b":")[1])
        for line in head.split(b"\r\n")
        if line.lower().startswith(b"content-length")
    )
    while len(body) < length:
        body += sock.recv(4096)
    return head


def test_late_request_heads_are_cut_off(tmp_path: Path) -> None:
    server = Server(tmp_path, {"SQUEAL_HEADER_TIMEOUT": "1", "SQUEAL_KEEP_ALIVE_TIMEOUT": "30"})
    server.start()
    try:
        address = ("127.0.0.1", server.port)
        with socket.create_connection(address) as silent:
            assert _closed_within(silent, 10) < 3  # opened, nothing sent
        with socket.create_connection(address) as slow:
            slow.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n")  # the head never ends
            assert _closed_within(slow, 10) < 3
        with socket.create_connection(address) as kept:
            kept.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n")
            assert _response(kept).startswith(b"HTTP/1.1 200")
            # Kept alive (30 s) while idle; the next request's head has its own second.
            kept.settimeout(1.5)  # longer than the head deadline: idle is not late
            with pytest.raises(TimeoutError):
                kept.recv(1)
            kept.sendall(b"GET /health HTTP/1.1\r\n")
            assert _closed_within(kept, 10) < 3
        with socket.create_connection(address) as pipelined:
            # A second head, pipelined behind the first request, has its own deadline.
            pipelined.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\nGET /heal")
            assert _response(pipelined).startswith(b"HTTP/1.1 200")
            assert _closed_within(pipelined, 10) < 3
        with socket.create_connection(address) as early:
            # Answered (415) before its body is read: the rest of the body is no late head.
            early.sendall(
                b"POST /predict HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
                b"Content-Length: 100\r\n\r\npreset"
            )
            assert _response(early).startswith(b"HTTP/1.1 415")
            early.sendall(b",wheel.mass")
            early.settimeout(1.5)
            with pytest.raises(TimeoutError):
                early.recv(1)
        # A request whose head arrives in time is answered as ever, byte by byte.
        with socket.create_connection(address) as steady:
            for byte in b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n":
                steady.sendall(bytes([byte]))
            assert _response(steady).startswith(b"HTTP/1.1 200")
    finally:
        server.stop()
