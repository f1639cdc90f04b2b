"""Closed-form mode coupling of a wheel mode and a rail mode through the contact.

The linearised structure (12)–(14), its closed-form eigen solution (25), the system modal
damping (20)/(21), the coupling regimes (26)/(28), their optima (27)/(30), the single rail
parameter models (31)–(33), the non-proportionality factor (36) and the exact complex
eigenvalue cross-check of Meehan (2020).

Every function broadcasts over numpy arrays: one call evaluates a whole batch of cases.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from domain.arrays import Array, CodeArray, ComplexArray, floats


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


def coupling_factor(
    mode_angle: ArrayLike, friction: ArrayLike, sliding_direction: ArrayLike
) -> tuple[Array, Array]:
    r"""Friction-weighted projection s and coupling factor f(μ, q), docs/MODEL.md §3.

    Parameters
    ----------
    mode_angle : array_like
        Angle q between the wheel mode direction and the contact plane [rad].
    friction : array_like
        Nominal friction coefficient μ(ξ_o) [-].
    sliding_direction : array_like
        d_w: +1 leading inner wheel, −1 leading outer wheel [-].

    Returns
    -------
    s, f : numpy.ndarray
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
    q = floats(mode_angle)
    s = np.sin(q) + floats(sliding_direction) * floats(friction) * np.cos(q)
    return s, s * np.sin(q)


@dataclass(frozen=True)
class LinearStructure:
    """The wheel and rail modes coupled through the contact, linearised with μ frozen (14).

    Attributes
    ----------
    wheel_mass, wheel_damping, wheel_stiffness : array_like
        Wheel modal m_w [kg], c_w [N·s/m], k_w [N/m].
    rail_mass, rail_damping, rail_stiffness : array_like
        Rail modal m_r [kg], c_r [N·s/m], k_r [N/m] in the contact direction.
    contact_stiffness : array_like
        Hertzian contact stiffness k_H [N/m].
    mode_angle : array_like
        q [rad].
    friction : array_like
        Nominal friction coefficient μ(ξ_o) [-].
    sliding_direction : array_like
        d_w [-]: +1 leading inner, −1 leading outer wheel.
    """

    wheel_mass: ArrayLike
    wheel_damping: ArrayLike
    wheel_stiffness: ArrayLike
    rail_mass: ArrayLike
    rail_damping: ArrayLike
    rail_stiffness: ArrayLike
    contact_stiffness: ArrayLike
    mode_angle: ArrayLike
    friction: ArrayLike
    sliding_direction: ArrayLike


def structural_matrices(structure: LinearStructure) -> tuple[Array, Array, Array]:
    r"""Mass, damping and (non-symmetric) stiffness matrices of the linearised structure (14).

    Returns
    -------
    M, C, K : numpy.ndarray
        Shape ``(..., 2, 2)`` in [kg], [N·s/m], [N/m], coordinates (y_w, y_r).

    Notes
    -----
    .. math::

        K = \begin{bmatrix} k_w + k_H f & -k_H s \\ -k_H \sin q & k_r + k_H \end{bmatrix}

    Examples
    --------
    >>> structure = LinearStructure(74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9,
    ...                             0.16, 0.330, -1.0)
    >>> M, C, K = structural_matrices(structure)
    >>> (K / 1e9).round(4)  # non-symmetric: friction
    array([[ 3.5403,  0.1864],
           [-0.1784,  3.82  ]])

    References
    ----------
    .. [1] Meehan (2020), eq. (14).
    """
    x = structure
    s, f = coupling_factor(x.mode_angle, x.friction, x.sliding_direction)
    kH = floats(x.contact_stiffness)
    shape = np.broadcast_shapes(*(np.shape(getattr(x, n)) for n in x.__dataclass_fields__))
    M = np.zeros((*shape, 2, 2))
    C = np.zeros((*shape, 2, 2))
    K = np.empty((*shape, 2, 2))
    M[..., 0, 0], M[..., 1, 1] = x.wheel_mass, x.rail_mass
    C[..., 0, 0], C[..., 1, 1] = x.wheel_damping, x.rail_damping
    K[..., 0, 0] = floats(x.wheel_stiffness) + kH * f
    K[..., 0, 1] = -kH * s
    K[..., 1, 0] = -kH * np.sin(floats(x.mode_angle))
    K[..., 1, 1] = floats(x.rail_stiffness) + kH
    return M, C, K


