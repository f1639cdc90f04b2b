"""Limit-cycle squeal amplitude (22)–(24) and sound pressure level (9).

Each equation is a compiled scalar function of one case.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
.. [2] P. A. Meehan, X. Liu, "Modelling and mitigation of wheel squeal noise amplitude",
   J. Sound Vib. 413 (2018) 144–158.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from domain.compiled import equation, kernel
from domain.creep import nominal_creepage

#: Iteration cap of the Newton solve of (23); it converges in one or two.
_NEWTON_ITERATIONS = 40
#: A Newton step below this times x is the last one needed: the error after it is of order
#: step² cot x / x² relative to x (the left side's f″/2f′ is −cot x ≤ 1/x), under 1e-16.
_LAST_STEP = 1e-8
#: (−1)^((n−1)/2) / n! for n = 19, 17, …, 3: the odd Taylor series of sin y − y, by Horner.
_SERIES = tuple((-1.0) ** ((n - 1) // 2) / math.factorial(n) for n in range(19, 1, -2))


@equation
def energy_balance_ratio(
    system_modal_damping: float,
    forcing_factor: float,
    slip_slope: float,
    sliding_slope: float,
    contact_parameter: float,
    rolling_speed: float,
) -> float:
    r"""Right-hand side R of the limit-cycle energy balance (23) [-].

    Parameters
    ----------
    system_modal_damping : float
        c_si of the squealing mode [N·s/m].
    forcing_factor : float
        k_Fi [-].
    slip_slope, sliding_slope : float
        k_z1, k_z2 [-].
    contact_parameter : float
        Analytical contact parameter k_z3a = N/ξ_c [N].
    rolling_speed : float
        V_0 [m/s].

    Notes
    -----
    .. math::

        R = \frac{2π (V_0 c_{si} + k_{Fi} k_{z2} k_{z3a})}{k_{Fi} k_{z3a} (k_{z1} - k_{z2})}

    R ≥ 0: no squeal; −π < R < 0: a limit cycle; R ≤ −π: none within the bilinear model.
    A zero denominator gives ±inf or NaN, which no limit cycle has.

    Examples
    --------
    Table 1 at θ_c = 0:

    >>> print(f"{energy_balance_ratio(103.0, 1.0, 0.3801, -0.0301, 1000 / 0.007, 17.8):.4f}")
    -0.2645

    References
    ----------
    .. [1] Meehan (2020), eq. (23).
    """
    kF, kz3 = forcing_factor, contact_parameter
    numerator = 2.0 * math.pi * (rolling_speed * system_modal_damping + kF * sliding_slope * kz3)
    return numerator / (kF * kz3 * (slip_slope - sliding_slope))


@equation
def _sin_minus_identity(y: float) -> float:
    """sin y − y without the cancellation of small y (odd Taylor series below y = 1)."""
    if y >= 1.0:
        return math.sin(y) - y
    y2 = y * y
    series = 0.0
    for coefficient in _SERIES:
        series = series * y2 + coefficient
    return series * y2 * y


@kernel
def _phase_samples(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """(−(sin 2x − 2x))^{1/3} at every x: the data of the starting polynomial's fit."""
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = np.cbrt(-_sin_minus_identity(2.0 * x[i]))
    return out


def _fit_initial_phase() -> tuple[float, ...]:
    """Coefficients of x ≈ u P(u²), u = (−R)^{1/3}, fitted once over the whole range of (23).

    x(u) is analytic and odd on [0, π^{1/3}] (R ≈ −4x³/3 near 0, and the slope of the left side
    stays −4 at π/2), so a polynomial start is good to about 1e-9 and two Newton steps finish.
    """
    x = np.linspace(0.0, np.pi / 2, 4001)[1:]
    u = _phase_samples(x)
    coefficients = np.polynomial.polynomial.polyfit(u**2, x / u, 14)
    return tuple(float(c) for c in coefficients[::-1])  # highest power first, for Horner


_INITIAL_PHASE = _fit_initial_phase()


