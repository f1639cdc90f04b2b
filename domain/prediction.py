"""The analytical squeal prediction of Meehan (2020): one compiled loop over a batch's cases.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, doi:10.1016/j.jsv.2019.115025.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum, IntFlag
from typing import Any, NamedTuple, cast

import numba
import numpy as np
from numpy.typing import NDArray

from domain import amplitude, columns, coupling
from domain.arrays import Array
from domain.batch import CaseBatch, Columns
from domain.compiled import equation, kernel, parallel_kernel, run_batch
from domain.coupling import Regime
from domain.linearisation import CaseLinearisation, linearise_case, linearise_row
from domain.operating_point import fastest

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


#: The warnings that put a case outside the analytical model's scope (docs/MODEL.md §5), as
#: opposed to those of legal but unusual inputs and of the simulated level.
OUT_OF_SCOPE = (
    ScopeWarning.REVERSE_SLIDING
    | ScopeWarning.HIGH_SPL
    | ScopeWarning.NON_PROPORTIONAL_DAMPING
    | ScopeWarning.SLIP_REGION
    | ScopeWarning.UNBOUNDED
    | ScopeWarning.STIFFNESS_COUPLING
    | ScopeWarning.CLOSED_FORM_DISAGREES
)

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


@equation
def unpredictable_reason(
    divergent: bool, non_oscillatory: bool, friction: float, finite: bool
) -> int:
    """The :class:`Unpredictable` code of a case: the first reason that applies.

    Parameters
    ----------
    divergent : bool
        The structure diverges statically (:func:`domain.coupling.modal_coupling`).
    non_oscillatory : bool
        The fastest exponent at the operating point is real and growing.
    friction : float
        μ(ξ_o) of the case's creep curve at the operating point [-].
    finite : bool
        Every output that must have a value has one.

    Examples
    --------
    >>> Unpredictable(unpredictable_reason(False, False, -0.1, True)).name
    'NEGATIVE_FRICTION'
    """
    if divergent:
        return Unpredictable.STATIC_DIVERGENCE.value
    if non_oscillatory:
        return Unpredictable.NON_OSCILLATORY_GROWTH.value
    if friction < 0:
        return Unpredictable.NEGATIVE_FRICTION.value
    if not finite:
        return Unpredictable.NOT_FINITE.value
    return Unpredictable.NONE.value


class CasePrediction(NamedTuple):
    """The analytical prediction of one case; see :class:`SquealPrediction`."""

    squeal: bool
    velocity_amplitude: float
    velocity_amplitude_taylor: float
    spl: float
    frequency: float
    growth_rate: float
    mode: int
    closed_form_squeal: bool
    closed_form_growth_rate: float
    modal_damping: float
    amplitude_status: int
    warnings: int
    within_creep_model: bool
    non_proportionality: float
    reverse_sliding_limit: float
    unpredictable: int


#: ScopeWarning's bits as an IntEnum, which the compiled code can read (numba types no IntFlag).
_Flag = cast(Any, IntEnum("_Flag", {w.name: w.value for w in ScopeWarning if w.name}))

_LOW_BAND = (2 * math.pi * FREQUENCY_BAND[0]) ** 2
_HIGH_BAND = (2 * math.pi * FREQUENCY_BAND[1]) ** 2


@equation
def _outside_band(frequency_squared: float) -> bool:
    return frequency_squared < _LOW_BAND or frequency_squared > _HIGH_BAND


@equation
def predict_case(
    lin: CaseLinearisation,
    wheel_mass: float,
    wheel_damping: float,
    mode_angle: float,
    contact_angle: float,
    critical_creep: float,
    static_friction: float,
    angle_of_attack: float,
    rolling_speed: float,
    spl_offset: float,
) -> CasePrediction:
    """Squeal occurrence, amplitude and SPL of one linearised case.

    The verdict, growth rate, frequency and mode are those of the fastest-growing exponent of
    the exact linearisation at the steady sliding state (:mod:`domain.operating_point`). The
    closed form explains them: its dominant mode has the larger σ_i of (19), and where both
    verdicts are squeal its amplitude solves the energy balance (23) with c_si and k_Fi of that
    mode; (24) is given beside it. The scope checks of docs/MODEL.md §5 become
    :class:`ScopeWarning` flags.
    """
    m, op = lin.modes, lin.steady
    sigma_1, sigma_2 = lin.growth_rates
    # The closed form's dominant mode: the larger σ_i (the first on a tie).
    if sigma_1 >= sigma_2 or math.isnan(sigma_1):
        sigma, c_s, k_F = sigma_1, m.system_modal_damping_1[0], 1.0
    else:
        sigma, c_s, k_F = sigma_2, m.system_modal_damping_2[0], m.forcing_factor_2.real
    closed_form_squeal = sigma > 0
    # The verdict, its growth and frequency: the operating point (§4a).
    e = op.exponents
    s, first = fastest(e)
    growth, frequency = s.real, abs(s.imag) / (2 * math.pi)
    squeal = growth > 0
    sliding = lin.nominal_creepage > critical_creep
    kz1, kz2, kz3a = lin.slip_slope, lin.sliding_slope, lin.contact_parameter
    ratio = amplitude.energy_balance_ratio(c_s, k_F, kz1, kz2, kz3a, rolling_speed)
    margin = amplitude.attack_margin(angle_of_attack, contact_angle, critical_creep, mode_angle)
    solved = amplitude.velocity_amplitude(ratio, rolling_speed, margin)
    taylor = amplitude.velocity_amplitude_taylor(c_s, k_F, kz1, kz2, kz3a, rolling_speed, margin)
    # σ > 0 with R ≥ 0 can only come from a negative forcing factor: reported unbounded
    # rather than a number invented.
    if not squeal:
        status = AmplitudeStatus.NO_SQUEAL
    elif not closed_form_squeal:
        status = AmplitudeStatus.CLOSED_FORM_STABLE
    elif not sliding:
        status = AmplitudeStatus.SLIP_REGION
    elif ratio <= -math.pi or not math.isfinite(solved):
        status = AmplitudeStatus.UNBOUNDED
    else:
        status = AmplitudeStatus.SOLVED
    if status == AmplitudeStatus.NO_SQUEAL:
        A, taylor = 0.0, 0.0
    elif status == AmplitudeStatus.SOLVED:
        A = solved
    else:
        A = math.nan
    if not sliding or status == AmplitudeStatus.CLOSED_FORM_STABLE:
        taylor = math.nan if status != AmplitudeStatus.NO_SQUEAL else 0.0
    spl = amplitude.sound_pressure_level(A, spl_offset)
    limit = amplitude.reverse_sliding_limit(
        angle_of_attack, contact_angle, critical_creep, rolling_speed, mode_angle
    )
    f_np = coupling.non_proportionality(
        wheel_mass, wheel_damping, lin.rail_mass, lin.rail_damping, mode_angle, m.s
    )
    W = _Flag
    warnings = 0
    if limit < A:
        warnings |= W.REVERSE_SLIDING
    if spl > HIGH_SPL_LIMIT:
        warnings |= W.HIGH_SPL
    if abs(f_np) > NON_PROPORTIONALITY_LIMIT:
        warnings |= W.NON_PROPORTIONAL_DAMPING
    if status == AmplitudeStatus.SLIP_REGION:
        warnings |= W.SLIP_REGION
    if status == AmplitudeStatus.UNBOUNDED:
        warnings |= W.UNBOUNDED
    if m.regime == Regime.STIFFNESS_COUPLING:
        warnings |= W.STIFFNESS_COUPLING
    if rolling_speed > HIGH_SPEED_LIMIT:
        warnings |= W.HIGH_SPEED
    if _outside_band(m.wheel_frequency_squared):
        warnings |= W.WHEEL_FREQUENCY
    if _outside_band(m.rail_frequency_squared):
        warnings |= W.RAIL_FREQUENCY
    if static_friction > HIGH_FRICTION_LIMIT:
        warnings |= W.HIGH_FRICTION
    if squeal != closed_form_squeal:
        warnings |= W.CLOSED_FORM_DISAGREES
    finite = (
        math.isfinite(frequency)
        and math.isfinite(growth)
        and math.isfinite(sigma)
        and math.isfinite(c_s)
        and math.isfinite(limit)
        and math.isfinite(lin.friction)
        and math.isfinite(lin.nominal_creepage)
        and math.isfinite(kz1)
        and math.isfinite(kz2)
    )
    return CasePrediction(
        squeal,
        A,
        taylor,
        spl,
        frequency,
        growth,
        1 if first else 2,
        closed_form_squeal,
        sigma,
        c_s,
        status.value,
        warnings,
        math.isfinite(A) and not limit < A,
        f_np,
        limit,
        unpredictable_reason(m.statically_divergent, e.non_oscillatory, op.friction, finite),
    )


class _Real(IntEnum):
    """Rows of the prediction's real outputs."""

    VELOCITY_AMPLITUDE = 0
    VELOCITY_AMPLITUDE_TAYLOR = 1
    SPL = 2
    FREQUENCY = 3
    GROWTH_RATE = 4
    CLOSED_FORM_GROWTH_RATE = 5
    MODAL_DAMPING = 6
    NON_PROPORTIONALITY = 7
    REVERSE_SLIDING_LIMIT = 8
    FRICTION = 9
    NOMINAL_CREEPAGE = 10
    SLIP_SLOPE = 11
    SLIDING_SLOPE = 12
    LOCAL_SLOPE = 13
    WHEEL_DISPLACEMENT = 14
    RAIL_DISPLACEMENT = 15
    WARNINGS = 16


