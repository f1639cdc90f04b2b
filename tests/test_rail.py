"""Rail parameters at the contact angle (A.1)."""

from __future__ import annotations

import numpy as np
import pytest

from domain.elementwise import elementwise
from domain.rail import rail_at_contact_angle


def test_stiffness_case_rail_at_016() -> None:
    # Source: Meehan (2020) §3.2: 76.3 kg and 1097 N·s/m at θ_c = 0.16 rad;
    # tolerance: the published rounding.
    mass = rail_at_contact_angle(57.6 * 1.35, 14.4 * 1.35, 0.16)
    damping = rail_at_contact_angle(2.21e4 * 0.05, 1.547e4 * 0.05, 0.16)
    assert mass == pytest.approx(76.3, abs=0.05)
    assert damping == pytest.approx(1097, abs=0.5)


def test_limits() -> None:
    assert rail_at_contact_angle(2.0, 5.0, 0.0) == pytest.approx(2.0)
    assert rail_at_contact_angle(2.0, 5.0, np.pi / 2) == pytest.approx(5.0)
    theta = np.linspace(0, np.pi / 2, 7)
    np.testing.assert_allclose(
        elementwise(rail_at_contact_angle, 2.0, 5.0, theta),
        2 * np.cos(theta) ** 2 + 5 * np.sin(theta) ** 2,
    )
