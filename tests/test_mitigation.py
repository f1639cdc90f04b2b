"""The least change that stops squeal (issue 11, point 3, the domain's part): each lever's
threshold against an independent oracle, the closed form of the uncoupled wheel mode, and
against the verdict itself, the threshold put back into the prediction."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_cases
from domain.batch import CaseBatch
from domain.mitigation import Lever, lever_thresholds
from domain.parameters import MEEHAN2020
from domain.prediction import predict

#: Each lever within the schema's range of its field (the rail damping factor to 100).
BOUNDS = {
    Lever.WHEEL_DAMPING: (0.0, 1e6),
    Lever.RAIL_DAMPING: (0.0, 100.0),
    Lever.STATIC_FRICTION: (1e-9, 2.0),
    Lever.ANGLE_OF_ATTACK: (0.0, 0.1),
    Lever.CONTACT_ANGLE: (0.0, np.pi / 2),
    Lever.ROLLING_SPEED: (0.1, 150.0),
}


def test_wheel_damping_threshold_is_the_creep_damping_uncoupled() -> None:
    # At θ_c = 0 the wheel mode is uncoupled (f = 0): it grows while c_w + N μ′(ξ_o)/V_0 < 0,
    # so the damper that stops it is −N μ′(ξ_o)/V_0, μ′ the de Beer curve's local slope.
    batch = CaseBatch.from_case(MEEHAN2020)
    t = lever_thresholds(batch, {Lever.WHEEL_DAMPING: BOUNDS[Lever.WHEEL_DAMPING]})
    p = predict(batch)
    n, v0 = MEEHAN2020["contact"]["normal_load"], MEEHAN2020["operation"]["rolling_speed"]
    assert t.growth_rate[0] > 0
    assert t.threshold[0, 0] == pytest.approx(-n * p.local_slope[0] / v0, rel=1e-9)
    # The rail does not take part at θ_c = 0: no rail damping stops it.
    rail = lever_thresholds(batch, {Lever.RAIL_DAMPING: BOUNDS[Lever.RAIL_DAMPING]})
    assert np.isnan(rail.threshold[0, 0])


def _with(batch: CaseBatch, i: int, lever: Lever, value: float) -> CaseBatch:
    """Case i of a batch with one lever at ``value`` (an axial mode following θ_c)."""
    fields = {f: np.atleast_1d(getattr(batch, f))[i] for f in batch.__dataclass_fields__}
    if lever == Lever.WHEEL_DAMPING:
        fields["wheel_damping"] = value
    elif lever == Lever.RAIL_DAMPING:
        fields["rail_vertical_damping"] *= value
        fields["rail_lateral_damping"] *= value
    elif lever == Lever.STATIC_FRICTION:
        fields["static_friction"] = value
    elif lever == Lever.ANGLE_OF_ATTACK:
        fields["angle_of_attack"] = value
    elif lever == Lever.CONTACT_ANGLE:
        if fields["mode_angle"] == fields["contact_angle"]:
            fields["mode_angle"] = value
        fields["contact_angle"] = value
    else:
        fields["rolling_speed"] = value
    return CaseBatch.from_arrays(**fields)


def test_every_threshold_put_back_stops_the_growth() -> None:
    batch = random_cases(np.random.default_rng(12), 60)
    t = lever_thresholds(batch, BOUNDS)
    checked = 0
    for i in range(60):
        g0 = t.growth_rate[i]
        for k, lever in enumerate(t.levers):
            value = t.threshold[i, k]
            if not np.isfinite(value):
                continue
            low, high = BOUNDS[lever]
            assert low <= value <= high
            at = predict(_with(batch, i, lever, value)).growth_rate[0]
            # The threshold is the first value of the other verdict, within the bisection's
            # width: its growth is zero to the growth's own scale, of the other sign.
            assert abs(at) <= 1e-6 * max(1.0, abs(g0)), (i, lever, g0, at)
            checked += 1
    assert checked > 100
    assert (t.growth_rate > 0).any() and (t.growth_rate < 0).any()  # squealing and quiet