@dataclass(frozen=True)
class ModalCoupling:
    """Closed-form modal solution of the coupled wheel–rail structure, (12), (20), (21), (25).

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
        (p_1, p_2) and (pL_1, pL_2): φ_1 = [1, p_1], φ_2 = [p_2, 1], ψ_1 = [1, pL_1],
        ψ_2 = [pL_2, 1]. :attr:`right` and :attr:`left` assemble the vectors.
    modal_mass, modal_damping, modal_stiffness : numpy.ndarray, complex, (..., 2)
        m_i = ψ_iᵀ M φ_i [kg], c_i = ψ_iᵀ C φ_i [N·s/m], k_i = λ_i m_i [N/m] (12).
    forcing_factor : numpy.ndarray, complex, (..., 2)
        k_Fi = ψ_i,w φ_i,w (18): 1 for mode 1 [-].
    system_modal_damping : numpy.ndarray, (..., 2)
        c_si (20), or c_si− of (21) under stiffness coupling [N·s/m].
    system_modal_damping_pair : numpy.ndarray, (..., 2, 2)
        (c_si−, c_si+) of (21); both equal c_si under viscous coupling [N·s/m].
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
    modal_stiffness: ComplexArray
    forcing_factor: ComplexArray
    system_modal_damping: Array
    system_modal_damping_pair: Array

    def statically_divergent(self) -> NDArray[np.bool_]:
        """Cases whose structure diverges statically instead of vibrating: a real eigenvalue
        λ_i ≤ 0 of K φ = λ M φ (D ≥ 0).

        The friction-coupled contact stiffness k_H f of (12) is negative for f < 0; where it
        makes an eigenvalue non-positive, a mode creeps away without oscillating. (17)–(24)
        assume oscillating modes, so such a case has no squeal prediction. (ω_w² ≤ 0 alone
        is not divergence: the rail's coupling can still hold both modes.) With realistic
        stiffnesses |k_H f| is a few percent of k_w.
        """
        divergent: NDArray[np.bool_] = (self.discriminant >= 0) & (
            self.eigenvalues.real.min(axis=-1) <= 0
        )
        return divergent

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


def modal_coupling(structure: LinearStructure) -> ModalCoupling:
    r"""Closed-form eigen solution and modal quantities of the coupled structure.

    Parameters
    ----------
    structure : LinearStructure

    Returns
    -------
    ModalCoupling

    Notes
    -----
    With Δ = ω_w² − ω_r² and r = ±√D (principal root, i√|D| for D < 0),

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
    (c_1 = c_w) as f → 0. The modal quantities follow (12) and (18); c_si follows (20) for
    D ≥ 0 and (21) with the factor 2 Re(m_i) (docs/MODEL.md *Reading*) for D < 0.

    Examples
    --------
    Table 1 at 0.16 rad with round rail values (the paper's case, with the rail rotated by
    (A.1), has c_s1 = −490 N·s/m):

    >>> m = modal_coupling(
    ...     LinearStructure(74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9, 0.16, 0.330, -1.0)
    ... )
    >>> Regime(int(m.regime)).name, m.frequency.round(1)
    ('VISCOUS_COUPLING', array([1101.8, 1304.8]))
    >>> print(f"{m.system_modal_damping[0]:.1f}")
    -488.5

    References
    ----------
    .. [1] Meehan (2020), eqs. (12), (13), (18), (20), (21), (25).
    """
    x = structure
    mw, cw, kw = floats(x.wheel_mass), floats(x.wheel_damping), floats(x.wheel_stiffness)
    mr, cr, kr = floats(x.rail_mass), floats(x.rail_damping), floats(x.rail_stiffness)
    kH = floats(x.contact_stiffness)
    s, f = coupling_factor(x.mode_angle, x.friction, x.sliding_direction)
    sin_q = np.sin(floats(x.mode_angle))
    ww2 = (kw + kH * f) / mw
    wr2 = (kr + kH) / mr
    delta = ww2 - wr2
    D = delta**2 + 4.0 * f * kH**2 / (mw * mr)
    sqrt_D = np.sqrt(D.astype(complex))
    branch = np.where((D < 0) | (delta <= 0), 1.0, -1.0)
    root = branch * sqrt_D
    lam = np.stack([(ww2 + wr2 - root) / 2, (ww2 + wr2 + root) / 2], axis=-1)
    den = delta - root
    # Δ − r vanishes only for identical decoupled modes (Δ = 0, f = 0): no coupling to express.
    singular = den == 0
    inv = np.where(singular, 0.0, 1.0 / np.where(singular, 1.0, den))
    p1 = -2 * kH * sin_q / mr * inv
    pL1 = -2 * kH * s / mr * inv
    p2 = 2 * kH * s / mw * inv
    pL2 = 2 * kH * sin_q / mw * inv
    p = np.stack([p1, p2], axis=-1).astype(np.complex128, copy=False)
    pL = np.stack([pL1, pL2], axis=-1).astype(np.complex128, copy=False)
    # ψ_iᵀ X φ_i for X = diag(x_w, x_r): mode 1 is [1, pL1]·[1, p1], mode 2 [pL2, 1]·[p2, 1].
    complex_ = np.complex128
    m_i = np.stack([mw + pL1 * mr * p1, pL2 * mw * p2 + mr], -1).astype(complex_, copy=False)
    c_i = np.stack([cw + pL1 * cr * p1, pL2 * cw * p2 + cr], -1).astype(complex_, copy=False)
    k_i = lam * m_i
    k_F = np.stack([np.ones_like(p1), pL2 * p2], axis=-1).astype(complex_, copy=False)
    pair = _system_modal_damping_pair(m_i, c_i, lam, D)
    regime = np.where(
        f == 0,
        Regime.UNCOUPLED,
        np.where(D < 0, Regime.STIFFNESS_COUPLING, Regime.VISCOUS_COUPLING),
    ).astype(np.int8)
    return ModalCoupling(
        s=s,
        coupling_factor=f,
        wheel_frequency_squared=ww2,
        rail_frequency_squared=wr2,
        discriminant=D,
        regime=regime,
        eigenvalues=lam,
        eigenvector_components=p,
        left_eigenvector_components=pL,
        modal_mass=m_i,
        modal_damping=c_i,
        modal_stiffness=k_i,
        forcing_factor=k_F,
        system_modal_damping=pair[..., 0],
        system_modal_damping_pair=pair,
    )


def _system_modal_damping_pair(
    modal_mass: ComplexArray, modal_damping: ComplexArray, eigenvalue: ComplexArray, D: Array
) -> Array:
    r"""(c_si−, c_si+): (20) for D ≥ 0, (21) for D < 0, shape (..., 2, 2)."""
    result: Array = np.repeat(modal_damping.real[..., None], 2, axis=-1)
    stiff = D < 0
    if np.any(stiff):
        m, c, lam = modal_mass[stiff], modal_damping[stiff], eigenvalue[stiff]
        x = c / (2 * m)
        # k_i / m_i = λ_i exactly, by the definition k_i = λ_i m_i.
        root = np.sqrt(x**2 - lam)
        a = 2 * m.real * (x - root).real
        b = 2 * m.real * (x + root).real
        result[stiff] = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=-1)
    return result


def coupling_effect(coupling_factor: ArrayLike) -> CodeArray:
    r"""Effect of the structural coupling on squeal, criteria (26) and (28).

    Parameters
    ----------
    coupling_factor : array_like
        f(μ, q) = sin q (sin q + d_w μ cos q) [-].

    Returns
    -------
    numpy.ndarray of int8
        :class:`CouplingEffect` codes.

    Notes
    -----
    The sign of pL_i p_i is the sign of f (25). f < 0 exactly when d_w = −1 and
    0 < tan q < μ, the amplifying condition of (26) and (28); f > 0 when d_w = +1 or
    tan q > μ, which decays squeal; f = 0 has no effect. D < 0 requires f < 0, so stiffness
    coupling always amplifies (28).

    Examples
    --------
    >>> [CouplingEffect(c).name for c in coupling_effect([-0.02, 0.0, 0.3])]
    ['AMPLIFYING', 'NONE', 'DECAYING']

    References
    ----------
    .. [1] Meehan (2020), eqs. (26), (28).
    """
    f = floats(coupling_factor)
    result: CodeArray = np.where(
        f < 0,
        CouplingEffect.AMPLIFYING,
        np.where(f > 0, CouplingEffect.DECAYING, CouplingEffect.NONE),
    ).astype(np.int8)
    return result


def effective_damping(
    system_modal_damping: ArrayLike,
    forcing_factor: ArrayLike,
    creep_slope: ArrayLike,
    contact_parameter: ArrayLike,
    rolling_speed: ArrayLike,
) -> Array:
    r"""Effective system damping of a mode, the bracket of (17) [N·s/m].

    Parameters
    ----------
    system_modal_damping : array_like
        c_si [N·s/m].
    forcing_factor : array_like
        k_Fi [-] (real part under stiffness coupling).
    creep_slope : array_like
        k_z: k_z2 when ξ_o > ξ_c, else k_z1 [-].
    contact_parameter : array_like
        Analytical contact parameter k_z3a = N/ξ_c [N].
    rolling_speed : array_like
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
    result: Array = floats(system_modal_damping) + floats(forcing_factor) * floats(
        creep_slope
    ) * floats(contact_parameter) / floats(rolling_speed)
    return result


def growth_rate(effective_damping: ArrayLike, modal_mass: ArrayLike) -> Array:
    r"""Exponential growth rate of the squeal velocity amplitude, equation (19) [1/s].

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
    result: Array = -floats(effective_damping) / (2.0 * np.real(np.asarray(modal_mass)))
    return result


@dataclass(frozen=True)
class ExactModes:
    """Complex eigenvalues of the linearised system, the exact cross-check of (19).

    Attributes
    ----------
    growth_rates : numpy.ndarray, (..., 2)
        Real parts of the two oscillatory eigenvalues, by ascending frequency [1/s].
    frequencies : numpy.ndarray, (..., 2)
        Damped frequencies |Im s|/2π, ascending [Hz].
    eigenvalues : numpy.ndarray, complex, (..., 2)
        The eigenvalues with Im s ≥ 0 [1/s].
    """

    growth_rates: Array
    frequencies: Array
    eigenvalues: ComplexArray


def exact_modes(M: ArrayLike, C: ArrayLike, K: ArrayLike) -> ExactModes:
    r"""Complex eigenvalue analysis of M ÿ + C ẏ + K y = 0, batched.

    Parameters
    ----------
    M, C, K : array_like
        Matrices of shape (..., 2, 2) [kg], [N·s/m], [N/m]. For the squeal cross-check, C is
        C_lin = diag(c_w + k_z k_z3a/V_0, c_r), the creep slope added to the wheel damping.

    Returns
    -------
    ExactModes

    Notes
    -----
    The 4×4 state matrices [[0, I], [−M⁻¹K, −M⁻¹C]] of the whole batch go to one
    ``numpy.linalg.eigvals`` call. The paper: "the exponent in (19) is equivalent to the real
    part of the roots in a complex eigenvalue analysis".

    Examples
    --------
    Two uncoupled unit-mass oscillators, ω = 2 and 3 rad/s, the first with c = 0.2 N·s/m:

    >>> modes = exact_modes(np.eye(2), np.diag([0.2, 0.0]), np.diag([4.0, 9.0]))
    >>> modes.growth_rates  # −c/2m of each
    array([-0.1,  0. ])

    References
    ----------
    .. [1] Meehan (2020), §2.2, after eq. (21).
    """
    M_, C_, K_ = (np.asarray(x, float) for x in (M, C, K))
    Minv = np.linalg.inv(M_)
    shape = np.broadcast_shapes(M_.shape, C_.shape, K_.shape)[:-2]
    A = np.zeros((*shape, 4, 4))
    A[..., 0:2, 2:4] = np.eye(2)
    A[..., 2:4, 0:2] = -Minv @ K_
    A[..., 2:4, 2:4] = -Minv @ C_
    ev = np.linalg.eigvals(A)
    # The two eigenvalues of largest imaginary part are one of each conjugate pair.
    order = np.argsort(ev.imag, axis=-1)[..., 2:]
    upper = np.take_along_axis(ev, order, axis=-1)
    return ExactModes(
        growth_rates=upper.real,
        frequencies=np.abs(upper.imag) / (2 * np.pi),
        eigenvalues=upper.astype(np.complex128, copy=False),
    )


def non_proportionality(
    wheel_mass: ArrayLike,
    wheel_damping: ArrayLike,
    rail_mass: ArrayLike,
    rail_damping: ArrayLike,
    mode_angle: ArrayLike,
    s: ArrayLike,
) -> Array:
    r"""Non-proportional damping factor f_np, equation (36) [-].

    Notes
    -----
    .. math::

        f_{np} = \frac{c_r k_{21} m_w}{c_w k_{12} m_r}
               = \frac{c_r m_w \sin q}{c_w m_r s}   \quad (36)

    with k_12 = −k_H s and k_21 = −k_H sin q. It is 0 when q = 0 and infinite when s = 0
    (one-way coupling) or c_w = 0. |f_np| ≤ 500 kept the analytical errors within 3 dB in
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
    num = floats(rail_damping) * floats(wheel_mass) * np.sin(floats(mode_angle))
    den = floats(wheel_damping) * floats(rail_mass) * floats(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / den
    result: Array = np.where(num == 0, 0.0, np.where(den == 0, np.inf, ratio))
    return result


@dataclass(frozen=True)
class OptimumAngles:
    """Optimum mode angles of viscous coupling, (27), and extreme coupling factors.

    Attributes
    ----------
    amplification_angle : numpy.ndarray
        q of maximum amplification, ½ atan μ, for d_w = −1; NaN for d_w = +1 (never amplifies)
        [rad].
    amplification_factor : numpy.ndarray
        f there, ½(1 − √(1+μ²)) [-]; NaN for d_w = +1.
    decay_angle : numpy.ndarray
        q of maximum decay: π/2 for d_w = −1, π/2 − ½ atan μ for d_w = +1 [rad].
    decay_factor : numpy.ndarray
        f there: 1 for d_w = −1, ½(1 + √(1+μ²)) for d_w = +1 [-].
    """

    amplification_angle: Array
    amplification_factor: Array
    decay_angle: Array
    decay_factor: Array


def optimum_mode_angles(friction: ArrayLike, sliding_direction: ArrayLike) -> OptimumAngles:
    r"""Mode angles of maximum viscous coupling amplification and decay, equation (27).

    Parameters
    ----------
    friction : array_like
        μ [-].
    sliding_direction : array_like
        d_w [-].

    Notes
    -----
    f(μ, q) = sin q (sin q + d_w μ cos q) = ½(1 − cos 2q) + ½ d_w μ sin 2q has its extremes at
    tan 2q = −d_w μ, which gives (27).

    Examples
    --------
    >>> opt = optimum_mode_angles(0.3308, -1.0)  # Table 1: ½ atan μ ≈ 9.15°
    >>> print(f"{np.degrees(opt.amplification_angle):.2f} deg")
    9.15 deg

    References
    ----------
    .. [1] Meehan (2020), eq. (27).
    """
    mu = floats(friction)
    dw = floats(sliding_direction)
    half = 0.5 * np.arctan(mu)
    root = np.sqrt(1 + mu**2)
    outer = dw < 0
    return OptimumAngles(
        amplification_angle=np.where(outer, half, np.nan),
        amplification_factor=np.where(outer, 0.5 * (1 - root), np.nan),
        decay_angle=np.where(outer, np.pi / 2, np.pi / 2 - half),
        decay_factor=np.where(outer, 1.0, 0.5 * (1 + root)),
    )


def max_stiffness_coupling_damping(
    wheel_mass: ArrayLike,
    rail_mass: ArrayLike,
    contact_stiffness: ArrayLike,
    friction: ArrayLike,
    wheel_frequency: ArrayLike,
    rail_frequency: ArrayLike,
) -> Array:
    r"""Largest negative system modal damping of stiffness coupling, equation (30) [N·s/m].

    Parameters
    ----------
    wheel_mass, rail_mass : array_like
        m_w, m_r [kg].
    contact_stiffness : array_like
        k_H [N/m].
    friction : array_like
        μ [-].
    wheel_frequency, rail_frequency : array_like
        Uncoupled ω_w, ω_r [rad/s].

    Returns
    -------
    numpy.ndarray
        |c_s|max, positive; reached at matched uncoupled frequencies and q = ½ atan μ.

    Notes
    -----
    .. math::

        |c_s|_{max} ≈ 2 k_H \sqrt{m_w/(2 m_r)}\,\sqrt{\sqrt{1+μ^2} - 1}\,/\min(ω_w, ω_r)
        \quad (30)

    Examples
    --------
    The §3.2 stiffness case tuned to matched modes; the paper gives 52.4 kN·s/m:

    >>> w = 2 * np.pi * 1097.0
    >>> print(f"{max_stiffness_coupling_damping(74.5, 76.3, 1.12e9, 0.33, w, w):.4g}")
    5.23e+04

    References
    ----------
    .. [1] Meehan (2020), eq. (30).
    """
    mu = floats(friction)
    result: Array = (
        2
        * floats(contact_stiffness)
        * np.sqrt(floats(wheel_mass) / (2 * floats(rail_mass)))
        * np.sqrt(np.sqrt(1 + mu**2) - 1)
        / np.minimum(floats(wheel_frequency), floats(rail_frequency))
    )
    return result


@dataclass(frozen=True)
class SingleRailParameterModels:
    """Closed forms of the single rail parameter models, (31)–(33).

    Attributes
    ----------
    mass_only_product : numpy.ndarray
        pL p_1 with the rail a mass only, ω_r² = k_H/m_r (31) [-].
    mass_only_discriminant : numpy.ndarray
        D of the mass-only model (31): stiffness coupling where negative.
    stiffness_only_product : numpy.ndarray
        pL p_1 = f/(1 + k_r/k_H)² (32) [-].
    damping_only_damping : numpy.ndarray
        c_1/k_F1 = c_w + f c_r (33) [N·s/m].
    """

    mass_only_product: Array
    mass_only_discriminant: Array
    stiffness_only_product: Array
    damping_only_damping: Array


def single_rail_parameter_models(
    wheel_mass: ArrayLike,
    wheel_damping: ArrayLike,
    wheel_stiffness: ArrayLike,
    rail_mass: ArrayLike,
    rail_damping: ArrayLike,
    rail_stiffness: ArrayLike,
    contact_stiffness: ArrayLike,
    coupling_factor: ArrayLike,
) -> SingleRailParameterModels:
    r"""Rail as a modal mass, stiffness or damping only, equations (31)–(33).

    Notes
    -----
    Mass only (31): ω_r² = k_H/m_r; viscous coupling (D ≥ 0) leaves c_1/k_F1 = c_w and
    D < 0 gives stiffness coupling bounded by (30). Stiffness only (32):
    pL p_1 = f/(1 + k_r/k_H)², c_1/k_F1 = c_w. Damping only (33): c_1/k_F1 = c_w + f c_r.

    Examples
    --------
    >>> m = single_rail_parameter_models(74.5, 103.0, 3.57e9, 56.5, 2.2e4, 2.7e9, 1.12e9, -0.02)
    >>> float(m.damping_only_damping)  # c_w + f c_r: the rail damping amplifies
    -337.0

    References
    ----------
    .. [1] Meehan (2020), eqs. (31)–(33).
    """
    f = floats(coupling_factor)
    kH = floats(contact_stiffness)
    mw, mr = floats(wheel_mass), floats(rail_mass)
    ww2 = (floats(wheel_stiffness) + kH * f) / mw
    wr2 = kH / mr
    delta = ww2 - wr2
    D = delta**2 + 4 * f * kH**2 / (mw * mr)
    # Real branch of (31) where D ≥ 0; the complex branch is the general closed form.
    den = (np.abs(delta) + np.sqrt(np.maximum(D, 0.0))) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        mass_only = np.where(den > 0, 4 * f * kH**2 / (mr**2 * den), 0.0)
    return SingleRailParameterModels(
        mass_only_product=mass_only,
        mass_only_discriminant=D,
        stiffness_only_product=f / (1 + floats(rail_stiffness) / kH) ** 2,
        damping_only_damping=floats(wheel_damping) + f * floats(rail_damping),
    )