@equation
def critical_phase(ratio: float) -> float:
    r"""Solve sin(2x) − 2x = R for x = ω_i t_c ∈ (0, π/2), equation (23).

    Parameters
    ----------
    ratio : float
        R [-].

    Returns
    -------
    float
        x [rad]; NaN where −π < R < 0 does not hold (no squeal, or no bounded limit cycle).

    Notes
    -----
    The left side falls monotonically from 0 to −π on (0, π/2) (its derivative is −4 sin² x)
    and is concave there, so the root is unique and Newton's method converges to it from a
    start near it. The start is a polynomial in u = (−R)^{1/3}, fitted once at import to the
    exact relation (good to about 1e-9 rad); Newton steps follow until one is below
    1e-8 x, after which the error is under 1e-16 x (:data:`_LAST_STEP`): usually one step.

    Examples
    --------
    >>> x = critical_phase(-0.2645)
    >>> print(f"{x:.4f} {math.sin(2 * x) - 2 * x:.4f}")
    0.5973 -0.2645
    >>> critical_phase(-4.0)  # no bounded limit cycle
    nan

    References
    ----------
    .. [1] Meehan (2020), eq. (23).
    """
    if not (ratio < 0 and -math.pi < ratio):
        return math.nan
    u = float(np.cbrt(-ratio))
    u2 = u * u
    poly = 0.0
    for coefficient in _INITIAL_PHASE:
        poly = poly * u2 + coefficient
    x = min(max(u * poly, 0.0), math.pi / 2)
    for _ in range(_NEWTON_ITERATIONS):
        step = (_sin_minus_identity(2.0 * x) - ratio) / (-4.0 * math.sin(x) ** 2)
        x = min(x - step, math.pi / 2)
        if not abs(step) > _LAST_STEP * x:
            break
    return x


@equation
def attack_margin(
    angle_of_attack: float, contact_angle: float, critical_creep: float, mode_angle: float
) -> float:
    r"""Δθ_A = (θ_A / cos θ_c − ξ_c) cos q, equation (23) [rad].

    Examples
    --------
    >>> print(f"{attack_margin(0.016, 0.0, 0.007, 0.0):.4f} rad")  # Table 1, θ_c = q = 0
    0.0090 rad

    References
    ----------
    .. [1] Meehan (2020), eqs. (23), (24).
    """
    return (nominal_creepage(angle_of_attack, contact_angle) - critical_creep) * math.cos(
        mode_angle
    )


@equation
def velocity_amplitude(ratio: float, rolling_speed: float, attack_margin: float) -> float:
    r"""Limit-cycle wheel velocity amplitude from the energy balance, equation (23) [m/s].

    Parameters
    ----------
    ratio : float
        R of (23) [-].
    rolling_speed : float
        V_0 [m/s].
    attack_margin : float
        Δθ_A [rad].

    Returns
    -------
    float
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
    return rolling_speed * attack_margin / math.cos(critical_phase(ratio))


@equation
def velocity_amplitude_taylor(
    system_modal_damping: float,
    forcing_factor: float,
    slip_slope: float,
    sliding_slope: float,
    contact_parameter: float,
    rolling_speed: float,
    attack_margin: float,
) -> float:
    r"""Closed-form Taylor approximation of the squeal amplitude, equation (24) [m/s].

    Parameters are those of :func:`energy_balance_ratio` and the margin Δθ_A [rad].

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
    >>> A = velocity_amplitude_taylor(103.0, 1.0, 0.3801, -0.0301, 1000 / 0.007, 17.8, 0.009)
    >>> print(f"{A:.4f} m/s")  # (23) gives 0.1937 m/s
    0.1919 m/s

    References
    ----------
    .. [1] Meehan (2020), eq. (24); Meehan & Liu (2018).
    """
    sliding_damping = forcing_factor * sliding_slope * contact_parameter / rolling_speed
    if sliding_damping == 0 or sliding_slope == 0:
        return math.nan
    c_sys = (system_modal_damping + sliding_damping) / sliding_damping
    k_z12 = 1.0 - slip_slope / sliding_slope
    if not (c_sys > 0 and k_z12 > 0):
        return math.nan
    phase = float(np.cbrt(3.0 * math.pi * c_sys / (2.0 * k_z12)))
    if not phase < math.pi / 2:
        return math.nan
    return rolling_speed * attack_margin / math.cos(phase)


@equation
def sound_pressure_level(velocity_amplitude: float, spl_offset: float) -> float:
    r"""Sound pressure level of the squealing wheel, equation (9) [dB].

    Parameters
    ----------
    velocity_amplitude : float
        Wheel velocity amplitude A_ω [m/s].
    spl_offset : float
        SPL_const, the radiation and transmission constant [dB] (130 dB in the paper).

    Notes
    -----
    .. math:: SPL = 20 \log_{10} A_ω + SPL_{const}   \quad (9)

    Examples
    --------
    >>> print(f"{sound_pressure_level(0.2, 130.0):.2f} dB")
    116.02 dB
    >>> sound_pressure_level(0.0, 130.0)  # no amplitude: no level
    nan

    References
    ----------
    .. [1] Meehan (2020), eq. (9).
    """
    if not velocity_amplitude > 0:
        return math.nan
    return 20.0 * math.log10(velocity_amplitude) + spl_offset


@equation
def reverse_sliding_limit(
    angle_of_attack: float,
    contact_angle: float,
    critical_creep: float,
    rolling_speed: float,
    mode_angle: float,
) -> float:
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
    return (
        (nominal_creepage(angle_of_attack, contact_angle) + critical_creep)
        * rolling_speed
        * math.cos(mode_angle)
    )
