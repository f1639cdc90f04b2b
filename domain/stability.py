"""The stability analysis of a batch: regime, both coupled modes, the exact eigenvalues, f_np
and the optimum mode angles and extreme modal damping of the closed form.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (17)–(21), (25)–(30), (36).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from domain import coupling
from domain.arrays import Array
from domain.batch import CaseBatch
from domain.compiled import kernel
from domain.linearisation import ExactModes, Linearisation, linearise
from domain.prediction import Unpredictable, unpredictable_reason


@dataclass(frozen=True)
class OptimumAngleArrays:
    """:class:`domain.coupling.OptimumAngles` of every case, arrays of the batch shape."""

    amplification_angle: Array  #: [rad]; NaN for d_w = +1
    amplification_factor: Array  #: [-]; NaN for d_w = +1
    decay_angle: Array  #: [rad]
    decay_factor: Array  #: [-]


@dataclass(frozen=True)
class StabilityAnalysis:
    """Everything /stability reports, as arrays of the batch shape.

    Attributes
    ----------
    linearisation : Linearisation
        Creep slopes, μ(ξ_o) and the closed-form modal solution (modes on the last axis).
    coupling_effect : numpy.ndarray of int8
        :class:`domain.coupling.CouplingEffect` codes, (26)/(28).
    wheel_frequency, rail_frequency : numpy.ndarray
        Uncoupled ω_w/2π and ω_r/2π including the contact stiffness [Hz]; ω_w is NaN where
        ω_w² ≤ 0 (the contact's friction stiffness outweighs the wheel's own).
    growth_rate_pairs : numpy.ndarray, (..., 2, 2)
        σ_i with (c_si−, c_si+) of (21) [1/s]; both equal σ_i under viscous coupling.
    exact : domain.linearisation.ExactModes
        The complex eigenvalues of the closed form's linearisation.
    non_proportionality : numpy.ndarray
        f_np (36) [-]; +inf for one-way coupling.
    optimum : OptimumAngleArrays
        Mode angles of maximum viscous amplification and decay (27).
    max_stiffness_coupling_damping : numpy.ndarray
        |c_s|max of stiffness coupling at matched modes (30) [N·s/m].
    unpredictable_code : numpy.ndarray of int8
        :class:`domain.prediction.Unpredictable` codes; see :meth:`unpredictable`.
    """

    linearisation: Linearisation
    coupling_effect: NDArray[np.int8]
    wheel_frequency: Array
    rail_frequency: Array
    growth_rate_pairs: Array
    exact: ExactModes
    non_proportionality: Array
    optimum: OptimumAngleArrays
    max_stiffness_coupling_damping: Array
    unpredictable_code: NDArray[np.int8]

    def unpredictable(self) -> NDArray[np.int8]:
        """:class:`domain.prediction.Unpredictable` codes; f_np, the amplification optimum,
        and the uncoupled wheel frequency and (30), which have no value where ω_w² ≤ 0, may
        be undefined."""
        return self.unpredictable_code

    def computed(self) -> NDArray[np.bool_]:
        """Cases with an analysis (:meth:`unpredictable` is NONE)."""
        result: NDArray[np.bool_] = self.unpredictable_code == Unpredictable.NONE
        return result


@kernel
def _analyse_rows(
    wheel_mass: Array,
    wheel_damping: Array,
    rail_mass: Array,
    rail_damping: Array,
    contact_stiffness: Array,
    mode_angle: Array,
    sliding_direction: Array,
    friction: Array,
    s: Array,
    coupling_factor: Array,
    wheel_frequency_squared: Array,
    rail_frequency_squared: Array,
    divergent: NDArray[np.bool_],
    non_oscillatory: NDArray[np.bool_],
    op_friction: Array,
    finite: NDArray[np.bool_],
    out: Array,
    codes: NDArray[np.int8],
) -> None:
    for i in range(out.shape[1]):
        ww2, wr2 = wheel_frequency_squared[i], rail_frequency_squared[i]
        ww = math.sqrt(ww2) if ww2 >= 0 else math.nan  # ω_w² ≤ 0: no uncoupled frequency
        wr = math.sqrt(wr2) if wr2 >= 0 else math.nan
        opt = coupling.optimum_mode_angles(friction[i], sliding_direction[i])
        out[0, i], out[1, i] = ww / (2 * math.pi), wr / (2 * math.pi)
        out[2, i] = coupling.non_proportionality(
            wheel_mass[i], wheel_damping[i], rail_mass[i], rail_damping[i], mode_angle[i], s[i]
        )
        out[3, i], out[4, i], out[5, i], out[6, i] = opt
        out[7, i] = coupling.max_stiffness_coupling_damping(
            wheel_mass[i], rail_mass[i], contact_stiffness[i], friction[i], ww, wr
        )
        codes[0, i] = coupling.coupling_effect(coupling_factor[i])
        finite_here = (
            finite[i]
            and math.isfinite(out[1, i])
            and math.isfinite(opt.decay_angle)
            and math.isfinite(opt.decay_factor)
        )
        codes[1, i] = unpredictable_reason(
            divergent[i], non_oscillatory[i], op_friction[i], finite_here
        )


def stability_analysis(batch: CaseBatch) -> StabilityAnalysis:
    """Closed-form and exact stability of every case of a batch.

    Parameters
    ----------
    batch : CaseBatch

    Returns
    -------
    StabilityAnalysis

    Examples
    --------
    Table 1 at 0.16 rad, the paper's case of maximum viscous coupling (§3.1):

    >>> from domain.parameters import MEEHAN2020_VISCOUS
    >>> a = stability_analysis(CaseBatch.from_case(MEEHAN2020_VISCOUS))
    >>> coupling.Regime(a.linearisation.modes.regime[0]).name
    'VISCOUS_COUPLING'
    >>> print(f"{a.wheel_frequency[0]:.1f} {a.rail_frequency[0]:.1f}")  # paper: 1097, 1309 Hz
    1097.1 1308.9
    >>> print(f"{a.linearisation.modes.system_modal_damping[0, 0]:.1f}")  # paper: -490.3
    -484.7

    References
    ----------
    .. [1] Meehan (2020), eqs. (20), (21), (25)–(27), (30), (36).
    """
    lin = linearise(batch)
    m, op = lin.modes, lin.operating_point
    # Every output that must have a value (the uncoupled wheel frequency, f_np, the
    # amplification optimum and (30) may have none).
    required = (
        lin.friction,
        m.discriminant,
        m.coupling_factor,
        m.frequency,
        m.modal_mass.real,
        m.system_modal_damping,
        m.forcing_factor.real,
        lin.effective_damping,
        lin.growth_rates,
        lin.exact_modes.growth_rates,
        lin.exact_modes.frequencies,
        op.exponents.real,
        op.exponents.imag,
    )
    finite = np.ones(batch.shape, dtype=bool)
    for a in required:
        finite &= np.isfinite(a) if a.ndim == finite.ndim else np.isfinite(a).all(axis=-1)
    n = finite.size
    out = np.empty((8, n))
    codes = np.empty((2, n), dtype=np.int8)

    def f(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.ascontiguousarray(a, dtype=float).ravel()

    def b(a: NDArray[np.bool_]) -> NDArray[np.bool_]:
        return np.ascontiguousarray(a).ravel()

    c = batch
    _analyse_rows(
        f(c.wheel_mass),
        f(c.wheel_damping),
        f(lin.rail_mass),
        f(lin.rail_damping),
        f(c.contact_stiffness),
        f(c.mode_angle),
        f(c.sliding_direction),
        f(lin.friction),
        f(m.s),
        f(m.coupling_factor),
        f(m.wheel_frequency_squared),
        f(m.rail_frequency_squared),
        b(m.divergent),
        b(op.non_oscillatory),
        f(op.friction),
        b(finite),
        out,
        codes,
    )
    shape = batch.shape
    rows = [out[k].reshape(shape) for k in range(8)]
    return StabilityAnalysis(
        linearisation=lin,
        coupling_effect=codes[0].reshape(shape),
        wheel_frequency=rows[0],
        rail_frequency=rows[1],
        growth_rate_pairs=lin.pair_growth_rates,
        exact=lin.exact_modes,
        non_proportionality=rows[2],
        optimum=OptimumAngleArrays(rows[3], rows[4], rows[5], rows[6]),
        max_stiffness_coupling_damping=rows[7],
        unpredictable_code=codes[1].reshape(shape),
    )
