"""The analytical squeal prediction of Meehan (2020), a whole batch of cases per call.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, fields, is_dataclass
from enum import IntEnum, IntFlag
from itertools import pairwise
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from domain import amplitude, coupling, creep
from domain.arrays import Array
from domain.batch import CaseBatch
from domain.operating_point import OperatingPoint, operating_point

#: |f_np| above which the paper's analytical errors exceeded 3 dB (36).
NON_PROPORTIONALITY_LIMIT = 500.0
#: SPL above which the analytical model loses accuracy (§3.4) [dB].
HIGH_SPL_LIMIT = 125.0
#: Plausibility: rolling speeds above this are unusual for curves that squeal [m/s].
HIGH_SPEED_LIMIT = 60.0
#: Plausibility: the band of squeal frequencies in which wheel and rail modes usually lie [Hz].
FREQUENCY_BAND = (200.0, 10_000.0)
#: Plausibility: a static friction coefficient above this is unusual for steel on steel [-].
HIGH_FRICTION_LIMIT = 1.0


class AmplitudeStatus(IntEnum):
    """Why the limit-cycle amplitude is (or is not) a number."""

    SOLVED = 0  #: −π < R < 0: solved from (23)
    NO_SQUEAL = 1  #: the steady sliding state is stable: amplitude 0
    SLIP_REGION = 2  #: squeal with ξ_o ≤ ξ_c: (23) does not apply
    UNBOUNDED = 3  #: R ≤ −π: no limit cycle inside the bilinear creep model
    CLOSED_FORM_STABLE = 4  #: squeal at the operating point, but no mode of (19) grows: (23)
    #: has no growing mode to balance


class AmplitudeSource(IntEnum):
    """What gave a case its level (amplitude and SPL)."""

    NONE = 0  #: no level: no squeal (amplitude 0), or none computed
    ENERGY_BALANCE = 1  #: the limit cycle of the energy balance (23)
    SIMULATION = 2  #: the settled limit cycle of the nonlinear simulation


class Unpredictable(IntEnum):
    """Why a case has no prediction; NONE where it has one."""

    NONE = 0
    #: A real eigenvalue λ ≤ 0 of K φ = λ M φ: a mode creeps away statically
    #: (:meth:`domain.coupling.ModalCoupling.statically_divergent`).
    STATIC_DIVERGENCE = 1
    #: The fastest exponent at the operating point is real and growing: the steady state
    #: diverges without oscillating (:attr:`OperatingPoint.non_oscillatory`).
    NON_OSCILLATORY_GROWTH = 2
    #: The case's creep curve gives μ(ξ_o) < 0: (15) extrapolated past zero friction.
    NEGATIVE_FRICTION = 3
    #: An always-defined output is not finite (an overflow or a singular system).
    NOT_FINITE = 4


def unpredictable(lin: Linearisation, required: Sequence[Array]) -> NDArray[np.int8]:
    """:class:`Unpredictable` codes of a linearised batch whose outputs ``required`` must be
    finite; the first reason that applies."""
    finite = np.ones(lin.friction.shape, dtype=bool)
    for a in required:
        finite &= np.isfinite(a) if a.ndim == finite.ndim else np.isfinite(a).all(axis=-1)
    op = lin.operating_point
    result: NDArray[np.int8] = np.select(
        [
            lin.modes.statically_divergent(),
            op.non_oscillatory,
            op.friction < 0,
            ~finite,
        ],
        [
            Unpredictable.STATIC_DIVERGENCE,
            Unpredictable.NON_OSCILLATORY_GROWTH,
            Unpredictable.NEGATIVE_FRICTION,
            Unpredictable.NOT_FINITE,
        ],
        Unpredictable.NONE,
    ).astype(np.int8)
    return result


class ScopeWarning(IntFlag):
    """Scope checks of the analytical model, docs/MODEL.md §5."""

    NONE = 0
    REVERSE_SLIDING = 1  #: A_ω exceeds (V_c/cos θ_c + ξ_c V_0) cos q
    HIGH_SPL = 2  #: SPL above 125 dB
    NON_PROPORTIONAL_DAMPING = 4  #: |f_np| > 500
    SLIP_REGION = 8  #: ξ_o ≤ ξ_c and the mode still grows
    UNBOUNDED = 16  #: R ≤ −π
    STIFFNESS_COUPLING = 32  #: D < 0: the paper's amplitudes go beyond the creep model here
    HIGH_SPEED = 64  #: plausibility: V_0 above HIGH_SPEED_LIMIT
    WHEEL_FREQUENCY = 128  #: plausibility: ω_w/2π outside FREQUENCY_BAND
    RAIL_FREQUENCY = 256  #: plausibility: ω_r/2π outside FREQUENCY_BAND
    HIGH_FRICTION = 512  #: plausibility: μ_s above HIGH_FRICTION_LIMIT
    CLOSED_FORM_DISAGREES = 1024  #: the closed form (19) and the operating point disagree
    LEVEL_NOT_SIMULATED = 2048  #: a level was asked of the simulation, over its case limit
    SIMULATION_UNSETTLED = 4096  #: the simulated run did not (or could not) settle
    SIMULATION_REFUSED = 8192  #: the engine cannot run this case


SCOPE_WARNING_TEXT: dict[ScopeWarning, str] = {
    ScopeWarning.REVERSE_SLIDING: "the creep oscillation reaches reverse full sliding: the "
    "amplitude exceeds the bilinear creep model's range (Meehan 2020, §3.2)",
    ScopeWarning.HIGH_SPL: "SPL above 125 dB: the analytical model loses accuracy (§3.4)",
    ScopeWarning.NON_PROPORTIONAL_DAMPING: "|f_np| > 500: strongly non-proportional damping, "
    "analytical errors may exceed 3 dB (36)",
    ScopeWarning.SLIP_REGION: "nominal creepage at or below the critical creep with a growing "
    "mode: the energy balance (23) does not apply",
    ScopeWarning.UNBOUNDED: "R <= -pi: no limit cycle inside the bilinear creep model; the "
    "amplitude is bounded only by creep nonlinearity beyond it",
    ScopeWarning.STIFFNESS_COUPLING: "stiffness mode coupling (D < 0): check the amplitude with "
    "the time-domain simulation",
    ScopeWarning.HIGH_SPEED: f"rolling speed above {HIGH_SPEED_LIMIT:g} m/s: legal but unusual "
    "for a squealing curve; check the unit (m/s, not km/h)",
    ScopeWarning.WHEEL_FREQUENCY: "the wheel mode (with the contact stiffness) lies outside "
    f"{FREQUENCY_BAND[0]:g} Hz to {FREQUENCY_BAND[1]:g} Hz, where squealing wheel modes lie: "
    "check its mass and stiffness",
    ScopeWarning.RAIL_FREQUENCY: "the rail mode (with the contact stiffness) lies outside "
    f"{FREQUENCY_BAND[0]:g} Hz to {FREQUENCY_BAND[1]:g} Hz: check its mass and stiffness",
    ScopeWarning.HIGH_FRICTION: f"static friction above {HIGH_FRICTION_LIMIT:g}: legal but "
    "unusual for wheel on rail",
    ScopeWarning.CLOSED_FORM_DISAGREES: "the paper's closed form (19) gives the other verdict "
    "than the exact linearisation at the operating point, which decides (docs/MODEL.md §4a)",
    ScopeWarning.LEVEL_NOT_SIMULATED: "no level: the request's cases to simulate exceeded the "
    "service's limit (SQUEAL_MAX_SIMULATED_CASES); send them in smaller requests",
    ScopeWarning.SIMULATION_UNSETTLED: "no simulated level: the run did not settle on a limit "
    "cycle within its duration, or its growth is too slow to settle within "
    "SQUEAL_MAX_SIMULATED_DURATION, or the request's wall-clock budget ran out; the level is "
    "(23)'s where it has one",
    ScopeWarning.SIMULATION_REFUSED: "no simulated level: the engine cannot run this case (a "
    "contact or mode angle of pi/2, more samples than a run holds, or bilinear creep slopes, "
    "which it does not integrate: it integrates the de Beer curve); the level is (23)'s where "
    "it has one",
}


@dataclass(frozen=True)
class Linearisation:
    """The linearised squeal system of a batch: creep slopes and closed-form modes."""

    case: CaseBatch
    nominal_creepage: Array
    friction: Array
    slip_slope: Array
    sliding_slope: Array
    creep_slope: Array
    analytical_contact_parameter: Array
    structure: coupling.LinearStructure
    modes: coupling.ModalCoupling
    effective_damping: Array  # (..., 2) [N·s/m], with c_si (c_si− under stiffness coupling)
    growth_rates: Array  # (..., 2) [1/s], σ_i of (19) with c_si
    operating_point: OperatingPoint  # the exact linearisation at the steady state (§4a)

    def growth_rate_pairs(self) -> Array:
        """σ_i with (c_si−, c_si+) of (21), shape (..., 2, 2) [1/s]: under stiffness coupling
        the growing and the decaying member of the coupled pair."""
        m, c = self.modes, self.case
        c_eff = coupling.effective_damping(
            m.system_modal_damping_pair,
            m.forcing_factor.real[..., None],
            self.creep_slope[..., None, None],
            self.analytical_contact_parameter[..., None, None],
            c.rolling_speed[..., None, None],
        )
        return coupling.growth_rate(c_eff, m.modal_mass[..., None])

    def matrices(self) -> tuple[Array, Array, Array]:
        """M, C_lin, K of the linearised system, C_lin with the creep slope on the wheel."""
        c = self.case
        M, C, K = coupling.structural_matrices(self.structure)
        C = C.copy()
        C[..., 0, 0] += self.creep_slope * self.analytical_contact_parameter / c.rolling_speed
        return M, C, K

    def exact(self) -> coupling.ExactModes:
        """Exact complex eigenvalues of the linearised system (the cross-check of (19))."""
        return coupling.exact_modes(*self.matrices())


#: The fields of the linearised structure that the batch holds as they are (all but μ).
_STRUCTURE_FROM_BATCH = tuple(
    f.name for f in fields(coupling.LinearStructure) if f.name != "friction"
)


def linearise(case: CaseBatch) -> Linearisation:
    """Creep slopes, nominal friction and the closed-form modes of every case.

    The friction coefficient in the coupling terms is the de Beer value at the nominal
    creepage, μ(ξ_o) (docs/MODEL.md §3 *Reading*); the growth uses the bilinear slope at ξ_o,
    k_z2 beyond the critical creep and k_z1 below it, with k_z3a = N/ξ_c (§4 *Reading*).

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> lin = linearise(CaseBatch.from_case(MEEHAN2020))
    >>> print(f"{lin.slip_slope[0]:.4f} {lin.sliding_slope[0]:.4f} {lin.friction[0]:.4f}")
    0.3801 -0.0301 0.3308
    """
    c = case
    xi_o = creep.nominal_creepage(c.angle_of_attack, c.contact_angle)
    de_beer = (c.static_friction, c.contact_parameter, c.normal_load, c.rolling_speed)
    mu = creep.de_beer_friction(xi_o, *de_beer)
    tuned = creep.bilinear_slopes(xi_o, c.critical_creep, *de_beer)
    kz1 = np.where(np.isnan(c.slip_slope), tuned.slip_slope, c.slip_slope)
    kz2 = np.where(np.isnan(c.sliding_slope), tuned.sliding_slope, c.sliding_slope)
    kz = np.where(xi_o > c.critical_creep, kz2, kz1)
    kz3a = creep.analytical_contact_parameter(c.normal_load, c.critical_creep)
    # Every parameter of the structure is the batch's (the rail's rotated by (A.1)) but μ.
    structure = coupling.LinearStructure(
        **{name: getattr(c, name) for name in _STRUCTURE_FROM_BATCH},
        friction=mu,
    )
    modes = coupling.modal_coupling(structure)
    c_eff = coupling.effective_damping(
        modes.system_modal_damping,
        modes.forcing_factor.real,
        kz[..., None],
        kz3a[..., None],
        c.rolling_speed[..., None],
    )
    sigma = coupling.growth_rate(c_eff, modes.modal_mass)
    return Linearisation(
        case=c,
        nominal_creepage=xi_o,
        friction=mu,
        slip_slope=kz1,
        sliding_slope=kz2,
        creep_slope=kz,
        analytical_contact_parameter=kz3a,
        structure=structure,
        modes=modes,
        effective_damping=c_eff,
        growth_rates=sigma,
        operating_point=operating_point(c, c.slip_slope, c.sliding_slope, structure, modes),
    )


@dataclass(frozen=True)
class SquealPrediction:
    """Analytical squeal prediction of a batch of cases; arrays of the batch shape.

    Attributes
    ----------
    squeal : numpy.ndarray of bool
        The steady sliding state is unstable: the dominant exponent of the operating point
        grows (docs/MODEL.md §4a).
    velocity_amplitude : numpy.ndarray
        Limit-cycle wheel velocity amplitude from (23) [m/s]; 0 without squeal, NaN where the
        model has no bounded answer (see ``amplitude_status``).
    velocity_amplitude_taylor : numpy.ndarray
        The Taylor form (24) [m/s]; NaN where it has no value.
    spl : numpy.ndarray
        Sound pressure level (9) [dB]; NaN without a finite, non-zero amplitude.
    frequency : numpy.ndarray
        Damped frequency of the dominant exponent at the operating point, Im s/2π [Hz].
    growth_rate : numpy.ndarray
        Re s of the dominant exponent at the operating point [1/s].
    mode : numpy.ndarray of int8
        Dominant mode at the operating point, 1 or 2 (numbered as the closed-form modes).
    closed_form_squeal, closed_form_growth_rate : numpy.ndarray
        The paper's verdict and σ of its dominant mode, (19) with the slopes of (35) [1/s].
    regime, coupling_effect : numpy.ndarray of int8
        :class:`domain.coupling.Regime` and :class:`domain.coupling.CouplingEffect` codes.
    modal_damping : numpy.ndarray
        c_si of the closed form's dominant mode, c_si− under stiffness coupling [N·s/m].
    amplitude_status : numpy.ndarray of int8
        :class:`AmplitudeStatus` codes.
    amplitude_source : numpy.ndarray of int8
        :class:`AmplitudeSource` codes: ENERGY_BALANCE where (23) solved, else NONE
        (:func:`domain.simulated_level.with_simulated_levels` adds SIMULATION).
    warnings : numpy.ndarray of int16
        :class:`ScopeWarning` bit flags.
    within_creep_model : numpy.ndarray of bool
        The amplitude is a number inside the bilinear creep model's range.
    non_proportionality : numpy.ndarray
        f_np (36) [-]; ±inf for one-way coupling.
    reverse_sliding_limit : numpy.ndarray
        Amplitude at which the creep reaches reverse full sliding [m/s].
    linearisation : Linearisation
        The creep slopes, friction and modal solution behind the prediction.
    """

    squeal: NDArray[np.bool_]
    velocity_amplitude: Array
    velocity_amplitude_taylor: Array
    spl: Array
    frequency: Array
    growth_rate: Array
    mode: NDArray[np.int8]
    closed_form_squeal: NDArray[np.bool_]
    closed_form_growth_rate: Array
    regime: NDArray[np.int8]
    coupling_effect: NDArray[np.int8]
    modal_damping: Array
    amplitude_status: NDArray[np.int8]
    amplitude_source: NDArray[np.int8]
    warnings: NDArray[np.int16]
    within_creep_model: NDArray[np.bool_]
    non_proportionality: Array
    reverse_sliding_limit: Array
    linearisation: Linearisation

    def unpredictable(self) -> NDArray[np.int8]:
        """:class:`Unpredictable` codes: why a case has no prediction (NONE where it has).

        Inputs inside physical ranges can still combine to a divergent structure, a steady
        state that diverges without oscillating, a negative friction coefficient, an overflow
        or a singular system; such a case has no prediction, and a caller must not read one.
        """
        lin = self.linearisation
        required = (
            self.frequency,
            self.growth_rate,
            self.closed_form_growth_rate,
            self.modal_damping,
            self.reverse_sliding_limit,
            lin.friction,
            lin.nominal_creepage,
            lin.slip_slope,
            lin.sliding_slope,
        )
        return unpredictable(lin, required)

    def computed(self) -> NDArray[np.bool_]:
        """Cases with a prediction (:meth:`unpredictable` is NONE)."""
        result: NDArray[np.bool_] = self.unpredictable() == Unpredictable.NONE
        return result


def predict(case: CaseBatch, workers: int | None = None) -> SquealPrediction:
    """Predict squeal occurrence, amplitude and SPL for every case of a batch.

    Parameters
    ----------
    case : CaseBatch
        The batch.
    workers : int, optional
        Threads for a large one-dimensional batch (default: the number of cores). numpy
        releases the GIL inside its array loops, so chunks of one batch run in parallel;
        batches under ``2 * PARALLEL_CHUNK`` cases run in the calling thread.

    Returns
    -------
    SquealPrediction

    Notes
    -----
    The verdict, growth rate, frequency and mode are those of the fastest-growing exponent of
    the exact linearisation at the steady sliding state (:mod:`domain.operating_point`). The
    closed form explains them: its dominant mode has the larger σ_i of (19), and where both
    verdicts are squeal its amplitude solves the energy balance (23) with c_si and k_Fi of that
    mode; (24) is given beside it.
    The scope checks of docs/MODEL.md §5 become :class:`ScopeWarning` flags.

    Examples
    --------
    Table 1 without and with viscous coupling (θ_c = 0 and 0.16 rad); the paper: up to about
    5 dB louder, at 1102 Hz:

    >>> from domain.parameters import MEEHAN2020
    >>> p = predict(CaseBatch.from_case(MEEHAN2020, contact_angle=[0.0, 0.16]))
    >>> p.squeal, p.spl.round(1), p.frequency.round(0)
    (array([ True,  True]), array([115.7, 121. ]), array([1102., 1102.]))

    References
    ----------
    .. [1] Meehan (2020), eqs. (9), (17)–(24), (36).
    """
    n = case.wheel_mass.size
    threads = min(workers or os.cpu_count() or 1, n // PARALLEL_CHUNK)
    if case.wheel_mass.ndim != 1 or threads < 2:
        return _predict(case)
    bounds = np.linspace(0, n, threads + 1).astype(int)
    chunks = [_slice(case, slice(a, b)) for a, b in pairwise(bounds.tolist())]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        parts = list(pool.map(_predict, chunks))
    return _concatenate(parts)


#: Smallest chunk worth a thread of its own [cases].
PARALLEL_CHUNK = 20_000

_T = TypeVar("_T")


def _slice(obj: _T, index: slice) -> _T:
    """The same dataclass with every array (and nested dataclass) cut to ``index``."""
    values = {}
    for f in fields(obj):  # type: ignore[arg-type]
        v = getattr(obj, f.name)
        values[f.name] = _slice(v, index) if is_dataclass(v) else v[index]
    return type(obj)(**values)


def _concatenate(parts: Sequence[_T]) -> _T:
    """Join dataclasses of array chunks along the batch axis."""
    first = parts[0]
    values = {}
    for f in fields(first):  # type: ignore[arg-type]
        items = [getattr(p, f.name) for p in parts]
        values[f.name] = (
            _concatenate(items) if is_dataclass(items[0]) else np.concatenate(items, axis=0)
        )
    return type(first)(**values)


def _predict(case: CaseBatch) -> SquealPrediction:
    lin = linearise(case)
    c, modes = case, lin.modes
    dominant = np.argmax(lin.growth_rates, axis=-1)[..., None]

    def pick(x: NDArray[Any]) -> NDArray[Any]:
        return np.take_along_axis(x, dominant, axis=-1)[..., 0]

    sigma: Array = pick(lin.growth_rates)
    c_s: Array = pick(modes.system_modal_damping)
    k_F: Array = pick(modes.forcing_factor.real)
    closed_form_squeal = sigma > 0
    # The verdict, its growth and frequency: the operating point (§4a); the closed form
    # explains it and gives the level through (23).
    op = lin.operating_point
    growth: Array = op.pick(op.growth_rates)
    frequency: Array = op.pick(op.frequencies)
    squeal = growth > 0
    sliding = lin.nominal_creepage > c.critical_creep
    limit_cycle = amplitude.ModalCreep(
        c_s,
        k_F,
        lin.slip_slope,
        lin.sliding_slope,
        lin.analytical_contact_parameter,
        c.rolling_speed,
    )
    ratio = amplitude.energy_balance_ratio(limit_cycle)
    margin = amplitude.attack_margin(
        c.angle_of_attack, c.contact_angle, c.critical_creep, c.mode_angle
    )
    solved = amplitude.velocity_amplitude(ratio, c.rolling_speed, margin)
    taylor = amplitude.velocity_amplitude_taylor(limit_cycle, margin)
    status = np.select(
        [~squeal, ~closed_form_squeal, ~sliding, ratio <= -np.pi, np.isfinite(solved)],
        [
            AmplitudeStatus.NO_SQUEAL,
            AmplitudeStatus.CLOSED_FORM_STABLE,
            AmplitudeStatus.SLIP_REGION,
            AmplitudeStatus.UNBOUNDED,
            AmplitudeStatus.SOLVED,
        ],
        # σ > 0 with R ≥ 0 can only come from a negative forcing factor; report it unbounded
        # rather than invent a number.
        AmplitudeStatus.UNBOUNDED,
    ).astype(np.int8)
    A = np.where(status == AmplitudeStatus.SOLVED, solved, np.nan)
    A = np.where(status == AmplitudeStatus.NO_SQUEAL, 0.0, A)
    taylor = np.where(status == AmplitudeStatus.NO_SQUEAL, 0.0, np.where(sliding, taylor, np.nan))
    taylor = np.where(status == AmplitudeStatus.CLOSED_FORM_STABLE, np.nan, taylor)
    spl = amplitude.sound_pressure_level(A, c.spl_offset)
    limit = amplitude.reverse_sliding_limit(
        c.angle_of_attack, c.contact_angle, c.critical_creep, c.rolling_speed, c.mode_angle
    )
    f_np = coupling.non_proportionality(
        c.wheel_mass,
        c.wheel_damping,
        lin.structure.rail_mass,
        lin.structure.rail_damping,
        c.mode_angle,
        modes.s,
    )
    W = ScopeWarning
    warnings = (
        np.where(limit < A, W.REVERSE_SLIDING, 0)
        | np.where(spl > HIGH_SPL_LIMIT, W.HIGH_SPL, 0)
        | np.where(np.abs(f_np) > NON_PROPORTIONALITY_LIMIT, W.NON_PROPORTIONAL_DAMPING, 0)
        | np.where(status == AmplitudeStatus.SLIP_REGION, W.SLIP_REGION, 0)
        | np.where(status == AmplitudeStatus.UNBOUNDED, W.UNBOUNDED, 0)
        | np.where(modes.regime == coupling.Regime.STIFFNESS_COUPLING, W.STIFFNESS_COUPLING, 0)
        | np.where(c.rolling_speed > HIGH_SPEED_LIMIT, W.HIGH_SPEED, 0)
        | np.where(_outside_band(modes.wheel_frequency_squared), W.WHEEL_FREQUENCY, 0)
        | np.where(_outside_band(modes.rail_frequency_squared), W.RAIL_FREQUENCY, 0)
        | np.where(c.static_friction > HIGH_FRICTION_LIMIT, W.HIGH_FRICTION, 0)
        | np.where(squeal != closed_form_squeal, W.CLOSED_FORM_DISAGREES, 0)
    ).astype(np.int16)
    within = np.isfinite(A) & ~(limit < A)
    return SquealPrediction(
        squeal=squeal,
        velocity_amplitude=A,
        velocity_amplitude_taylor=taylor,
        spl=spl,
        frequency=frequency,
        growth_rate=growth,
        mode=(op.dominant + 1).astype(np.int8),
        closed_form_squeal=closed_form_squeal,
        closed_form_growth_rate=sigma,
        regime=modes.regime,
        coupling_effect=coupling.coupling_effect(modes.coupling_factor),
        modal_damping=c_s,
        amplitude_status=status,
        amplitude_source=np.where(
            status == AmplitudeStatus.SOLVED, AmplitudeSource.ENERGY_BALANCE, AmplitudeSource.NONE
        ).astype(np.int8),
        warnings=warnings,
        within_creep_model=within,
        non_proportionality=f_np,
        reverse_sliding_limit=limit,
        linearisation=lin,
    )


def _outside_band(frequency_squared: Array) -> NDArray[np.bool_]:
    low, high = (2 * np.pi * np.array(FREQUENCY_BAND)) ** 2
    result: NDArray[np.bool_] = (frequency_squared < low) | (frequency_squared > high)
    return result


def scope_warning_texts(flags: int) -> list[str]:
    """The scope warnings of one case's flag word, in a fixed order.

    Examples
    --------
    >>> scope_warning_texts(int(ScopeWarning.HIGH_SPL))
    ['SPL above 125 dB: the analytical model loses accuracy (§3.4)']
    """
    return [text for flag, text in SCOPE_WARNING_TEXT.items() if flags & flag]
