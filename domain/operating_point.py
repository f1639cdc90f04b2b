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

from dataclasses import dataclass, fields

import numba
import numpy as np
from numpy.typing import NDArray

from domain import coupling, creep
from domain.arrays import Array, ComplexArray, floats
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
        return _diagonal(self.wheel_mass, self.rail_mass)

    @property
    def damping(self) -> Array:
        """C, shape (..., 2, 2) [N·s/m]."""
        return _diagonal(self.wheel_damping, self.rail_damping)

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


def operating_point(
    case: CaseBatch,
    slip_slope: Array,
    sliding_slope: Array,
    structure: coupling.LinearStructure,
    modes: coupling.ModalCoupling,
) -> OperatingPoint:
    """The exact linearisation of (1)–(6) about the steady sliding state.

    Parameters
    ----------
    case : CaseBatch
    slip_slope, sliding_slope : numpy.ndarray
        k_z1 and k_z2 of the case: the bilinear curve (15) is the case's creep curve where
        the case gives both (NaN in the batch means not given); else the de Beer curve (5).
    structure : domain.coupling.LinearStructure
        The case's structure (its rail at the contact angle, (A.1)).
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
    k22 = floats(structure.rail_stiffness) + kH
    # The steady state: K y_s = F_0 by Cramer's rule (det K = 0 only for a divergent case).
    load = -c.sliding_direction * mu * c.normal_load * cos_q
    with np.errstate(divide="ignore", invalid="ignore"):
        det = k11 * k22 - k12 * k21
        y_w = load * k22 / det
        y_r = -k21 * load / det
    f_n = kH * (y_w * sin_q - y_r)
    c11 = c.wheel_damping + slope * (c.normal_load + f_n) / c.rolling_speed
    # First-order perturbation of the closed-form modes by the damping, s ≈ i √λ_i −
    # (c_i + k_Fi Δc_11) / 2 m_i, with Δc_11 the creep damping: Newton's start.
    creep_damping = c11 - c.wheel_damping
    guess = 1j * np.sqrt(modes.eigenvalues.astype(complex)) - (
        modes.modal_damping + modes.forcing_factor * creep_damping[..., None]
    ) / (2 * modes.modal_mass)
    mw, mr, cr, c11, k11, k12, k21, k22 = np.broadcast_arrays(
        structure.wheel_mass, structure.rail_mass, structure.rail_damping, c11, k11, k12, k21, k22
    )
    quartic = _Quartic(mw, c11, k11, mr, cr, k22, k12 * k21)
    exponents, non_oscillatory = _exponents(quartic, guess)
    return OperatingPoint(
        friction=mu,
        creep_slope=slope,
        static_displacement=np.stack([y_w, y_r], -1),
        static_normal_force=f_n,
        wheel_mass=mw,
        rail_mass=mr,
        wheel_damping=c11,
        rail_damping=cr,
        stiffness_entries=np.stack([k11, k12, k21, k22], -1),
        exponents=exponents,
        non_oscillatory=non_oscillatory,
    )


def _diagonal(a: Array, b: Array) -> Array:
    out = np.zeros((*np.shape(a), 2, 2))
    out[..., 0, 0], out[..., 1, 1] = a, b
    return out


@dataclass(frozen=True)
class _Quartic:
    """(m_w s² + c11 s + k11)(m_r s² + c_r s + k22) − k12 k21 of every case, its coefficient
    arrays of one shape (broadcast by :func:`operating_point`)."""

    mw: Array
    c11: Array
    k11: Array
    mr: Array
    cr: Array
    k22: Array
    k12k21: Array

    def take(self, where: NDArray[np.bool_]) -> _Quartic:
        """The cases ``where``, one-dimensional."""
        return _Quartic(*(getattr(self, f.name)[where] for f in fields(self)))


def _exponents(q: _Quartic, guess: ComplexArray) -> tuple[ComplexArray, NDArray[np.bool_]]:
    """The roots s (Im s ≥ 0) of the quartic, one from each start ``guess`` (..., 2), and
    whether the fastest of all four roots is real and growing; see :func:`operating_point`."""
    # Scaled by ω0 so that the coefficients are of order one: x = s/ω0, and the quartic is
    # Q_w(x) Q_r(x) − κ with monic quadratics Q_w = x² + a_w x + b_w, Q_r = x² + a_r x + b_r.
    with np.errstate(all="ignore"):
        w0 = np.sqrt(np.maximum(np.abs(q.k11) / q.mw, np.abs(q.k22) / q.mr))
        coefficients = [
            np.ascontiguousarray(a, dtype=float).ravel()
            for a in (
                q.c11 / (q.mw * w0),
                q.k11 / (q.mw * w0**2),
                q.cr / (q.mr * w0),
                q.k22 / (q.mr * w0**2),
                q.k12k21 / (q.mw * q.mr * w0**4),
            )
        ]
        x = np.ascontiguousarray((guess / w0[..., None]).reshape(-1, 2), dtype=complex)
    a_w, b_w, a_r, b_r, kappa = coefficients
    good = _newton(a_w, b_w, a_r, b_r, kappa, x, NEWTON_STEPS, RESIDUAL_TOLERANCE)
    good = good.reshape(w0.shape)
    s: ComplexArray = x.reshape(guess.shape) * w0[..., None]
    # Two distinct roots of the upper half-plane and their conjugates are all four: none
    # real. Only the fallback's cases can have a real root.
    non_oscillatory = np.zeros(w0.shape, dtype=bool)
    if not good.all():
        s[~good], non_oscillatory[~good] = _numpy_exponents(q.take(~good), guess[~good])
    return s, non_oscillatory


@numba.njit(cache=True)
def _newton(
    a_w: Array, b_w: Array, a_r: Array, b_r: Array, kappa: Array, x: ComplexArray,
    steps: int, tolerance: float,
) -> NDArray[np.bool_]:  # fmt: skip
    """Newton's method in place on both starts ``x[i]`` of each quartic
    Q_w(x) Q_r(x) − κ; whether each case's two roots are accepted: a backward error
    |P(x)| / Σ|a_k||x|^k within ``tolerance``, in the upper half-plane, and distinct."""
    n = x.shape[0]
    good = np.empty(n, dtype=np.bool_)
    for i in range(n):
        aw, bw, ar, br, k = a_w[i], b_w[i], a_r[i], b_r[i], kappa[i]
        c3, c2 = aw + ar, bw + br + aw * ar
        c1, c0 = aw * br + ar * bw, bw * br - k
        ok = True
        for j in range(2):
            z = x[i, j]
            for _ in range(steps):
                qw = (z + aw) * z + bw
                qr = (z + ar) * z + br
                dp = (2 * z + aw) * qr + (2 * z + ar) * qw
                if dp == 0:
                    break
                z = z - (qw * qr - k) / dp
            p = ((z + aw) * z + bw) * ((z + ar) * z + br) - k
            r = abs(z)
            scale = (((r + abs(c3)) * r + abs(c2)) * r + abs(c1)) * r + abs(c0)
            # Written to be False for NaN: such a case goes to numpy's eigenvalues.
            if not (abs(p) <= tolerance * scale and z.imag > 0):
                ok = False
            x[i, j] = z
        size = max(abs(x[i, 0]), abs(x[i, 1]), 1e-300)
        if not abs(x[i, 0] - x[i, 1]) > 1e-6 * size:
            ok = False
        good[i] = ok
    return good


def _numpy_exponents(q: _Quartic, guess: ComplexArray) -> tuple[ComplexArray, NDArray[np.bool_]]:
    """numpy's eigenvalues of the state matrix of one-dimensional cases, each start
    ``guess`` (n, 2) taking the nearest; and whether the fastest of the four is real and
    growing."""
    n = q.mw.size
    A = np.zeros((n, 4, 4))
    A[:, 0, 2] = A[:, 1, 3] = 1.0
    # K12 K21 is all the roots depend on: K12 = k12k21, K21 = 1 gives the same quartic.
    A[:, 2, 0], A[:, 2, 1], A[:, 2, 2] = -q.k11 / q.mw, -q.k12k21 / q.mw, -q.c11 / q.mw
    A[:, 3, 0], A[:, 3, 1], A[:, 3, 3] = -1.0 / q.mr, -q.k22 / q.mr, -q.cr / q.mr
    # A case whose matrices overflowed has no roots: NaN, which computed() refuses.
    finite = np.isfinite(A).all(axis=(1, 2))
    roots = np.full((n, 4), np.nan + 0j)
    roots[finite] = np.linalg.eigvals(A[finite])
    # Each mode takes the root nearest its start among those of the upper half-plane (a real
    # root stands for itself: a divergent or overdamped mode).
    upper = np.where(roots.imag >= 0, roots, np.inf)
    out = np.empty((n, 2), complex)
    for i in range(2):
        nearest = np.argmin(np.abs(upper - guess[:, i, None]), axis=-1)
        out[:, i] = np.take_along_axis(upper, nearest[:, None], -1)[:, 0]
        upper = upper.copy()
        np.put_along_axis(upper, nearest[:, None], np.inf, -1)
    fastest = np.take_along_axis(
        roots, np.argmax(np.where(np.isnan(roots.real), -np.inf, roots.real), -1)[:, None], -1
    )[:, 0]
    real = np.abs(fastest.imag) <= 1e-9 * np.abs(fastest)
    return out, real & (fastest.real > 0)
