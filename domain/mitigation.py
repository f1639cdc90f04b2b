"""The least change that stops squeal: for each lever, the value at which the verdict's growth
rate reaches zero, the other fields held, and the value at which the level falls to a target
(docs/MODEL.md §12).

The verdict of a case is the sign of the growth rate of the fastest exponent at its
operating point (§4a). Along one lever that growth rate is a smooth function of the lever's
value; its zero nearest the case's value is the lever's threshold. Each case and lever is
bracketed by stepping outward from the case's value, both directions in order of distance,
until the growth changes sign, and the bracket is then narrowed by the Illinois method with a
bisection safeguard, in one compiled loop over the batch's cases (no per-case Python), on
every core.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, (15), (17)–(23).
.. [2] M. Dowell and P. Jarratt, "A modified regula falsi method for computing the root of an
   equation", BIT 11 (1971) 168–174 (the Illinois method).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from domain import columns
from domain.arrays import Array
from domain.batch import CaseBatch, Columns
from domain.compiled import equation, kernel, parallel_kernel, run_batch
from domain.linearisation import linearise_case
from domain.operating_point import fastest
from domain.prediction import Unpredictable, predict_one
from domain.wheel_modes import mode_starts


class Lever(IntEnum):
    """What a track owner can change, and the field it moves."""

    WHEEL_DAMPING = 0  #: wheel.damping: a wheel damper's rating [N·s/m]
    RAIL_DAMPING = 1  #: a common factor on the rail's vertical and lateral dampings [-]
    #: The local slope of the creep curve at the operating point per critical creep, the
    #: units of k_z2 in (15), with μ(ξ_o) held: a friction modifier [-]
    SLIDING_SLOPE = 2
    STATIC_FRICTION = 3  #: creep.static_friction: a friction modifier's level [-]
    ANGLE_OF_ATTACK = 4  #: operation.angle_of_attack: steering [rad]
    CONTACT_ANGLE = 5  #: contact.angle: rail grinding, either side [rad]
    ROLLING_SPEED = 6  #: operation.rolling_speed [m/s]


class Objective(IntEnum):
    """What a lever's root is the root of."""

    GROWTH = 0  #: the verdict's growth rate [1/s]: the threshold of squeal
    LEVEL = 1  #: the SPL less a target [dB]: where the level falls to the target


#: Steps of the bracket search from the case's value to each bound. They lengthen by
#: SCAN_GROWTH each, so that the first is 1/137 of the way and the last 0.45 of it: a small
#: change (the one that matters) is found as finely as by 137 even steps, a far one coarser;
#: a lever without a threshold costs 16 evaluations. 16 steps of 1.25 cost 32; against a
#: dense grid (bench/scan_resolution.py, cases with a change) they agreed on 99.8-100 % per
#: lever (the contact angle 79.7 %), these on 98.1-100 % (72.6 %): misses are narrow bands.
SCAN_STEPS = 8
SCAN_GROWTH = 1.8
#: Golden-section steps probing where the objective came near zero between scan steps
#: without crossing it: they narrow the probed interval to 0.618^12, 1/300 of it.
PROBES = 12
GOLDEN_SECTION = (3.0 - math.sqrt(5.0)) / 2.0
#: Most iterations narrowing a bracket: the safeguard's bisections halve it at least every
#: six, so that 150 narrow it by 2^-25 at worst; the tolerance ends it long before.
MAX_REFINEMENTS = 150
#: A bracket is narrow enough at RELATIVE_TOLERANCE of its end's magnitude plus
#: RANGE_TOLERANCE of the lever's range (for a threshold at zero): a damper's rating of
#: 250 N·s/m to 10⁻⁷ N·s/m in a range of 10⁶, the growth there zero to 10⁻⁹/s. 1e-13 of
#: both cost 8 % more evaluations.
RELATIVE_TOLERANCE = 1e-10
RANGE_TOLERANCE = 1e-13
#: Batches of at least this many cases run on every core: a case takes about a hundred
#: growth evaluations, so a small batch already pays for the threads.
PARALLEL_THRESHOLD = 16


