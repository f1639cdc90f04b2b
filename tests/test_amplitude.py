"""Limit-cycle amplitude (23), its Taylor form (24) and SPL (9)."""

from __future__ import annotations

import numpy as np
import pytest

from domain.amplitude import (
    critical_phase,
    energy_balance_ratio,
    sound_pressure_level,
    velocity_amplitude,
    velocity_amplitude_taylor,
)
from domain.elementwise import elementwise


def test_critical_phase_solves_23_over_its_whole_range() -> None:
    R = -np.linspace(1e-12, np.pi - 1e-12, 200001)
    x = elementwise(critical_phase, R)
    assert np.all((x > 0) & (x <= np.pi / 2))
    # Residual against an independent extended-precision evaluation.
    xl = x.astype(np.longdouble)
    residual = np.sin(2 * xl) - 2 * xl - R.astype(np.longdouble)
    assert np.max(np.abs(residual) / np.maximum(np.abs(R), 1e-3)) < 1e-12


def test_critical_phase_outside_the_range() -> None:
    assert np.all(np.isnan(elementwise(critical_phase, [0.0, 0.5, -np.pi, -4.0])))


def _amplitudes(c_sys: np.ndarray, k_z12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Build (c_s, k_z1, k_z2) that realise the given C_sys and K_z12 with k_F = 1.
    kz2 = -0.03
    kz1 = (1 - k_z12) * kz2
    kz3a, V0 = 1000 / 0.007, 17.8
    sliding = kz2 * kz3a / V0
    c_s = c_sys * sliding - sliding
    ratio = elementwise(energy_balance_ratio, c_s, 1.0, kz1, kz2, kz3a, V0)
    exact = elementwise(velocity_amplitude, ratio, V0, 0.009)
    taylor = elementwise(velocity_amplitude_taylor, c_s, 1.0, kz1, kz2, kz3a, V0, 0.009)
    return exact, taylor


def test_taylor_form_within_1_db_where_the_paper_claims_it() -> None:
    # Source: Meehan (2020) after (24), Meehan & Liu (2018): within 1 dB for K_z12 > 6, the
    # regime of falling-friction squeal with positive structural damping (0 < C_sys ≤ 1).
    c_sys, k_z12 = np.meshgrid(np.linspace(1e-3, 1.0, 400), np.linspace(6.0001, 200, 400))
    exact, taylor = _amplitudes(c_sys.ravel(), k_z12.ravel())
    assert np.max(np.abs(20 * np.log10(taylor / exact))) < 1.0


def test_taylor_form_departs_under_strong_negative_coupling() -> None:
    # Viscous coupling at θ_c = 0.16 gives C_sys ≈ 3: (24) is then 1.3 dB below (23), which is
    # why velocity_amplitude is solved from (23) and (24) only reported beside it.
    exact, taylor = _amplitudes(np.array([3.03]), np.array([13.8]))
    assert 1.0 < 20 * np.log10(exact[0] / taylor[0]) < 2.0


def test_sound_pressure_level_9() -> None:
    assert sound_pressure_level(1.0, 130.0) == pytest.approx(130.0)
    assert sound_pressure_level(0.1, 130.0) == pytest.approx(110.0)
    assert np.isnan(sound_pressure_level(0.0, 130.0))
