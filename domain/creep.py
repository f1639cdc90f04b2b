"""Lateral creep: the de Beer falling-friction curve and its bilinear approximation.

The nominal creepage (7), the de Beer curve (5) with its normalised creepage (8), the bilinear
curve (15) and its tuning (35), and the contact parameter of the analytical model; written out
in docs/MODEL.md §§2 and 4 (P. A. Meehan, J. Sound Vib. 465 (2020) 115025, with the curve of
de Beer et al. as that paper gives it).

Each equation is a compiled scalar function; the analytical batch loops and the simulation's
right-hand side call the same ones. :func:`domain.elementwise.elementwise` evaluates them
over arrays (curves, tests).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from domain.compiled import equation

#: Velocity constants of the de Beer speed factor h(v) in (5) [m/s].
DE_BEER_VELOCITY_1 = 0.138
DE_BEER_VELOCITY_2 = 6.9
#: exp(−6.9/v) = exp(−0.138/v)^50: one exponential and six products instead of two.
_VELOCITY_RATIO = 50
assert DE_BEER_VELOCITY_2 == _VELOCITY_RATIO * DE_BEER_VELOCITY_1
#: Beyond x = a/v of 700, x² e^(−x) underflows: the term of h′(v) is 0 [-].
_NEGLIGIBLE_EXPONENT = 700.0


@equation
def nominal_creepage(angle_of_attack: float, contact_angle: float) -> float:
    r"""Nominal lateral creepage in the contact plane, equation (7).

    Parameters
    ----------
    angle_of_attack : float
        Angle of attack θ_A [rad].
    contact_angle : float
        Contact angle θ_c [rad].

    Returns
    -------
    float
        ξ_o = θ_A / cos θ_c [-].

    Examples
    --------
    >>> print(f"{nominal_creepage(0.016, 0.16):.6f}")  # Table 1: 16 mrad at 0.16 rad
    0.016207

    References
    ----------
    .. [1] Meehan (2020), eq. (7).
    """
    return angle_of_attack / math.cos(contact_angle)


@equation
def _creepage_factor(normalised_creepage: float) -> tuple[float, float]:
    """g(u) of (5) and its derivative g′(u): u − u²/3 + u³/27 and 1 − 2u/3 + u²/9 up to
    u = 3, 1 and 0 beyond."""
    u = normalised_creepage
    if u <= 3.0:
        return u * (1.0 - u * (1.0 / 3.0 - u * (1.0 / 27.0))), 1.0 - u * (
            2.0 / 3.0 - u * (1.0 / 9.0)
        )
    return 1.0, 0.0


@equation
def _speed_factor(slip_velocity: float) -> tuple[float, float]:
    """h(v) of (5) and its derivative h′(v) [s/m]; h → 1 and h′ → 0 as v → 0.

    exp(−6.9/v) = exp(−0.138/v)^50: one exponential and six products instead of two. h′(v) =
    −Σ ½ a_k x_k² e^(−x_k) / a_k with x_k = a_k / v: as v → 0 the exponentials win
    (x² e^(−x) → 0), where x² alone would overflow.
    """
    v = slip_velocity
    if v <= 0.0:
        return 1.0, 0.0
    e1 = math.exp(-DE_BEER_VELOCITY_1 / v)
    e2 = e1 * e1
    e4 = e2 * e2
    e8 = e4 * e4
    e16 = e8 * e8
    e32 = e16 * e16
    e50 = e32 * e16 * e2
    dh = 0.0
    for velocity, e in ((DE_BEER_VELOCITY_1, e1), (DE_BEER_VELOCITY_2, e50)):
        x = velocity / v
        if x < _NEGLIGIBLE_EXPONENT:
            dh -= 0.5 * x * x * e / velocity
    return 1.0 - 0.5 * e1 - 0.5 * e50, dh


@equation
def de_beer_adhesion(
    normalised_creepage: float, slip_velocity: float, static_friction: float
) -> float:
    r"""μ_s g(ξ′) h(v) of (5) for ξ ≥ 0: the de Beer curve by its normalised creepage and slip
    velocity [-].

    Parameters
    ----------
    normalised_creepage : float
        ξ′ = |ξ| k_z3 / N (8) [-].
    slip_velocity : float
        v = |ξ| V_0 [m/s].
    static_friction : float
        μ_s [-].

    Notes
    -----
    .. math:: g(u) = u - u^2/3 + u^3/27\ (u ≤ 3),\ 1\ \text{beyond}; \quad
              h(v) = 1 - ½ e^{-0.138/v} - ½ e^{-6.9/v}

    so that h → 1 as v → 0. The simulation's right-hand side calls this with ξ′ and v of its
    state (:func:`domain.equations_of_motion.friction`).

    Examples
    --------
    >>> print(f"{de_beer_adhesion(0.016 * 273.3, 0.016 * 17.8, 0.478):.4f}")  # Table 1
    0.3308
    """
    g, _ = _creepage_factor(normalised_creepage)
    h, _ = _speed_factor(slip_velocity)
    return static_friction * g * h


@equation
def de_beer_friction(
    creepage: float,
    static_friction: float,
    contact_parameter: float,
    normal_load: float,
    rolling_speed: float,
) -> float:
    r"""Lateral adhesion ratio μ(ξ) of de Beer et al., equation (5).

    Parameters
    ----------
    creepage : float
        Lateral creepage ξ [-]; the curve is odd in ξ.
    static_friction : float
        Static friction coefficient constant μ_s [-].
    contact_parameter : float
        Simulation contact parameter k_z3 [N].
    normal_load : float
        Nominal normal load N [N].
    rolling_speed : float
        Rolling speed V_0 [m/s].

    Returns
    -------
    float
        μ(ξ) [-].

    Notes
    -----
    .. math::

        μ(ξ) = \operatorname{sign}(ξ)\, μ_s\, g(ξ')\, h(|ξ| V_0),\quad
        ξ' = |ξ| k_{z3} / N  \quad (8)

    with g and h of :func:`de_beer_adhesion`.

    Examples
    --------
    Table 1 (dry) at the critical creep and at the nominal creepage:

    >>> print(f"{de_beer_friction(0.007, 0.478, 2.733e5, 1000.0, 17.8):.4f}")
    0.3801
    >>> print(f"{de_beer_friction(-0.016, 0.478, 2.733e5, 1000.0, 17.8):.4f}")  # odd in ξ
    -0.3308

    References
    ----------
    .. [1] Meehan (2020), eqs. (5) and (8).
    """
    a = abs(creepage)
    mu = de_beer_adhesion(a * contact_parameter / normal_load, a * rolling_speed, static_friction)
    return mu if creepage >= 0.0 else -mu


@equation
def de_beer_slope(
    creepage: float,
    static_friction: float,
    contact_parameter: float,
    normal_load: float,
    rolling_speed: float,
) -> float:
    r"""Local slope dμ/dξ of the de Beer curve (5) [-], even in ξ.

    Parameters
    ----------
    creepage : float
        Lateral creepage ξ [-].
    static_friction, contact_parameter, normal_load, rolling_speed : float
        μ_s [-], k_z3 [N], N [N], V_0 [m/s], as :func:`de_beer_friction`.

    Returns
    -------
    float
        dμ/dξ [-]: negative where friction falls with creepage, the source of squeal.

    Notes
    -----
    The derivative of (5) for ξ > 0, with u = ξ k_z3/N and v = ξ V_0:

    .. math::

        \frac{dμ}{dξ} = μ_s \left[ g'(u) \frac{k_{z3}}{N} h(v) + g(u)\, h'(v)\, V_0 \right],
        \quad g'(u) = 1 - \frac{2u}{3} + \frac{u^2}{9}\ (u ≤ 3,\ 0\ \text{beyond}),
        \quad h'(v) = -\frac{0.138}{2v^2} e^{-0.138/v} - \frac{6.9}{2v^2} e^{-6.9/v}

    At ξ = 0 the slope is μ_s k_z3 / N (h and its derivatives vanish as v → 0).

    Examples
    --------
    Table 1 at its nominal creepage, beyond the friction peak (falling friction), and at the
    critical creep, before it:

    >>> print(f"{de_beer_slope(0.016, 0.478, 2.733e5, 1000.0, 17.8):.3f}")
    -4.458
    >>> print(f"{de_beer_slope(0.007, 0.478, 2.733e5, 1000.0, 17.8):.3f}")
    2.416

    References
    ----------
    .. [1] Meehan (2020), eq. (5); docs/MODEL.md §4a.
    """
    a = abs(creepage)
    per_creepage = contact_parameter / normal_load
    g, dg = _creepage_factor(a * per_creepage)
    h, dh = _speed_factor(a * rolling_speed)
    return static_friction * (dg * per_creepage * h + g * dh * rolling_speed)


class BilinearSlopes(NamedTuple):
    """The slopes of the bilinear creep curve (15) [-]."""

    slip_slope: float  #: k_z1, the friction at the critical creep
    sliding_slope: float  #: k_z2, the full-sliding slope per critical creep (negative: falling)


@equation
def bilinear_slopes(
    nominal_creepage: float,
    critical_creep: float,
    static_friction: float,
    contact_parameter: float,
    normal_load: float,
    rolling_speed: float,
) -> BilinearSlopes:
    r"""Tune the bilinear creep slopes to the de Beer curve, equation (35).

    Parameters
    ----------
    nominal_creepage : float
        ξ_o [-].
    critical_creep : float
        ξ_c [-].
    static_friction, contact_parameter, normal_load, rolling_speed : float
        de Beer curve parameters μ_s [-], k_z3 [N], N [N], V_0 [m/s].

    Returns
    -------
    BilinearSlopes

    Notes
    -----
    .. math::

        k_{z1} = μ(ξ_c), \qquad
        k_{z2} = \frac{(μ(2ξ_o - ξ_c) - μ(ξ_c))\, ξ_c}{2ξ_o - 2ξ_c}   \quad (35)

    The sliding slope is the secant from the critical creep to the far side of a creep
    oscillation centred on ξ_o. At ξ_o = ξ_c the secant degenerates to the tangent (a central
    difference), which is what is returned there.

    Examples
    --------
    Table 1 at θ_c = 0; the paper gives k_z1 = 0.380 and k_z2 = −0.030:

    >>> slopes = bilinear_slopes(0.016, 0.007, 0.478, 2.733e5, 1000.0, 17.8)
    >>> print(f"{slopes.slip_slope:.4f} {slopes.sliding_slope:.4f}")
    0.3801 -0.0301

    References
    ----------
    .. [1] Meehan (2020), eq. (35).
    """
    xo, xc = nominal_creepage, critical_creep
    mu_c = de_beer_friction(xc, static_friction, contact_parameter, normal_load, rolling_speed)
    span = 2.0 * xo - 2.0 * xc
    if abs(span) <= 1e-12 * max(xc, 1e-300):
        step = 1e-6 * xc
        ahead = de_beer_friction(
            xc + step, static_friction, contact_parameter, normal_load, rolling_speed
        )
        behind = de_beer_friction(
            xc - step, static_friction, contact_parameter, normal_load, rolling_speed
        )
        return BilinearSlopes(mu_c, (ahead - behind) / (2.0 * step) * xc)
    far = de_beer_friction(
        2.0 * xo - xc, static_friction, contact_parameter, normal_load, rolling_speed
    )
    return BilinearSlopes(mu_c, (far - mu_c) * xc / span)


@equation
def bilinear_friction(
    creepage: float, slip_slope: float, sliding_slope: float, critical_creep: float
) -> float:
    r"""Bilinear adhesion ratio, equation (15), odd in ξ.

    Parameters
    ----------
    creepage : float
        ξ [-].
    slip_slope, sliding_slope : float
        k_z1, k_z2 [-].
    critical_creep : float
        ξ_c [-].

    Returns
    -------
    float
        μ [-]: k_z1 ξ/ξ_c up to ξ_c, k_z1 + k_z2 (ξ/ξ_c − 1) beyond.

    Examples
    --------
    Meets (5) at ξ_c and at 2ξ_o − ξ_c, by (35):

    >>> print(f"{bilinear_friction(0.025, 0.3801, -0.0301, 0.007):.4f}")
    0.3027

    References
    ----------
    .. [1] Meehan (2020), eq. (15).
    """
    u = abs(creepage) / critical_creep
    mu = slip_slope * u if u <= 1.0 else slip_slope + sliding_slope * (u - 1.0)
    return mu if creepage >= 0.0 else -mu


@equation
def bilinear_slope(
    creepage: float, slip_slope: float, sliding_slope: float, critical_creep: float
) -> float:
    r"""Local slope dμ/dξ of the bilinear curve (15) [-], even in ξ.

    Returns
    -------
    float
        k_z1/ξ_c up to the critical creep, k_z2/ξ_c beyond.

    Examples
    --------
    >>> print(f"{bilinear_slope(0.016, 0.3801, -0.0301, 0.007):.3f}")
    -4.300

    References
    ----------
    .. [1] Meehan (2020), eq. (15).
    """
    u = abs(creepage) / critical_creep
    return (slip_slope if u <= 1.0 else sliding_slope) / critical_creep


@equation
def analytical_contact_parameter(normal_load: float, critical_creep: float) -> float:
    r"""Contact parameter of the analytical model, k_z3a = N / ξ_c [N].

    Notes
    -----
    docs/MODEL.md §4 *Reading*: in (17), (19), (23) and (24) the contact parameter is the bilinear
    curve's normalisation, so that N dμ/dξ = k_z k_z3a, not the simulation's k_z3.

    Examples
    --------
    >>> print(f"{analytical_contact_parameter(1000.0, 0.007):.5g} N")  # Table 1
    1.4286e+05 N
    """
    return normal_load / critical_creep
