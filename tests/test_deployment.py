"""The deployment files, checked as far as a machine without a Docker engine can: the compose
file's structure and every command and setting it gives, and the Dockerfile's build context,
from which the service must install and start."""

from __future__ import annotations

import fnmatch
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest
import yaml

from service.cli import build_parser
from service.settings import Settings

ROOT = Path(__file__).resolve().parents[1]

#: The Compose Specification's top-level and service keys this file may use
#: (compose-spec.io: "Services top-level elements"; extensions are x-*).
TOP_LEVEL = {"name", "services", "volumes", "networks", "configs", "secrets"}
SERVICE_KEYS = {
    "build",
    "image",
    "command",
    "entrypoint",
    "environment",
    "depends_on",
    "healthcheck",
    "ports",
    "volumes",
    "restart",
    "hostname",
    "deploy",
}
HEALTHCHECK_KEYS = {"test", "interval", "timeout", "retries", "start_period", "disable"}
DEPENDS_CONDITIONS = {"service_started", "service_healthy", "service_completed_successfully"}
DURATION = re.compile(r"^\d+(\.\d+)?(us|ms|s|m|h)$")


@pytest.fixture(scope="module")
def compose() -> dict[str, Any]:
    loaded: dict[str, Any] = yaml.safe_load((ROOT / "compose.yaml").read_text())
    return loaded


def test_the_compose_file_uses_only_the_specifications_keys(compose: dict[str, Any]) -> None:
    assert {k for k in compose if not k.startswith("x-")} <= TOP_LEVEL
    for name, service in compose["services"].items():
        assert set(service) <= SERVICE_KEYS, name
        health = service["healthcheck"]  # every service has one
        assert set(health) <= HEALTHCHECK_KEYS, name
        assert health["test"][0] in ("CMD", "CMD-SHELL"), name
        for key in ("interval", "timeout", "start_period"):
            if key in health:
                assert DURATION.match(health[key]), (name, key)
        for needed, how in service.get("depends_on", {}).items():
            assert needed in compose["services"] and how["condition"] in DEPENDS_CONDITIONS
        for port in service.get("ports", []):
            assert re.fullmatch(r"\d+:\d+", port), (name, port)
    for volume in (v for s in compose["services"].values() for v in s.get("volumes", [])):
        assert volume.split(":")[0] in compose.get("volumes", {}), volume


def test_the_compose_file_runs_two_apis_two_workers_redis_and_postgresql(
    compose: dict[str, Any],
) -> None:
    services = compose["services"]
    roles = {name: s["command"][:2] for name, s in services.items() if s.get("build") == "."}
    assert sorted(roles.values()) == [["squeal", "serve"]] * 2 + [["squeal", "worker"]] * 2
    parser = build_parser()
    for name, role in roles.items():
        command = services[name]["command"]
        args = parser.parse_args(command[1:])  # a command the CLI takes
        if role == ["squeal", "serve"]:
            assert args.workers == 0, "an API replica runs no workers"
        # Every replica and worker reaches the same queue and store, by the services' names.
        env = services[name]["environment"]
        assert env["SQUEAL_QUEUE_URL"].startswith("redis://redis:6379/")
        assert env["SQUEAL_STORE_URL"].startswith("postgresql://")
        assert "@postgres:5432/" in env["SQUEAL_STORE_URL"]
        fields = {f"SQUEAL_{f.upper()}" for f in Settings.model_fields}
        assert set(env) <= fields, "every variable is a setting of the service"
        assert {"redis", "postgres"} <= set(services[name]["depends_on"])
    assert services["redis"]["image"].startswith("redis:")
    assert services["postgres"]["image"].startswith("postgres:")
    # The store's credentials are the PostgreSQL service's own.
    pg = services["postgres"]["environment"]
    store = services["api-1"]["environment"]["SQUEAL_STORE_URL"]
    assert (
        store
        == f"postgresql://{pg['POSTGRES_USER']}:{pg['POSTGRES_PASSWORD']}@postgres:5432/{pg['POSTGRES_DB']}"
    )
    # Worker hosts are told apart in the leases by their host names.
    hosts = [services[n]["hostname"] for n, r in roles.items() if r[1] == "worker"]
    assert len(set(hosts)) == len(hosts)
    worker_check = services["worker-1"]["healthcheck"]["test"]
    assert parser.parse_args(worker_check[2:]).func.__name__ == "_check_worker"