@kernel  # called, not inlined: the loops call it from many places
def operating_point_of(row: Array) -> tuple[float, float, float, float]:
    """The verdict's growth rate [1/s] of one case given as a row of fields (in the order of
    :mod:`domain.columns`), Re s of the fastest exponent at the operating point as
    :func:`domain.prediction.predict_case` takes it (NaN where the case has no prediction);
    with ξ_o [-], μ(ξ_o) and dμ/dξ at ξ_o of the case's creep curve [-]."""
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
    growth = fastest(lin.steady.exponents)[0].real
    # No verdict where the case has no prediction (Unpredictable): a statically divergent
    # structure, a steady state diverging without oscillating, μ(ξ_o) < 0.
    if (
        lin.modes.statically_divergent
        or lin.steady.exponents.non_oscillatory
        or lin.steady.friction < 0
    ):
        growth = math.nan
    return growth, lin.nominal_creepage, lin.steady.friction, lin.steady.creep_slope


@kernel
def level_of(row: Array) -> tuple[bool, float, int]:
    """The verdict, the SPL [dB] (NaN without a level) and the :class:`Unpredictable` code of
    one case given as a column of a batch block: :func:`domain.prediction.predict_one`."""
    p = predict_one(
        row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], row[9],
        row[10], row[11], row[12], row[13], row[14], row[15], row[16], row[17], row[18],
        row[19], row[20], row[21],
    )  # fmt: skip
    return p.squeal, p.spl, p.unpredictable


@equation
def _dominant(rows: Array) -> tuple[float, int]:
    """A wheel's verdict over its modes (the rows): the largest growth rate [1/s] and its
    row, the first of equal ones (:func:`domain.wheel_modes.dominant_modes`); NaN where a
    mode has no prediction (then neither has the wheel)."""
    best, at = -math.inf, 0
    for j in range(rows.shape[0]):
        g = operating_point_of(rows[j])[0]
        if math.isnan(g):
            return math.nan, 0
        if g > best:
            best, at = g, j
    return best, at


@equation
def _excess(rows: Array, objective: int, target: float) -> float:
    """Positive on the side of the lever where the wheel squeals (GROWTH: its largest growth
    rate) or is louder than ``target`` (LEVEL: its dominant mode's SPL); NaN where it cannot
    be said. A squealing wheel without a level (docs/MODEL.md §5) counts as louder than any
    target."""
    growth, at = _dominant(rows)
    if objective == Objective.GROWTH or math.isnan(growth):
        return growth
    squeal, spl, unpredictable = level_of(rows[at])
    if unpredictable != Unpredictable.NONE:
        return math.nan
    if not squeal:
        return -1.0
    return spl - target if math.isfinite(spl) else 1.0


@equation
def _value(base: Array, lever: int, slope: float, dominant: int) -> float:
    """The wheel's own value of a lever: its field (the wheel damping of its dominant mode),
    1 for the rail damping factor, and the creep curve's slope at the operating point per
    critical creep for the sliding slope."""
    if lever == Lever.WHEEL_DAMPING:
        return float(base[dominant, columns.WHEEL_DAMPING])
    if lever == Lever.RAIL_DAMPING:
        return 1.0
    if lever == Lever.SLIDING_SLOPE:
        return slope * float(base[0, columns.CRITICAL_CREEP])
    if lever == Lever.STATIC_FRICTION:
        return float(base[0, columns.STATIC_FRICTION])
    if lever == Lever.ANGLE_OF_ATTACK:
        return float(base[0, columns.ANGLE_OF_ATTACK])
    if lever == Lever.CONTACT_ANGLE:
        return float(base[0, columns.CONTACT_ANGLE])
    return float(base[0, columns.ROLLING_SPEED])


