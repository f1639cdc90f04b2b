"""de Beer creep curve (5) and the bilinear tuning (35)."""

from __future__ import annotations

import numpy as np
import pytest

from domain.creep import (
    analytical_contact_parameter,
    bilinear_friction,
    bilinear_slopes,
    de_beer_friction,
    nominal_creepage,
)
from domain.elementwise import elementwise

TABLE1 = dict(
    static_friction=0.478, contact_parameter=2.733e5, normal_load=1000.0, rolling_speed=17.8
)


def test_bilinear_slopes_table1() -> None:
    # Source: Meehan (2020) Table 1, k_z1 = 0.380, k_z2 = -0.030 at θ_c = 0 (docs/MODEL.md §8);
    # tolerance: half a unit of the published third decimal.
    creep = bilinear_slopes(nominal_creepage(0.016, 0.0), 0.007, **TABLE1)
    assert creep.slip_slope == pytest.approx(0.380, abs=5e-4)
    assert creep.sliding_slope == pytest.approx(-0.030, abs=5e-4)
    # docs/MODEL.md §8 "this reading": 0.3801, -0.0301.
    assert creep.slip_slope == pytest.approx(0.3801, abs=5e-5)
    assert creep.sliding_slope == pytest.approx(-0.0301, abs=5e-5)


def test_de_beer_is_odd_and_saturates() -> None:
    xi = np.linspace(1e-5, 0.2, 500)
    args = tuple(TABLE1.values())
    mu = elementwise(de_beer_friction, xi, *args)
    np.testing.assert_allclose(elementwise(de_beer_friction, -xi, *args), -mu, rtol=0, atol=0)
    assert de_beer_friction(0.0, **TABLE1) == 0.0
    # g(u) reaches 1 at u = 3 continuously: u - u²/3 + u³/27 = 1 there.
    xi3 = 3 * 1000.0 / 2.733e5
    below, above = elementwise(de_beer_friction, [xi3 * (1 - 1e-9), xi3 * (1 + 1e-9)], *args)
    assert below == pytest.approx(above, rel=1e-7)
    # Falling friction beyond the peak: the negative slope that drives squeal.
    assert np.all(np.diff(elementwise(de_beer_friction, np.linspace(0.02, 0.1, 50), *args)) < 0)


def test_bilinear_curve_meets_de_beer_at_both_tuning_points() -> None:
    # (35) makes the bilinear curve pass through μ(ξ_c) and μ(2ξ_o − ξ_c).
    args = tuple(TABLE1.values())
    xo = np.array([0.009, 0.016, 0.03])
    kz1, kz2 = elementwise(bilinear_slopes, xo, 0.007, *args)
    for point in (np.full(3, 0.007), 2 * xo - 0.007):
        np.testing.assert_allclose(
            elementwise(bilinear_friction, point, kz1, kz2, 0.007),
            elementwise(de_beer_friction, point, *args),
            rtol=1e-12,
        )


def test_degenerate_secant_is_the_tangent() -> None:
    at = bilinear_slopes(0.007, 0.007, **TABLE1).sliding_slope
    near = bilinear_slopes(0.007 * (1 + 1e-5), 0.007, **TABLE1).sliding_slope
    assert np.isfinite(at)
    assert at == pytest.approx(near, rel=1e-3)


def test_analytical_contact_parameter_normalises_the_bilinear_slope() -> None:
    # docs/MODEL.md §4 Reading: k_z3a is what makes N dμ/dξ = k_z k_z3a on the bilinear curve
    # (15), in both regions; checked against the curve's numerical slope.
    creep = bilinear_slopes(0.016, 0.007, **TABLE1)
    kz3a = analytical_contact_parameter(1000.0, 0.007)
    step = 1e-7
    for xi, k_z in ((0.003, creep.slip_slope), (0.012, creep.sliding_slope)):
        ahead = bilinear_friction(xi + step, *creep, 0.007)
        slope = (ahead - bilinear_friction(xi - step, *creep, 0.007)) / (2 * step)
        assert 1000.0 * slope == pytest.approx(k_z * kz3a, rel=1e-6)
