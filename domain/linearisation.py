"""The linearised squeal system of every case: creep slopes, the closed-form modes and the
exact exponents, computed case by case by one compiled loop.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (5)–(21), (25), (35); docs/MODEL.md §§3–4a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from domain import columns, coupling
from domain.arrays import Array, ComplexArray
from domain.batch import CaseBatch, Columns
from domain.compiled import equation, kernel
from domain.coupling import ClosedFormModes, ModalCoupling, modal_coupling
from domain.creep import (
    analytical_contact_parameter,
    bilinear_friction,
    bilinear_slope,
    bilinear_slopes,
    de_beer_friction,
    de_beer_slope,
    nominal_creepage,
)
from domain.operating_point import (
    Exponents,
    OperatingPoint,
    SteadySliding,
    exponents_of_modes,
    steady_sliding,
)
from domain.rail import rail_at_contact_angle


class CaseLinearisation(NamedTuple):
    """The linearised squeal system of one case."""

    nominal_creepage: float  #: ξ_o (7) [-]
    friction: float  #: μ(ξ_o) of the de Beer curve (5), in the coupling terms [-]
    slip_slope: float  #: k_z1, the case's or tuned by (35) [-]
    sliding_slope: float  #: k_z2, the case's or tuned by (35) [-]
    creep_slope: float  #: k_z: k_z2 beyond the critical creep, k_z1 below [-]
    contact_parameter: float  #: k_z3a = N/ξ_c [N]
    rail_mass: float  #: m_r at the contact angle (A.1) [kg]
    rail_damping: float  #: c_r at the contact angle [N·s/m]
    rail_stiffness: float  #: k_r at the contact angle [N/m]
    modes: ClosedFormModes  #: the closed-form modes with μ(ξ_o)
    effective_damping: tuple[float, float]  #: c_eff,i of (17) with c_si (c_si−) [N·s/m]
    growth_rates: tuple[float, float]  #: σ_i of (19) [1/s]
    steady: SteadySliding  #: the exact linearisation at the operating point (§4a)


@equation
def linearise_case(
    wheel_mass: float,
    wheel_damping: float,
    wheel_stiffness: float,
    sliding_direction: float,
    mode_angle: float,
    rail_vertical_mass: float,
    rail_vertical_damping: float,
    rail_vertical_stiffness: float,
    rail_lateral_mass: float,
    rail_lateral_damping: float,
    rail_lateral_stiffness: float,
    contact_stiffness: float,
    normal_load: float,
    contact_angle: float,
    static_friction: float,
    critical_creep: float,
    contact_parameter: float,
    slip_slope: float,
    sliding_slope: float,
    angle_of_attack: float,
    rolling_speed: float,
) -> CaseLinearisation:
    """Creep slopes, nominal friction, the closed-form modes and the operating point of one
    case (the fields of :class:`domain.batch.CaseBatch`, without the SPL offset).

    The friction coefficient in the coupling terms is the de Beer value at the nominal
    creepage, μ(ξ_o) (docs/MODEL.md §3 *Reading*); the growth uses the bilinear slope at ξ_o,
    k_z2 beyond the critical creep and k_z1 below it, with k_z3a = N/ξ_c (§4 *Reading*). A NaN
    slope is tuned to the de Beer curve by (35).

    Examples
    --------
    >>> lin = linearise_case(74.5, 103.0, 3.57e9, -1.0, 0.0, 57.6, 2.21e4, 2.754e9, 14.4,
    ...                      1.547e4, 6.885e8, 1.12e9, 1000.0, 0.0, 0.478, 0.007, 2.733e5,
    ...                      math.nan, math.nan, 0.016, 17.8)
    >>> print(f"{lin.slip_slope:.4f} {lin.sliding_slope:.4f} {lin.friction:.4f}")
    0.3801 -0.0301 0.3308
    """
    mr = rail_at_contact_angle(rail_vertical_mass, rail_lateral_mass, contact_angle)
    cr = rail_at_contact_angle(rail_vertical_damping, rail_lateral_damping, contact_angle)
    kr = rail_at_contact_angle(rail_vertical_stiffness, rail_lateral_stiffness, contact_angle)
    mu_s, kz3, N, V0 = static_friction, contact_parameter, normal_load, rolling_speed
    xi_o = nominal_creepage(angle_of_attack, contact_angle)
    mu = de_beer_friction(xi_o, mu_s, kz3, N, V0)
    kz1, kz2 = slip_slope, sliding_slope
    if math.isnan(kz1) or math.isnan(kz2):
        tuned = bilinear_slopes(xi_o, critical_creep, mu_s, kz3, N, V0)
        kz1 = tuned.slip_slope if math.isnan(kz1) else kz1
        kz2 = tuned.sliding_slope if math.isnan(kz2) else kz2
        # The case's creep curve is de Beer's: the operating point takes its local slope.
        mu_case = mu
        slope_case = de_beer_slope(xi_o, mu_s, kz3, N, V0)
    else:
        # Both slopes given: the bilinear curve (15) is the case's creep curve.
        mu_case = bilinear_friction(xi_o, kz1, kz2, critical_creep)
        slope_case = bilinear_slope(xi_o, kz1, kz2, critical_creep)
    kz = kz2 if xi_o > critical_creep else kz1
    kz3a = analytical_contact_parameter(normal_load, critical_creep)
    modes = modal_coupling(
        wheel_mass,
        wheel_damping,
        wheel_stiffness,
        mr,
        cr,
        kr,
        contact_stiffness,
        mode_angle,
        mu,
        sliding_direction,
    )
    c_eff_1 = coupling.effective_damping(
        modes.system_modal_damping_1[0], 1.0, kz, kz3a, rolling_speed
    )
    c_eff_2 = coupling.effective_damping(
        modes.system_modal_damping_2[0], modes.forcing_factor_2.real, kz, kz3a, rolling_speed
    )
    steady = steady_sliding(
        mu_case,
        slope_case,
        N,
        V0,
        wheel_mass,
        wheel_damping,
        wheel_stiffness,
        mr,
        cr,
        kr,
        contact_stiffness,
        mode_angle,
        sliding_direction,
        modes,
    )
    return CaseLinearisation(
        xi_o,
        mu,
        kz1,
        kz2,
        kz,
        kz3a,
        mr,
        cr,
        kr,
        modes,
        (c_eff_1, c_eff_2),
        (
            coupling.growth_rate(c_eff_1, modes.modal_mass_1.real),
            coupling.growth_rate(c_eff_2, modes.modal_mass_2.real),
        ),
        steady,
    )


@equation
def linearise_row(c: Columns, i: int) -> CaseLinearisation:
    """:func:`linearise_case` of case ``i`` of a batch's columns."""
    return linearise_case(
        c[columns.WHEEL_MASS, i],
        c[columns.WHEEL_DAMPING, i],
        c[columns.WHEEL_STIFFNESS, i],
        c[columns.SLIDING_DIRECTION, i],
        c[columns.MODE_ANGLE, i],
        c[columns.RAIL_VERTICAL_MASS, i],
        c[columns.RAIL_VERTICAL_DAMPING, i],
        c[columns.RAIL_VERTICAL_STIFFNESS, i],
        c[columns.RAIL_LATERAL_MASS, i],
        c[columns.RAIL_LATERAL_DAMPING, i],
        c[columns.RAIL_LATERAL_STIFFNESS, i],
        c[columns.CONTACT_STIFFNESS, i],
        c[columns.NORMAL_LOAD, i],
        c[columns.CONTACT_ANGLE, i],
        c[columns.STATIC_FRICTION, i],
        c[columns.CRITICAL_CREEP, i],
        c[columns.CONTACT_PARAMETER, i],
        c[columns.SLIP_SLOPE, i],
        c[columns.SLIDING_SLOPE, i],
        c[columns.ANGLE_OF_ATTACK, i],
        c[columns.ROLLING_SPEED, i],
    )


