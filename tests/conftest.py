"""Shared builders (the published parameter sets as domain batches) and fixtures."""

from __future__ import annotations

import os
from collections.abc import AsyncIterator, Callable, Iterator
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import settings

from domain.batch import CaseBatch
from domain.parameters import MEEHAN2020, MEEHAN2020_STIFFNESS

# Property tests draw the same examples on every run: a failure reproduces.
settings.register_profile("fixed", derandomize=True, deadline=None)
settings.load_profile("fixed")


def table1(**overrides: Any) -> CaseBatch:
    """Meehan (2020) Table 1 (:data:`domain.parameters.MEEHAN2020`: leading outer wheel,
    axial mode q = θ_c), fields overridden by the names of :class:`domain.batch.CaseBatch`."""
    return CaseBatch.from_case(MEEHAN2020, **overrides)


def stiffness_case(**overrides: Any) -> CaseBatch:
    """§3.2 / Appendix A (:data:`domain.parameters.MEEHAN2020_STIFFNESS`): rail masses x1.35,
    dampings x0.05, θ_c = 0.16 rad."""
    return CaseBatch.from_case(MEEHAN2020_STIFFNESS, **overrides)


#: The domain of random_cases, drawn in this order: (field, scale, low, high); "log" draws
#: log-uniformly, "sign" picks d_w = ±1.
RANDOM_DOMAIN: tuple[tuple[str, str, float, float], ...] = (
    ("wheel_mass", "log", 30, 150),
    ("wheel_damping", "log", 10, 1000),
    ("wheel_stiffness", "log", 1e9, 1e10),
    ("sliding_direction", "sign", -1, 1),
    ("rail_vertical_mass", "log", 10, 100),
    ("rail_vertical_damping", "log", 100, 3e4),
    ("rail_vertical_stiffness", "log", 1e8, 5e9),
    ("rail_lateral_mass", "log", 5, 50),
    ("rail_lateral_damping", "log", 100, 3e4),
    ("rail_lateral_stiffness", "log", 1e8, 5e9),
    ("contact_stiffness", "log", 5e8, 2e9),
    ("normal_load", "log", 500, 5e4),
    ("static_friction", "uniform", 0.2, 0.6),
    ("critical_creep", "uniform", 0.003, 0.01),
    ("contact_parameter", "log", 1e5, 1e6),
    ("angle_of_attack", "uniform", 0.001, 0.04),
    ("rolling_speed", "uniform", 5, 40),
)


def random_cases(rng: np.random.Generator, n: int) -> CaseBatch:
    """Broad, physically plausible random batch (both wheels, all regimes; axial modes at
    contact angles up to 0.6 rad)."""
    theta = rng.uniform(0.0, 0.6, n)
    values: dict[str, Any] = {"mode_angle": theta, "contact_angle": theta, "spl_offset": 130.0}
    for name, scale, low, high in RANDOM_DOMAIN:
        if scale == "sign":
            values[name] = rng.choice([-1.0, 1.0], n)
        elif scale == "log":
            values[name] = np.exp(rng.uniform(np.log(low), np.log(high), n))
        else:
            values[name] = rng.uniform(low, high, n)
    return CaseBatch.from_arrays(**values)


@pytest.fixture(scope="session", autouse=True)
def _data_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The in-process service's job store and queue live in a temporary data directory."""
    from service.jobs.huey_app import job_queue
    from service.jobs.store import job_store
    from service.settings import get_settings

    previous = os.environ.get("SQUEAL_DATA_DIR")
    os.environ["SQUEAL_DATA_DIR"] = str(tmp_path_factory.mktemp("data"))
    for cached in (get_settings, job_store, job_queue):
        cached.cache_clear()
    yield
    if previous is None:
        os.environ.pop("SQUEAL_DATA_DIR", None)
    else:
        os.environ["SQUEAL_DATA_DIR"] = previous
    for cached in (get_settings, job_store, job_queue):
        cached.cache_clear()


#: Sets a ``SQUEAL_*`` setting for one test: ``setting("max_job_steps", "1000")``.
Setting = Callable[[str, str], None]


@pytest.fixture
def setting(monkeypatch: pytest.MonkeyPatch) -> Iterator[Setting]:
    """Change settings for one test; the service re-reads them, and they are restored after."""
    from service.settings import get_settings

    def change(name: str, value: str) -> None:
        monkeypatch.setenv(f"SQUEAL_{name.upper()}", value)
        get_settings.cache_clear()

    yield change
    monkeypatch.undo()  # before the cache is cleared, so that it is re-read without them
    get_settings.cache_clear()


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
async def client() -> AsyncIterator[httpx.AsyncClient]:
    """httpx against the ASGI app in process."""
    from service.main import app

    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://test") as c:
        yield c


# ------------------------------------------------------------------ real servers

#: The servers the backend tests run against: .ci/run sets both (CI runs beside a PostgreSQL
#: and a Redis); elsewhere those tests skip, saying why.
POSTGRES_URL = os.environ.get("SQUEAL_TEST_POSTGRES_URL")
REDIS_URL = os.environ.get("SQUEAL_TEST_REDIS_URL")

NO_POSTGRES = "SQUEAL_TEST_POSTGRES_URL is unset: no PostgreSQL to test against (.ci/run sets it)"
NO_REDIS = "SQUEAL_TEST_REDIS_URL is unset: no Redis to test against (.ci/run sets it)"


def with_schema(url: str, schema: str) -> str:
    """A libpq URL whose sessions use ``schema`` (search_path) alone."""
    return f"{url}{'&' if '?' in url else '?'}options=-csearch_path%3D{schema}"


@pytest.fixture
def postgres_url() -> Iterator[str]:
    """A PostgreSQL URL of a schema of this test's own, dropped after it."""
    if not POSTGRES_URL:
        pytest.skip(NO_POSTGRES)
    import uuid

    import psycopg

    schema = f"squeal_test_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(POSTGRES_URL, autocommit=True) as db:
        db.execute(f"create schema {schema}")
    yield with_schema(POSTGRES_URL, schema)
    with psycopg.connect(POSTGRES_URL, autocommit=True) as db:
        db.execute(f"drop schema {schema} cascade")


_redis_databases = iter(range(1_000_000))


@pytest.fixture
def redis_url() -> Iterator[str]:
    """A Redis URL of a database of this test's own (1–15 in turn, emptied before and after;
    database 0 is left alone)."""
    if not REDIS_URL:
        pytest.skip(NO_REDIS)
    import redis

    base = REDIS_URL.rstrip("/")
    if base.rsplit("/", 1)[-1].isdigit():  # a database given in the URL: ours replaces it
        base = base.rsplit("/", 1)[0]
    url = f"{base}/{1 + next(_redis_databases) % 15}"
    client = redis.Redis.from_url(url)
    client.flushdb()
    yield url
    client.flushdb()
    client.close()
