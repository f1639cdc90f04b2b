"""The least change that stops squeal (issue 11, point 3, the domain's part): each lever's
threshold against an independent oracle, the closed form of the uncoupled wheel mode, and
against the verdict itself, the threshold put back into the prediction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import random_cases
from domain.batch import CaseBatch
from domain.linearisation import linearise
from domain.mitigation import Lever, lever_thresholds
from domain.parameters import MEEHAN2020
from domain.prediction import Unpredictable, predict

#: Each lever within the schema's range of its field (the rail damping factor: the rail's
#: dampings within theirs).
BOUNDS = {
    Lever.WHEEL_DAMPING: (0.0, 1e6),
    Lever.RAIL_DAMPING: (0.0, 1e7),
    Lever.SLIDING_SLOPE: (-5.0, 5.0),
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


def test_sliding_slope_threshold_is_the_creep_slope_that_cancels_the_wheel_damping() -> None:
    # At θ_c = 0 the wheel mode grows while c_w + N μ′/V_0 < 0: a friction modifier stops it
    # where μ′ = −c_w V_0 / N, which in the units of (15) (per critical creep) is
    # s = −ξ_c c_w V_0 / N = −0.012834 for Table 1.
    batch = CaseBatch.from_case(MEEHAN2020)
    t = lever_thresholds(batch, {Lever.SLIDING_SLOPE: BOUNDS[Lever.SLIDING_SLOPE]})
    m = MEEHAN2020
    expected = (
        -m["creep"]["critical_creep"]
        * m["wheel"]["damping"]
        * m["operation"]["rolling_speed"]
        / m["contact"]["normal_load"]
    )
    assert t.threshold[0, 0] == pytest.approx(expected, rel=1e-9)
    # Its own value is the de Beer curve's local slope at ξ_o per critical creep.
    p = predict(batch)
    assert t.current[0, 0] == pytest.approx(p.local_slope[0] * m["creep"]["critical_creep"])
    assert t.current[0, 0] < expected  # falling faster than the threshold: it squeals


def _with(batch: CaseBatch, i: int, lever: Lever, value: float | np.ndarray) -> CaseBatch:
    """Case i of a batch with one lever at ``value`` (one case per value of an array; an
    axial mode following θ_c; for the sliding slope, the bilinear curve through the case's
    μ(ξ_o) with that slope there)."""
    values = np.atleast_1d(np.asarray(value, dtype=float))
    one = {f: np.atleast_1d(getattr(batch, f))[i] for f in batch.__dataclass_fields__}
    fields = {f: np.full(values.shape, v, dtype=float) for f, v in one.items()}
    if lever == Lever.WHEEL_DAMPING:
        fields["wheel_damping"] = values
    elif lever == Lever.SLIDING_SLOPE:
        op = linearise(CaseBatch.from_arrays(**one)).operating_point
        p = predict(CaseBatch.from_arrays(**one))
        beyond = p.nominal_creepage[0] / one["critical_creep"] - 1.0
        # μ(ξ_o) of the case's own curve: de Beer's, or the bilinear curve it gives.
        fields["slip_slope"] = op.friction[0] - values * beyond
        fields["sliding_slope"] = values
    elif lever == Lever.RAIL_DAMPING:
        fields["rail_vertical_damping"] = one["rail_vertical_damping"] * values
        fields["rail_lateral_damping"] = one["rail_lateral_damping"] * values
    elif lever == Lever.STATIC_FRICTION:
        fields["static_friction"] = values
    elif lever == Lever.ANGLE_OF_ATTACK:
        fields["angle_of_attack"] = values
    elif lever == Lever.CONTACT_ANGLE:
        if one["mode_angle"] == one["contact_angle"]:
            fields["mode_angle"] = values
        fields["contact_angle"] = values
    else:
        fields["rolling_speed"] = values
    return CaseBatch.from_arrays(**fields)


@pytest.mark.parametrize("slopes", ["de_beer", "bilinear"])
def test_every_threshold_put_back_stops_the_growth(slopes: str) -> None:
    batch = random_cases(np.random.default_rng(12), 60)
    if slopes == "bilinear":  # given slopes: the bilinear curve (15) is the cases' own
        rng = np.random.default_rng(13)
        batch = replace(
            batch,
            slip_slope=rng.uniform(0.2, 0.6, 60),
            sliding_slope=rng.uniform(-0.08, 0.0, 60),
        )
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
            p = predict(_with(batch, i, lever, value))
            at = p.growth_rate[0]
            # The threshold is the first value of the other verdict, within the bisection's
            # width: a verdict of the model, its growth zero to the growth's own scale, of
            # the other sign.
            assert p.unpredictable()[0] == Unpredictable.NONE, (i, lever)
            assert (at > 0) != (g0 > 0), (i, lever, g0, at)
            if slopes == "bilinear" and abs(at) > 1e-6 * max(1.0, abs(g0)):
                # The bilinear curve's slope jumps at ξ_o = ξ_c, and the growth with it:
                # there the threshold is the jump, to the root finder's width (10^-10 of the
                # value; 10^-13 of the range, below it here).
                assert p.nominal_creepage[0] == pytest.approx(batch.critical_creep[i], rel=1e-9)
                continue
            assert abs(at) <= 1e-6 * max(1.0, abs(g0)), (i, lever, g0, at)
            checked += 1
    assert checked > 100
    assert (t.growth_rate > 0).any() and (t.growth_rate < 0).any()  # squealing and quiet


def test_a_wheel_of_several_modes_is_stopped_when_every_mode_is() -> None:
    # Three modes of one wheel (Table 1's and two stiffer ones): the wheel's verdict is its
    # modes' largest growth; each threshold put back into every mode leaves that largest
    # growth at zero, of the other sign.
    stiffness = np.array([3.57e9, 4.5e9, 8e9])
    batch = CaseBatch.from_case(
        MEEHAN2020,
        wheel_stiffness=np.tile(stiffness, 4),
        wheel_damping=np.tile([103.0, 50.0, 60.0], 4),
        contact_angle=np.repeat([0.0, 0.08, 0.16, 0.24], 3),
    )
    t = lever_thresholds(batch, BOUNDS, modes=[3, 3, 3, 3])
    own = predict(batch).growth_rate.reshape(4, 3)
    np.testing.assert_array_equal(t.growth_rate, own.max(axis=1))
    checked = 0
    for w in range(4):
        dominant = 3 * w + int(np.argmax(own[w]))
        for k, lever in enumerate(t.levers):
            value = t.threshold[w, k]
            if not np.isfinite(value):
                continue
            rows = [3 * w + j for j in range(3)]
            if lever == Lever.WHEEL_DAMPING:  # the dominant mode's damper alone
                moved = [_with(batch, r, lever, value) if r == dominant else
                         _with(batch, r, lever, batch.wheel_damping[r]) for r in rows]  # fmt: skip
            else:
                moved = [_with(batch, r, lever, value) for r in rows]
            at = max(float(predict(m).growth_rate[0]) for m in moved)
            assert (at > 0) != (t.growth_rate[w] > 0), (w, lever)
            assert abs(at) <= 1e-6 * max(1.0, abs(t.growth_rate[w])), (w, lever, at)
            checked += 1
    assert checked >= 8


def _grid_nearest(batch: CaseBatch, i: int, lever: Lever, start: float) -> tuple[float, float]:
    """The nearest sign change of the growth on a fine grid of the lever's range (even and
    logarithmic points together), by the prediction alone: (its distance, the grid's step
    there)."""
    low, high = BOUNDS[lever]
    grid = np.unique(
        np.concatenate(
            [np.linspace(low, high, 4001), np.geomspace(max(low, high * 1e-7), high, 4001)]
        )
    )
    p = predict(_with(batch, i, lever, grid))
    g = p.growth_rate
    g0 = predict(_with(batch, i, lever, start)).growth_rate[0]
    # A verdict of the other sign where the model has one (not where a mode diverges
    # without oscillating or the friction turns negative).
    other = ((g > 0) != (g0 > 0)) & (p.unpredictable() == Unpredictable.NONE)
    if not other.any():
        return np.inf, 0.0
    k = int(np.argmin(np.where(other, np.abs(grid - start), np.inf)))
    step = float(np.max(np.abs(np.diff(grid[max(k - 1, 0) : k + 2]))))
    return float(abs(grid[k] - start)), step


@pytest.mark.parametrize(
    "lever", [Lever.WHEEL_DAMPING, Lever.STATIC_FRICTION, Lever.ANGLE_OF_ATTACK]
)
def test_the_threshold_is_the_nearest_change_of_verdict_on_a_fine_grid(lever: Lever) -> None:
    # An independent search: the prediction on 8,000 values of the lever. Where the grid
    # sees a change of verdict within a tenth of the range, the threshold is that change
    # (to the grid's step); it is never farther than the grid's nearest.
    batch = random_cases(np.random.default_rng(5), 80)
    t = lever_thresholds(batch, {lever: BOUNDS[lever]})
    low, high = BOUNDS[lever]
    near = 0
    computed = predict(batch).unpredictable() == Unpredictable.NONE
    for i in range(80):
        if not computed[i]:  # no verdict of its own: no threshold either
            assert np.isnan(t.threshold[i, 0])
            continue
        start, ours = t.current[i, 0], t.threshold[i, 0]
        distance, step = _grid_nearest(batch, i, lever, start)
        if np.isfinite(ours):
            assert abs(ours - start) <= distance + step, (i, ours, distance)
        if distance <= 0.1 * (high - low):
            near += 1
            assert np.isfinite(ours), (i, distance)
            assert abs(abs(ours - start) - distance) <= step, (i, ours, distance)
    assert near >= 5


def test_the_target_level_put_back_gives_the_target() -> None:
    batch = random_cases(np.random.default_rng(3), 80)
    p = predict(batch)
    loud = np.isfinite(p.spl) & p.squeal
    target = np.where(loud, p.spl - 6.0, 90.0)
    levers = {lv: BOUNDS[lv] for lv in (Lever.WHEEL_DAMPING, Lever.STATIC_FRICTION,
                                        Lever.ROLLING_SPEED)}  # fmt: skip
    t = lever_thresholds(batch, levers, target_spl=target)
    checked = 0
    for i in np.flatnonzero(loud):
        for k, lever in enumerate(t.levers):
            value = t.target[i, k]
            if not np.isfinite(value):
                continue
            q = predict(_with(batch, i, lever, value))
            # The first value at or below the target: the target itself where the level
            # falls continuously, or the onset's jump to no squeal.
            if q.squeal[0]:
                assert q.spl[0] == pytest.approx(target[i], abs=1e-6)
            checked += 1
    assert checked > 20
    # Quiet cases are below any target already: their own value.
    quiet = np.flatnonzero(~p.squeal)
    np.testing.assert_array_equal(t.target[quiet], t.current[quiet])
