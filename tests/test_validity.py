"""The operating point's verdict and growth against the nonlinear simulation, on random
plausible cases (bench/validity.py draws them; its README table is the same measure on 400)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # about 240 simulated runs

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("validity", ROOT / "bench" / "validity.py")
assert _spec is not None and _spec.loader is not None
validity = importlib.util.module_from_spec(_spec)
sys.modules["validity"] = validity  # its dataclasses look their module up
_spec.loader.exec_module(validity)


def test_the_operating_point_agrees_with_the_simulation() -> None:
    v = validity.measure(120, seed=7)
    p, simulated = v.prediction, v.simulated_squeal
    agree = (p.squeal == simulated).mean()
    assert agree >= 0.97, f"verdicts agree on {agree:.1%}"
    assert 0.1 < simulated.mean() < 0.9  # both verdicts are exercised
    growing = (p.growth_rate > 0.5) & (v.simulated_growth > 0.5)
    assert growing.sum() >= 10
    error = np.abs(p.growth_rate[growing] / v.simulated_growth[growing] - 1)
    assert (error <= 0.05).all(), f"worst growth error {error.max():.1%}"


def test_the_growth_estimate_reads_a_known_growth() -> None:
    # The oracle's own check: a history growing at exactly 3/s at 1 kHz reads 3/s.
    from domain.simulation import SimulationResult

    t = np.arange(0, 1.0, 1 / 20_000)
    v = 1e-5 * np.exp(3.0 * t) * np.sin(2 * np.pi * 1000 * t)
    history = np.zeros((t.size, 7))
    history[:, 1] = v
    nan = float("nan")
    run = SimulationResult(
        time=t, history=history, velocity_amplitude=nan, spl=nan, frequency=1000.0,
        growth_rate=nan, time_to_steady=nan, peak_velocity=nan, trough_velocity=nan,
        min_creepage=nan, max_creepage=nan, reverse_sliding=False, contact_loss=False,
        settled=False, steps=0, rejected_steps=0, status="ok", wall_time=0.0,
    )  # fmt: skip
    assert validity.linear_growth(run, 1000.0) == pytest.approx(3.0, rel=1e-3)