@equation
def closed_form_exponents(
    wheel_mass: float,
    wheel_damping: float,
    lin: CaseLinearisation,
    mode_angle: float,
    sliding_direction: float,
    contact_stiffness: float,
    wheel_stiffness: float,
    rolling_speed: float,
) -> Exponents:
    """The exact exponents of the closed form's own linearisation, the cross-check of (19):
    M, K of (14) with μ(ξ_o), C_lin = diag(c_w + k_z k_z3a / V_0, c_r).

    The paper: "the exponent in (19) is equivalent to the real part of the roots in a complex
    eigenvalue analysis". Solved as the operating point's (:func:`quartic_exponents`).
    """
    k11, k12, k21, k22 = coupling.stiffness_matrix(
        wheel_stiffness,
        lin.rail_stiffness,
        contact_stiffness,
        mode_angle,
        lin.friction,
        sliding_direction,
    )
    c11 = coupling.effective_damping(
        wheel_damping, 1.0, lin.creep_slope, lin.contact_parameter, rolling_speed
    )
    return exponents_of_modes(
        wheel_mass,
        c11,
        k11,
        lin.rail_mass,
        lin.rail_damping,
        k22,
        k12 * k21,
        lin.modes,
        c11 - wheel_damping,
    )


class _Real(IntEnum):
    """Rows of the linearisation's real outputs."""

    NOMINAL_CREEPAGE = 0
    FRICTION = 1
    SLIP_SLOPE = 2
    SLIDING_SLOPE = 3
    CREEP_SLOPE = 4
    CONTACT_PARAMETER = 5
    RAIL_MASS = 6
    RAIL_DAMPING = 7
    RAIL_STIFFNESS = 8
    S = 9
    COUPLING_FACTOR = 10
    WHEEL_FREQUENCY_SQUARED = 11
    RAIL_FREQUENCY_SQUARED = 12
    DISCRIMINANT = 13
    REGIME = 14
    DIVERGENT = 15
    PAIR_1_MINUS = 16
    PAIR_1_PLUS = 17
    PAIR_2_MINUS = 18
    PAIR_2_PLUS = 19
    EFFECTIVE_DAMPING_1 = 20
    EFFECTIVE_DAMPING_2 = 21
    GROWTH_1 = 22
    GROWTH_2 = 23
    GROWTH_1_PLUS = 24
    GROWTH_2_PLUS = 25
    OP_FRICTION = 26
    OP_CREEP_SLOPE = 27
    OP_WHEEL_DISPLACEMENT = 28
    OP_RAIL_DISPLACEMENT = 29
    OP_NORMAL_FORCE = 30
    OP_WHEEL_DAMPING = 31
    OP_K11 = 32
    OP_K12 = 33
    OP_K21 = 34
    OP_K22 = 35
    OP_NON_OSCILLATORY = 36
    K11 = 37
    K12 = 38
    K21 = 39
    K22 = 40
    LINEAR_WHEEL_DAMPING = 41


