"""The least change that stops squeal: for each lever, the value at which the verdict's growth
rate reaches zero, the other fields held (docs/MODEL.md §12).

The verdict of a case is the sign of the growth rate of the fastest exponent at its
operating point (§4a). Along one lever that growth rate is a smooth function of the lever's
value; its zero nearest the case's value is the lever's threshold. Each case and lever is
bracketed by stepping from the case's value toward the lever's bound until the growth changes
sign, then bisected, in one compiled loop over the batch (no per-case Python).

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, (17)–(21) (the growth and its damping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from domain import columns
from domain.arrays import Array
from domain.batch import CaseBatch, Columns
from domain.compiled import equation, kernel
from domain.linearisation import linearise_case
from domain.operating_point import fastest


class Lever(IntEnum):
    """What a track owner can change, and the field it moves."""

    WHEEL_DAMPING = 0  #: wheel.damping: a wheel damper's rating [N·s/m]
    RAIL_DAMPING = 1  #: a common factor on the rail's vertical and lateral dampings [-]
    STATIC_FRICTION = 2  #: creep.static_friction: a friction modifier's level [-]
    ANGLE_OF_ATTACK = 3  #: operation.angle_of_attack: steering [rad]
    CONTACT_ANGLE = 4  #: contact.angle: rail grinding, either side [rad]
    ROLLING_SPEED = 5  #: operation.rolling_speed [m/s]


#: Steps of the bracket search from the case's value to a bound (geometric where the bound
#: is far, so that a threshold near the value is found as closely as one near the bound).
SCAN_STEPS = 24
#: Bisections of a bracket: its width falls by 2^-48, below 1e-14 of the bracket.
BISECTIONS = 48


@kernel  # called, not inlined: the loop calls it from five places
def growth_of(row: Array) -> float:
    """The verdict's growth rate [1/s] of one case given as a column of a batch block (the
    fields in the order of :mod:`domain.columns`): Re s of the fastest exponent at the
    operating point, as :func:`domain.prediction.predict_case` takes it."""
    lin = linearise_case(
        row[columns.WHEEL_MASS],
        row[columns.WHEEL_DAMPING],
        row[columns.WHEEL_STIFFNESS],
        row[columns.SLIDING_DIRECTION],
        row[columns.MODE_ANGLE],
        row[columns.RAIL_VERTICAL_MASS],
        row[columns.RAIL_VERTICAL_DAMPING],
        row[columns.RAIL_VERTICAL_STIFFNESS],
        row[columns.RAIL_LATERAL_MASS],
        row[columns.RAIL_LATERAL_DAMPING],
        row[columns.RAIL_LATERAL_STIFFNESS],
        row[columns.CONTACT_STIFFNESS],
        row[columns.NORMAL_LOAD],
        row[columns.CONTACT_ANGLE],
        row[columns.STATIC_FRICTION],
        row[columns.CRITICAL_CREEP],
        row[columns.CONTACT_PARAMETER],
        row[columns.SLIP_SLOPE],
        row[columns.SLIDING_SLOPE],
        row[columns.ANGLE_OF_ATTACK],
        row[columns.ROLLING_SPEED],
    )
    return fastest(lin.steady.exponents)[0].real


@equation
def _value(base: Array, lever: int) -> float:
    """The case's own value of a lever (the rail damping factor is 1)."""
    if lever == Lever.WHEEL_DAMPING:
        return float(base[columns.WHEEL_DAMPING])
    if lever == Lever.RAIL_DAMPING:
        return 1.0
    if lever == Lever.STATIC_FRICTION:
        return float(base[columns.STATIC_FRICTION])
    if lever == Lever.ANGLE_OF_ATTACK:
        return float(base[columns.ANGLE_OF_ATTACK])
    if lever == Lever.CONTACT_ANGLE:
        return float(base[columns.CONTACT_ANGLE])
    return float(base[columns.ROLLING_SPEED])


