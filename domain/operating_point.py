"""Squeal onset at the operating point: (1)–(6) linearised exactly about the steady sliding
state, docs/MODEL.md §4a.

The closed form of the paper, (19) with the bilinear slopes of (35), is tuned for the limit
cycle's energy balance. Whether squeal starts at all is the stability of the steady sliding
state, set by the local slope of the case's creep curve at the nominal creepage. This module
gives that stability: the exponents s of det(s² M + s C + K) = 0, two per mode.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (1)–(6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from domain import coupling, creep
from domain.arrays import Array, ComplexArray
from domain.batch import CaseBatch

#: Newton steps on each exponent from the closed-form modes' estimate.
NEWTON_STEPS = 3
#: Largest residual |P(x)| / Σ|a_k||x|^k of an accepted exponent (else numpy's eigenvalues).
RESIDUAL_TOLERANCE = 1e-11


@dataclass(frozen=True)
class OperatingPoint:
    """The linearised squeal system at the steady sliding state of every case.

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
    mass, damping, stiffness : numpy.ndarray, (..., 2, 2)
        M, C, K of the linearised equations [kg], [N·s/m], [N/m].
    exponents : numpy.ndarray, complex, (..., 2)
        s_i = σ_i + i ω_i of modes 1 and 2 (the members with ω_i ≥ 0), numbered as the
        closed-form modes of :func:`domain.coupling.modal_coupling` [1/s].
    """

    friction: Array
    creep_slope: Array
    static_displacement: Array
    static_normal_force: Array
    mass: Array
    damping: Array
    stiffness: Array
    exponents: ComplexArray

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


def operating_point(
    case: CaseBatch, slip_slope: Array, sliding_slope: Array, modes: coupling.ModalCoupling
) -> OperatingPoint:
    """The exact linearisation of (1)–(6) about the steady sliding state.

    Parameters
    ----------
    case : CaseBatch
    slip_slope, sliding_slope : numpy.ndarray
        k_z1 and k_z2 of the case: the bilinear curve (15) is the case's creep curve where
        the case gives both (NaN in the batch means not given); else the de Beer curve (5).
    modes : domain.coupling.ModalCoupling
        The closed-form modes: their eigenvalues start the root search and number the modes.

    Returns
    -------
    OperatingPoint

    Notes
    -----
    With s = sin q + d_w μ cos q, μ and μ′ at ξ_o, the steady state y_s solves
    K y_s = (−d_w μ N cos q, 0), F_N,s = k_H (y_w,s sin q − y_r,s), and

    .. math::

        M = \\operatorname{diag}(m_w, m_r), \\quad
        C = \\operatorname{diag}(c_w + μ′ (N + F_{N,s}) / V_0,\\ c_r), \\quad
        K = \\begin{bmatrix} k_w + k_H s \\sin q & -k_H s \\\\
                             -k_H \\sin q & k_r + k_H \\end{bmatrix}

    The exponents are the roots of the quartic
    (m_w s² + C_11 s + K_11)(m_r s² + c_r s + K_22) − K_12 K_21, found by Newton's method
    from the closed-form modes perturbed by the damping (s_i ≈ i √λ_i − (c_i + k_Fi ΔC_11) /
    2 m_i) and checked by their residual; a case whose
    roots fail the check (two starts meeting one root, an overdamped or divergent mode) gets
    numpy's eigenvalues of the 4×4 state matrix instead.

    Examples
    --------
    Table 1 at θ_c = 0 and θ_A = 12 mrad; the nonlinear simulation grows at 1.859/s, (19)
    gives 1.327/s (docs/MODEL.md §4a):

    >>> from domain.parameters import MEEHAN2020
    >>> from domain.prediction import linearise
    >>> lin = linearise(CaseBatch.from_case(MEEHAN2020, angle_of_attack=0.012))
    >>> op = lin.operating_point
    >>> print(f"{op.pick(op.growth_rates)[0]:.3f} /s at {op.pick(op.frequencies)[0]:.1f} Hz")
    1.851 /s at 1101.7 Hz
    """
    c = case
    xi_o = creep.nominal_creepage(c.angle_of_attack, c.contact_angle)
    bilinear = ~np.isnan(slip_slope) & ~np.isnan(sliding_slope)
    given = creep.BilinearCreep(
        slip_slope=np.where(bilinear, slip_slope, 1.0),
        sliding_slope=np.where(bilinear, sliding_slope, 0.0),
        critical_creep=c.critical_creep,
    )
    de_beer = (c.static_friction, c.contact_parameter, c.normal_load, c.rolling_speed)
    mu = np.where(
        bilinear, creep.bilinear_friction(xi_o, given), creep.de_beer_friction(xi_o, *de_beer)
    )
    slope = np.where(
        bilinear, creep.bilinear_slope(xi_o, given), creep.de_beer_slope(xi_o, *de_beer)
    )
    sin_q, cos_q = np.sin(c.mode_angle), np.cos(c.mode_angle)
    s = sin_q + c.sliding_direction * mu * cos_q
    kH = c.contact_stiffness
    k11 = c.wheel_stiffness + kH * s * sin_q
    k12 = -kH * s
    k21 = -kH * sin_q
    k22 = c.rail_stiffness + kH
    # The steady state: K y_s = F_0 by Cramer's rule (det K = 0 only for a divergent case).
    load = -c.sliding_direction * mu * c.normal_load * cos_q
    with np.errstate(divide="ignore", invalid="ignore"):
        det = k11 * k22 - k12 * k21
        y_w = load * k22 / det
        y_r = -k21 * load / det
    f_n = kH * (y_w * sin_q - y_r)
    c11 = c.wheel_damping + slope * (c.normal_load + f_n) / c.rolling_speed
    shape = np.shape(k11)
    zeros = np.zeros(shape)
    M = np.stack(
        [np.stack([c.wheel_mass + zeros, zeros], -1), np.stack([zeros, c.rail_mass + zeros], -1)],
        -2,
    )
    C = np.stack(
        [np.stack([c11 + zeros, zeros], -1), np.stack([zeros, c.rail_damping + zeros], -1)], -2
    )
    K = np.stack([np.stack([k11, k12], -1), np.stack([k21, k22], -1)], -2)
    # First-order perturbation of the closed-form modes by the damping, s ≈ i √λ_i −
    # (c_i + k_Fi Δc_11) / 2 m_i, with Δc_11 the creep damping: Newton's start.
    creep_damping = c11 - c.wheel_damping
    guess = 1j * np.sqrt(modes.eigenvalues.astype(complex)) - (
        modes.modal_damping + modes.forcing_factor * creep_damping[..., None]
    ) / (2 * modes.modal_mass)
    exponents = _exponents(
        c.wheel_mass, c11, k11, c.rail_mass, c.rail_damping, k22, k12 * k21, guess
    )
    return OperatingPoint(
        friction=mu,
        creep_slope=slope,
        static_displacement=np.stack([y_w, y_r], -1),
        static_normal_force=f_n,
        mass=M,
        damping=C,
        stiffness=K,
        exponents=exponents,
    )


def _exponents(
    mw: Array,
    c11: Array,
    k11: Array,
    mr: Array,
    cr: Array,
    k22: Array,
    k12k21: Array,
    guess: ComplexArray,
) -> ComplexArray:
    """The roots s (Im s ≥ 0) of (m_w s² + c11 s + k11)(m_r s² + c_r s + k22) = k12 k21,
    one from each start ``guess`` (..., 2); see :func:`operating_point`."""
    # Scaled by ω0 so that the coefficients are of order one: x = s/ω0, and the quartic is
    # Q_w(x) Q_r(x) − κ with monic quadratics Q_w = x² + a_w x + b_w, Q_r = x² + a_r x + b_r.
    w0 = np.sqrt(np.maximum(np.abs(k11) / mw, np.abs(k22) / mr))
    a_w, b_w = (c11 / (mw * w0))[..., None], (k11 / (mw * w0**2))[..., None]
    a_r, b_r = (cr / (mr * w0))[..., None], (k22 / (mr * w0**2))[..., None]
    kappa = (k12k21 / (mw * mr * w0**4))[..., None]
    x = guess / w0[..., None]
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            q_w = (x + a_w) * x + b_w
            q_r = (x + a_r) * x + b_r
            dp = (2 * x + a_w) * q_r + (2 * x + a_r) * q_w
            x = x - np.where(dp != 0, (q_w * q_r - kappa) / np.where(dp != 0, dp, 1.0), 0)
        p = ((x + a_w) * x + b_w) * ((x + a_r) * x + b_r) - kappa
        # Backward error: |P(x)| against Σ|a_k||x|^k of the expanded quartic's coefficients.
        r = np.abs(x)
        coefficients = (
            a_w + a_r,
            b_w + b_r + a_w * a_r,
            a_w * b_r + a_r * b_w,
            b_w * b_r - kappa,
        )
        scale = np.ones_like(r)
        for a in coefficients:
            scale = scale * r + np.abs(a)
        residual = np.abs(p) / scale
    distinct = np.abs(x[..., 0] - x[..., 1]) > 1e-6 * np.maximum(np.abs(x).max(-1), 1e-300)
    oscillating = (x.imag > 0).all(-1)
    good = (residual <= RESIDUAL_TOLERANCE).all(-1) & distinct & oscillating
    s: ComplexArray = x * w0[..., None]
    if not good.all():
        s = s.copy()
        s[~good] = _numpy_exponents(mw, c11, k11, mr, cr, k22, k12k21, guess, ~good)
    return s


def _numpy_exponents(
    mw: Array,
    c11: Array,
    k11: Array,
    mr: Array,
    cr: Array,
    k22: Array,
    k12k21: Array,
    guess: ComplexArray,
    where: NDArray[np.bool_],
) -> ComplexArray:
    """numpy's eigenvalues of the state matrix for the cases ``where``, each start ``guess``
    taking the nearest."""
    n = int(where.sum())
    A = np.zeros((n, 4, 4))
    A[:, 0, 2] = A[:, 1, 3] = 1.0
    k12k21_w = np.broadcast_to(k12k21, where.shape)[where]
    k11_w, k22_w = (
        np.broadcast_to(k11, where.shape)[where],
        np.broadcast_to(k22, where.shape)[where],
    )
    mw_w, mr_w = np.broadcast_to(mw, where.shape)[where], np.broadcast_to(mr, where.shape)[where]
    c11_w, cr_w = np.broadcast_to(c11, where.shape)[where], np.broadcast_to(cr, where.shape)[where]
    # K12 K21 is all the roots depend on: K12 = k12k21, K21 = 1 gives the same quartic.
    A[:, 2, 0], A[:, 2, 1], A[:, 2, 2] = -k11_w / mw_w, -k12k21_w / mw_w, -c11_w / mw_w
    A[:, 3, 0], A[:, 3, 1], A[:, 3, 3] = -1.0 / mr_w, -k22_w / mr_w, -cr_w / mr_w
    # A case whose matrices overflowed has no roots: NaN, which computed() refuses.
    finite = np.isfinite(A).all(axis=(1, 2))
    roots = np.full((n, 4), np.nan + 0j)
    roots[finite] = np.linalg.eigvals(A[finite])
    start = np.broadcast_to(guess, (*where.shape, 2))[where]
    # Each mode takes the root nearest its start among those of the upper half-plane (a real
    # root stands for itself: a divergent or overdamped mode).
    upper = np.where(roots.imag >= 0, roots, np.inf)
    out = np.empty((n, 2), complex)
    for i in range(2):
        nearest = np.argmin(np.abs(upper - start[:, i, None]), axis=-1)
        out[:, i] = np.take_along_axis(upper, nearest[:, None], -1)[:, 0]
        upper = upper.copy()
        np.put_along_axis(upper, nearest[:, None], np.inf, -1)
    return out