class _Complex(IntEnum):
    """Rows of the linearisation's complex outputs."""

    EIGENVALUE_1 = 0
    EIGENVALUE_2 = 1
    P1 = 2
    P2 = 3
    PL1 = 4
    PL2 = 5
    MODAL_MASS_1 = 6
    MODAL_MASS_2 = 7
    MODAL_DAMPING_1 = 8
    MODAL_DAMPING_2 = 9
    FORCING_FACTOR_2 = 10
    OP_EXPONENT_1 = 11
    OP_EXPONENT_2 = 12
    EXACT_1 = 13
    EXACT_2 = 14


@kernel
def _linearise_rows(c: Columns, out: NDArray[np.float64], z: NDArray[np.complex128]) -> None:
    R, Z = _Real, _Complex
    for i in range(out.shape[1]):
        lin = linearise_row(c, i)
        m, op = lin.modes, lin.steady
        kz, kz3a, V0 = lin.creep_slope, lin.contact_parameter, c[columns.ROLLING_SPEED, i]
        out[R.NOMINAL_CREEPAGE, i] = lin.nominal_creepage
        out[R.FRICTION, i] = lin.friction
        out[R.SLIP_SLOPE, i] = lin.slip_slope
        out[R.SLIDING_SLOPE, i] = lin.sliding_slope
        out[R.CREEP_SLOPE, i] = kz
        out[R.CONTACT_PARAMETER, i] = kz3a
        out[R.RAIL_MASS, i] = lin.rail_mass
        out[R.RAIL_DAMPING, i] = lin.rail_damping
        out[R.RAIL_STIFFNESS, i] = lin.rail_stiffness
        out[R.S, i] = m.s
        out[R.COUPLING_FACTOR, i] = m.coupling_factor
        out[R.WHEEL_FREQUENCY_SQUARED, i] = m.wheel_frequency_squared
        out[R.RAIL_FREQUENCY_SQUARED, i] = m.rail_frequency_squared
        out[R.DISCRIMINANT, i] = m.discriminant
        out[R.REGIME, i] = m.regime
        out[R.DIVERGENT, i] = m.statically_divergent
        out[R.PAIR_1_MINUS, i], out[R.PAIR_1_PLUS, i] = m.system_modal_damping_1
        out[R.PAIR_2_MINUS, i], out[R.PAIR_2_PLUS, i] = m.system_modal_damping_2
        out[R.EFFECTIVE_DAMPING_1, i], out[R.EFFECTIVE_DAMPING_2, i] = lin.effective_damping
        out[R.GROWTH_1, i], out[R.GROWTH_2, i] = lin.growth_rates
        # σ_i with c_si+ of (21)'s pair (σ_i itself is c_si−'s): the decaying coupled root.
        for row, c_s, k_F, mass in (
            (R.GROWTH_1_PLUS, m.system_modal_damping_1[1], 1.0, m.modal_mass_1.real),
            (R.GROWTH_2_PLUS, m.system_modal_damping_2[1], m.forcing_factor_2.real,
             m.modal_mass_2.real),
        ):  # fmt: skip
            out[row, i] = coupling.growth_rate(
                coupling.effective_damping(c_s, k_F, kz, kz3a, V0), mass
            )
        out[R.OP_FRICTION, i] = op.friction
        out[R.OP_CREEP_SLOPE, i] = op.creep_slope
        out[R.OP_WHEEL_DISPLACEMENT, i] = op.wheel_displacement
        out[R.OP_RAIL_DISPLACEMENT, i] = op.rail_displacement
        out[R.OP_NORMAL_FORCE, i] = op.static_normal_force
        out[R.OP_WHEEL_DAMPING, i] = op.wheel_damping
        out[R.OP_K11, i], out[R.OP_K12, i], out[R.OP_K21, i], out[R.OP_K22, i] = op.stiffness
        out[R.OP_NON_OSCILLATORY, i] = op.exponents.non_oscillatory
        q, dw = c[columns.MODE_ANGLE, i], c[columns.SLIDING_DIRECTION, i]
        kH, kw = c[columns.CONTACT_STIFFNESS, i], c[columns.WHEEL_STIFFNESS, i]
        mw, cw = c[columns.WHEEL_MASS, i], c[columns.WHEEL_DAMPING, i]
        k = coupling.stiffness_matrix(kw, lin.rail_stiffness, kH, q, lin.friction, dw)
        out[R.K11, i], out[R.K12, i], out[R.K21, i], out[R.K22, i] = k
        out[R.LINEAR_WHEEL_DAMPING, i] = coupling.effective_damping(cw, 1.0, kz, kz3a, V0)
        z[Z.EIGENVALUE_1, i], z[Z.EIGENVALUE_2, i] = m.eigenvalue_1, m.eigenvalue_2
        z[Z.P1, i], z[Z.P2, i] = m.eigenvector_1, m.eigenvector_2
        z[Z.PL1, i], z[Z.PL2, i] = m.left_eigenvector_1, m.left_eigenvector_2
        z[Z.MODAL_MASS_1, i], z[Z.MODAL_MASS_2, i] = m.modal_mass_1, m.modal_mass_2
        z[Z.MODAL_DAMPING_1, i], z[Z.MODAL_DAMPING_2, i] = m.modal_damping_1, m.modal_damping_2
        z[Z.FORCING_FACTOR_2, i] = m.forcing_factor_2
        z[Z.OP_EXPONENT_1, i], z[Z.OP_EXPONENT_2, i] = op.exponents.mode_1, op.exponents.mode_2
        exact = closed_form_exponents(mw, cw, lin, q, dw, kH, kw, V0)
        z[Z.EXACT_1, i], z[Z.EXACT_2, i] = exact.mode_1, exact.mode_2