@equation
def _range(
    base: Array, lever: int, low: float, high: float, creepage: float, friction: float
) -> tuple[float, float]:
    """The lever's range for this wheel from its field's bounds: for the rail damping factor
    the factors keeping every mode's rail dampings within theirs (none for an undamped
    rail); for the sliding slope those keeping the slip slope k_z1 = μ(ξ_o) − s (ξ_o/ξ_c − 1)
    of the curve positive (none where ξ_o ≤ ξ_c: the operating point is not on the falling
    branch)."""
    if lever == Lever.RAIL_DAMPING:
        most, least = 0.0, math.inf
        for j in range(base.shape[0]):
            for k in (columns.RAIL_VERTICAL_DAMPING, columns.RAIL_LATERAL_DAMPING):
                most = max(most, base[j, k])
                least = min(least, base[j, k])
        if not most > 0:
            return 1.0, 1.0
        return (low / least if low > 0 and least > 0 else 0.0), high / most
    if lever == Lever.SLIDING_SLOPE:
        beyond = creepage / base[0, columns.CRITICAL_CREEP] - 1.0
        if not beyond > 0 or not friction > 0:
            return math.nan, math.nan
        return low, min(high, math.nextafter(friction / beyond, -math.inf))
    return low, high


@equation
def _set(
    rows: Array,
    base: Array,
    lever: int,
    value: float,
    dominant: int,
    creepage: float,
    friction: float,
) -> None:
    """Rows = the wheel's modes with the lever at ``value``: the wheel damping of the
    dominant mode alone, every other lever on every mode. An axial mode's angle (q = θ_c)
    follows the contact angle; the sliding slope replaces the creep curve by the bilinear
    curve (15) through μ(ξ_o) with that slope at ξ_o."""
    if lever == Lever.WHEEL_DAMPING:
        rows[dominant, columns.WHEEL_DAMPING] = value
        return
    for j in range(rows.shape[0]):
        row, own = rows[j], base[j]
        if lever == Lever.RAIL_DAMPING:
            row[columns.RAIL_VERTICAL_DAMPING] = own[columns.RAIL_VERTICAL_DAMPING] * value
            row[columns.RAIL_LATERAL_DAMPING] = own[columns.RAIL_LATERAL_DAMPING] * value
        elif lever == Lever.SLIDING_SLOPE:
            beyond = creepage / own[columns.CRITICAL_CREEP] - 1.0
            row[columns.SLIP_SLOPE] = friction - value * beyond
            row[columns.SLIDING_SLOPE] = value
        elif lever == Lever.STATIC_FRICTION:
            row[columns.STATIC_FRICTION] = value
        elif lever == Lever.ANGLE_OF_ATTACK:
            row[columns.ANGLE_OF_ATTACK] = value
        elif lever == Lever.CONTACT_ANGLE:
            if own[columns.MODE_ANGLE] == own[columns.CONTACT_ANGLE]:
                row[columns.MODE_ANGLE] = value
            row[columns.CONTACT_ANGLE] = value
        else:
            row[columns.ROLLING_SPEED] = value


#: Largest ratio of a scan's ends stepped in log space: beyond it (a bound at the smallest
#: float above zero) the first step would cover nearly the whole way.
LOG_SCAN_RATIO = 1e8


@equation
def _point(start: float, end: float, k: int) -> float:
    """Step k of SCAN_STEPS from ``start`` to ``end``, each SCAN_GROWTH times the last: in
    log space where both are positive and a decade to LOG_SCAN_RATIO apart, else in the
    value."""
    t = (SCAN_GROWTH**k - 1.0) / (SCAN_GROWTH**SCAN_STEPS - 1.0)
    if start > 0 and end > 0:
        ratio = max(end / start, start / end)
        if 10 < ratio <= LOG_SCAN_RATIO:
            return float(start * (end / start) ** t)
    return start + (end - start) * t


class _Search(NamedTuple):
    """One lever of one wheel, searched for one objective's root."""

    rows: Array  #: the wheel's modes as moved: work rows (modes, fields)
    base: Array  #: the wheel's modes
    lever: int
    dominant: int  #: the row of the dominant mode, whose damping the wheel damping moves
    creepage: float  #: ξ_o of the case [-]
    friction: float  #: μ(ξ_o) of its creep curve [-]
    objective: int  #: an :class:`Objective`
    target: float  #: the target SPL of Objective.LEVEL [dB]


@equation
def _excess_at(s: _Search, value: float) -> float:
    """:func:`_excess` of the wheel with the lever at ``value``."""
    _set(s.rows, s.base, s.lever, value, s.dominant, s.creepage, s.friction)
    return _excess(s.rows, s.objective, s.target)


