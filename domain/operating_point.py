"""Squeal onset at the operating point: (1)–(6) linearised exactly about the steady sliding
state, docs/MODEL.md §4a.

The closed form of the paper, (19) with the bilinear slopes of (35), is tuned for the limit
cycle's energy balance. Whether squeal starts at all is the stability of the steady sliding
state, set by the local slope of the case's creep curve at the nominal creepage. This module
gives that stability: the exponents s of det(s² M + s C + K) = 0, two per mode, as compiled
scalar functions of one case; :class:`OperatingPoint` holds a batch's.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (1)–(6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from domain.arrays import Array, ComplexArray
from domain.compiled import complex_sqrt, equation, kernel, modulus
from domain.coupling import ClosedFormModes, stiffness_matrix

#: Newton steps on each exponent from the closed-form modes' estimate before its residual is
#: first checked: the estimate is good to about 1e-3, so two quadratic steps usually reach
#: the tolerance.
NEWTON_STEPS = 2
#: Most Newton steps before the state matrix's eigenvalues are taken instead: a start far
#: from its root (a heavily damped wheel, a slow train) converges in a few more.
MAX_NEWTON_STEPS = 12
#: Largest residual |P(x)| / Σ|a_k||x|^k of an accepted exponent (else the eigenvalues of the
#: state matrix).
RESIDUAL_TOLERANCE = 1e-11


class Exponents(NamedTuple):
    """The exponents of a linearised case: one of each conjugate pair, by mode."""

    mode_1: complex  #: s_1 = σ_1 + i ω_1, ω_1 ≥ 0 [1/s]
    mode_2: complex  #: s_2 [1/s]
    non_oscillatory: bool  #: the fastest of all four roots is real and growing


@equation
def fastest(e: Exponents) -> tuple[complex, bool]:
    """The exponent that decides the verdict, the one of larger Re s (mode 1 on a tie or
    where mode 1's is NaN), and whether it is mode 1."""
    first = e.mode_1.real >= e.mode_2.real or math.isnan(e.mode_1.real)
    return (e.mode_1 if first else e.mode_2), first


@equation
def perturbed_exponent(
    eigenvalue: complex,
    modal_damping: complex,
    forcing_factor: complex,
    modal_mass: complex,
    wheel_damping_change: float,
) -> complex:
    r"""First-order estimate of a mode's exponent with damping added to the wheel [1/s].

    Notes
    -----
    .. math:: s_i ≈ i \sqrt{λ_i} - (c_i + k_{Fi} Δc_{11}) / (2 m_i)

    the closed-form mode (12), (18) perturbed by the damping: Newton's start in
    :func:`quartic_exponents`.

    Examples
    --------
    >>> s = perturbed_exponent(4.8e7 + 0j, 103.0 + 0j, 1.0 + 0j, 74.5 + 0j, -241.6)
    >>> print(f"{s.real:.3f} {s.imag:.1f}")
    0.930 6928.2
    """
    return 1j * complex_sqrt(eigenvalue) - (
        modal_damping + forcing_factor * wheel_damping_change
    ) / (2.0 * modal_mass)


@kernel
def _state_matrix_exponents(
    wheel_mass: float,
    wheel_damping: float,
    k11: float,
    rail_mass: float,
    rail_damping: float,
    k22: float,
    k12k21: float,
    start_1: complex,
    start_2: complex,
) -> Exponents:
    """All four exponents, each start taking the nearest of the upper half-plane (a real root
    stands for itself: a divergent or overdamped mode): by Newton from the uncoupled modes
    where that finds four distinct roots (a heavily damped mode, whose closed-form start is
    far from its root), else the eigenvalues of the 4×4 state matrix (LAPACK)."""
    mw, mr = wheel_mass, rail_mass
    w0 = math.sqrt(max(abs(k11) / mw, abs(k22) / mr))
    aw, bw = wheel_damping / (mw * w0), k11 / (mw * w0 * w0)
    ar, br = rail_damping / (mr * w0), k22 / (mr * w0 * w0)
    z0, z1, z2, z3, found = _uncoupled_starts_roots(aw, bw, ar, br, k12k21 / (mw * mr * w0**4))
    if found:
        roots = np.array([z0 * w0, z1 * w0, z2 * w0, z3 * w0])
        return _chosen_exponents(roots, start_1, start_2)
    A = np.zeros((4, 4), dtype=np.complex128)
    A[0, 2] = A[1, 3] = 1.0
    # K12 K21 is all the roots depend on: K12 = k12k21, K21 = 1 gives the same quartic.
    A[2, 0], A[2, 1], A[2, 2] = -k11 / mw, -k12k21 / mw, -wheel_damping / mw
    A[3, 0], A[3, 1], A[3, 3] = -1.0 / mr, -k22 / mr, -rail_damping / mr
    for a in A.ravel():
        if not (math.isfinite(a.real) and math.isfinite(a.imag)):
            nan = complex(math.nan, math.nan)
            return Exponents(nan, nan, False)
    return _chosen_exponents(np.linalg.eigvals(A), start_1, start_2)


@equation
def _chosen_exponents(roots: Any, start_1: complex, start_2: complex) -> Exponents:
    """Of the quartic's four roots, the upper half-plane's nearest each start."""
    # A solver returns a real root with an imaginary part of rounding size: it is
    # real (a divergent or overdamped mode), of the upper half-plane.
    for k in range(4):
        if abs(roots[k].imag) <= 1e-9 * abs(roots[k]):
            roots[k] = complex(roots[k].real, 0.0)
    taken = np.zeros(4, dtype=np.bool_)
    chosen = np.empty(2, dtype=np.complex128)
    for j, start in enumerate((start_1, start_2)):
        best, best_distance = -1, math.inf
        for k in range(4):
            if roots[k].imag >= 0 and not taken[k]:
                distance = abs(roots[k] - start)
                if distance < best_distance:
                    best, best_distance = k, distance
        if best < 0:
            chosen[j] = complex(math.nan, math.nan)
        else:
            taken[best] = True
            chosen[j] = roots[best]
    fastest = roots[0]
    for k in range(1, 4):
        if roots[k].real > fastest.real:
            fastest = roots[k]
    real = abs(fastest.imag) <= 1e-9 * abs(fastest)
    return Exponents(chosen[0], chosen[1], real and fastest.real > 0)


@equation
def _polish(
    z: complex, aw: float, bw: float, ar: float, br: float, kappa: float
) -> tuple[complex, bool]:
    """Newton's steps on Q_w(x) Q_r(x) − κ from ``z``: at least NEWTON_STEPS, then until
    the backward error |P(x)| / Σ|a_k||x|^k is within RESIDUAL_TOLERANCE (at most
    MAX_NEWTON_STEPS), and one step more; the root and whether it is (False for NaN)."""
    c3, c2 = aw + ar, bw + br + aw * ar
    c1, c0 = aw * br + ar * bw, bw * br - kappa
    for k in range(MAX_NEWTON_STEPS + 1):
        qw = (z + aw) * z + bw
        qr = (z + ar) * z + br
        if k >= NEWTON_STEPS:
            r = modulus(z)
            scale = (((r + abs(c3)) * r + abs(c2)) * r + abs(c1)) * r + abs(c0)
            if modulus(qw * qr - kappa) <= RESIDUAL_TOLERANCE * scale:
                # One step more: the residual bounds the error only by 1e-11 / |P′|, which
                # near a double root is far from converged (a real pair would pass for a
                # complex one); the step squares the error.
                dp = (2 * z + aw) * qr + (2 * z + ar) * qw
                if dp != 0:
                    z = z - (qw * qr - kappa) / dp
                return z, True
            if k == MAX_NEWTON_STEPS or not math.isfinite(r):
                break
        dp = (2 * z + aw) * qr + (2 * z + ar) * qw
        if dp == 0:
            break
        z = z - (qw * qr - kappa) / dp
    return z, False


@equation
def _newton_root(
    z: complex, aw: float, bw: float, ar: float, br: float, kappa: float
) -> tuple[complex, bool]:
    """:func:`_polish` from ``z``; the root and whether it is accepted: within the tolerance
    and in the upper half-plane, off the real axis (a root this close to it is a real one,
    an overdamped or divergent mode, which :func:`_state_matrix_exponents` tells as such)."""
    z, ok = _polish(z, aw, bw, ar, br, kappa)
    return z, ok and z.imag > 1e-9 * modulus(z)


@equation
def _quadratic_roots(a: float, b: float) -> tuple[complex, complex]:
    """The roots of x² + a x + b, the larger in modulus without cancellation."""
    d = complex_sqrt(complex(a * a - 4.0 * b, 0.0))
    big = -0.5 * (a + d) if a >= 0 else -0.5 * (a - d)
    return big, (b / big if big != 0 else 0j)


@equation
def _uncoupled_starts_roots(
    aw: float, bw: float, ar: float, br: float, kappa: float
) -> tuple[complex, complex, complex, complex, bool]:
    """All four roots of Q_w Q_r − κ by Newton from the roots of Q_w and Q_r (the uncoupled
    modes, real where one is overdamped), and whether they are: each within the tolerance
    and all four distinct (then they are every root)."""
    w1, w2 = _quadratic_roots(aw, bw)
    r1, r2 = _quadratic_roots(ar, br)
    z0, ok0 = _polish(w1, aw, bw, ar, br, kappa)
    z1, ok1 = _polish(w2, aw, bw, ar, br, kappa)
    z2, ok2 = _polish(r1, aw, bw, ar, br, kappa)
    z3, ok3 = _polish(r2, aw, bw, ar, br, kappa)
    ok = ok0 and ok1 and ok2 and ok3
    # Four roots of the monic quartic sum to −(a_w + a_r): two starts meeting one root fail it.
    total = z0 + z1 + z2 + z3
    size = modulus(z0) + modulus(z1) + modulus(z2) + modulus(z3)
    if not modulus(total + (aw + ar)) <= 1e-9 * size:
        ok = False
    zs = (z0, z1, z2, z3)
    for i in range(4):
        for j in range(i + 1, 4):
            if not modulus(zs[i] - zs[j]) > 1e-6 * max(modulus(zs[i]), modulus(zs[j])):
                ok = False
    return z0, z1, z2, z3, ok


@equation
def quartic_exponents(
    wheel_mass: float,
    wheel_damping: float,
    k11: float,
    rail_mass: float,
    rail_damping: float,
    k22: float,
    k12k21: float,
    start_1: complex,
    start_2: complex,
) -> Exponents:
    r"""The exponents of M ÿ + C ẏ + K y = 0 with M, C diagonal: the roots of the quartic
    (m_w s² + c_11 s + K_11)(m_r s² + c_r s + K_22) − K_12 K_21.

    Parameters
    ----------
    wheel_mass, wheel_damping, k11 : float
        m_w [kg], C_11 [N·s/m], K_11 [N/m].
    rail_mass, rail_damping, k22 : float
        m_r [kg], c_r [N·s/m], K_22 [N/m].
    k12k21 : float
        K_12 K_21 [N²/m²].
    start_1, start_2 : complex
        Estimates of the two modes' exponents (:func:`perturbed_exponent`) [1/s].

    Returns
    -------
    Exponents

    Notes
    -----
    Scaled by ω_0 = max(√|K_11/m_w|, √|K_22/m_r|) so that the coefficients are of order one
    (x = s/ω_0, monic quadratics Q_w = x² + a_w x + b_w, Q_r = x² + a_r x + b_r, the quartic
    Q_w Q_r − κ), Newton's steps go from each start (:func:`_polish`: two, then until the
    residual is within tolerance, at most :data:`MAX_NEWTON_STEPS`). Two roots are accepted
    when each has a backward error |P(x)| / Σ|a_k||x|^k within :data:`RESIDUAL_TOLERANCE`,
    lies in the upper half-plane, and the two are distinct: then they and their conjugates
    are all four roots and none is real. Otherwise (two starts meeting one root, an
    overdamped or divergent mode) the case takes all four roots from the uncoupled modes'
    starts, or failing that the eigenvalues of its 4×4 state matrix
    (:func:`_state_matrix_exponents`).

    Examples
    --------
    Two uncoupled unit-mass oscillators, ω = 2 and 3 rad/s, the first with c = 0.2 N·s/m:

    >>> e = quartic_exponents(1.0, 0.2, 4.0, 1.0, 0.0, 9.0, 0.0, 2j, 3j)
    >>> print(f"{e.mode_1.real:.3f} {e.mode_2.real:.3f}")  # −c/2m of each
    -0.100 0.000
    """
    mw, mr = wheel_mass, rail_mass
    w0 = math.sqrt(max(abs(k11) / mw, abs(k22) / mr))
    aw, bw = wheel_damping / (mw * w0), k11 / (mw * w0 * w0)
    ar, br = rail_damping / (mr * w0), k22 / (mr * w0 * w0)
    kappa = k12k21 / (mw * mr * w0**4)
    z1, ok1 = _newton_root(start_1 / w0, aw, bw, ar, br, kappa)
    z2, ok2 = _newton_root(start_2 / w0, aw, bw, ar, br, kappa)
    distinct = modulus(z1 - z2) > 1e-6 * max(modulus(z1), modulus(z2), 1e-300)
    if ok1 and ok2 and distinct:
        return Exponents(z1 * w0, z2 * w0, False)
    return _state_matrix_exponents(
        wheel_mass, wheel_damping, k11, rail_mass, rail_damping, k22, k12k21, start_1, start_2
    )


@equation
def exponents_of_modes(
    wheel_mass: float,
    wheel_damping: float,
    k11: float,
    rail_mass: float,
    rail_damping: float,
    k22: float,
    k12k21: float,
    modes: ClosedFormModes,
    added_damping: float,
) -> Exponents:
    """:func:`quartic_exponents` started from the closed-form modes perturbed by the damping
    added to the wheel, C_11 − c_w (:func:`perturbed_exponent`): numbered as those modes."""
    m = modes
    return quartic_exponents(
        wheel_mass,
        wheel_damping,
        k11,
        rail_mass,
        rail_damping,
        k22,
        k12k21,
        perturbed_exponent(m.eigenvalue_1, m.modal_damping_1, 1.0 + 0j, m.modal_mass_1,
                           added_damping),
        perturbed_exponent(m.eigenvalue_2, m.modal_damping_2, m.forcing_factor_2,
                           m.modal_mass_2, added_damping),
    )  # fmt: skip


class SteadySliding(NamedTuple):
    """The linearised squeal system of one case at its steady sliding state."""

    friction: float  #: μ(ξ_o) of the case's creep curve [-]
    creep_slope: float  #: dμ/dξ of that curve at ξ_o [-]
    wheel_displacement: float  #: y_w of the steady state [m]
    rail_displacement: float  #: y_r of the steady state [m]
    static_normal_force: float  #: F_N (3) there [N]
    wheel_damping: float  #: C_11 = c_w + μ′ (N + F_N) / V_0 [N·s/m]
    stiffness: tuple[float, float, float, float]  #: K_11, K_12, K_21, K_22 [N/m]
    exponents: Exponents  #: the exponents, numbered as the closed-form modes


@equation
def steady_sliding(
    friction: float,
    creep_slope: float,
    normal_load: float,
    rolling_speed: float,
    wheel_mass: float,
    wheel_damping: float,
    wheel_stiffness: float,
    rail_mass: float,
    rail_damping: float,
    rail_stiffness: float,
    contact_stiffness: float,
    mode_angle: float,
    sliding_direction: float,
    modes: ClosedFormModes,
) -> SteadySliding:
    r"""The exact linearisation of (1)–(6) about the steady sliding state of one case.

    Parameters
    ----------
    friction, creep_slope : float
        μ(ξ_o) and dμ/dξ there of the case's creep curve [-]: the bilinear curve (15) where the
        case gives both slopes, else the de Beer curve (5)
        (:func:`domain.linearisation.linearise_case`).
    normal_load, rolling_speed : float
        N [N], V_0 [m/s].
    wheel_mass, wheel_damping, wheel_stiffness : float
        m_w [kg], c_w [N·s/m], k_w [N/m].
    rail_mass, rail_damping, rail_stiffness : float
        m_r, c_r, k_r at the contact angle (A.1).
    contact_stiffness, mode_angle, sliding_direction : float
        k_H [N/m], q [rad], d_w [-].
    modes : domain.coupling.ClosedFormModes
        The closed-form modes: their eigenvalues start the root search and number the modes.

    Returns
    -------
    SteadySliding

    Notes
    -----
    With s = sin q + d_w μ cos q, μ and μ′ at ξ_o, the steady state y_s solves
    K y_s = (−d_w μ N cos q, 0), F_N,s = k_H (y_w,s sin q − y_r,s), and

    .. math::

        M = \operatorname{diag}(m_w, m_r), \quad
        C = \operatorname{diag}(c_w + μ′ (N + F_{N,s}) / V_0,\ c_r), \quad
        K = \begin{bmatrix} k_w + k_H s \sin q & -k_H s \\
                             -k_H \sin q & k_r + k_H \end{bmatrix}

    K is (14)'s with μ of the case's curve (:func:`domain.coupling.stiffness_matrix`). The
    exponents are :func:`exponents_of_modes` with the creep damping added.

    Examples
    --------
    Table 1 at θ_c = 0 and θ_A = 12 mrad; the nonlinear simulation grows at 1.859/s, (19)
    gives 1.327/s (docs/MODEL.md §4a):

    >>> from domain.batch import CaseBatch
    >>> from domain.parameters import MEEHAN2020
    >>> from domain.linearisation import linearise
    >>> op = linearise(CaseBatch.from_case(MEEHAN2020, angle_of_attack=0.012)).operating_point
    >>> print(f"{op.pick(op.growth_rates)[0]:.3f} /s at {op.pick(op.frequencies)[0]:.1f} Hz")
    1.851 /s at 1101.7 Hz
    """
    mu, slope = friction, creep_slope
    sin_q, cos_q = math.sin(mode_angle), math.cos(mode_angle)
    kH = contact_stiffness
    k11, k12, k21, k22 = stiffness_matrix(
        wheel_stiffness, rail_stiffness, kH, mode_angle, mu, sliding_direction
    )
    # The steady state: K y_s = F_0 by Cramer's rule (det K = 0 only for a divergent case).
    load = -sliding_direction * mu * normal_load * cos_q
    det = k11 * k22 - k12 * k21
    y_w = load * k22 / det
    y_r = -k21 * load / det
    f_n = kH * (y_w * sin_q - y_r)
    c11 = wheel_damping + slope * (normal_load + f_n) / rolling_speed
    exponents = exponents_of_modes(
        wheel_mass, c11, k11, rail_mass, rail_damping, k22, k12 * k21, modes, c11 - wheel_damping
    )
    return SteadySliding(mu, slope, y_w, y_r, f_n, c11, (k11, k12, k21, k22), exponents)


@dataclass(frozen=True)
class OperatingPoint:
    """The linearised squeal system at the steady sliding state of every case of a batch
    (:class:`SteadySliding` of each).

    Attributes
    ----------
    friction : numpy.ndarray
        μ(ξ_o) of the case's creep curve (de Beer (5), or (15) where both slopes are given)
        [-].
    creep_slope : numpy.ndarray
        dμ/dξ of that curve at ξ_o [-].
    static_displacement : numpy.ndarray, (..., 2)
        Wheel and rail displacement of the steady sliding state [m].
    static_normal_force : numpy.ndarray
        F_N (3) there [N]; the creep damping acts on N + F_N.
    wheel_mass, rail_mass : numpy.ndarray
        The diagonal of M [kg].
    wheel_damping, rail_damping : numpy.ndarray
        The diagonal of C [N·s/m], the wheel's with the creep damping μ′ (N + F_N) / V_0.
    stiffness_entries : numpy.ndarray, (..., 4)
        K_11, K_12, K_21, K_22 [N/m].
    exponents : numpy.ndarray, complex, (..., 2)
        s_i = σ_i + i ω_i of modes 1 and 2 (the members with ω_i ≥ 0), numbered as the
        closed-form modes of :func:`domain.coupling.modal_coupling` [1/s].
    non_oscillatory : numpy.ndarray of bool
        The fastest of the four exponents is real and growing: the steady state diverges
        without oscillating (the creep's negative damping beyond a mode's critical damping).
        No tonal squeal; such a case has no prediction.
    """

    friction: Array
    creep_slope: Array
    static_displacement: Array
    static_normal_force: Array
    wheel_mass: Array
    rail_mass: Array
    wheel_damping: Array
    rail_damping: Array
    stiffness_entries: Array
    exponents: ComplexArray
    non_oscillatory: NDArray[np.bool_]

    @property
    def mass(self) -> Array:
        """M, shape (..., 2, 2) [kg]."""
        return diagonal(self.wheel_mass, self.rail_mass)

    @property
    def damping(self) -> Array:
        """C, shape (..., 2, 2) [N·s/m]."""
        return diagonal(self.wheel_damping, self.rail_damping)

    @property
    def stiffness(self) -> Array:
        """K, shape (..., 2, 2) [N/m]."""
        k = self.stiffness_entries
        result: Array = k.reshape(*k.shape[:-1], 2, 2)
        return result

    @property
    def growth_rates(self) -> Array:
        """σ_i = Re s_i of both modes [1/s]."""
        result: Array = self.exponents.real
        return result

    @property
    def frequencies(self) -> Array:
        """ω_i/2π of both modes, damped [Hz]."""
        result: Array = np.abs(self.exponents.imag) / (2 * np.pi)
        return result

    @property
    def dominant(self) -> NDArray[np.intp]:
        """Index (0 or 1) of the mode that grows fastest."""
        result: NDArray[np.intp] = np.argmax(self.exponents.real, axis=-1)
        return result

    def pick(self, per_mode: Array) -> Array:
        """The dominant mode's entry of a (..., 2) array."""
        result: Array = np.take_along_axis(per_mode, self.dominant[..., None], axis=-1)[..., 0]
        return result


def diagonal(a: Array, b: Array) -> Array:
    """Diagonal 2×2 matrices of the entries ``a``, ``b``, shape (..., 2, 2)."""
    out = np.zeros((*np.shape(a), 2, 2))
    out[..., 0, 0], out[..., 1, 1] = a, b
    return out
