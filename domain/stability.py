"""The stability analysis of a batch: regime, both coupled modes, the exact eigenvalues, f_np
and the optimum mode angles and extreme modal damping of the closed form.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, eqs. (17)–(21), (25)–(30), (36).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from domain import coupling
from domain.arrays import Array
from domain.batch import CaseBatch
from domain.prediction import Linearisation, Unpredictable, linearise, unpredictable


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
    exact : domain.coupling.ExactModes
        The complex eigenvalues of the linearised system.
    non_proportionality : numpy.ndarray
        f_np (36) [-]; ±inf for one-way coupling.
    optimum : domain.coupling.OptimumAngles
        Mode angles of maximum viscous amplification and decay (27).
    max_stiffness_coupling_damping : numpy.ndarray
        |c_s|max of stiffness coupling at matched modes (30) [N·s/m].
    """

    linearisation: Linearisation
    coupling_effect: NDArray[np.int8]
    wheel_frequency: Array
    rail_frequency: Array
    growth_rate_pairs: Array
    exact: coupling.ExactModes
    non_proportionality: Array
    optimum: coupling.OptimumAngles
    max_stiffness_coupling_damping: Array

    def unpredictable(self) -> NDArray[np.int8]:
        """:class:`domain.prediction.Unpredictable` codes; f_np, the amplification optimum,
        and the uncoupled wheel frequency and (30), which have no value where ω_w² ≤ 0, may
        be undefined."""
        lin, m = self.linearisation, self.linearisation.modes
        required = (
            lin.friction,
            m.discriminant,
            m.coupling_factor,
            self.rail_frequency,
            self.optimum.decay_angle,
            self.optimum.decay_factor,
            m.frequency,
            m.modal_mass.real,
            m.system_modal_damping,
            m.forcing_factor.real,
            lin.effective_damping,
            lin.growth_rates,
            self.exact.growth_rates,
            self.exact.frequencies,
            lin.operating_point.exponents.real,
            lin.operating_point.exponents.imag,
        )
        return unpredictable(lin, required)

    def computed(self) -> NDArray[np.bool_]:
        """Cases with an analysis (:meth:`unpredictable` is NONE)."""
        result: NDArray[np.bool_] = self.unpredictable() == Unpredictable.NONE
        return result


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
    m = lin.modes
    with np.errstate(invalid="ignore"):  # ω_w² ≤ 0: no uncoupled wheel frequency (NaN)
        ww, wr = np.sqrt(m.wheel_frequency_squared), np.sqrt(m.rail_frequency_squared)
    return StabilityAnalysis(
        linearisation=lin,
        coupling_effect=coupling.coupling_effect(m.coupling_factor),
        wheel_frequency=ww / (2 * np.pi),
        rail_frequency=wr / (2 * np.pi),
        growth_rate_pairs=lin.growth_rate_pairs(),
        exact=lin.exact(),
        non_proportionality=coupling.non_proportionality(
            batch.wheel_mass,
            batch.wheel_damping,
            lin.structure.rail_mass,
            lin.structure.rail_damping,
            batch.mode_angle,
            m.s,
        ),
        optimum=coupling.optimum_mode_angles(lin.friction, batch.sliding_direction),
        max_stiffness_coupling_damping=coupling.max_stiffness_coupling_damping(
            batch.wheel_mass, lin.structure.rail_mass, batch.contact_stiffness, lin.friction, ww, wr
        ),
    )