class _Code(IntEnum):
    """Rows of the prediction's small-integer outputs."""

    SQUEAL = 0
    MODE = 1
    CLOSED_FORM_SQUEAL = 2
    REGIME = 3
    COUPLING_EFFECT = 4
    AMPLITUDE_STATUS = 5
    AMPLITUDE_SOURCE = 6
    WITHIN_CREEP_MODEL = 7
    UNPREDICTABLE = 8


@equation
def _predict_row(c: Columns, i: int, out: NDArray[np.float64], codes: NDArray[np.int8]) -> None:
    R, K = _Real, _Code
    lin = linearise_row(c, i)
    p = predict_case(
        lin,
        c[columns.WHEEL_MASS, i],
        c[columns.WHEEL_DAMPING, i],
        c[columns.MODE_ANGLE, i],
        c[columns.CONTACT_ANGLE, i],
        c[columns.CRITICAL_CREEP, i],
        c[columns.STATIC_FRICTION, i],
        c[columns.ANGLE_OF_ATTACK, i],
        c[columns.ROLLING_SPEED, i],
        c[columns.SPL_OFFSET, i],
    )
    out[R.VELOCITY_AMPLITUDE, i] = p.velocity_amplitude
    out[R.VELOCITY_AMPLITUDE_TAYLOR, i] = p.velocity_amplitude_taylor
    out[R.SPL, i] = p.spl
    out[R.FREQUENCY, i] = p.frequency
    out[R.GROWTH_RATE, i] = p.growth_rate
    out[R.CLOSED_FORM_GROWTH_RATE, i] = p.closed_form_growth_rate
    out[R.MODAL_DAMPING, i] = p.modal_damping
    out[R.NON_PROPORTIONALITY, i] = p.non_proportionality
    out[R.REVERSE_SLIDING_LIMIT, i] = p.reverse_sliding_limit
    out[R.FRICTION, i] = lin.friction
    out[R.NOMINAL_CREEPAGE, i] = lin.nominal_creepage
    out[R.SLIP_SLOPE, i] = lin.slip_slope
    out[R.SLIDING_SLOPE, i] = lin.sliding_slope
    out[R.LOCAL_SLOPE, i] = lin.steady.creep_slope
    out[R.WHEEL_DISPLACEMENT, i] = lin.steady.wheel_displacement
    out[R.RAIL_DISPLACEMENT, i] = lin.steady.rail_displacement
    out[R.WARNINGS, i] = p.warnings
    codes[K.SQUEAL, i] = p.squeal
    codes[K.MODE, i] = p.mode
    codes[K.CLOSED_FORM_SQUEAL, i] = p.closed_form_squeal
    codes[K.REGIME, i] = lin.modes.regime
    codes[K.COUPLING_EFFECT, i] = coupling.coupling_effect(lin.modes.coupling_factor)
    codes[K.AMPLITUDE_STATUS, i] = p.amplitude_status
    solved = p.amplitude_status == AmplitudeStatus.SOLVED
    codes[K.AMPLITUDE_SOURCE, i] = (
        AmplitudeSource.ENERGY_BALANCE if solved else AmplitudeSource.NONE
    )
    codes[K.WITHIN_CREEP_MODEL, i] = p.within_creep_model
    codes[K.UNPREDICTABLE, i] = p.unpredictable