@equation
def _set(row: Array, base: Array, lever: int, value: float, axial: bool) -> None:
    """Row = the case with the lever at ``value`` (an axial wheel mode's angle follows the
    contact angle)."""
    if lever == Lever.WHEEL_DAMPING:
        row[columns.WHEEL_DAMPING] = value
    elif lever == Lever.RAIL_DAMPING:
        row[columns.RAIL_VERTICAL_DAMPING] = base[columns.RAIL_VERTICAL_DAMPING] * value
        row[columns.RAIL_LATERAL_DAMPING] = base[columns.RAIL_LATERAL_DAMPING] * value
    elif lever == Lever.STATIC_FRICTION:
        row[columns.STATIC_FRICTION] = value
    elif lever == Lever.ANGLE_OF_ATTACK:
        row[columns.ANGLE_OF_ATTACK] = value
    elif lever == Lever.CONTACT_ANGLE:
        row[columns.CONTACT_ANGLE] = value
        if axial:
            row[columns.MODE_ANGLE] = value
    else:
        row[columns.ROLLING_SPEED] = value


@equation
def _toward(
    row: Array, base: Array, lever: int, axial: bool, start: float, end: float, g0: float
) -> float:
    """The zero of the growth rate between the case's value ``start`` and ``end`` nearest
    ``start`` (NaN where the sign does not change on the way): a scan for the first sign
    change, geometric where both ends are positive and far apart, then bisection."""
    if start == end or math.isnan(g0):
        return math.nan
    geometric = start > 0 and end > 0 and (end / start > 10 or start / end > 10)
    previous = start
    for k in range(1, SCAN_STEPS + 1):
        t = k / SCAN_STEPS
        v = start * (end / start) ** t if geometric else start + (end - start) * t
        _set(row, base, lever, v, axial)
        g = growth_of(row)
        if not math.isnan(g) and (g > 0) != (g0 > 0):
            lo, hi = previous, v
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                _set(row, base, lever, mid, axial)
                gm = growth_of(row)
                if (gm > 0) == (g0 > 0):
                    lo = mid
                else:
                    hi = mid
            return hi  # the first value with the other verdict
        previous = v
    return math.nan


@kernel
def _thresholds(
    c: Columns,
    levers: NDArray[np.int64],
    lows: Array,
    highs: Array,
    out: Array,
    current: Array,
    growth: Array,
) -> None:
    for i in range(c.shape[1]):
        base = c[:, i].copy()
        row = base.copy()
        axial = base[columns.MODE_ANGLE] == base[columns.CONTACT_ANGLE]
        g0 = growth_of(base)
        growth[i] = g0
        for k in range(levers.shape[0]):
            lever = levers[k]
            start = _value(base, lever)
            current[i, k] = start
            down = _toward(row, base, lever, axial, start, lows[k], g0)
            for j in range(row.shape[0]):
                row[j] = base[j]
            up = _toward(row, base, lever, axial, start, highs[k], g0)
            for j in range(row.shape[0]):
                row[j] = base[j]
            if math.isnan(down):
                out[i, k] = up
            elif math.isnan(up):
                out[i, k] = down
            else:
                out[i, k] = down if start - down <= up - start else up


@dataclass(frozen=True)
class Thresholds:
    """The threshold of each lever for each case (NaN where none lies within the lever's
    bounds), the case's growth rate and its own values."""

    growth_rate: Array  #: (cases,) [1/s]
    current: Array  #: (cases, levers): the case's value of each lever
    threshold: Array  #: (cases, levers): the nearest value with the other verdict
    levers: tuple[Lever, ...]


def lever_thresholds(batch: CaseBatch, bounds: dict[Lever, tuple[float, float]]) -> Thresholds:
    """For every case of a batch and every lever of ``bounds`` (its valid range), the value
    nearest the case's own at which the verdict changes: for a squealing case the least
    change that stops it, for a quiet one the margin before it starts.

    Examples
    --------
    Table 1 at θ_c = 0 squeals; a wheel damper of a few hundred N·s/m stops it:

    >>> from domain.parameters import MEEHAN2020
    >>> t = lever_thresholds(CaseBatch.from_case(MEEHAN2020), {Lever.WHEEL_DAMPING: (0, 1e6)})
    >>> 100 < float(t.threshold[0, 0]) < 1000
    True
    """
    levers = tuple(bounds)
    c = batch.columns()
    c = c.reshape(c.shape[0], -1)
    n = c.shape[1]
    out = np.full((n, len(levers)), np.nan)
    current = np.full((n, len(levers)), np.nan)
    growth = np.full(n, np.nan)
    lows = np.array([bounds[lv][0] for lv in levers], dtype=float)
    highs = np.array([bounds[lv][1] for lv in levers], dtype=float)
    kinds = np.array([int(lv) for lv in levers], dtype=np.int64)
    _thresholds(c, kinds, lows, highs, out, current, growth)
    return Thresholds(growth, current, out, levers)
