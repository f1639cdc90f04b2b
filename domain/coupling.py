"""Closed-form mode coupling of a wheel mode and a rail mode through the contact.

The linearised structure (12)–(14), its closed-form eigen solution (25), the system modal
damping (20)/(21), the coupling regimes (26)/(28), their optima (27)/(30), the single rail
parameter models (31)–(33) and the non-proportionality factor (36) of Meehan (2020).

Each equation is a compiled scalar function of one case; :class:`ModalCoupling` holds a
batch's closed-form modes as the batch loops of :mod:`domain.prediction` write them.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from domain.arrays import Array, CodeArray, ComplexArray
from domain.compiled import complex_sqrt, equation, kernel


class Regime(IntEnum):
    """Mode coupling regime, by the discriminant D of (25)."""

    UNCOUPLED = 0  #: f = 0: the modes decouple
    VISCOUS_COUPLING = 1  #: D ≥ 0: real eigenvectors, stability set by the modal damping (20)
    STIFFNESS_COUPLING = 2  #: D < 0: complex eigenvectors, complex modal stiffness (21)


class CouplingEffect(IntEnum):
    """Effect of the structural coupling on squeal, (26) and (28)."""

    NONE = 0
    AMPLIFYING = 1
    DECAYING = 2


@equation
def coupling_factor(
    mode_angle: float, friction: float, sliding_direction: float
) -> tuple[float, float]:
    r"""Friction-weighted projection s and coupling factor f(μ, q), docs/MODEL.md §3.

    Parameters
    ----------
    mode_angle : float
        Angle q between the wheel mode direction and the contact plane [rad].
    friction : float
        Nominal friction coefficient μ(ξ_o) [-].
    sliding_direction : float
        d_w: +1 leading inner wheel, −1 leading outer wheel [-].

    Returns
    -------
    s, f : float
        s = sin q + d_w μ cos q and f = s sin q [-].

    Examples
    --------
    Leading outer wheel, axial mode at 0.16 rad, μ(ξ_o) = 0.330 (Table 1):

    >>> s, f = coupling_factor(0.16, 0.330, -1.0)
    >>> print(f"{s:.4f} {f:.4f}")  # f < 0: amplifying (26)
    -0.1665 -0.0265

    References
    ----------
    .. [1] Meehan (2020), eqs. (14) and (25).
    """
    sin_q = math.sin(mode_angle)
    s = sin_q + sliding_direction * friction * math.cos(mode_angle)
    return s, s * sin_q


@equation
def stiffness_matrix(
    wheel_stiffness: float,
    rail_stiffness: float,
    contact_stiffness: float,
    mode_angle: float,
    friction: float,
    sliding_direction: float,
) -> tuple[float, float, float, float]:
    r"""The (non-symmetric) stiffness matrix of the linearised structure, equation (14) [N/m].

    Parameters
    ----------
    wheel_stiffness, rail_stiffness, contact_stiffness : float
        k_w, k_r (in the contact direction), k_H [N/m].
    mode_angle, friction, sliding_direction : float
        q [rad], μ [-], d_w [-].

    Returns
    -------
    K11, K12, K21, K22 : float
        Entries in coordinates (y_w, y_r).

    Notes
    -----
    .. math::

        K = \begin{bmatrix} k_w + k_H f & -k_H s \\ -k_H \sin q & k_r + k_H \end{bmatrix}

    Examples
    --------
    >>> K = stiffness_matrix(3.57e9, 2.7e9, 1.12e9, 0.16, 0.330, -1.0)
    >>> print(" ".join(f"{k / 1e9:.4f}" for k in K))  # non-symmetric: friction
    3.5403 0.1864 -0.1784 3.8200

    References
    ----------
    .. [1] Meehan (2020), eq. (14).
    """
    s, f = coupling_factor(mode_angle, friction, sliding_direction)
    kH = contact_stiffness
    return wheel_stiffness + kH * f, -kH * s, -kH * math.sin(mode_angle), rail_stiffness + kH


class ClosedFormModes(NamedTuple):
    """The closed-form modal solution of one case, (12), (18), (20), (21), (25).

    Mode 1 is the wheel branch; φ_1 = [1, p_1], φ_2 = [p_2, 1], ψ_1 = [1, pL_1],
    ψ_2 = [pL_2, 1].
    """

    s: float  #: sin q + d_w μ cos q [-]
    coupling_factor: float  #: f = s sin q [-]
    wheel_frequency_squared: float  #: uncoupled ω_w² with the contact stiffness [rad²/s²]
    rail_frequency_squared: float  #: uncoupled ω_r² with the contact stiffness [rad²/s²]
    discriminant: float  #: D of (25) [rad⁴/s⁴]
    regime: int  #: a :class:`Regime` code
    eigenvalue_1: complex  #: λ_1 of K φ = λ M φ [rad²/s²]
    eigenvalue_2: complex  #: λ_2 [rad²/s²]
    eigenvector_1: complex  #: p_1 [-]
    eigenvector_2: complex  #: p_2 [-]
    left_eigenvector_1: complex  #: pL_1 [-]
    left_eigenvector_2: complex  #: pL_2 [-]
    modal_mass_1: complex  #: m_1 = ψ_1ᵀ M φ_1 [kg]
    modal_mass_2: complex  #: m_2 [kg]
    modal_damping_1: complex  #: c_1 = ψ_1ᵀ C φ_1 [N·s/m]
    modal_damping_2: complex  #: c_2 [N·s/m]
    forcing_factor_2: complex  #: k_F2 = pL_2 p_2 (18); k_F1 = 1 [-]
    system_modal_damping_1: tuple[float, float]  #: (c_s1−, c_s1+) of (21), or c_s1 twice [N·s/m]
    system_modal_damping_2: tuple[float, float]  #: (c_s2−, c_s2+) [N·s/m]
    statically_divergent: bool  #: a real eigenvalue λ_i ≤ 0: see :func:`modal_coupling`


@equation
def system_modal_damping(
    modal_mass: complex, modal_damping: complex, eigenvalue: complex, discriminant: float
) -> tuple[float, float]:
    r"""(c_si−, c_si+): c_si of (20) twice for D ≥ 0, the pair of (21) for D < 0 [N·s/m].

    Notes
    -----
    Under stiffness coupling, with x = c_i / 2m_i and k_i/m_i = λ_i (12),

    .. math::

        c_{si±} = 2 \operatorname{Re}(m_i)\, \operatorname{Re}\left(x ± \sqrt{x^2 - λ_i}\right)
        \quad (21)

    with the factor 2 Re(m_i) of docs/MODEL.md's *Reading*; the smaller is c_si−.

    Examples
    --------
    >>> system_modal_damping(74.5 + 0j, 103.0 + 0j, 4.8e7 + 0j, 1.0)  # viscous: c_si = Re c_i
    (103.0, 103.0)

    References
    ----------
    .. [1] Meehan (2020), eqs. (20), (21).
    """
    if not discriminant < 0:
        return modal_damping.real, modal_damping.real
    x = modal_damping / (2.0 * modal_mass)
    root = complex_sqrt(x * x - eigenvalue)
    a = 2.0 * modal_mass.real * (x - root).real
    b = 2.0 * modal_mass.real * (x + root).real
    return min(a, b), max(a, b)


@equation
def modal_coupling(
    wheel_mass: float,
    wheel_damping: float,
    wheel_stiffness: float,
    rail_mass: float,
    rail_damping: float,
    rail_stiffness: float,
    contact_stiffness: float,
    mode_angle: float,
    friction: float,
    sliding_direction: float,
) -> ClosedFormModes:
    r"""Closed-form eigen solution and modal quantities of the coupled structure.

    Parameters
    ----------
    wheel_mass, wheel_damping, wheel_stiffness : float
        Wheel modal m_w [kg], c_w [N·s/m], k_w [N/m].
    rail_mass, rail_damping, rail_stiffness : float
        Rail modal m_r [kg], c_r [N·s/m], k_r [N/m] in the contact direction.
    contact_stiffness : float
        Hertzian contact stiffness k_H [N/m].
    mode_angle : float
        q [rad].
    friction : float
        Nominal friction coefficient μ(ξ_o) [-].
    sliding_direction : float
        d_w [-]: +1 leading inner, −1 leading outer wheel.

    Returns
    -------
    ClosedFormModes

    Notes
    -----
    With M = diag(m_w, m_r), K of (14) (:func:`stiffness_matrix`), ω_w² = K_11/m_w,
    ω_r² = K_22/m_r, Δ = ω_w² − ω_r², D = Δ² + 4 f k_H²/(m_w m_r) and r = ±√D (principal
    root, i√|D| for D < 0),

    .. math::

        λ_{1,2} = (ω_w^2 + ω_r^2 ∓ r)/2, \quad
        p_1 = \frac{-2 k_H \sin q}{m_r (Δ - r)}, \quad
        p_{L1} = \frac{-2 k_H s}{m_r (Δ - r)}, \quad
        p_2 = \frac{2 k_H s}{m_w (Δ - r)}, \quad
        p_{L2} = \frac{2 k_H \sin q}{m_w (Δ - r)}

    which are docs/MODEL.md §3's p_i = m_w (ω_w² − λ_1)/(k_H s), … rewritten with
    (Δ + r)(Δ − r) = −4 f k_H²/(m_w m_r) so that no division by s or sin q remains, and give its
    pL_i p_i = 4 f k_H² / (m_j² (Δ − r)²) (25). Mode 1 is the wheel branch: r = +√D whenever
    ω_w ≤ ω_r or D < 0 (docs/MODEL.md's numbering, every case of the paper) and r = −√D when the
    wheel lies above the rail, so that mode 1 tends continuously to the bare wheel mode
    (c_1 = c_w) as f → 0. Δ − r vanishes only for identical decoupled modes (Δ = 0, f = 0),
    which have no coupling to express: p = pL = 0 there. The modal quantities follow (12) and
    (18), ψ_iᵀ X φ_i for X = diag(x_w, x_r); c_si follows :func:`system_modal_damping`.

    The structure diverges statically instead of vibrating where an eigenvalue is real and
    λ_i ≤ 0 (D ≥ 0): the friction-coupled contact stiffness k_H f of (12) is negative for
    f < 0, and where it makes an eigenvalue non-positive a mode creeps away without
    oscillating. (17)–(24) assume oscillating modes, so such a case has no squeal prediction.
    (ω_w² ≤ 0 alone is not divergence: the rail's coupling can still hold both modes.)

    Examples
    --------
    Table 1 at 0.16 rad with round rail values (the paper's case, with the rail rotated by
    (A.1), has c_s1 = −490 N·s/m):

    >>> m = modal_coupling(74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9, 0.16, 0.330, -1.0)
    >>> Regime(m.regime).name
    'VISCOUS_COUPLING'
    >>> print(f"{m.system_modal_damping_1[0]:.1f}")
    -488.5

    References
    ----------
    .. [1] Meehan (2020), eqs. (12), (13), (18), (20), (21), (25).
    """
    mw, cw, mr, cr, kH = wheel_mass, wheel_damping, rail_mass, rail_damping, contact_stiffness
    s, f = coupling_factor(mode_angle, friction, sliding_direction)
    sin_q = math.sin(mode_angle)
    k11, _, _, k22 = stiffness_matrix(
        wheel_stiffness, rail_stiffness, kH, mode_angle, friction, sliding_direction
    )
    ww2 = k11 / mw
    wr2 = k22 / mr
    delta = ww2 - wr2
    D = delta * delta + 4.0 * f * kH * kH / (mw * mr)
    branch = 1.0 if (D < 0 or delta <= 0) else -1.0
    root = branch * (complex(math.sqrt(D), 0.0) if D >= 0 else complex(0.0, math.sqrt(-D)))
    lam1 = (ww2 + wr2 - root) / 2.0
    lam2 = (ww2 + wr2 + root) / 2.0
    den = delta - root
    inv = 0j if den == 0 else 1.0 / den
    p1 = -2.0 * kH * sin_q / mr * inv
    pL1 = -2.0 * kH * s / mr * inv
    p2 = 2.0 * kH * s / mw * inv
    pL2 = 2.0 * kH * sin_q / mw * inv
    m1 = mw + pL1 * mr * p1
    m2 = pL2 * mw * p2 + mr
    c1 = cw + pL1 * cr * p1
    c2 = pL2 * cw * p2 + cr
    if f == 0:
        regime = Regime.UNCOUPLED.value
    elif D < 0:
        regime = Regime.STIFFNESS_COUPLING.value
    else:
        regime = Regime.VISCOUS_COUPLING.value
    return ClosedFormModes(
        s,
        f,
        ww2,
        wr2,
        D,
        regime,
        lam1,
        lam2,
        p1,
        p2,
        pL1,
        pL2,
        m1,
        m2,
        c1,
        c2,
        pL2 * p2,
        system_modal_damping(m1, c1, lam1, D),
        system_modal_damping(m2, c2, lam2, D),
        D >= 0 and (lam1.real <= 0 or lam2.real <= 0),
    )


@equation
def coupling_effect(coupling_factor: float) -> int:
    r"""Effect of the structural coupling on squeal, criteria (26) and (28).

    Parameters
    ----------
    coupling_factor : float
        f(μ, q) = sin q (sin q + d_w μ cos q) [-].

    Returns
    -------
    int
        A :class:`CouplingEffect` code.

    Notes
    -----
    The sign of pL_i p_i is the sign of f (25). f < 0 exactly when d_w = −1 and
    0 < tan q < μ, the amplifying condition of (26) and (28); f > 0 when d_w = +1 or
    tan q > μ, which decays squeal; f = 0 has no effect. D < 0 requires f < 0, so stiffness
    coupling always amplifies (28).

    Examples
    --------
    >>> [CouplingEffect(coupling_effect(f)).name for f in (-0.02, 0.0, 0.3)]
    ['AMPLIFYING', 'NONE', 'DECAYING']

    References
    ----------
    .. [1] Meehan (2020), eqs. (26), (28).
    """
    if coupling_factor < 0:
        return CouplingEffect.AMPLIFYING.value
    if coupling_factor > 0:
        return CouplingEffect.DECAYING.value
    return CouplingEffect.NONE.value


@equation
def effective_damping(
    system_modal_damping: float,
    forcing_factor: float,
    creep_slope: float,
    contact_parameter: float,
    rolling_speed: float,
) -> float:
    r"""Effective system damping of a mode, the bracket of (17) [N·s/m].

    Parameters
    ----------
    system_modal_damping : float
        c_si [N·s/m].
    forcing_factor : float
        k_Fi [-] (real part under stiffness coupling).
    creep_slope : float
        k_z: k_z2 when ξ_o > ξ_c, else k_z1 [-].
    contact_parameter : float
        Analytical contact parameter k_z3a = N/ξ_c [N].
    rolling_speed : float
        V_0 [m/s].

    Notes
    -----
    .. math:: c_{eff,i} = c_{si} + k_{Fi} k_z k_{z3a} / V_0    \quad (17)

    Examples
    --------
    Table 1 at θ_c = 0 (c_s1 = c_w, k_F1 = 1, k_z2 = −0.0301, k_z3a = N/ξ_c):

    >>> print(f"{effective_damping(103.0, 1.0, -0.0301, 1000 / 0.007, 17.8):.1f} N s/m")
    -138.6 N s/m

    References
    ----------
    .. [1] Meehan (2020), eq. (17).
    """
    return system_modal_damping + forcing_factor * creep_slope * contact_parameter / rolling_speed


@equation
def growth_rate(effective_damping: float, modal_mass: float) -> float:
    r"""Exponential growth rate of the squeal velocity amplitude, equation (19) [1/s].

    Parameters
    ----------
    effective_damping : float
        c_eff,i of (17) [N·s/m].
    modal_mass : float
        Re m_i [kg].

    Notes
    -----
    .. math:: σ_i = -c_{eff,i} / (2 \operatorname{Re} m_i)   \quad (19)

    positive when squeal grows.

    Examples
    --------
    >>> print(f"{growth_rate(-138.57, 74.5):.3f} 1/s")  # negative damping: squeal grows
    0.930 1/s

    References
    ----------
    .. [1] Meehan (2020), eq. (19).
    """
    return -effective_damping / (2.0 * modal_mass)


@equation
def non_proportionality(
    wheel_mass: float,
    wheel_damping: float,
    rail_mass: float,
    rail_damping: float,
    mode_angle: float,
    s: float,
) -> float:
    r"""Non-proportional damping factor f_np, equation (36) [-].

    Notes
    -----
    .. math::

        f_{np} = \frac{c_r k_{21} m_w}{c_w k_{12} m_r}
               = \frac{c_r m_w \sin q}{c_w m_r s}   \quad (36)

    with k_12 = −k_H s and k_21 = −k_H sin q. It is 0 when q = 0 and infinite when s = 0
    (one-way coupling) or c_w = 0 (+inf). |f_np| ≤ 500 kept the analytical errors within 3 dB in
    the paper.

    Examples
    --------
    >>> s, _ = coupling_factor(0.16, 0.330, -1.0)
    >>> print(f"{non_proportionality(74.5, 103.0, 56.5, 2.2e4, 0.16, s):.1f}")
    -269.5

    References
    ----------
    .. [1] Meehan (2020), eq. (36).
    """
    num = rail_damping * wheel_mass * math.sin(mode_angle)
    den = wheel_damping * rail_mass * s
    if num == 0:
        return 0.0
    if den == 0:
        return math.inf
    return num / den


class OptimumAngles(NamedTuple):
    """Optimum mode angles of viscous coupling, (27), and extreme coupling factors."""

    #: q of maximum amplification, ½ atan μ, for d_w = −1; NaN for d_w = +1 [rad]
    amplification_angle: float
    #: f there, ½(1 − √(1+μ²)); NaN for d_w = +1 [-]
    amplification_factor: float
    #: q of maximum decay: π/2 for d_w = −1, π/2 − ½ atan μ for d_w = +1 [rad]
    decay_angle: float
    #: f there: 1 for d_w = −1, ½(1 + √(1+μ²)) for d_w = +1 [-]
    decay_factor: float


@equation
def optimum_mode_angles(friction: float, sliding_direction: float) -> OptimumAngles:
    r"""Mode angles of maximum viscous coupling amplification and decay, equation (27).

    Parameters
    ----------
    friction : float
        μ [-].
    sliding_direction : float
        d_w [-].

    Notes
    -----
    f(μ, q) = sin q (sin q + d_w μ cos q) = ½(1 − cos 2q) + ½ d_w μ sin 2q has its extremes at
    tan 2q = −d_w μ, which gives (27).

    Examples
    --------
    >>> opt = optimum_mode_angles(0.3308, -1.0)  # Table 1: ½ atan μ ≈ 9.15°
    >>> print(f"{math.degrees(opt.amplification_angle):.2f} deg")
    9.15 deg

    References
    ----------
    .. [1] Meehan (2020), eq. (27).
    """
    half = 0.5 * math.atan(friction)
    root = math.sqrt(1.0 + friction * friction)
    if sliding_direction < 0:
        return OptimumAngles(half, 0.5 * (1.0 - root), math.pi / 2, 1.0)
    return OptimumAngles(math.nan, math.nan, math.pi / 2 - half, 0.5 * (1.0 + root))


@equation
def max_stiffness_coupling_damping(
    wheel_mass: float,
    rail_mass: float,
    contact_stiffness: float,
    friction: float,
    wheel_frequency: float,
    rail_frequency: float,
) -> float:
    r"""Largest negative system modal damping of stiffness coupling, equation (30) [N·s/m].

    Parameters
    ----------
    wheel_mass, rail_mass : float
        m_w, m_r [kg].
    contact_stiffness : float
        k_H [N/m].
    friction : float
        μ [-].
    wheel_frequency, rail_frequency : float
        Uncoupled ω_w, ω_r [rad/s].

    Returns
    -------
    float
        |c_s|max, positive; reached at matched uncoupled frequencies and q = ½ atan μ.

    Notes
    -----
    .. math::

        |c_s|_{max} ≈ 2 k_H \sqrt{m_w/(2 m_r)}\,\sqrt{\sqrt{1+μ^2} - 1}\,/\min(ω_w, ω_r)
        \quad (30)

    Examples
    --------
    The §3.2 stiffness case tuned to matched modes; the paper gives 52.4 kN·s/m:

    >>> w = 2 * math.pi * 1097.0
    >>> print(f"{max_stiffness_coupling_damping(74.5, 76.3, 1.12e9, 0.33, w, w):.4g}")
    5.23e+04

    References
    ----------
    .. [1] Meehan (2020), eq. (30).
    """
    # Python's min would drop a NaN frequency (ω_w² < 0): no bound then.
    lower = (
        math.nan
        if math.isnan(wheel_frequency + rail_frequency)
        else min(wheel_frequency, rail_frequency)
    )
    return (
        2.0
        * contact_stiffness
        * math.sqrt(wheel_mass / (2.0 * rail_mass))
        * math.sqrt(math.sqrt(1.0 + friction * friction) - 1.0)
        / lower
    )


class SingleRailParameterModels(NamedTuple):
    """Closed forms of the single rail parameter models, (31)–(33)."""

    mass_only_product: float  #: pL p_1 with the rail a mass only, ω_r² = k_H/m_r (31) [-]
    mass_only_discriminant: float  #: D of (31): stiffness coupling where negative [rad⁴/s⁴]
    stiffness_only_product: float  #: pL p_1 = f/(1 + k_r/k_H)² (32) [-]
    damping_only_damping: float  #: c_1/k_F1 = c_w + f c_r (33) [N·s/m]


@kernel
def single_rail_parameter_models(
    wheel_mass: float,
    wheel_damping: float,
    wheel_stiffness: float,
    rail_mass: float,
    rail_damping: float,
    rail_stiffness: float,
    contact_stiffness: float,
    coupling_factor: float,
) -> SingleRailParameterModels:
    r"""Rail as a modal mass, stiffness or damping only, equations (31)–(33).

    Notes
    -----
    Mass only (31): ω_r² = k_H/m_r; viscous coupling (D ≥ 0) leaves c_1/k_F1 = c_w and
    D < 0 gives stiffness coupling bounded by (30); its real branch is returned where D ≥ 0,
    0 elsewhere (the general closed form covers the complex one). Stiffness only (32):
    pL p_1 = f/(1 + k_r/k_H)², c_1/k_F1 = c_w. Damping only (33): c_1/k_F1 = c_w + f c_r.

    Examples
    --------
    >>> m = single_rail_parameter_models(74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9, -0.02)
    >>> m.damping_only_damping  # c_w + f c_r: the rail damping amplifies
    -337.0

    References
    ----------
    .. [1] Meehan (2020), eqs. (31)–(33).
    """
    f, kH = coupling_factor, contact_stiffness
    mw, mr = wheel_mass, rail_mass
    ww2 = (wheel_stiffness + kH * f) / mw
    wr2 = kH / mr
    delta = ww2 - wr2
    D = delta * delta + 4.0 * f * kH * kH / (mw * mr)
    den = (abs(delta) + math.sqrt(max(D, 0.0))) ** 2
    mass_only = 4.0 * f * kH * kH / (mr * mr * den) if den > 0 else 0.0
    return SingleRailParameterModels(
        mass_only,
        D,
        f / (1.0 + rail_stiffness / kH) ** 2,
        wheel_damping + f * rail_damping,
    )


@dataclass(frozen=True)
class ModalCoupling:
    """The closed-form modes of a batch (:class:`ClosedFormModes` of every case).

    Arrays have the batch shape, with a trailing axis of length 2 (mode 1, mode 2) where noted.

    Attributes
    ----------
    s, coupling_factor : numpy.ndarray
        s = sin q + d_w μ cos q and f = s sin q [-].
    wheel_frequency_squared, rail_frequency_squared : numpy.ndarray
        Uncoupled ω_w², ω_r² including the contact stiffness [rad²/s²].
    discriminant : numpy.ndarray
        D of (25) [rad⁴/s⁴].
    regime : numpy.ndarray of int8
        :class:`Regime` codes.
    eigenvalues : numpy.ndarray, complex, (..., 2)
        λ_1, λ_2 of K φ = λ M φ [rad²/s²].
    eigenvector_components, left_eigenvector_components : numpy.ndarray, complex, (..., 2)
        (p_1, p_2) and (pL_1, pL_2); :attr:`right` and :attr:`left` assemble the vectors.
    modal_mass, modal_damping : numpy.ndarray, complex, (..., 2)
        m_i = ψ_iᵀ M φ_i [kg], c_i = ψ_iᵀ C φ_i [N·s/m] (12).
    forcing_factor : numpy.ndarray, complex, (..., 2)
        k_Fi = ψ_i,w φ_i,w (18): 1 for mode 1 [-].
    system_modal_damping_pair : numpy.ndarray, (..., 2, 2)
        (c_si−, c_si+) of (21); both equal c_si under viscous coupling [N·s/m].
    divergent : numpy.ndarray of bool
        Statically divergent cases (:func:`modal_coupling`).
    """

    s: Array
    coupling_factor: Array
    wheel_frequency_squared: Array
    rail_frequency_squared: Array
    discriminant: Array
    regime: CodeArray
    eigenvalues: ComplexArray
    eigenvector_components: ComplexArray
    left_eigenvector_components: ComplexArray
    modal_mass: ComplexArray
    modal_damping: ComplexArray
    forcing_factor: ComplexArray
    system_modal_damping_pair: Array
    divergent: NDArray[np.bool_]

    def statically_divergent(self) -> NDArray[np.bool_]:
        """Cases whose structure diverges statically instead of vibrating: a real eigenvalue
        λ_i ≤ 0 of K φ = λ M φ (D ≥ 0); see :func:`modal_coupling`."""
        return self.divergent

    @property
    def system_modal_damping(self) -> Array:
        """c_si (20), or c_si− of (21) under stiffness coupling [N·s/m], shape (..., 2)."""
        result: Array = self.system_modal_damping_pair[..., 0]
        return result

    @property
    def modal_stiffness(self) -> ComplexArray:
        """k_i = λ_i m_i (12) [N/m], shape (..., 2)."""
        result: ComplexArray = self.eigenvalues * self.modal_mass
        return result

    @property
    def right(self) -> ComplexArray:
        """Right eigenvectors φ_i, shape (..., 2, 2), ``[..., i, :]`` = (wheel, rail)."""
        return _vectors(self.eigenvector_components)

    @property
    def left(self) -> ComplexArray:
        """Left eigenvectors ψ_i, shape (..., 2, 2), ``[..., i, :]`` = (wheel, rail)."""
        return _vectors(self.left_eigenvector_components)

    @property
    def frequency(self) -> Array:
        """Undamped modal frequencies Re(√λ_i)/2π [Hz], shape (..., 2)."""
        result: Array = np.sqrt(self.eigenvalues).real / (2 * np.pi)
        return result


def _vectors(components: ComplexArray) -> ComplexArray:
    one = np.ones_like(components[..., 0])
    return np.stack(
        [np.stack([one, components[..., 0]], -1), np.stack([components[..., 1], one], -1)], -2
    )
