"""Limit-cycle squeal amplitude (22)–(24) and sound pressure level (9).

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
.. [2] P. A. Meehan, X. Liu, "Modelling and mitigation of wheel squeal noise amplitude",
   J. Sound Vib. 413 (2018) 144–158.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from domain.arrays import Array, floats

#: Iteration cap of the vectorised Newton solve of (23); it converges in two or three.
_NEWTON_ITERATIONS = 40


@dataclass(frozen=True)
class ModalCreep:
    """What the energy balance of a squealing mode needs: the mode and the bilinear curve.

    Attributes
    ----------
    system_modal_damping : array_like
        c_si [N·s/m].
    forcing_factor : array_like
        k_Fi [-].
    slip_slope, sliding_slope : array_like
        k_z1, k_z2 [-].
    contact_parameter : array_like
        Analytical contact parameter k_z3a = N/ξ_c [N].
    rolling_speed : array_like
        V_0 [m/s].
    """

    system_modal_damping: ArrayLike
    forcing_factor: ArrayLike
    slip_slope: ArrayLike
    sliding_slope: ArrayLike
    contact_parameter: ArrayLike
    rolling_speed: ArrayLike


def energy_balance_ratio(mode: ModalCreep) -> Array:
    r"""Right-hand side R of the limit-cycle energy balance (23) [-].

    Notes
    -----
    .. math::

        R = \frac{2π (V_0 c_{si} + k_{Fi} k_{z2} k_{z3a})}{k_{Fi} k_{z3a} (k_{z1} - k_{z2})}

    R ≥ 0: no squeal; −π < R < 0: a limit cycle; R ≤ −π: none within the bilinear model.

    Examples
    --------
    Table 1 at θ_c = 0:

    >>> TABLE1 = ModalCreep(103.0, 1.0, 0.3801, -0.0301, 1000 / 0.007, 17.8)
    >>> print(f"{energy_balance_ratio(TABLE1):.4f}")
    -0.2645

    References
    ----------
    .. [1] Meehan (2020), eq. (23).
    """
    kF, kz3 = floats(mode.forcing_factor), floats(mode.contact_parameter)
    kz1, kz2 = floats(mode.slip_slope), floats(mode.sliding_slope)
    V0, c_s = floats(mode.rolling_speed), floats(mode.system_modal_damping)
    with np.errstate(divide="ignore", invalid="ignore"):
        result: Array = 2 * np.pi * (V0 * c_s + kF * kz2 * kz3) / (kF * kz3 * (kz1 - kz2))
    return result


def _sin_minus_identity(y: Array) -> Array:
    """sin y − y without the cancellation of small y (odd Taylor series below y = 1)."""
    y2 = y * y
    series = np.zeros_like(y)
    for n in range(19, 1, -2):  # coefficients (−1)^((n−1)/2) / n!, n = 19 … 3, by Horner
        series = series * y2 + (-1.0) ** ((n - 1) // 2) / math.factorial(n)
    result: Array = np.where(y < 1.0, series * y2 * y, np.sin(y) - y)
    return result


def _fit_initial_phase() -> NDArray[np.float64]:
    """Coefficients of x ≈ u P(u²), u = (−R)^{1/3}, fitted once over the whole range of (23).

    x(u) is analytic and odd on [0, π^{1/3}] (R ≈ −4x³/3 near 0, and the slope of the left side
    stays −4 at π/2), so a polynomial start is good to about 1e-9 and two Newton steps finish.
    """
    x = np.linspace(0.0, np.pi / 2, 4001)[1:]
    u = np.cbrt(-_sin_minus_identity(2 * x))
    coefficients: NDArray[np.float64] = np.polynomial.polynomial.polyfit(u**2, x / u, 14)
    return coefficients


def _initial_phase(u: Array) -> Array:
    guess: Array = np.clip(
        u * np.polynomial.polynomial.polyval(u**2, _INITIAL_PHASE), 0.0, np.pi / 2
    )
    return guess


_INITIAL_PHASE = _fit_initial_phase()


def critical_phase(ratio: ArrayLike) -> Array:
    r"""Solve sin(2x) − 2x = R for x = ω_i t_c ∈ (0, π/2), equation (23).

    Parameters
    ----------
    ratio : array_like
        R [-].

    Returns
    -------
    numpy.ndarray
        x [rad]; NaN where −π < R < 0 does not hold (no squeal, or no bounded limit cycle).

    Notes
    -----
    The left side falls monotonically from 0 to −π on (0, π/2) (its derivative is −4 sin² x)
    and is concave there, so the root is unique and Newton's method converges to it from a
    start near it. The start is a polynomial in u = (−R)^{1/3}, fitted once at import to the
    exact relation (good to about 1e-9 rad); the whole batch then takes Newton steps, each
    only on the elements not yet converged, until every step is below a few ulp.

    Examples
    --------
    >>> x = critical_phase([-0.2645, -4.0])  # the second has no bounded limit cycle
    >>> x.round(4)
    array([0.5973,    nan])
    >>> print(f"{np.sin(2 * x[0]) - 2 * x[0]:.4f}")
    -0.2645

    References
    ----------
    .. [1] Meehan (2020), eq. (23).
    """
    R = floats(ratio)
    valid = (R < 0) & (-np.pi < R)
    result: Array = np.full(R.shape, np.nan)
    r = R[valid]
    x = _initial_phase(np.cbrt(-r))
    active = np.arange(r.size)
    # Iterate only the elements not yet converged: most settle in three or four steps.
    for _ in range(_NEWTON_ITERATIONS):
        xa, ra = x[active], r[active]
        step = (_sin_minus_identity(2 * xa) - ra) / (-4 * np.sin(xa) ** 2)
        xa = np.minimum(xa - step, np.pi / 2)
        x[active] = xa
        active = active[np.abs(step) > 16 * np.finfo(float).eps * xa]
        if active.size == 0:
            break
    result[valid] = x
    return result


def attack_margin(
    angle_of_attack: ArrayLike,
    contact_angle: ArrayLike,
    critical_creep: ArrayLike,
    mode_angle: ArrayLike,
) -> Array:
    r"""Δθ_A = (θ_A / cos θ_c − ξ_c) cos q, equation (23) [rad].

    Examples
    --------
    >>> print(f"{attack_margin(0.016, 0.0, 0.007, 0.0):.4f} rad")  # Table 1, θ_c = q = 0
    0.0090 rad

    References
    ----------
    .. [1] Meehan (2020), eqs. (23), (24).
    """
    result: Array = (
        floats(angle_of_attack) / np.cos(floats(contact_angle)) - floats(critical_creep)
    ) * np.cos(floats(mode_angle))
    return result


def velocity_amplitude(
    ratio: ArrayLike, rolling_speed: ArrayLike, attack_margin: ArrayLike
) -> Array:
    r"""Limit-cycle wheel velocity amplitude from the energy balance, equation (23) [m/s].

    Parameters
    ----------
    ratio : array_like
        R of (23) [-].
    rolling_speed : array_like
        V_0 [m/s].
    attack_margin : array_like
        Δθ_A [rad].

    Returns
    -------
    numpy.ndarray
        A_ω = V_0 Δθ_A / cos x with sin 2x − 2x = R; NaN outside −π < R < 0.

    Examples
    --------
    Table 1 at θ_c = 0 (the simulation settles at 0.23 m/s, §3.2):

    >>> print(f"{velocity_amplitude(-0.26447, 17.8, 0.009):.4f} m/s")
    0.1937 m/s

    References
    ----------
    .. [1] Meehan (2020), eq. (23).
    """
    x = critical_phase(ratio)
    result: Array = floats(rolling_speed) * floats(attack_margin) / np.cos(x)
    return result


def velocity_amplitude_taylor(mode: ModalCreep, attack_margin: ArrayLike) -> Array:
    r"""Closed-form Taylor approximation of the squeal amplitude, equation (24) [m/s].

    Notes
    -----
    .. math::

        A_ω ≈ \frac{V_0 Δθ_A}{\cos[(3π C_{sys} / (2 K_{z12}))^{1/3}]},\quad
        C_{sys} = \frac{c_{si} + k_F k_{z2} k_{z3a}/V_0}{k_F k_{z2} k_{z3a}/V_0},\quad
        K_{z12} = 1 - k_{z1}/k_{z2}

    within 1 dB of (23) for K_z12 > 6. NaN where the cosine's argument leaves (0, π/2) or
    C_sys ≤ 0 (no squeal).

    Examples
    --------
    >>> TABLE1 = ModalCreep(103.0, 1.0, 0.3801, -0.0301, 1000 / 0.007, 17.8)
    >>> print(f"{velocity_amplitude_taylor(TABLE1, 0.009):.4f} m/s")  # (23) gives 0.1937 m/s
    0.1919 m/s

    References
    ----------
    .. [1] Meehan (2020), eq. (24); Meehan & Liu (2018).
    """
    kz1, kz2 = floats(mode.slip_slope), floats(mode.sliding_slope)
    V0 = floats(mode.rolling_speed)
    sliding_damping = floats(mode.forcing_factor) * kz2 * floats(mode.contact_parameter) / V0
    with np.errstate(divide="ignore", invalid="ignore"):
        c_sys = (floats(mode.system_modal_damping) + sliding_damping) / sliding_damping
        k_z12 = 1 - kz1 / kz2
        phase = np.cbrt(3 * np.pi * c_sys / (2 * k_z12))
    ok = (c_sys > 0) & (k_z12 > 0) & (phase < np.pi / 2)
    result: Array = np.where(
        ok, V0 * floats(attack_margin) / np.cos(np.where(ok, phase, 0.0)), np.nan
    )
    return result


def sound_pressure_level(velocity_amplitude: ArrayLike, spl_offset: ArrayLike) -> Array:
    r"""Sound pressure level of the squealing wheel, equation (9) [dB].

    Parameters
    ----------
    velocity_amplitude : array_like
        Wheel velocity amplitude A_ω [m/s].
    spl_offset : array_like
        SPL_const, the radiation and transmission constant [dB] (130 dB in the paper).

    Notes
    -----
    .. math:: SPL = 20 \log_{10} A_ω + SPL_{const}   \quad (9)

    Examples
    --------
    >>> sound_pressure_level([0.2, 1.0, 0.0], 130.0).round(2)  # no amplitude: no level
    array([116.02, 130.  ,    nan])

    References
    ----------
    .. [1] Meehan (2020), eq. (9).
    """
    A = floats(velocity_amplitude)
    with np.errstate(divide="ignore", invalid="ignore"):
        result: Array = np.where(A > 0, 20 * np.log10(np.where(A > 0, A, 1.0)) + spl_offset, np.nan)
    return result


def reverse_sliding_limit(
    angle_of_attack: ArrayLike,
    contact_angle: ArrayLike,
    critical_creep: ArrayLike,
    rolling_speed: ArrayLike,
    mode_angle: ArrayLike,
) -> Array:
    r"""Largest velocity amplitude that keeps the creep out of reverse full sliding [m/s].

    Notes
    -----
    A_ω ≤ (V_c / cos θ_c + ξ_c V_0) cos q with V_c = θ_A V_0 (docs/MODEL.md §5, the paper's
    arrows in Figs 7b and 9a).

    Examples
    --------
    >>> print(f"{reverse_sliding_limit(0.016, 0.0, 0.007, 17.8, 0.0):.4f} m/s")  # Table 1
    0.4094 m/s

    References
    ----------
    .. [1] Meehan (2020), §3.2.
    """
    V0 = floats(rolling_speed)
    result: Array = (
        floats(angle_of_attack) * V0 / np.cos(floats(contact_angle)) + floats(critical_creep) * V0
    ) * np.cos(floats(mode_angle))
    return result
