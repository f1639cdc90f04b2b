"""Real processes of the service for the tests: API replicas (``squeal serve --workers 0``) and
worker hosts (``squeal worker``), each logging to a file of its own."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_until(condition: Callable[[], Any], what: str, deadline: float = 30) -> Any:
    """Poll ``condition`` until it gives something true; that, or AssertionError after
    ``deadline`` seconds."""
    end = time.monotonic() + deadline
    while True:
        found = condition()
        if found:
            return found
        if time.monotonic() > end:
            raise AssertionError(f"{what} within {deadline} s")
        time.sleep(0.05)


class Process:
    """One ``python -m service.cli`` process."""

    def __init__(self, name: str, args: list[str], env: dict[str, str], logs: Path) -> None:
        self.name = name
        self.args = args
        self.env = env
        self.log_path = logs / f"{name}.log"
        self.popen: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        log = open(self.log_path, "ab")  # noqa: SIM115  # the child writes it; closed at stop
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "service.cli", *self.args],
            cwd=ROOT,
            env={**os.environ, **self.env},
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        log.close()

    @property
    def pid(self) -> int:
        assert self.popen is not None
        return self.popen.pid

    def signal(self, sig: int) -> None:
        assert self.popen is not None
        self.popen.send_signal(sig)

    def stop(self) -> None:
        if self.popen is None:
            return
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGTERM)
            try:
                self.popen.wait(20)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(10)
        self.popen = None

    def kill(self) -> None:
        """SIGKILL, and wait for it to be reaped."""
        assert self.popen is not None
        self.popen.kill()
        self.popen.wait(10)

    def log_lines(self) -> list[dict[str, Any]]:
        """Its JSON log lines (others, such as a traceback's, left out)."""
        lines = []
        for text in self.log_path.read_text(errors="replace").splitlines():
            if text.startswith("{"):
                with contextlib.suppress(ValueError):
                    lines.append(json.loads(text))
        return lines


class Api(Process):
    def __init__(self, name: str, env: dict[str, str], logs: Path) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        args = ["serve", "--workers", "0", "--port", str(self.port), "--log-level", "info"]
        super().__init__(name, args, env, logs)

    def start(self) -> None:
        super().start()

        def healthy() -> bool:
            try:
                return httpx.get(f"{self.url}/health", timeout=1).status_code == 200
            except httpx.TransportError:
                return False

        wait_until(healthy, f"{self.name} answers /health", deadline=60)

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30)


class Worker(Process):
    def __init__(self, name: str, env: dict[str, str], logs: Path, concurrency: int = 1) -> None:
        args = ["worker", "--concurrency", str(concurrency), "--log-level", "info"]
        super().__init__(name, args, env, logs)


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"
