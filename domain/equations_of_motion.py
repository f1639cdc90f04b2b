"""The squeal equations of motion (1)–(6) as compiled scalar functions for the integrator.

Written once, here: the integrator's right-hand side, the recorded forces of a history and
the tests' and benchmark's SciPy references all call :func:`contact_forces` and :func:`rhs`.
The kernels allow fused multiply-adds (``fastmath={"contract"}``) and nothing else of
fast-math: IEEE semantics otherwise, results bit-for-bit repeatable on one machine.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (1)–(6); docs/MODEL.md §2.
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np
from numpy.typing import NDArray

from domain.creep import de_beer_adhesion


class Param(IntEnum):
    """Slots of a case's parameter row ``p`` (:func:`domain.simulation.kernel_parameters`).

    The last four are derived once per run so that the right-hand side needs no division.
    """

    WHEEL_MASS = 0  #: m_w [kg]
    WHEEL_DAMPING = 1  #: c_w [N·s/m]
    WHEEL_STIFFNESS = 2  #: k_w [N/m]
    RAIL_MASS = 3  #: m_r at the contact angle [kg]
    RAIL_DAMPING = 4  #: c_r [N·s/m]
    RAIL_STIFFNESS = 5  #: k_r [N/m]
    CONTACT_STIFFNESS = 6  #: k_H [N/m]
    SIN_MODE_ANGLE = 7  #: sin q [-]
    COS_MODE_ANGLE = 8  #: cos q [-]
    SLIDING_DIRECTION = 9  #: d_w [-]
    NORMAL_LOAD = 10  #: N [N]
    STATIC_FRICTION = 11  #: μ_s [-]
    CONTACT_PARAMETER = 12  #: k_z3 [N]
    ROLLING_SPEED = 13  #: V_0 [m/s]
    NOMINAL_CREEPAGE = 14  #: ξ_o = θ_A / cos θ_c [-]
    INVERSE_WHEEL_MASS = 15  #: 1/m_w [1/kg]
    INVERSE_RAIL_MASS = 16  #: 1/m_r [1/kg]
    CREEPAGE_PER_VELOCITY = 17  #: d_w / (cos q · V_0) of (6) [s/m]
    NORMALISED_PER_CREEPAGE = 18  #: k_z3 / N of (8) [-]


N_PARAMS = len(Param)


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def friction(xi: float, p: NDArray[np.float64]) -> float:
    """de Beer μ(ξ) (5) of the case's parameter row: :func:`domain.creep.de_beer_adhesion`
    with ξ′ and v of the creepage, odd in ξ.

    Examples
    --------
    >>> from domain.batch import CaseBatch
    >>> from domain.parameters import MEEHAN2020
    >>> from domain.simulation import kernel_parameters
    >>> p = kernel_parameters(CaseBatch.from_case(MEEHAN2020))[0]
    >>> print(f"{friction(0.016, p):.4f} {friction(-0.016, p):.4f}")  # Table 1, odd in ξ
    0.3308 -0.3308
    """
    a = abs(xi)
    mu: float = de_beer_adhesion(
        a * p[Param.NORMALISED_PER_CREEPAGE], a * p[Param.ROLLING_SPEED], p[Param.STATIC_FRICTION]
    )
    return mu if xi >= 0.0 else -mu


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def contact_forces(
    wheel_displacement: float,
    wheel_velocity: float,
    rail_displacement: float,
    p: NDArray[np.float64],
) -> tuple[float, float, float]:
    """Dynamic normal force F_N (3) [N], creepage ξ (6) [-] and friction force F_f (4) [N].

    Examples
    --------
    At rest the creepage is the nominal one and the friction force is d_w μ(ξ_o) N:

    >>> from domain.batch import CaseBatch
    >>> from domain.parameters import MEEHAN2020
    >>> from domain.simulation import kernel_parameters
    >>> p = kernel_parameters(CaseBatch.from_case(MEEHAN2020))[0]
    >>> f_n, xi, f_f = contact_forces(0.0, 0.0, 0.0, p)
    >>> print(f"{f_n:.1f} N, {xi:.4f}, {f_f:.1f} N")
    0.0 N, 0.0160, -330.8 N
    """
    f_n = p[Param.CONTACT_STIFFNESS] * (
        wheel_displacement * p[Param.SIN_MODE_ANGLE] - rail_displacement
    )
    xi = p[Param.NOMINAL_CREEPAGE] + p[Param.CREEPAGE_PER_VELOCITY] * wheel_velocity
    f_f = p[Param.SLIDING_DIRECTION] * friction(xi, p) * (p[Param.NORMAL_LOAD] + f_n)
    return f_n, xi, f_f


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def rhs(
    y0: float, y1: float, y2: float, y3: float, p: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """Equations (1)–(2) for the state (y_w, ẏ_w, y_r, ẏ_r): its time derivative.

    Examples
    --------
    At rest with θ_c = q = 0 only the friction force acts on the wheel, −F_f cos q / m_w:

    >>> from domain.batch import CaseBatch
    >>> from domain.parameters import MEEHAN2020
    >>> from domain.simulation import kernel_parameters
    >>> p = kernel_parameters(CaseBatch.from_case(MEEHAN2020))[0]
    >>> print(" ".join(f"{x:.3f}" for x in rhs(0.0, 0.0, 0.0, 0.0, p)))
    0.000 4.440 0.000 0.000
    """
    f_n, _, f_f = contact_forces(y0, y1, y2, p)
    a_w = (
        -p[Param.WHEEL_DAMPING] * y1
        - p[Param.WHEEL_STIFFNESS] * y0
        - f_n * p[Param.SIN_MODE_ANGLE]
        - f_f * p[Param.COS_MODE_ANGLE]
    ) * p[Param.INVERSE_WHEEL_MASS]
    a_r = (-p[Param.RAIL_DAMPING] * y3 - p[Param.RAIL_STIFFNESS] * y2 + f_n) * p[
        Param.INVERSE_RAIL_MASS
    ]
    return y1, a_w, y3, a_r