@equation
def _refine(
    s: _Search,
    positive: bool,
    lo: float,
    f_lo: float,
    hi: float,
    f_hi: float,
    scale: float,
) -> float:
    """Narrow a bracket [lo, hi] (lo on the case's side, hi on the other) by the Illinois
    method; every third step a bisection where the bracket has not halved since the last
    check (regula falsi's iterates converge while one end stays, so a width that does not
    halve in one step is no failure; a bisection after each such step was measured 30 %
    slower), and a bisection where an end has no value. The end of the other side (a NaN
    counts as the case's side, so that the answer is a value known to be on the other)."""
    checkpoint = abs(hi - lo)
    last = 0  # which end the previous step moved: -1 lo, +1 hi
    for it in range(MAX_REFINEMENTS):
        width = abs(hi - lo)
        if width <= RELATIVE_TOLERANCE * max(abs(lo), abs(hi)) + RANGE_TOLERANCE * scale:
            break
        bisect = False
        if it > 0 and it % 3 == 0:
            bisect = width > 0.5 * checkpoint
            checkpoint = width
        x = 0.5 * (lo + hi)
        if not bisect and math.isfinite(f_lo) and math.isfinite(f_hi) and f_lo != f_hi:
            y = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            if min(lo, hi) < y < max(lo, hi):
                x = y
        f = _excess_at(s, x)
        if math.isnan(f) or (f > 0) == positive:
            lo, f_lo = x, f
            if last == -1:
                f_hi *= 0.5
            last = -1
        else:
            hi, f_hi = x, f
            if last == 1:
                f_lo *= 0.5
            last = 1
    return hi


@equation
def _probe(
    s: _Search,
    positive: bool,
    a: float,
    b: float,
    f_b: float,
    c: float,
) -> tuple[float, float]:
    """A point of the other side between ``a`` and ``c``, about ``b`` where the objective
    came nearest zero of the three, by a golden-section search toward zero (NaN, NaN where
    PROBES steps find none): a band of the other verdict narrower than the scan's steps."""
    sign = 1.0 if positive else -1.0
    h_b = sign * f_b
    for _ in range(PROBES):
        far = c if abs(c - b) > abs(b - a) else a
        x = b + GOLDEN_SECTION * (far - b)
        f = _excess_at(s, x)
        if math.isnan(f):
            break
        if (f > 0) != positive:
            return x, f
        h = sign * f
        if h < h_b:  # x is the new middle; b an end
            if far == c:
                a = b
            else:
                c = b
            b, h_b = x, h
        elif far == c:
            c = x
        else:
            a = x
    return math.nan, math.nan


@equation
def _nearest(
    s: _Search,
    start: float,
    low: float,
    high: float,
    f_start: float,
) -> float:
    """The root of the objective nearest ``start`` within [low, high] (NaN where the sign
    does not change there): both directions stepped in order of distance, a step where the
    objective turns back from zero probed by :func:`_probe`, each bracket narrowed by
    :func:`_refine`; a direction stops once its steps are farther than a root found, or at
    a value without a prediction."""
    if math.isnan(f_start) or math.isnan(low) or math.isnan(high):
        return math.nan
    positive = f_start > 0
    sign = 1.0 if positive else -1.0
    scale = high - low
    best, best_distance = math.nan, math.inf
    k_down, k_up = 0, 0
    # Each direction's last two points (the one before the last: NaN at the start).
    prev_down, prev_up = start, start
    f_down, f_up = f_start, f_start
    before_down, before_up = math.nan, math.nan
    f_before_down, f_before_up = math.nan, math.nan
    down_done, up_done = not start > low, not start < high
    while not (down_done and up_done):
        v_down = _point(start, low, k_down + 1)
        v_up = _point(start, high, k_up + 1)
        down = not down_done and (up_done or start - v_down <= v_up - start)
        if down:
            v, prev, f_prev, before, f_before = (
                v_down, prev_down, f_down, before_down, f_before_down,
            )  # fmt: skip
        else:
            v, prev, f_prev, before, f_before = v_up, prev_up, f_up, before_up, f_before_up
        done = abs(prev - start) >= best_distance
        f = math.nan
        if not done:
            f = _excess_at(s, v)
            lo, f_lo, hi, f_hi = prev, f_prev, v, f
            other = not math.isnan(f) and (f > 0) != positive
            if (
                not other
                and math.isfinite(f)
                and math.isfinite(f_prev)
                and math.isfinite(f_before)
                and sign * f_prev < sign * f_before
                and sign * f_prev < sign * f
            ):
                x, f_x = _probe(s, positive, before, prev, f_prev, v)
                if not math.isnan(x):
                    other = True
                    lo, f_lo, hi, f_hi = before, f_before, x, f_x
            if other:
                r = _refine(s, positive, lo, f_lo, hi, f_hi, scale)
                if abs(r - start) < best_distance:
                    best, best_distance = r, abs(r - start)
                done = True
            elif math.isnan(f):
                # Where the model has no prediction the lever's search ends: beyond it a
                # verdict would be reached only through values without one.
                done = True
        if down:
            before_down, f_before_down = prev_down, f_down
            prev_down, f_down, k_down = v, f, k_down + 1
            down_done = done or k_down == SCAN_STEPS
        else:
            before_up, f_before_up = prev_up, f_up
            prev_up, f_up, k_up = v, f, k_up + 1
            up_done = done or k_up == SCAN_STEPS
    return best


