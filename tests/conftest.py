"""Shared builders: the published parameter sets as domain batches."""

from __future__ import annotations

import os
import tempfile
from collections.abc import AsyncIterator
from typing import Any

import httpx

# The service's job store and queue live in SQUEAL_DATA_DIR: keep the suite's out of the tree.
os.environ.setdefault("SQUEAL_DATA_DIR", tempfile.mkdtemp(prefix="squeal-test-"))

import numpy as np
import pytest

from domain.prediction import SquealCase


def table1(**overrides: Any) -> SquealCase:
    """Meehan (2020) Table 1, leading outer wheel, axial mode (q = θ_c), as a batch.

    Keyword overrides take the names of :class:`domain.prediction.SquealCase`; ``rail_scale``
    style multipliers are applied by the callers.
    """
    values: dict[str, Any] = dict(
        wheel_mass=74.5,
        wheel_damping=103.0,
        wheel_stiffness=3.57e9,
        sliding_direction=-1.0,
        rail_vertical_mass=57.6,
        rail_vertical_damping=2.21e4,
        rail_vertical_stiffness=2.754e9,
        rail_lateral_mass=14.4,
        rail_lateral_damping=1.547e4,
        rail_lateral_stiffness=6.885e8,
        contact_stiffness=1.12e9,
        normal_load=1000.0,
        contact_angle=0.0,
        static_friction=0.478,
        critical_creep=0.007,
        contact_parameter=2.733e5,
        angle_of_attack=0.016,
        rolling_speed=17.8,
        spl_offset=130.0,
    )
    values.update(overrides)
    values.setdefault("mode_angle", values["contact_angle"])
    return SquealCase.from_arrays(**values)


def stiffness_case(**overrides: Any) -> SquealCase:
    """§3.2 / Appendix A: rail masses x1.35, dampings x0.05, θ_c = 0.16 rad."""
    values: dict[str, Any] = dict(
        rail_vertical_mass=57.6 * 1.35,
        rail_lateral_mass=14.4 * 1.35,
        rail_vertical_damping=2.21e4 * 0.05,
        rail_lateral_damping=1.547e4 * 0.05,
        contact_angle=0.16,
    )
    values.update(overrides)
    return table1(**values)


def random_cases(rng: np.random.Generator, n: int) -> SquealCase:
    """Broad, physically plausible random batch (both wheels, all regimes)."""

    def u(a: float, b: float) -> np.ndarray:
        return rng.uniform(a, b, n)

    def lu(a: float, b: float) -> np.ndarray:
        return np.exp(rng.uniform(np.log(a), np.log(b), n))

    theta = u(0.0, 0.6)
    return SquealCase.from_arrays(
        wheel_mass=lu(30, 150),
        wheel_damping=lu(10, 1000),
        wheel_stiffness=lu(1e9, 1e10),
        sliding_direction=rng.choice([-1.0, 1.0], n),
        mode_angle=theta,
        rail_vertical_mass=lu(10, 100),
        rail_vertical_damping=lu(100, 3e4),
        rail_vertical_stiffness=lu(1e8, 5e9),
        rail_lateral_mass=lu(5, 50),
        rail_lateral_damping=lu(100, 3e4),
        rail_lateral_stiffness=lu(1e8, 5e9),
        contact_stiffness=lu(5e8, 2e9),
        normal_load=lu(500, 5e4),
        contact_angle=theta,
        static_friction=u(0.2, 0.6),
        critical_creep=u(0.003, 0.01),
        contact_parameter=lu(1e5, 1e6),
        angle_of_attack=u(0.001, 0.04),
        rolling_speed=u(5, 40),
        spl_offset=130.0,
    )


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
