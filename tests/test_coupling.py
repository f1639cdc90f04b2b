"""Closed-form mode coupling (12)–(33) against the paper's numbers and against numerics."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import random_cases, stiffness_case, table1
from domain import coupling
from domain.creep import de_beer_friction
from domain.elementwise import elementwise
from domain.linearisation import linearise


def test_uncoupled_at_zero_contact_angle() -> None:
    # Source: docs/MODEL.md §8, θ_c = 0: c_s1 = c_w = 103 N·s/m (exact: f = 0).
    lin = linearise(table1())
    assert lin.modes.regime[0] == coupling.Regime.UNCOUPLED
    assert lin.modes.system_modal_damping[0, 0] == pytest.approx(103.0, rel=1e-12)


def test_viscous_coupling_reference() -> None:
    lin = linearise(table1(contact_angle=0.16))
    m = lin.modes
    # Source: Meehan (2020) §3.1: ω_w/2π = 1097 Hz, ω_r/2π = 1309 Hz (rounded to 1 Hz).
    assert np.sqrt(m.wheel_frequency_squared[0]) / (2 * np.pi) == pytest.approx(1097, abs=0.5)
    assert np.sqrt(m.rail_frequency_squared[0]) / (2 * np.pi) == pytest.approx(1309, abs=0.5)
    assert m.regime[0] == coupling.Regime.VISCOUS_COUPLING
    # Source: paper c_s1 = -490.3 N·s/m; docs/MODEL.md §8 reading -484.7. Tolerance: 0.1 N·s/m
    # on the reading, 1.5 % on the paper (the reading's stated difference).
    assert m.system_modal_damping[0, 0] == pytest.approx(-484.7, abs=0.1)
    assert m.system_modal_damping[0, 0] == pytest.approx(-490.3, rel=0.015)


def test_stiffness_coupling_reference() -> None:
    m = linearise(stiffness_case()).modes
    assert m.discriminant[0] < 0
    assert m.regime[0] == coupling.Regime.STIFFNESS_COUPLING
    # Source: paper c_s1- = -3.05e4 N·s/m, reading -3.04e4 (docs/MODEL.md §8); tolerance 0.5 %.
    assert m.system_modal_damping[0, 0] == pytest.approx(-3.04e4, rel=5e-3)
    assert m.system_modal_damping[0, 0] == pytest.approx(-3.05e4, rel=5e-3)
    minus, plus = m.system_modal_damping_pair[0, 0]
    assert minus < 0 < plus


def test_matched_modes_and_equation_30() -> None:
    # Source: docs/MODEL.md §8: ω_r tuned to ω_w by scaling the rail stiffnesses: min c_s1- =
    # -51.2 kN·s/m (paper), -51.1 (reading); (30) gives 52.4 (paper), 52.3 (reading).
    scale = np.linspace(0.8, 1.1, 30001)
    lin = linearise(
        stiffness_case(
            rail_vertical_stiffness=2.754e9 * scale, rail_lateral_stiffness=6.885e8 * scale
        )
    )
    cs = lin.modes.system_modal_damping[:, 0]
    i = int(np.argmin(cs))
    assert cs[i] == pytest.approx(-51.1e3, rel=2e-3)
    assert cs[i] == pytest.approx(-51.2e3, rel=5e-3)
    w = np.sqrt(lin.modes.wheel_frequency_squared[i])
    r = np.sqrt(lin.modes.rail_frequency_squared[i])
    assert r == pytest.approx(w, rel=2e-3)  # the minimum sits at matched frequencies
    bound = coupling.max_stiffness_coupling_damping(
        74.5, lin.case.rail_mass[i], 1.12e9, lin.friction[i], w, r
    )
    assert bound == pytest.approx(52.3e3, rel=2e-3)
    assert bound == pytest.approx(52.4e3, rel=5e-3)


def test_rail_mass_only_optimum() -> None:
    # Source: docs/MODEL.md §8: rail mass only (k_r = c_r = 0), m_r = k_H/ω_w², q ≈ ½ atan μ:
    # min c_s1- = -9.43e4 N·s/m (paper), -9.39e4 (reading).
    q = np.linspace(0.05, 0.3, 20001)
    mu = elementwise(de_beer_friction, 0.016 / np.cos(q), 0.478, 2.733e5, 1000.0, 17.8)
    _, f = elementwise(coupling.coupling_factor, q, mu, -1.0)
    rail_mass = 1.12e9 * 74.5 / (3.57e9 + 1.12e9 * f)
    modes = elementwise(
        coupling.modal_coupling, 74.5, 103.0, 3.57e9, rail_mass, 0.0, 0.0, 1.12e9, q, mu, -1.0
    )
    cs = modes.system_modal_damping_1[:, 0]
    i = int(np.argmin(cs))
    assert cs[i] == pytest.approx(-9.39e4, rel=2e-3)
    assert cs[i] == pytest.approx(-9.43e4, rel=6e-3)
    assert q[i] == pytest.approx(0.5 * np.arctan(mu[i]), abs=0.01)


def _batch_matrices(lin):  # type: ignore[no-untyped-def]
    return lin.matrices()


@pytest.mark.parametrize("seed", range(10))
def test_eigenvectors_satisfy_the_eigenproblem(seed: int) -> None:
    # K φ = λ M φ and ψᵀ K = λ ψᵀ M for both modes, viscous and stiffness coupling alike.
    lin = linearise(random_cases(np.random.default_rng(seed), 200))
    M, _, K = _batch_matrices(lin)
    m = lin.modes
    for i in range(2):
        lam = m.eigenvalues[:, i, None]
        phi, psi = m.right[:, i, :], m.left[:, i, :]
        scale = np.abs(K).max(axis=(1, 2))[:, None] * np.abs(phi).max(axis=1)[:, None]
        residual = np.einsum("nij,nj->ni", K, phi) - lam * np.einsum("nij,nj->ni", M, phi)
        assert np.all(np.abs(residual) <= 1e-9 * scale)
        scale = np.abs(K).max(axis=(1, 2))[:, None] * np.abs(psi).max(axis=1)[:, None]
        residual = np.einsum("ni,nij->nj", psi, K) - lam * np.einsum("ni,nij->nj", psi, M)
        assert np.all(np.abs(residual) <= 1e-9 * scale)


def test_eigenvalues_match_numpy() -> None:
    lin = linearise(random_cases(np.random.default_rng(3), 500))
    M, _, K = _batch_matrices(lin)
    numeric = np.sort_complex(np.linalg.eigvals(np.linalg.inv(M) @ K))
    closed = np.sort_complex(lin.modes.eigenvalues)
    np.testing.assert_allclose(closed, numeric, rtol=1e-9)


def test_eigenvector_products_equal_equation_25() -> None:
    # (25)'s pL_i p_i against eigenvectors computed numerically: right ones of M⁻¹K, left ones
    # of M⁻¹Kᵀ (M is diagonal), normalised as docs/MODEL.md §3 (wheel component of mode 1,
    # rail component of mode 2 equal to 1), matched to the closed-form modes by eigenvalue.
    lin = linearise(random_cases(np.random.default_rng(4), 500))
    m, c = lin.modes, lin.case
    M, _, K = _batch_matrices(lin)
    A = np.linalg.solve(M, K)
    values, right = np.linalg.eig(A)
    values_left, left = np.linalg.eig(np.linalg.solve(M, np.swapaxes(K, -1, -2)))
    kH, mw, mr = c.contact_stiffness, c.wheel_mass, c.rail_mass
    delta = m.wheel_frequency_squared - m.rail_frequency_squared
    root = np.sqrt(delta.astype(complex) ** 2 + 4 * m.coupling_factor * kH**2 / (mw * mr))
    branch = np.where((m.discriminant < 0) | (delta <= 0), 1.0, -1.0)  # mode 1: wheel branch
    for i, (own, other, mass) in enumerate(((0, 1, mr), (1, 0, mw))):
        lam = m.eigenvalues[:, i]
        k = np.argmin(np.abs(values - lam[:, None]), axis=1)
        kl = np.argmin(np.abs(values_left - lam[:, None]), axis=1)
        phi = np.take_along_axis(right, k[:, None, None], axis=2)[..., 0]
        psi = np.take_along_axis(left, kl[:, None, None], axis=2)[..., 0]
        product = (psi[:, other] / psi[:, own]) * (phi[:, other] / phi[:, own])
        expected = 4 * m.coupling_factor * kH**2 / (mass**2 * (delta - branch * root) ** 2)
        separated = np.abs(values[np.arange(500), k] - values[np.arange(500), 1 - k]) > 1e-6 * (
            np.abs(lam)
        )
        assert separated.sum() > 450
        np.testing.assert_allclose(product[separated], expected[separated], rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_closed_form_growth_matches_exact_eigenvalues(seed: int) -> None:
    # The closed form uses undamped eigenvectors: first-order perturbation in the damping,
    # whose remainder grows with γ/|ω1 − ω2| (γ = max(c/2m), the largest modal decay rate).
    # Where the modes are well separated against the damping (|ω1 − ω2| > 50 γ, viscous
    # coupling) its growth rates match the exact complex eigenvalues' real parts to 5 % of γ:
    # measured worst 2.8 % over 1,000,000 random cases of this domain (seeds 0–249 of 4,000);
    # at 20 γ the worst is 20 %, at 100 γ 1.2 %.
    lin = linearise(random_cases(np.random.default_rng(seed), 2000))
    exact = lin.exact_modes
    M, C, _ = lin.matrices()
    gamma = np.maximum(np.abs(C[:, 0, 0] / M[:, 0, 0]), np.abs(C[:, 1, 1] / M[:, 1, 1])) / 2
    w = np.sqrt(lin.modes.eigenvalues)
    ok = (lin.modes.discriminant >= 0) & (np.abs(w[:, 0] - w[:, 1]) > 50 * gamma)
    order = np.argsort(w.real, axis=-1)
    closed = np.take_along_axis(lin.growth_rates, order, axis=-1)
    error = np.abs(closed - exact.growth_rates).max(axis=-1)
    assert ok.sum() > 500
    assert np.all(error[ok] <= 0.05 * gamma[ok])


def test_growth_reference_cases_match_exact() -> None:
    # Viscous θ_c = 0.16: closed form 4.955 1/s against exact 4.872 1/s; stiffness case:
    # 143.6 against 143.4 1/s. Tolerances: 2 % and 0.5 % (what the closed form achieves here).
    for case, rel in ((table1(contact_angle=0.16), 0.02), (stiffness_case(), 5e-3)):
        lin = linearise(case)
        assert lin.growth_rates.max() == pytest.approx(lin.exact_modes.growth_rates.max(), rel=rel)


def test_stiffness_pair_brackets_the_exact_pair() -> None:
    # Under stiffness coupling mode 1's (c_s1-, c_s1+) give the growing and decaying roots.
    lin = linearise(stiffness_case())
    grow, decay = lin.pair_growth_rates[0, 0]
    exact = np.sort(lin.exact_modes.growth_rates[0])
    assert grow == pytest.approx(exact[1], rel=5e-3)
    assert decay == pytest.approx(exact[0], rel=0.02)


@settings(max_examples=40, deadline=None)
@given(
    q=st.floats(0.0, np.pi / 2),
    mu=st.floats(0.05, 0.8),
    dw=st.sampled_from([-1.0, 1.0]),
    rail_damping=st.floats(10.0, 3e4),
)
def test_coupling_effect_criterion_26(q: float, mu: float, dw: float, rail_damping: float) -> None:
    # (26): amplifying exactly when d_w = -1 and 0 < tan q < μ, i.e. when c_1/k_F1 < c_w.
    _, f = coupling.coupling_factor(q, mu, dw)
    modes = coupling.modal_coupling(
        74.5, 103.0, 3.57e9, 56.5, rail_damping, 2.7e9, 1.12e9, q, mu, dw
    )
    effect = coupling.coupling_effect(f)
    if modes.discriminant < 0 or abs(f) < 1e-12:
        return
    by_angle = dw < 0 and 0 < np.tan(q) < mu
    assert (effect == coupling.CouplingEffect.AMPLIFYING) == by_angle
    ratio = modes.modal_damping_1.real  # c_1 / k_F1, k_F1 = 1
    assert (ratio < 103.0) == by_angle


def test_optimum_angles_27() -> None:
    # (27) against a brute-force search of f(μ, q) over q.
    q = np.linspace(0, np.pi / 2, 200001)
    for mu in (0.2, 0.33078, 0.6):
        opt = coupling.optimum_mode_angles(mu, -1.0)
        _, f = elementwise(coupling.coupling_factor, q, mu, -1.0)
        assert q[np.argmin(f)] == pytest.approx(opt.amplification_angle, abs=1e-4)
        assert f.min() == pytest.approx(opt.amplification_factor, abs=1e-9)
        assert q[np.argmax(f)] == pytest.approx(opt.decay_angle, abs=1e-4)
        inner = coupling.optimum_mode_angles(mu, 1.0)
        _, f = elementwise(coupling.coupling_factor, q, mu, 1.0)
        assert np.isnan(inner.amplification_angle)
        assert q[np.argmax(f)] == pytest.approx(inner.decay_angle, abs=1e-4)
        assert f.max() == pytest.approx(inner.decay_factor, abs=1e-9)
    # Source: docs/MODEL.md §8: q = ½ atan μ ≈ 9.15° at the Table 1 nominal friction.
    mu0 = de_beer_friction(0.016, 0.478, 2.733e5, 1000.0, 17.8)
    angle = coupling.optimum_mode_angles(mu0, -1.0).amplification_angle
    assert np.degrees(angle) == pytest.approx(9.15, abs=0.01)


def test_single_rail_parameter_models_are_limits_of_the_full_model() -> None:
    q, mu, dw = 0.12, 0.33, -1.0
    _, f = coupling.coupling_factor(q, mu, dw)
    tiny = 1e-7  # [kg]: a massless rail
    single = coupling.single_rail_parameter_models(
        74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9, f
    )
    # (33) damping only: c_1/k_F1 = c_w + f c_r.
    damping_only = coupling.modal_coupling(74.5, 103.0, 3.57e9, tiny, 2.2e4, 0.0, 1.12e9, q, mu, dw)
    assert damping_only.modal_damping_1.real == pytest.approx(single.damping_only_damping, rel=1e-6)
    # (32) stiffness only: pL p_1 = f/(1 + k_r/k_H)² and c_1/k_F1 = c_w.
    stiff_only = coupling.modal_coupling(74.5, 103.0, 3.57e9, tiny, 0.0, 2.7e9, 1.12e9, q, mu, dw)
    product = stiff_only.left_eigenvector_1 * stiff_only.eigenvector_1
    assert product.real == pytest.approx(single.stiffness_only_product, rel=1e-6)
    assert stiff_only.modal_damping_1.real == pytest.approx(103.0)
    # (31) mass only, viscous branch: the general closed form with k_r = c_r = 0.
    mass_only = coupling.modal_coupling(74.5, 103.0, 3.57e9, 56.5, 0.0, 0.0, 1.12e9, q, mu, dw)
    assert single.mass_only_discriminant >= 0
    product = mass_only.left_eigenvector_1 * mass_only.eigenvector_1
    assert product.real == pytest.approx(single.mass_only_product, rel=1e-9)
    assert mass_only.modal_damping_1.real == pytest.approx(103.0)  # c_1 / k_F1, k_F1 = 1


def test_non_proportionality_36() -> None:
    # f_np = c_r k21 m_w / (c_w k12 m_r), with M, K of the linearisation and the structural
    # damping (C_lin's wheel entry holds the creep damping besides c_w).
    lin = linearise(table1(contact_angle=0.16))
    M, C, K = _batch_matrices(lin)
    c = lin.case
    expected = C[:, 1, 1] * K[:, 1, 0] * M[:, 0, 0] / (c.wheel_damping * K[:, 0, 1] * M[:, 1, 1])
    got = elementwise(
        coupling.non_proportionality,
        c.wheel_mass, c.wheel_damping, c.rail_mass, c.rail_damping, c.mode_angle, lin.modes.s,
    )  # fmt: skip
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert coupling.non_proportionality(74.5, 103.0, 56.0, 2e4, 0.0, 0.3) == 0.0


def test_static_divergence_is_a_real_eigenvalue_at_or_below_zero() -> None:
    # Soft wheels on stiff contacts: k_H f < 0 at the leading outer wheel outweighs k_w in
    # part of the batch. The oracle is numpy's eigenvalues of M⁻¹K.
    rng = np.random.default_rng(11)
    n = 2000
    base = random_cases(rng, n)
    batch = replace(
        base,
        wheel_stiffness=np.exp(rng.uniform(np.log(1e3), np.log(1e9), n)),
        contact_stiffness=np.exp(rng.uniform(np.log(1e9), np.log(1e11), n)),
        static_friction=rng.uniform(0.2, 2.0, n),
    )
    lin = linearise(batch)
    M, _, K = _batch_matrices(lin)
    lam = np.linalg.eigvals(np.linalg.inv(M) @ K)
    real_non_positive = ((np.abs(lam.imag) <= 1e-9 * np.abs(lam)) & (lam.real <= 0)).any(axis=1)
    flagged = lin.modes.statically_divergent()
    assert 50 < flagged.sum() < n - 50
    np.testing.assert_array_equal(flagged, real_non_positive)
    # Where only ω_w² ≤ 0 (the wheel alone would diverge) both modes can still vibrate.
    wheel_alone = lin.modes.wheel_frequency_squared <= 0
    assert (wheel_alone & ~flagged).any()
    # Table 1 vibrates.
    assert not linearise(table1()).modes.statically_divergent().any()
