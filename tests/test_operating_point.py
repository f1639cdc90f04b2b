"""The exact linearisation at the operating point: its exponents against numpy's eigenvalues
of the state matrix, the creep slope against differences of the curve, and the verdicts."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import random_cases, table1
from domain.creep import bilinear_friction, de_beer_friction, de_beer_slope
from domain.elementwise import elementwise
from domain.linearisation import linearise
from domain.operating_point import quartic_exponents
from domain.prediction import ScopeWarning, predict


def _state_eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    A = np.zeros((n, 4, 4))
    A[:, 0:2, 2:4] = np.eye(2)
    A[:, 2:4, 0:2] = -np.linalg.solve(M, K)
    A[:, 2:4, 2:4] = -np.linalg.solve(M, C)
    return np.linalg.eigvals(A)


def _matched(n: int, seed: int) -> object:
    """Random leading outer wheels with the rail tuned to the wheel (ω_r within 2 % of
    ω_w) and lightly damped: stiffness coupling and near-double roots, where Newton's starts
    can meet (the fallback's cases)."""
    rng = np.random.default_rng(seed)
    base = random_cases(rng, n)
    wheel = (base.wheel_stiffness / base.wheel_mass) * rng.uniform(0.98, 1.02, n)
    return replace(
        base,
        sliding_direction=np.full(n, -1.0),
        rail_vertical_mass=(base.rail_vertical_stiffness + base.contact_stiffness) / wheel,
        rail_lateral_mass=(base.rail_lateral_stiffness + base.contact_stiffness) / wheel,
        rail_vertical_damping=base.rail_vertical_damping * 0.05,
        rail_lateral_damping=base.rail_lateral_damping * 0.05,
    )


@pytest.mark.parametrize("batch", ["random", "matched"])
def test_exponents_are_the_eigenvalues_of_the_state_matrix(batch: str) -> None:
    cases = (
        random_cases(np.random.default_rng(21), 4000) if batch == "random" else _matched(4000, 22)
    )
    op = linearise(cases).operating_point  # type: ignore[arg-type]
    eig = _state_eigenvalues(op.mass, op.damping, op.stiffness)
    s = op.exponents
    # Each exponent is an eigenvalue, the two are different eigenvalues of the upper
    # half-plane, and the fastest is the fastest of all four.
    # Near-double roots (matched modes) are ill-conditioned for numpy as for Newton: 1e-8.
    tolerance = 1e-9 if batch == "random" else 1e-8
    distance = np.abs(eig[:, :, None] - s[:, None, :]).min(axis=1)
    assert (distance <= tolerance * np.abs(s)).all()
    assert (s.imag > 0).all() and (np.abs(s[:, 0] - s[:, 1]) > 1e-6 * np.abs(s).max(1)).all()
    fastest = op.pick(op.growth_rates)
    assert (np.abs(fastest - eig.real.max(axis=1)) <= tolerance * np.abs(s).max(axis=1)).all()
    if batch == "matched":
        stiffness = linearise(cases).modes.regime == 2  # type: ignore[arg-type]
        assert stiffness.mean() > 0.2  # the batch does exercise stiffness coupling


def test_heavily_damped_exponents_are_the_eigenvalues_of_the_state_matrix() -> None:
    # Dampers far beyond a case's own (the mitigation levers' far ends): the closed-form
    # starts are far from the roots and some modes are overdamped (real roots), which the
    # roots from the uncoupled modes' starts, or the state matrix, give.
    rng = np.random.default_rng(23)
    base = random_cases(rng, 3000)
    factor = np.exp(rng.uniform(0.0, np.log(450.0), 3000))
    cases = replace(
        base,
        wheel_damping=np.exp(rng.uniform(np.log(10.0), np.log(1e6), 3000)),
        rail_vertical_damping=base.rail_vertical_damping * factor,
        rail_lateral_damping=base.rail_lateral_damping * factor,
        rolling_speed=np.exp(rng.uniform(np.log(0.1), np.log(150.0), 3000)),
    )
    op = linearise(cases).operating_point
    eig = _state_eigenvalues(op.mass, op.damping, op.stiffness)
    s = op.exponents
    finite = np.isfinite(s).all(axis=1)
    assert finite.all()
    eig, s = eig[finite], s[finite]
    distance = np.abs(eig[:, :, None] - s[:, None, :]).min(axis=1)
    assert (distance <= 1e-8 * np.abs(eig).max(axis=1)[:, None]).all()
    # Where every root is oscillatory, the verdict's is the fastest of all four (an
    # overdamped mode's exponent is its root nearest the mode's start).
    real = (np.abs(eig.imag) <= 1e-9 * np.abs(eig)).any(axis=1)
    fastest = op.pick(op.growth_rates)[finite]
    scale = np.abs(eig).max(axis=1)
    close = np.abs(fastest - eig.real.max(axis=1)) <= 1e-8 * scale
    assert close[~real].all()
    assert real.mean() > 0.05  # the batch does reach overdamped modes


@pytest.mark.slow  # a long-double reference over 3,000 cases: 5 s, a quarter of test-fast
def test_near_critical_damping_tells_real_roots_from_complex_ones() -> None:
    # A growing wheel mode within 1e-9 to 1e-3 of critical damping (negative creep damping),
    # weakly coupled: its roots are a real pair or a complex pair of tiny frequency. Whether
    # the fastest is real (non-oscillatory growth) must be the long-double roots' answer.
    rng = np.random.default_rng(3)
    wrong = 0
    for _ in range(3000):
        aw = -2.0 * (1 + 10 ** rng.uniform(-9, -3) * rng.choice([-1, 1]))
        br, ar = 10 ** rng.uniform(-0.3, 0.3), 10 ** rng.uniform(-3, -1)
        kappa = 10 ** rng.uniform(-9, -4) * rng.choice([-1, 1])
        e = quartic_exponents(
            1.0, aw, 1.0, 1.0, ar, br, kappa, complex(-aw / 2, 1e-3), 1j * np.sqrt(br) - ar / 2
        )
        coefficients = np.polymul([1, aw, 1.0], [1, ar, br])
        coefficients[-1] -= kappa
        roots = np.roots(coefficients).astype(np.clongdouble)
        a = [np.longdouble(v) for v in (aw, 1.0, ar, br, kappa)]
        for _ in range(100):  # Newton in long double to the roots' full accuracy
            qw, qr = (roots + a[0]) * roots + a[1], (roots + a[2]) * roots + a[3]
            dp = (2 * roots + a[0]) * qr + (2 * roots + a[2]) * qw
            roots = roots - np.where(dp != 0, (qw * qr - a[4]) / np.where(dp != 0, dp, 1), 0)
        fastest = roots.astype(complex)[np.argmax(roots.real)]
        real = abs(fastest.imag) <= 1e-9 * abs(fastest) and fastest.real > 0
        wrong += bool(e.non_oscillatory) != real
    assert wrong == 0


def test_de_beer_slope_is_the_derivative_of_the_curve() -> None:
    xi = np.concatenate([np.linspace(1e-4, 0.05, 400), -np.linspace(1e-4, 0.05, 50)])
    args = (0.478, 2.733e5, 1000.0, 17.8)
    h = 1e-7
    ahead, behind = (elementwise(de_beer_friction, xi + d, *args) for d in (h, -h))
    numeric = (ahead - behind) / (2 * h)
    np.testing.assert_allclose(elementwise(de_beer_slope, xi, *args), numeric, rtol=1e-6, atol=1e-6)
    # At rest the slope is μ_s k_z3 / N: the curve's initial slope.
    assert float(de_beer_slope(0.0, *args)) == pytest.approx(0.478 * 2.733e5 / 1000.0)


def test_given_bilinear_slopes_make_the_bilinear_curve_the_cases() -> None:
    case = table1(contact_angle=0.2, slip_slope=0.35, sliding_slope=-0.05)
    op = linearise(case).operating_point
    xi_o = 0.016 / np.cos(0.2)
    assert float(op.friction[0]) == pytest.approx(bilinear_friction(xi_o, 0.35, -0.05, 0.007))
    assert float(op.creep_slope[0]) == pytest.approx(-0.05 / 0.007)
    # Without them, the de Beer curve.
    plain = linearise(table1(contact_angle=0.2)).operating_point
    assert float(plain.creep_slope[0]) == pytest.approx(
        float(de_beer_slope(xi_o, 0.478, 2.733e5, 1000.0, 17.8))
    )


def test_the_verdict_is_the_operating_points_and_disagreement_is_flagged() -> None:
    p = predict(random_cases(np.random.default_rng(23), 20_000))
    np.testing.assert_array_equal(p.squeal, p.growth_rate > 0)
    np.testing.assert_array_equal(p.closed_form_squeal, p.closed_form_growth_rate > 0)
    flagged = (p.warnings & ScopeWarning.CLOSED_FORM_DISAGREES) != 0
    np.testing.assert_array_equal(flagged, p.squeal != p.closed_form_squeal)
    assert 0 < flagged.sum() < 0.3 * flagged.size


def test_a_real_growing_exponent_is_flagged_not_taken_for_squeal() -> None:
    # Soft, light wheels under heavy loads at walking pace: the creep's negative damping
    # exceeds a mode's critical damping in part of the batch. numpy's eigenvalues are the
    # oracle: the flag is set exactly where the fastest of all four is real and growing.
    rng = np.random.default_rng(31)
    n = 3000
    base = random_cases(rng, n)
    cases = replace(
        base,
        wheel_mass=rng.uniform(5, 40, n),
        wheel_stiffness=np.exp(rng.uniform(np.log(1e7), np.log(1e9), n)),
        normal_load=np.exp(rng.uniform(np.log(1e4), np.log(1e6), n)),
        contact_parameter=np.exp(rng.uniform(np.log(1e6), np.log(1e8), n)),
        rolling_speed=rng.uniform(0.5, 5, n),
    )
    lin = linearise(cases)
    op = lin.operating_point
    eig = _state_eigenvalues(op.mass, op.damping, op.stiffness)
    fastest = eig[np.arange(n), np.argmax(eig.real, axis=1)]
    real_growing = (np.abs(fastest.imag) <= 1e-9 * np.abs(fastest)) & (fastest.real > 0)
    assert 20 < real_growing.sum() < n - 20
    np.testing.assert_array_equal(op.non_oscillatory, real_growing)
    p = predict(cases)
    from domain.prediction import Unpredictable

    flagged = p.unpredictable() == Unpredictable.NON_OSCILLATORY_GROWTH
    np.testing.assert_array_equal(flagged, real_growing & ~lin.modes.statically_divergent())