@dataclass(frozen=True)
class ExactModes:
    """Complex eigenvalues of the closed form's linearisation, the exact cross-check of (19).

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


@dataclass(frozen=True)
class Linearisation:
    """The linearised squeal system of a batch: creep slopes, closed-form modes, the exact
    exponents of the closed form's linearisation and the operating point."""

    case: CaseBatch
    nominal_creepage: Array
    friction: Array
    slip_slope: Array
    sliding_slope: Array
    creep_slope: Array
    analytical_contact_parameter: Array
    rail_mass: Array
    rail_damping: Array
    rail_stiffness: Array
    modes: ModalCoupling
    effective_damping: Array  # (..., 2) [N·s/m], with c_si (c_si− under stiffness coupling)
    growth_rates: Array  # (..., 2) [1/s], σ_i of (19) with c_si
    pair_growth_rates: Array  # (..., 2, 2) [1/s], σ_i with (c_si−, c_si+) of (21): under
    # stiffness coupling the growing and the decaying member of the coupled pair
    stiffness_entries: Array  # (..., 4) [N/m], K of (14) with μ(ξ_o)
    linear_wheel_damping: Array  # [N·s/m], c_w + k_z k_z3a / V_0
    exact_modes: ExactModes  # the exact exponents of this linearisation, the check of (19)
    operating_point: OperatingPoint  # the exact linearisation at the steady state (§4a)

    def matrices(self) -> tuple[Array, Array, Array]:
        """M, C_lin, K of the closed form's linearisation, C_lin with the creep slope on the
        wheel."""
        from domain.operating_point import diagonal

        c = self.case
        k = self.stiffness_entries
        return (
            diagonal(c.wheel_mass, self.rail_mass),
            diagonal(self.linear_wheel_damping, self.rail_damping),
            k.reshape(*k.shape[:-1], 2, 2),
        )