@kernel
def _predict_rows(c: Columns, out: NDArray[np.float64], codes: NDArray[np.int8]) -> None:
    for i in range(out.shape[1]):
        _predict_row(c, i, out, codes)


@parallel_kernel
def _predict_rows_parallel(c: Columns, out: NDArray[np.float64], codes: NDArray[np.int8]) -> None:
    for i in numba.prange(out.shape[1]):
        _predict_row(c, i, out, codes)


@kernel
def predict_one(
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
    spl_offset: float,
) -> CasePrediction:
    """The prediction of one case from its fields (those of :class:`CaseBatch`, in order;
    NaN slopes are tuned by (35)), without arrays: a compiled call of a few microseconds.

    Examples
    --------
    Table 1 (Meehan 2020) at θ_c = 0, q = θ_c:

    >>> p = predict_one(74.5, 103.0, 3.57e9, -1.0, 0.0, 57.6, 2.21e4, 2.754e9, 14.4, 1.547e4,
    ...                 6.885e8, 1.12e9, 1000.0, 0.0, 0.478, 0.007, 2.733e5, math.nan,
    ...                 math.nan, 0.016, 17.8, 130.0)
    >>> print(p.squeal, f"{p.spl:.1f} dB at {p.frequency:.0f} Hz")
    True 115.7 dB at 1102 Hz
    """
    lin = linearise_case(
        wheel_mass,
        wheel_damping,
        wheel_stiffness,
        sliding_direction,
        mode_angle,
        rail_vertical_mass,
        rail_vertical_damping,
        rail_vertical_stiffness,
        rail_lateral_mass,
        rail_lateral_damping,
        rail_lateral_stiffness,
        contact_stiffness,
        normal_load,
        contact_angle,
        static_friction,
        critical_creep,
        contact_parameter,
        slip_slope,
        sliding_slope,
        angle_of_attack,
        rolling_speed,
    )
    return predict_case(
        lin,
        wheel_mass,
        wheel_damping,
        mode_angle,
        contact_angle,
        critical_creep,
        static_friction,
        angle_of_attack,
        rolling_speed,
        spl_offset,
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
        f_np (36) [-]; +inf for one-way coupling.
    reverse_sliding_limit : numpy.ndarray
        Amplitude at which the creep reaches reverse full sliding [m/s].
    friction, nominal_creepage, slip_slope, sliding_slope : numpy.ndarray
        μ(ξ_o) of (5) [-], ξ_o [-], and k_z1, k_z2 (the case's or tuned by (35)) [-].
    local_slope : numpy.ndarray
        dμ/dξ of the case's creep curve at ξ_o [-].
    static_displacement : numpy.ndarray, (..., 2)
        Wheel and rail displacement of the steady sliding state [m].
    unpredictable_code : numpy.ndarray of int8
        :class:`Unpredictable` codes; see :meth:`unpredictable`.
    case : CaseBatch
        The batch predicted.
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
    friction: Array
    nominal_creepage: Array
    slip_slope: Array
    sliding_slope: Array
    local_slope: Array
    static_displacement: Array
    unpredictable_code: NDArray[np.int8]
    case: CaseBatch

    def unpredictable(self) -> NDArray[np.int8]:
        """:class:`Unpredictable` codes: why a case has no prediction (NONE where it has).

        Inputs inside physical ranges can still combine to a divergent structure, a steady
        state that diverges without oscillating, a negative friction coefficient, an overflow
        or a singular system; such a case has no prediction, and a caller must not read one.
        """
        return self.unpredictable_code

    def computed(self) -> NDArray[np.bool_]:
        """Cases with a prediction (:meth:`unpredictable` is NONE)."""
        result: NDArray[np.bool_] = self.unpredictable_code == Unpredictable.NONE
        return result


#: Smallest batch worth the cores [cases]: below it the thread pool's start costs more than
#: it saves.
PARALLEL_THRESHOLD = 20_000


def predict(case: CaseBatch, workers: int | None = None) -> SquealPrediction:
    """Predict squeal occurrence, amplitude and SPL for every case of a batch.

    Parameters
    ----------
    case : CaseBatch
        The batch.
    workers : int, optional
        Threads for a batch of at least :data:`PARALLEL_THRESHOLD` cases (default: numba's
        thread count, the number of cores); ``1`` keeps every batch in the calling thread.
        Smaller batches always run in the calling thread, which never starts numba's thread
        pool (a process that forks afterwards must not have started it); so does a batch that
        finds another parallel kernel running (:data:`domain.compiled.PARALLEL_LOCK`).

    Returns
    -------
    SquealPrediction

    Notes
    -----
    One compiled loop over the cases: :func:`domain.linearisation.linearise_case` and
    :func:`predict_case` of each, written straight into the result's arrays.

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
    shape = case.shape
    n = math.prod(shape)
    out = np.empty((len(_Real), n))
    codes = np.empty((len(_Code), n), dtype=np.int8)
    run_batch(
        _predict_rows_parallel,
        _predict_rows,
        n,
        PARALLEL_THRESHOLD,
        workers,
        case.columns(),
        out,
        codes,
    )
    R, K = _Real, _Code
    # One reshape for all rows: a batch of one pays for the Python around the loop, not for
    # the loop (2.9 µs of about 20).
    real = out.reshape(len(_Real), *shape)
    code = codes.reshape(len(_Code), *shape)

    return SquealPrediction(
        squeal=code[K.SQUEAL].view(np.bool_),
        velocity_amplitude=real[R.VELOCITY_AMPLITUDE],
        velocity_amplitude_taylor=real[R.VELOCITY_AMPLITUDE_TAYLOR],
        spl=real[R.SPL],
        frequency=real[R.FREQUENCY],
        growth_rate=real[R.GROWTH_RATE],
        mode=code[K.MODE],
        closed_form_squeal=code[K.CLOSED_FORM_SQUEAL].view(np.bool_),
        closed_form_growth_rate=real[R.CLOSED_FORM_GROWTH_RATE],
        regime=code[K.REGIME],
        coupling_effect=code[K.COUPLING_EFFECT],
        modal_damping=real[R.MODAL_DAMPING],
        amplitude_status=code[K.AMPLITUDE_STATUS],
        amplitude_source=code[K.AMPLITUDE_SOURCE],
        warnings=real[R.WARNINGS].astype(np.int16),
        within_creep_model=code[K.WITHIN_CREEP_MODEL].view(np.bool_),
        non_proportionality=real[R.NON_PROPORTIONALITY],
        reverse_sliding_limit=real[R.REVERSE_SLIDING_LIMIT],
        friction=real[R.FRICTION],
        nominal_creepage=real[R.NOMINAL_CREEPAGE],
        slip_slope=real[R.SLIP_SLOPE],
        sliding_slope=real[R.SLIDING_SLOPE],
        local_slope=real[R.LOCAL_SLOPE],
        static_displacement=np.moveaxis(
            real[R.WHEEL_DISPLACEMENT : R.RAIL_DISPLACEMENT + 1], 0, -1
        ),
        unpredictable_code=code[K.UNPREDICTABLE],
        case=case,
    )


def scope_warning_texts(flags: int) -> list[str]:
    """The scope warnings of one case's flag word, in a fixed order.

    Examples
    --------
    >>> scope_warning_texts(int(ScopeWarning.HIGH_SPL))
    ['SPL above 125 dB: the analytical model loses accuracy (§3.4)']
    """
    return [text for flag, text in SCOPE_WARNING_TEXT.items() if flags & flag]