def _instructions() -> list[tuple[str, str]]:
    lines, joined = [], ""
    for line in (ROOT / "Dockerfile").read_text().splitlines():
        if line.lstrip().startswith("#") or not line.strip():
            continue
        joined += line.rstrip("\\").rstrip() + " "
        if not line.rstrip().endswith("\\"):
            word, _, rest = joined.strip().partition(" ")
            lines.append((word.upper(), rest.strip()))
            joined = ""
    return lines


def _ignored(path: str, patterns: list[str]) -> bool:
    return any(
        fnmatch.fnmatch(path, p)
        or fnmatch.fnmatch(path, f"{p}/*")
        or fnmatch.fnmatch(Path(path).name, p.removeprefix("**/"))
        for p in patterns
    )


def build_context(into: Path) -> list[str]:
    """The files the Dockerfile's COPY instructions take (minus .dockerignore), copied into
    ``into`` as the image's /app; their sources."""
    patterns = [p.strip() for p in (ROOT / ".dockerignore").read_text().splitlines() if p.strip()]
    sources = []
    for word, rest in _instructions():
        if word != "COPY":
            continue
        *froms, dest = rest.split()
        for source in froms:
            assert (ROOT / source).exists(), f"COPY {source}: no such path"
            assert not _ignored(source, patterns), f"COPY {source} is in .dockerignore"
            sources.append(source)
            target = into / (source if dest.endswith("/") else dest.removeprefix("./"))
            if (ROOT / source).is_dir():
                shutil.copytree(
                    ROOT / source,
                    target,
                    ignore=lambda d, names: [n for n in names if _ignored(n, patterns)],
                )
            else:
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(ROOT / source, target)
    return sources


def test_the_dockerfile_copies_what_exists_and_runs_a_command_the_cli_takes() -> None:
    instructions = dict(_instructions())
    assert instructions["FROM"].startswith("python:3.11")
    cmd = yaml.safe_load(instructions["CMD"])  # the JSON form
    build_parser().parse_args(cmd[1:])
    assert "squeal warmup" in instructions["RUN"]  # the kernels compiled into the image


@pytest.mark.slow
def test_the_service_installs_and_starts_from_exactly_the_build_context(
    tmp_path: Path,
) -> None:
    app = tmp_path / "app"
    build_context(app)
    # The package builds from those files alone, with its modules and its command.
    wheels = tmp_path / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(wheels),
            str(app),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("squeal-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "service/main.py" in names and "domain/simulation.py" in names
    assert "service/jobs/migrations.py" in names
    entry = next(n for n in names if n.endswith("entry_points.txt"))
    assert "squeal = service.cli:main" in zipfile.ZipFile(wheel).read(entry).decode()
    # And its app answers from them: this venv's dependencies, none of the checkout's files
    # (an app built and asked in process; `squeal serve` would also compile the kernels for
    # this new path, minutes of both cores).
    env = {**os.environ, "PYTHONPATH": str(app), "SQUEAL_DATA_DIR": str(tmp_path / "data")}
    env.pop("SQUEAL_STORE_URL", None)
    env.pop("SQUEAL_QUEUE_URL", None)
    probe = (
        "import service, fastapi.testclient as t; from service.main import app; "
        "c = t.TestClient(app); "
        "print(service.__file__, c.get('/health').status_code, "
        "'/campaigns' in c.get('/openapi.json').json()['paths'])"
    )
    ran = subprocess.run(
        [sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert ran.returncode == 0, ran.stderr
    where, health, campaigns = ran.stdout.split()
    assert Path(where).is_relative_to(app) and health == "200" and campaigns == "True"
    help_text = subprocess.run(
        [sys.executable, "-m", "service.cli", "worker", "--help"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "--concurrency" in help_text