def linearise(case: CaseBatch) -> Linearisation:
    """The linearised squeal system of every case (:func:`linearise_case`).

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> lin = linearise(CaseBatch.from_case(MEEHAN2020))
    >>> print(f"{lin.slip_slope[0]:.4f} {lin.sliding_slope[0]:.4f} {lin.friction[0]:.4f}")
    0.3801 -0.0301 0.3308
    """
    shape = case.shape
    n = int(np.prod(shape))
    out = np.empty((len(_Real), n))
    z = np.empty((len(_Complex), n), dtype=np.complex128)
    _linearise_rows(case.columns(), out, z)
    R, Z = _Real, _Complex

    def real(row: int) -> Array:
        result: Array = out[row].reshape(shape)
        return result

    def pair(*rows: int) -> Array:
        result: Array = np.stack([out[r].reshape(shape) for r in rows], axis=-1)
        return result

    def cpair(a: int, b: int) -> ComplexArray:
        result: ComplexArray = np.stack([z[a].reshape(shape), z[b].reshape(shape)], axis=-1)
        return result

    forcing = np.stack([np.ones(shape, complex), z[Z.FORCING_FACTOR_2].reshape(shape)], -1)
    modes = ModalCoupling(
        s=real(R.S),
        coupling_factor=real(R.COUPLING_FACTOR),
        wheel_frequency_squared=real(R.WHEEL_FREQUENCY_SQUARED),
        rail_frequency_squared=real(R.RAIL_FREQUENCY_SQUARED),
        discriminant=real(R.DISCRIMINANT),
        regime=real(R.REGIME).astype(np.int8),
        eigenvalues=cpair(Z.EIGENVALUE_1, Z.EIGENVALUE_2),
        eigenvector_components=cpair(Z.P1, Z.P2),
        left_eigenvector_components=cpair(Z.PL1, Z.PL2),
        modal_mass=cpair(Z.MODAL_MASS_1, Z.MODAL_MASS_2),
        modal_damping=cpair(Z.MODAL_DAMPING_1, Z.MODAL_DAMPING_2),
        forcing_factor=forcing,
        system_modal_damping_pair=np.stack(
            [
                pair(R.PAIR_1_MINUS, R.PAIR_1_PLUS),
                pair(R.PAIR_2_MINUS, R.PAIR_2_PLUS),
            ],
            axis=-2,
        ),
        divergent=real(R.DIVERGENT) != 0,
    )
    exact = cpair(Z.EXACT_1, Z.EXACT_2)
    order = np.argsort(np.abs(exact.imag), axis=-1)  # by ascending frequency
    exact = np.take_along_axis(exact, order, axis=-1)
    operating = OperatingPoint(
        friction=real(R.OP_FRICTION),
        creep_slope=real(R.OP_CREEP_SLOPE),
        static_displacement=pair(R.OP_WHEEL_DISPLACEMENT, R.OP_RAIL_DISPLACEMENT),
        static_normal_force=real(R.OP_NORMAL_FORCE),
        wheel_mass=case.wheel_mass,
        rail_mass=real(R.RAIL_MASS),
        wheel_damping=real(R.OP_WHEEL_DAMPING),
        rail_damping=real(R.RAIL_DAMPING),
        stiffness_entries=pair(R.OP_K11, R.OP_K12, R.OP_K21, R.OP_K22),
        exponents=cpair(Z.OP_EXPONENT_1, Z.OP_EXPONENT_2),
        non_oscillatory=real(R.OP_NON_OSCILLATORY) != 0,
    )
    return Linearisation(
        case=case,
        nominal_creepage=real(R.NOMINAL_CREEPAGE),
        friction=real(R.FRICTION),
        slip_slope=real(R.SLIP_SLOPE),
        sliding_slope=real(R.SLIDING_SLOPE),
        creep_slope=real(R.CREEP_SLOPE),
        analytical_contact_parameter=real(R.CONTACT_PARAMETER),
        rail_mass=real(R.RAIL_MASS),
        rail_damping=real(R.RAIL_DAMPING),
        rail_stiffness=real(R.RAIL_STIFFNESS),
        modes=modes,
        effective_damping=pair(R.EFFECTIVE_DAMPING_1, R.EFFECTIVE_DAMPING_2),
        growth_rates=pair(R.GROWTH_1, R.GROWTH_2),
        pair_growth_rates=np.stack(
            [pair(R.GROWTH_1, R.GROWTH_1_PLUS), pair(R.GROWTH_2, R.GROWTH_2_PLUS)],
            axis=-2,
        ),
        stiffness_entries=pair(R.K11, R.K12, R.K21, R.K22),
        linear_wheel_damping=real(R.LINEAR_WHEEL_DAMPING),
        exact_modes=ExactModes(
            growth_rates=exact.real,
            frequencies=np.abs(exact.imag) / (2 * np.pi),
            eigenvalues=exact,
        ),
        operating_point=operating,
    )
