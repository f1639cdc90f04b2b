"""Lateral creep: the de Beer falling-friction curve and its bilinear approximation.

The nominal creepage (7), the de Beer curve (5) with its normalised creepage (8), the bilinear
curve (15) and its tuning (35), and the contact parameter of the analytical model; written out
in docs/MODEL.md §§2 and 4 (P. A. Meehan, J. Sound Vib. 465 (2020) 115025, with the curve of
de Beer et al. as that paper gives it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from domain.arrays import Array

#: Velocity constants of the de Beer speed factor h(v) in (5) [m/s].
DE_BEER_VELOCITY_1 = 0.138
DE_BEER_VELOCITY_2 = 6.9


def nominal_creepage(angle_of_attack: ArrayLike, contact_angle: ArrayLike) -> Array:
    r"""Nominal lateral creepage in the contact plane, equation (7).

    Parameters
    ----------
    angle_of_attack : array_like
        Angle of attack θ_A [rad].
    contact_angle : array_like
        Contact angle θ_c [rad].

    Returns
    -------
    numpy.ndarray
        ξ_o = θ_A / cos θ_c [-].

    Examples
    --------
    >>> nominal_creepage(0.016, [0.0, 0.16])  # Table 1: 16 mrad
    array([0.016     , 0.01620701])

    References
    ----------
    .. [1] Meehan (2020), eq. (7).
    """
    result: Array = np.asarray(angle_of_attack, dtype=float) / np.cos(
        np.asarray(contact_angle, float)
    )
    return result


def de_beer_friction(
    creepage: ArrayLike,
    static_friction: ArrayLike,
    contact_parameter: ArrayLike,
    normal_load: ArrayLike,
    rolling_speed: ArrayLike,
) -> Array:
    r"""Lateral adhesion ratio μ(ξ) of de Beer et al., equation (5).

    Parameters
    ----------
    creepage : array_like
        Lateral creepage ξ [-]; the curve is odd in ξ.
    static_friction : array_like
        Static friction coefficient constant μ_s [-].
    contact_parameter : array_like
        Simulation contact parameter k_z3 [N].
    normal_load : array_like
        Nominal normal load N [N].
    rolling_speed : array_like
        Rolling speed V_0 [m/s].

    Returns
    -------
    numpy.ndarray
        μ(ξ) [-].

    Notes
    -----
    .. math::

        μ(ξ) = \operatorname{sign}(ξ)\, μ_s\, g(ξ')\, h(|ξ| V_0),\quad
        ξ' = |ξ| k_{z3} / N  \quad (8)

    with :math:`g(u) = u - u^2/3 + u^3/27` for :math:`u ≤ 3` and 1 beyond, and
    :math:`h(v) = 1 - ½ e^{-0.138/v} - ½ e^{-6.9/v}`, so that h → 1 as v → 0.

    Examples
    --------
    Table 1 (dry) at the critical creep and at the nominal creepage:

    >>> de_beer_friction([0.007, 0.016], 0.478, 2.733e5, 1000.0, 17.8).round(4)
    array([0.3801, 0.3308])

    References
    ----------
    .. [1] Meehan (2020), eqs. (5) and (8).
    """
    xi = np.asarray(creepage, dtype=float)
    abs_xi = np.abs(xi)
    u = abs_xi * np.asarray(contact_parameter, float) / np.asarray(normal_load, float)
    g = np.where(u <= 3.0, u - u**2 / 3.0 + u**3 / 27.0, 1.0)
    slip_velocity = abs_xi * np.asarray(rolling_speed, float)
    # 1/v = inf at v = 0 gives exp(-inf) = 0, the h -> 1 limit; only the warning is silenced.
    with np.errstate(divide="ignore"):
        inv_v = 1.0 / slip_velocity
    h = 1.0 - 0.5 * np.exp(-DE_BEER_VELOCITY_1 * inv_v) - 0.5 * np.exp(-DE_BEER_VELOCITY_2 * inv_v)
    result: Array = np.sign(xi) * np.asarray(static_friction, float) * g * h
    return result


def de_beer_slope(
    creepage: ArrayLike,
    static_friction: ArrayLike,
    contact_parameter: ArrayLike,
    normal_load: ArrayLike,
    rolling_speed: ArrayLike,
) -> Array:
    r"""Local slope dμ/dξ of the de Beer curve (5) [-], even in ξ.

    Parameters
    ----------
    creepage : array_like
        Lateral creepage ξ [-].
    static_friction, contact_parameter, normal_load, rolling_speed : array_like
        μ_s [-], k_z3 [N], N [N], V_0 [m/s], as :func:`de_beer_friction`.

    Returns
    -------
    numpy.ndarray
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

    >>> de_beer_slope([0.016, 0.007], 0.478, 2.733e5, 1000.0, 17.8).round(3)
    array([-4.458,  2.416])

    References
    ----------
    .. [1] Meehan (2020), eq. (5); docs/MODEL.md §4a.
    """
    abs_xi = np.abs(np.asarray(creepage, dtype=float))
    per_creepage = np.asarray(contact_parameter, float) / np.asarray(normal_load, float)
    u = abs_xi * per_creepage
    g = np.where(u <= 3.0, u - u**2 / 3.0 + u**3 / 27.0, 1.0)
    dg = np.where(u <= 3.0, 1.0 - 2.0 * u / 3.0 + u**2 / 9.0, 0.0)
    speed = np.asarray(rolling_speed, float)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        inv_v = 1.0 / (abs_xi * speed)
        e1 = np.exp(-DE_BEER_VELOCITY_1 * inv_v)
        e2 = np.exp(-DE_BEER_VELOCITY_2 * inv_v)
        h = 1.0 - 0.5 * e1 - 0.5 * e2
        # h'(v) = −Σ ½ a_k x_k² e^(−x_k) / a_k with x_k = a_k / v: as v → 0 the exponentials
        # win (x² e^(−x) → 0), where x² alone would overflow.
        dh = np.zeros(np.shape(inv_v))
        for a, e in ((DE_BEER_VELOCITY_1, e1), (DE_BEER_VELOCITY_2, e2)):
            x = a * inv_v
            dh = dh - np.where(x < 700.0, 0.5 * x * x * e / a, 0.0)
    result: Array = np.asarray(static_friction, float) * (dg * per_creepage * h + g * dh * speed)
    return result


@dataclass(frozen=True)
class BilinearCreep:
    """Bilinear creep curve (15) tuned to the de Beer curve by (35).

    Attributes
    ----------
    slip_slope : numpy.ndarray
        k_z1, the friction at the critical creep [-].
    sliding_slope : numpy.ndarray
        k_z2, the full-sliding slope per critical creep [-] (negative: falling friction).
    critical_creep : numpy.ndarray
        ξ_c [-].
    """

    slip_slope: Array
    sliding_slope: Array
    critical_creep: Array


def bilinear_slopes(
    nominal_creepage: ArrayLike,
    critical_creep: ArrayLike,
    static_friction: ArrayLike,
    contact_parameter: ArrayLike,
    normal_load: ArrayLike,
    rolling_speed: ArrayLike,
) -> BilinearCreep:
    r"""Tune the bilinear creep slopes to the de Beer curve, equation (35).

    Parameters
    ----------
    nominal_creepage : array_like
        ξ_o [-].
    critical_creep : array_like
        ξ_c [-].
    static_friction, contact_parameter, normal_load, rolling_speed : array_like
        de Beer curve parameters μ_s [-], k_z3 [N], N [N], V_0 [m/s].

    Returns
    -------
    BilinearCreep

    Notes
    -----
    .. math::

        k_{z1} = μ(ξ_c), \qquad
        k_{z2} = \frac{(μ(2ξ_o - ξ_c) - μ(ξ_c))\, ξ_c}{2ξ_o - 2ξ_c}   \quad (35)

    The sliding slope is the secant from the critical creep to the far side of a creep
    oscillation centred on ξ_o. At ξ_o = ξ_c the secant degenerates to the tangent, which is
    what is returned there.

    Examples
    --------
    Table 1 at θ_c = 0; the paper gives k_z1 = 0.380 and k_z2 = −0.030:

    >>> creep = bilinear_slopes(0.016, 0.007, 0.478, 2.733e5, 1000.0, 17.8)
    >>> print(f"{creep.slip_slope:.4f} {creep.sliding_slope:.4f}")
    0.3801 -0.0301

    References
    ----------
    .. [1] Meehan (2020), eq. (35).
    """
    xo = np.asarray(nominal_creepage, float)
    xc = np.asarray(critical_creep, float)
    args = (static_friction, contact_parameter, normal_load, rolling_speed)
    mu_c = de_beer_friction(xc, *args)
    span = 2.0 * xo - 2.0 * xc
    degenerate = np.abs(span) <= 1e-12 * np.maximum(xc, 1e-300)
    safe_span = np.where(degenerate, 1.0, span)
    k_z2 = (de_beer_friction(2.0 * xo - xc, *args) - mu_c) * xc / safe_span
    if np.any(degenerate):
        # Central difference tangent in place of the degenerate secant at ξ_o = ξ_c.
        full = np.broadcast_arrays(xc, *(np.asarray(a, float) for a in args), k_z2)
        where = np.broadcast_to(degenerate, k_z2.shape)
        xc_d, *args_d = (a[where] for a in full[:-1])
        step = 1e-6 * xc_d
        tangent = (
            (de_beer_friction(xc_d + step, *args_d) - de_beer_friction(xc_d - step, *args_d))
            / (2.0 * step)
            * xc_d
        )
        k_z2 = np.array(k_z2, dtype=float)
        k_z2[where] = tangent
    return BilinearCreep(
        slip_slope=np.asarray(mu_c, float),
        sliding_slope=np.asarray(k_z2, float),
        critical_creep=np.broadcast_to(xc, np.shape(k_z2)).astype(float),
    )


def bilinear_friction(creepage: ArrayLike, creep: BilinearCreep) -> Array:
    r"""Bilinear adhesion ratio, equation (15), odd in ξ.

    Parameters
    ----------
    creepage : array_like
        ξ [-].
    creep : BilinearCreep
        Slopes and critical creep.

    Returns
    -------
    numpy.ndarray
        μ [-]: k_z1 ξ/ξ_c up to ξ_c, k_z1 + k_z2 (ξ/ξ_c − 1) beyond.

    Examples
    --------
    >>> creep = bilinear_slopes(0.016, 0.007, 0.478, 2.733e5, 1000.0, 17.8)
    >>> bilinear_friction([0.007, 0.025], creep).round(4)  # meets (5) at ξ_c and 2ξ_o − ξ_c
    array([0.3801, 0.3027])

    References
    ----------
    .. [1] Meehan (2020), eq. (15).
    """
    xi = np.asarray(creepage, float)
    u = np.abs(xi) / creep.critical_creep
    mu = np.where(u <= 1.0, creep.slip_slope * u, creep.slip_slope + creep.sliding_slope * (u - 1))
    result: Array = np.sign(xi) * mu
    return result


def bilinear_slope(creepage: ArrayLike, creep: BilinearCreep) -> Array:
    r"""Local slope dμ/dξ of the bilinear curve (15) [-], even in ξ.

    Returns
    -------
    numpy.ndarray
        k_z1/ξ_c up to the critical creep, k_z2/ξ_c beyond.

    Examples
    --------
    >>> creep = bilinear_slopes(0.016, 0.007, 0.478, 2.733e5, 1000.0, 17.8)
    >>> bilinear_slope([0.005, 0.016], creep).round(3)
    array([54.295, -4.297])

    References
    ----------
    .. [1] Meehan (2020), eq. (15).
    """
    u = np.abs(np.asarray(creepage, float)) / creep.critical_creep
    slope = np.where(u <= 1.0, creep.slip_slope, creep.sliding_slope)
    result: Array = slope / creep.critical_creep
    return result


def analytical_contact_parameter(normal_load: ArrayLike, critical_creep: ArrayLike) -> Array:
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
    result: Array = np.asarray(normal_load, float) / np.asarray(critical_creep, float)
    return result