@equation
def _restore(rows: Array, base: Array) -> None:
    for j in range(rows.shape[0]):
        for k in range(rows.shape[1]):
            rows[j, k] = base[j, k]


@kernel  # called, not inlined: inside a prange body numba's parfor passes hoisted its work
# arrays out of the loop, shared by the threads; compiled once, it also compiles faster
def _wheel_thresholds(
    c: Columns,
    g: int,
    starts: NDArray[np.int64],
    counts: NDArray[np.int64],
    levers: NDArray[np.int64],
    lows: Array,
    highs: Array,
    targets: Array,
    growth: Array,
    out: NDArray[np.float64],
) -> None:
    """Every lever of wheel ``g`` (rows starts[g] … + counts[g] of the batch, its modes):
    out[:, g, k] = current, low, high, threshold, the level there, the target's value."""
    # Rows (modes, fields), C-contiguous: each mode's fields a contiguous row.
    base = np.empty((counts[g], c.shape[0]))
    for j in range(counts[g]):
        for k in range(c.shape[0]):
            base[j, k] = c[k, starts[g] + j]
    rows = base.copy()
    g0, dominant = _dominant(base)
    _, creepage, friction, slope = operating_point_of(base[dominant])
    growth[g] = g0
    target = targets[g]
    f_level = math.nan
    if not math.isnan(target):
        f_level = _excess(base, Objective.LEVEL, target)
    for k in range(levers.shape[0]):
        lever = levers[k]
        start = _value(base, lever, slope, dominant)
        low, high = _range(base, lever, lows[k], highs[k], creepage, friction)
        growth_search = _Search(
            rows, base, lever, dominant, creepage, friction, Objective.GROWTH.value, 0.0
        )
        t = _nearest(growth_search, start, low, high, g0)
        _restore(rows, base)
        level = math.nan
        if math.isfinite(t):
            _set(rows, base, lever, t, dominant, creepage, friction)
            now, at = _dominant(rows)
            if now > 0:
                level = level_of(rows[at])[1]
            _restore(rows, base)
        reached = math.nan
        if f_level <= 0:  # at or below the target already
            reached = start
        elif f_level > 0:
            level_search = _Search(
                rows, base, lever, dominant, creepage, friction, Objective.LEVEL.value, target
            )
            reached = _nearest(level_search, start, low, high, f_level)
            _restore(rows, base)
        out[0, g, k] = start
        out[1, g, k] = low
        out[2, g, k] = high
        out[3, g, k] = t
        out[4, g, k] = level
        out[5, g, k] = reached


@kernel
def _thresholds(
    c: Columns,
    starts: NDArray[np.int64],
    counts: NDArray[np.int64],
    levers: NDArray[np.int64],
    lows: Array,
    highs: Array,
    targets: Array,
    growth: Array,
    out: NDArray[np.float64],
) -> None:
    for g in range(starts.shape[0]):
        _wheel_thresholds(c, g, starts, counts, levers, lows, highs, targets, growth, out)


