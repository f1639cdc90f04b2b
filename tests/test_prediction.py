"""The batch prediction: reference cases, scope, and vectorisation."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from conftest import random_cases, stiffness_case, table1
from domain.coupling import CouplingEffect, Regime
from domain.prediction import (
    AmplitudeStatus,
    CaseBatch,
    ScopeWarning,
    predict,
    scope_warning_texts,
)


def test_no_coupling_reference() -> None:
    p = predict(table1())
    assert bool(p.squeal[0])
    assert p.regime[0] == Regime.UNCOUPLED and p.coupling_effect[0] == CouplingEffect.NONE
    assert p.amplitude_status[0] == AmplitudeStatus.SOLVED
    assert p.modal_damping[0] == pytest.approx(103.0)
    # The analytical amplitude lies below the simulated 0.23 m/s (Meehan 2020, Fig. 4a: the
    # bilinear creep curve under-predicts near the critical creep) and within the creep model.
    assert 0.1 < p.velocity_amplitude[0] < 0.23
    assert p.velocity_amplitude[0] < p.reverse_sliding_limit[0]


def test_viscous_coupling_amplifies_outer_wheel_about_5_db() -> None:
    # Source: docs/MODEL.md §8 / Meehan (2020) §3.1: viscous coupling amplifies the leading outer
    # wheel's squeal by up to about 5 dB (analytical). Tolerance: 4 to 6 dB.
    base, coupled = predict(table1()), predict(table1(contact_angle=0.16))
    assert coupled.regime[0] == Regime.VISCOUS_COUPLING
    assert coupled.coupling_effect[0] == CouplingEffect.AMPLIFYING
    assert 4.0 < coupled.spl[0] - base.spl[0] < 6.0
    # Squeal frequency: 1102 Hz in the paper's simulation (Fig. 6a zoom), tolerance 1 Hz.
    assert coupled.frequency[0] == pytest.approx(1102, abs=1.0)


def test_largest_spl_slightly_below_half_atan_mu() -> None:
    # Meehan (2020) §3.1: the SPL maximum of the leading outer wheel lies at a contact angle
    # slightly less than ½ atan μ.
    theta = np.linspace(0.0, 0.35, 3501)
    p = predict(table1(contact_angle=theta))
    best = theta[np.nanargmax(p.spl)]
    half = 0.5 * np.arctan(p.friction[np.nanargmax(p.spl)])
    assert 0.7 * half < best < half


def test_inner_wheel_suppressed_at_nonzero_contact_angle() -> None:
    # Meehan (2020) abstract and §3.1: viscous coupling suppresses the inner wheel's squeal.
    p = predict(table1(contact_angle=0.16, sliding_direction=1.0))
    assert not p.squeal[0]
    assert p.velocity_amplitude[0] == 0.0 and np.isnan(p.spl[0])
    assert p.coupling_effect[0] == CouplingEffect.DECAYING
    assert p.amplitude_status[0] == AmplitudeStatus.NO_SQUEAL


def test_stiffness_coupling_is_beyond_the_creep_model() -> None:
    # Meehan (2020) §3.2, Fig. 7b: the analytical amplitude exceeds the bilinear creep model.
    p = predict(stiffness_case())
    assert p.regime[0] == Regime.STIFFNESS_COUPLING and bool(p.squeal[0])
    assert p.amplitude_status[0] == AmplitudeStatus.UNBOUNDED
    assert np.isnan(p.velocity_amplitude[0]) and not p.within_creep_model[0]
    flags = ScopeWarning(int(p.warnings[0]))
    assert ScopeWarning.UNBOUNDED in flags and ScopeWarning.STIFFNESS_COUPLING in flags
    assert len(scope_warning_texts(int(p.warnings[0]))) == 2


def test_slip_region() -> None:
    # ξ_o ≤ ξ_c: no falling friction; without coupling no squeal, amplitude 0.
    quiet = predict(table1(angle_of_attack=0.005))
    assert not quiet.squeal[0] and quiet.velocity_amplitude[0] == 0.0
    # Stiffness coupling still grows there: (23) does not apply, so no number is given.
    loud = predict(stiffness_case(angle_of_attack=0.005))
    assert bool(loud.squeal[0])
    assert loud.amplitude_status[0] == AmplitudeStatus.SLIP_REGION
    assert np.isnan(loud.velocity_amplitude[0])


def test_explicit_slopes_override_tuning() -> None:
    p = predict(table1(slip_slope=0.4, sliding_slope=-0.05))
    assert p.slip_slope[0] == 0.4 and p.sliding_slope[0] == -0.05


def _field_arrays(obj: object) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for f in fields(obj):  # type: ignore[arg-type]
        v = getattr(obj, f.name)
        if hasattr(v, "__dataclass_fields__"):
            out.update({f"{f.name}.{k}": a for k, a in _field_arrays(v).items()})
        else:
            out[f.name] = np.asarray(v)
    return out


def test_vectorised_equals_per_case_loop() -> None:
    batch = random_cases(np.random.default_rng(7), 300)
    whole = _field_arrays(predict(batch))
    for i in range(0, 300, 7):
        one = CaseBatch.from_arrays(
            **{f.name: getattr(batch, f.name)[i : i + 1] for f in fields(batch)}
        )
        for name, value in _field_arrays(predict(one)).items():
            np.testing.assert_array_equal(value[0], whole[name][i], err_msg=name)


def test_threaded_chunks_equal_one_thread() -> None:
    batch = random_cases(np.random.default_rng(8), 50_000)
    threaded, single = (
        _field_arrays(predict(batch, workers=2)),
        _field_arrays(predict(batch, workers=1)),
    )
    for name in single:
        np.testing.assert_array_equal(threaded[name], single[name], err_msg=name)


def test_broadcasting_scalars_and_grids() -> None:
    theta = np.linspace(0, 0.4, 5)[:, None]
    attack = np.linspace(0.008, 0.03, 4)[None, :]
    p = predict(table1(contact_angle=theta, angle_of_attack=attack))
    assert p.spl.shape == (5, 4)