@parallel_kernel
def _thresholds_parallel(
    c: Columns,
    starts: NDArray[np.int64],
    counts: NDArray[np.int64],
    levers: NDArray[np.int64],
    lows: Array,
    highs: Array,
    targets: Array,
    growth: Array,
    out: NDArray[np.float64],
) -> None:
    for g in numba.prange(starts.shape[0]):
        _wheel_thresholds(c, g, starts, counts, levers, lows, highs, targets, growth, out)


@dataclass(frozen=True)
class Thresholds:
    """Each lever of each wheel (a case, or a case's wheel modes together): its value, its
    range, its threshold and the value reaching a target level; arrays of (wheels, levers)
    unless said, NaN where there is none."""

    levers: tuple[Lever, ...]
    growth_rate: Array  #: (wheels,): the verdict's growth rate, the largest of its modes' [1/s]
    current: Array  #: the wheel's value of each lever (the lever's unit)
    low: Array  #: the lever's range searched for this wheel: its low end
    high: Array  #: and its high end
    threshold: Array  #: the nearest value with the other verdict (the lever's unit)
    level_after: Array  #: the SPL there [dB]; NaN where it does not squeal or has no level
    target: (
        Array  #: the nearest value at which the SPL is at or below the target (the lever's unit)
    )


def lever_thresholds(
    batch: CaseBatch,
    bounds: dict[Lever, tuple[float, float]],
    target_spl: float | Array | None = None,
    workers: int | None = None,
    modes: ArrayLike | None = None,
) -> Thresholds:
    """For every wheel of a batch and every lever of ``bounds`` (the valid range of its
    field; for the rail damping factor that of the rail's dampings [N·s/m]), the value
    nearest the wheel's own at which its verdict changes: for a squealing wheel the least
    change that stops it, for a quiet one the margin before it starts.

    Parameters
    ----------
    batch : CaseBatch
    bounds : dict
        Lever → (low, high) of its field, in the lever's units.
    target_spl : float or numpy.ndarray, optional
        A level per wheel (or one for all) [dB]: each lever's value nearest the wheel's own
        at which the SPL is at or below it (the wheel's own value where it already is).
    workers : int, optional
        Threads for a batch of at least :data:`PARALLEL_THRESHOLD` wheels (default: every
        core); ``1`` keeps it in the calling thread.
    modes : array_like of int, optional
        The number of consecutive rows of each wheel, its modes (docs/MODEL.md §10; default:
        one each). A wheel's verdict is its modes' largest growth rate, its level its dominant
        mode's; every lever moves every mode but the wheel damping, which moves the dominant
        mode's.

    Examples
    --------
    Table 1 at θ_c = 0 squeals; a wheel damper of a few hundred N·s/m stops it:

    >>> from domain.parameters import MEEHAN2020
    >>> t = lever_thresholds(CaseBatch.from_case(MEEHAN2020), {Lever.WHEEL_DAMPING: (0, 1e6)})
    >>> print(f"{t.threshold[0, 0]:.2f} N·s/m")
    250.47 N·s/m
    """
    levers = tuple(bounds)
    c = batch.columns()
    c = c.reshape(c.shape[0], -1)
    counts = np.ones(c.shape[1], dtype=np.int64) if modes is None else np.asarray(modes)
    counts = counts.astype(np.int64)
    starts = mode_starts(counts).astype(np.int64)
    if int(counts.sum()) != c.shape[1]:
        raise ValueError(f"modes count {int(counts.sum())} rows; the batch has {c.shape[1]}")
    n = len(counts)
    out = np.full((6, n, len(levers)), np.nan)
    growth = np.full(n, np.nan)
    lows = np.array([bounds[lv][0] for lv in levers], dtype=float)
    highs = np.array([bounds[lv][1] for lv in levers], dtype=float)
    kinds = np.array([int(lv) for lv in levers], dtype=np.int64)
    targets = np.broadcast_to(
        np.asarray(np.nan if target_spl is None else target_spl, dtype=float), (n,)
    ).copy()
    run_batch(
        _thresholds_parallel,
        _thresholds,
        n,
        PARALLEL_THRESHOLD,
        workers,
        c,
        starts,
        counts,
        kinds,
        lows,
        highs,
        targets,
        growth,
        out,
    )
    return Thresholds(levers, growth, *out)
