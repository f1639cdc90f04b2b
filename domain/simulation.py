"""Nonlinear time-domain squeal simulation of Meehan (2020) §2.1, equations (1)–(6).

A compiled (numba) adaptive Dormand–Prince 8(5,3) integrator with its 7th-order dense output
at the requested sample rate, advanced in rounds of a bounded number of step attempts so
that a caller can report progress and stop a run between rounds; a batch of cases runs in
parallel over the cores, each run going on by itself within a round (no barrier per step of
physical time).

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, §2.1 and §3.
.. [2] E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I*,
   2nd ed., Springer, 1993, §II.5 and §II.10 (DOP853).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from domain._dop853_kernel import attempt, dense
from domain.amplitude import sound_pressure_level
from domain.arrays import Array
from domain.batch import CaseBatch
from domain.compiled import PARALLEL_LOCK
from domain.equations_of_motion import N_PARAMS, Param, contact_forces, rhs

#: Columns of the sampled history.
CHANNELS = (
    "wheel_displacement",  # y_w [m]
    "wheel_velocity",  # ẏ_w [m/s]
    "rail_displacement",  # y_r [m]
    "rail_velocity",  # ẏ_r [m/s]
    "normal_force",  # F_N, dynamic part (3) [N]
    "friction_force",  # F_f (4) [N]
    "creepage",  # ξ (6) [-]
)
N_CHANNELS = len(CHANNELS)

#: Default relative and absolute tolerances of the error control (the speed reference's).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-11
#: Spacing of the times every run's steps end on [s]: the grid a run steps on alone and in
#: a batch alike, so that a case's history does not depend on its batch.
DEFAULT_CHUNK = 0.05

_SAFETY = 0.9
_EPS = float(np.finfo(float).eps)
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0

# Kernel status codes: OK means the run reached its stop time; PAUSED that the call made
# its most attempts and returns, so that the caller can check for a stop and the budgets.
OK, STEP_TOO_SMALL, NON_FINITE, PAUSED, STEP_BUDGET, TIME_BUDGET = 0, 1, 2, 3, 4, 5
#: Most step attempts of one kernel call per core: about 0.05 s of wall time on the reference
#: machine, so that a stop request is seen within a fraction of a second whatever the case.
ATTEMPTS_PER_CALL = 50_000


class State(IntEnum):
    """Slots of a run's integrator state row, kept between kernel calls."""

    WHEEL_DISPLACEMENT = 0  #: y_w [m]
    WHEEL_VELOCITY = 1  #: ẏ_w [m/s]
    RAIL_DISPLACEMENT = 2  #: y_r [m]
    RAIL_VELOCITY = 3  #: ẏ_r [m/s]
    DERIVATIVE = 4  #: f(y) at the current point, four slots from here (FSAL)
    TIME = 8  #: t [s]
    STEP = 9  #: the next step size to try [s]
    NEXT_SAMPLE = 10  #: index of the next output sample
    STEPS = 11  #: accepted steps so far
    REJECTED = 12  #: rejected steps so far
    LAST_ERROR = 13  #: error norm of the last accepted step


N_STATE = 14

#: Least samples per period of the bare wheel mode for the measures to hold.
MIN_SAMPLES_PER_PERIOD = 8
#: Most samples one run may hold (7 channels of float64: about 110 MB).
MAX_SAMPLES = 2_000_000
#: Largest duration of one run [s].
MAX_DURATION = 60.0


class SimulationInputError(ValueError):
    """A case or run setting the engine cannot integrate; ``parameter`` names it (a field of
    :class:`domain.batch.CaseBatch` or a keyword of :func:`simulate`)."""

    def __init__(self, parameter: str, message: str) -> None:
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter
        self.message = message


@numba.njit(cache=True, inline="always")
def _shrink(error: float) -> float:
    """0.9 error^(-1/8), the DOP853 step factor, by three square roots (cheaper than pow)."""
    return _SAFETY / math.sqrt(math.sqrt(math.sqrt(error)))


@numba.njit(cache=True, fastmath={"contract"})
def _derive(
    samples: NDArray[np.float64], params: NDArray[np.float64], counts: NDArray[np.int64]
) -> None:
    """F_N (3), F_f (4) and ξ (6) of every sampled state of the batch."""
    for i in range(samples.shape[0]):
        p = params[i]
        for k in range(counts[i]):
            row = samples[i, k]
            row[4], row[6], row[5] = contact_forces(row[0], row[1], row[2], p)


@numba.njit(cache=True, fastmath={"contract"})
def _advance(
    state: NDArray[np.float64],  # the slots of State
    t_stop: float,
    sample_dt: float,
    p: NDArray[np.float64],
    rtol: float,
    atol: float,
    samples: NDArray[np.float64],
    max_attempts: int,
) -> int:
    """Advance one run to ``t_stop``, writing every sample time passed into ``samples``;
    after ``max_attempts`` step attempts return PAUSED (call again to go on).

    Hairer's DOP853 step-size control (as SciPy's ``DOP853``) around the unrolled step of
    :mod:`domain._dop853_kernel`; samples come from the 7th-order dense output.
    """
    y0, y1 = state[State.WHEEL_DISPLACEMENT], state[State.WHEEL_VELOCITY]
    y2, y3 = state[State.RAIL_DISPLACEMENT], state[State.RAIL_VELOCITY]
    d = State.DERIVATIVE
    f0, f1, f2, f3 = state[d], state[d + 1], state[d + 2], state[d + 3]
    t = state[State.TIME]
    h_abs = state[State.STEP]
    k_next = int(state[State.NEXT_SAMPLE])
    steps = state[State.STEPS]
    rejected = state[State.REJECTED]
    n_samples = samples.shape[0]
    K = np.empty((16, 4))
    F = np.empty((7, 4))
    yv = np.empty(4)
    status = OK
    error_before = state[State.LAST_ERROR]
    attempts_before = steps + rejected
    while t < t_stop:
        if steps + rejected - attempts_before >= max_attempts:
            status = PAUSED
            break
        min_step = 20.0 * _EPS * max(abs(t), 1e-300)  # ten ulp of t (SciPy's bound), cheaply
        if h_abs < min_step:
            h_abs = min_step
        rejected_now = False
        while True:
            if h_abs < min_step:
                status = STEP_TOO_SMALL
                break
            t_new = min(t + h_abs, t_stop)
            h = t_new - t
            n0, n1, n2, n3, g0, g1, g2, g3, error = attempt(
                y0, y1, y2, y3, f0, f1, f2, f3, h, p, rtol, atol, K
            )
            if not math.isfinite(error):
                status = NON_FINITE
                break
            if error < 1.0:
                # The error estimate of this oscillation passes close to zero once in a while,
                # and the plain controller then oversizes the next step, which fails: grow
                # the step by no more than the previous step's error allows as well (a
                # quarter of the rejections of SciPy's DOP853 controller on Table 1).
                grow = max(error, error_before)
                factor = _MAX_FACTOR if grow == 0.0 else min(_MAX_FACTOR, _shrink(grow))
                if rejected_now:
                    factor = min(1.0, factor)
                h_abs = h * factor
                error_before = error
                break
            h_abs = h * max(_MIN_FACTOR, _shrink(error))
            rejected_now = True
            rejected += 1
        if status != OK:
            break
        steps += 1
        # Samples inside (t, t_new]: the 7th-order dense output needs three more stages.
        if k_next < n_samples and k_next * sample_dt <= t_new:
            yv[0], yv[1], yv[2], yv[3] = y0, y1, y2, y3
            dense(yv, h, p, K, F)
            dy = (n0 - y0, n1 - y1, n2 - y2, n3 - y3)
            fo = (f0, f1, f2, f3)
            fn = (g0, g1, g2, g3)
            for j in range(4):
                F[0, j] = dy[j]
                F[1, j] = h * fo[j] - dy[j]
                F[2, j] = 2.0 * dy[j] - h * (fn[j] + fo[j])
            while k_next < n_samples and k_next * sample_dt <= t_new:
                x = (k_next * sample_dt - t) / h
                for j in range(4):
                    acc = 0.0
                    for i in range(6, -1, -1):
                        acc += F[i, j]
                        acc *= x if (6 - i) % 2 == 0 else 1.0 - x
                    samples[k_next, j] = yv[j] + acc
                k_next += 1
        t = t_new
        y0, y1, y2, y3 = n0, n1, n2, n3
        f0, f1, f2, f3 = g0, g1, g2, g3
    state[State.WHEEL_DISPLACEMENT], state[State.WHEEL_VELOCITY] = y0, y1
    state[State.RAIL_DISPLACEMENT], state[State.RAIL_VELOCITY] = y2, y3
    state[d], state[d + 1], state[d + 2], state[d + 3] = f0, f1, f2, f3
    state[State.TIME] = t
    state[State.STEP] = h_abs
    state[State.NEXT_SAMPLE] = k_next
    state[State.STEPS] = steps
    state[State.REJECTED] = rejected
    state[State.LAST_ERROR] = error_before
    return status


@numba.njit(cache=True, inline="always", fastmath={"contract"})  # a kernel of one run too
def _advance_run(
    state: NDArray[np.float64],
    boundaries: NDArray[np.float64],
    next_boundary: NDArray[np.int64],
    i: int,
    sample_dt: float,
    p: NDArray[np.float64],
    rtol: float,
    atol: float,
    samples: NDArray[np.float64],
    status: NDArray[np.int64],
    attempts: int,
) -> None:
    """Advance run ``i`` by up to ``attempts`` step attempts, through as many chunk
    boundaries as it reaches; PAUSED if the attempts run out first."""
    spent = 0.0
    while status[i] == OK and next_boundary[i] < boundaries.shape[0]:
        before = state[State.STEPS] + state[State.REJECTED]
        code = _advance(
            state, boundaries[next_boundary[i]], sample_dt, p, rtol, atol, samples,
            attempts - int(spent),
        )  # fmt: skip
        spent += state[State.STEPS] + state[State.REJECTED] - before
        if code == OK:
            next_boundary[i] += 1
        else:
            status[i] = code


@numba.njit(cache=True, parallel=True, fastmath={"contract"})
def _advance_round_parallel(
    states: NDArray[np.float64],
    boundaries: NDArray[np.float64],
    next_boundary: NDArray[np.int64],
    sample_dt: NDArray[np.float64],
    params: NDArray[np.float64],
    rtol: float,
    atol: float,
    samples: NDArray[np.float64],
    status: NDArray[np.int64],
    attempts: int,
) -> None:
    """One round of :func:`_advance_run` over the runs, in parallel: each run goes on by
    itself through its chunk boundaries, so that no thread waits at a boundary for the
    others (the barrier is only at the end of the round)."""
    for i in numba.prange(states.shape[0]):
        _advance_run(
            states[i], boundaries, next_boundary, i, sample_dt[i], params[i], rtol, atol,
            samples[i], status, attempts,
        )  # fmt: skip


def check_case(batch: CaseBatch) -> None:
    """Refuse what the engine cannot integrate.

    Raises
    ------
    SimulationInputError
        Where cos q or cos θ_c vanishes: the creepage (6) divides by both.

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> check_case(CaseBatch.from_case(MEEHAN2020, contact_angle=np.pi / 2))
    Traceback (most recent call last):
    ...
    domain.simulation.SimulationInputError: contact_angle: ... needs a contact angle below π/2
    """
    # q defaults to θ_c: name θ_c first.
    for name, angle in (("contact_angle", "a contact angle"), ("mode_angle", "a mode angle")):
        if np.any(~_angle_below_right(getattr(batch, name))):
            raise SimulationInputError(name, f"the simulation needs {angle} below π/2")


def integrable(batch: CaseBatch) -> NDArray[np.bool_]:
    """Cases :func:`check_case` lets through: cos q and cos θ_c do not vanish."""
    result: NDArray[np.bool_] = _angle_below_right(batch.contact_angle) & _angle_below_right(
        batch.mode_angle
    )
    return result


def _angle_below_right(angle: Array) -> NDArray[np.bool_]:
    result: NDArray[np.bool_] = np.cos(angle) > 1e-9
    return result


def kernel_parameters(batch: CaseBatch) -> Array:
    """The kernel's parameter rows, shape (n, :data:`N_PARAMS`), of a batch (flattened).

    Raises
    ------
    SimulationInputError
        See :func:`check_case`.

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> p = kernel_parameters(CaseBatch.from_case(MEEHAN2020))
    >>> p.shape == (1, N_PARAMS), float(p[0, Param.SLIDING_DIRECTION])
    (True, -1.0)
    """
    check_case(batch)
    c = batch
    p = np.empty((c.wheel_mass.size, N_PARAMS))
    p[:, Param.WHEEL_MASS] = c.wheel_mass.ravel()
    p[:, Param.WHEEL_DAMPING] = c.wheel_damping.ravel()
    p[:, Param.WHEEL_STIFFNESS] = c.wheel_stiffness.ravel()
    p[:, Param.RAIL_MASS] = c.rail_mass.ravel()
    p[:, Param.RAIL_DAMPING] = c.rail_damping.ravel()
    p[:, Param.RAIL_STIFFNESS] = c.rail_stiffness.ravel()
    p[:, Param.CONTACT_STIFFNESS] = c.contact_stiffness.ravel()
    p[:, Param.SIN_MODE_ANGLE] = np.sin(c.mode_angle).ravel()
    p[:, Param.COS_MODE_ANGLE] = np.cos(c.mode_angle).ravel()
    p[:, Param.SLIDING_DIRECTION] = c.sliding_direction.ravel()
    p[:, Param.NORMAL_LOAD] = c.normal_load.ravel()
    p[:, Param.STATIC_FRICTION] = c.static_friction.ravel()
    p[:, Param.CONTACT_PARAMETER] = c.contact_parameter.ravel()
    p[:, Param.ROLLING_SPEED] = c.rolling_speed.ravel()
    p[:, Param.NOMINAL_CREEPAGE] = c.nominal_creepage.ravel()
    p[:, Param.INVERSE_WHEEL_MASS] = 1.0 / p[:, Param.WHEEL_MASS]
    p[:, Param.INVERSE_RAIL_MASS] = 1.0 / p[:, Param.RAIL_MASS]
    p[:, Param.CREEPAGE_PER_VELOCITY] = p[:, Param.SLIDING_DIRECTION] / (
        p[:, Param.COS_MODE_ANGLE] * p[:, Param.ROLLING_SPEED]
    )
    p[:, Param.NORMALISED_PER_CREEPAGE] = p[:, Param.CONTACT_PARAMETER] / p[:, Param.NORMAL_LOAD]
    return p


#: Default output rate in samples per period of the bare wheel mode (the paper's, §3).
SAMPLES_PER_PERIOD = 20


def wheel_frequency(batch: CaseBatch) -> Array:
    """Natural frequency of the bare wheel mode, √(k_w/m_w)/2π [Hz].

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> wheel_frequency(CaseBatch.from_case(MEEHAN2020)).round(1)
    array([1101.7])
    """
    result: Array = np.sqrt(batch.wheel_stiffness / batch.wheel_mass) / (2 * np.pi)
    return result


def default_sample_rate(batch: CaseBatch) -> Array:
    """:data:`SAMPLES_PER_PERIOD` samples per period of the bare wheel mode [Hz].

    Examples
    --------
    The paper sampled about 20 times per period of the bare wheel mode (1101.7 Hz):

    >>> from domain.parameters import MEEHAN2020_STIFFNESS
    >>> rate = default_sample_rate(CaseBatch.from_case(MEEHAN2020_STIFFNESS))[0]
    >>> print(f"{rate:.0f} Hz = {SAMPLES_PER_PERIOD} x {rate / SAMPLES_PER_PERIOD:.1f} Hz")
    22035 Hz = 20 x 1101.7 Hz
    """
    result: Array = SAMPLES_PER_PERIOD * wheel_frequency(batch)
    return result


#: Step attempts per period of the fastest uncoupled mode, for the budget estimate: the
#: measured most is 51 (the §3.2 stiffness case, which loses contact), Table 1 takes 9.
ATTEMPTS_PER_PERIOD = 100


def estimated_attempts(batch: CaseBatch, duration: float) -> Array:
    """A generous estimate of the step attempts a run of ``duration`` [s] takes.

    The step size is set by the fastest mode: :data:`ATTEMPTS_PER_PERIOD` attempts per
    period of the faster of √((k_w + k_H)/m_w) and √((k_r + k_H)/m_r).

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> print(f"{estimated_attempts(CaseBatch.from_case(MEEHAN2020), 60.0)[0]:.3g}")
    7.83e+06
    """
    wheel = (batch.wheel_stiffness + batch.contact_stiffness) / batch.wheel_mass
    rail = (batch.rail_stiffness + batch.contact_stiffness) / batch.rail_mass
    fastest = np.sqrt(np.maximum(wheel, rail)) / (2 * np.pi)
    result: Array = ATTEMPTS_PER_PERIOD * duration * fastest.ravel()
    return result


def run_sample_rate(
    batch: CaseBatch, duration: float, sample_rate: float | Array | None = None
) -> Array:
    """The output rate of each run [Hz], checked against what the measures need.

    Raises
    ------
    SimulationInputError
        For a duration outside (0, :data:`MAX_DURATION`] s, a rate below
        :data:`MIN_SAMPLES_PER_PERIOD` samples per wheel period, or more than
        :data:`MAX_SAMPLES` samples in a run.

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> batch = CaseBatch.from_case(MEEHAN2020)
    >>> run_sample_rate(batch, 3.0).round(0)
    array([22035.])
    >>> run_sample_rate(batch, 3.0, 1000.0)
    Traceback (most recent call last):
    ...
    domain.simulation.SimulationInputError: sample_rate: at least 8 samples ... >= 8813.86 Hz
    """
    if not (math.isfinite(duration) and 0 < duration <= MAX_DURATION):
        raise SimulationInputError("duration", f"{duration!r} s is outside (0, {MAX_DURATION:g}] s")
    natural = wheel_frequency(batch).ravel()
    rate = (
        default_sample_rate(batch).ravel()
        if sample_rate is None
        else np.broadcast_to(np.asarray(sample_rate, float), natural.shape).copy()
    )
    least = MIN_SAMPLES_PER_PERIOD * natural
    if np.any(~(rate >= least)):
        raise SimulationInputError(
            "sample_rate",
            f"at least {MIN_SAMPLES_PER_PERIOD} samples per wheel period are needed: "
            f">= {float(least.max()):.6g} Hz",
        )
    if np.any(duration * rate > MAX_SAMPLES):
        raise SimulationInputError(
            "sample_rate", f"duration x sample_rate exceeds {MAX_SAMPLES:,} samples"
        )
    result: Array = rate
    return result


@dataclass(frozen=True)
class SimulationResult:
    """One simulated run: the sampled history and the squeal measures drawn from it.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times [s].
    history : numpy.ndarray, (n_samples, 7)
        The :data:`CHANNELS` at each sample, SI units.
    velocity_amplitude : float
        Steady amplitude: half the peak-to-peak wheel velocity over the final settled cycles
        [m/s].
    spl : float
        (9) of that amplitude [dB]; NaN for a zero amplitude.
    frequency : float
        Oscillation frequency over the final cycles, from mean-crossings [Hz].
    growth_rate : float
        Exponential growth rate of the per-cycle amplitude, fitted in the exponential phase
        [1/s] (negative for a decaying run); NaN if too few cycles.
    time_to_steady : float
        First time the per-cycle amplitude reaches 90 % of the steady amplitude [s].
    peak_velocity, trough_velocity : float
        Largest and smallest wheel velocity over the final cycles [m/s] (offset at high
        amplitude).
    min_creepage, max_creepage : float
        Extremes of ξ over the run after the first cycle [-].
    reverse_sliding : bool
        The creepage passed −ξ_c on the side opposite the nominal: reverse full sliding.
    contact_loss : bool
        N + F_N < 0 at some sample: the model's contact force turned tensile.
    settled : bool
        The per-cycle amplitude over the final window varies by less than 1 %.
    steps, rejected_steps : int
        Accepted and rejected integrator steps.
    status : str
        ``"ok"``, ``"step_too_small"``, ``"non_finite"`` (the run diverged), ``"step_budget"``
        or ``"time_budget"`` (the run spent its budget before the end).
    wall_time : float
        Wall time of the integration [s]; for a run of :func:`simulate_batch`, of the whole
        batch, whose runs share the cores.
    """

    time: Array
    history: Array
    velocity_amplitude: float
    spl: float
    frequency: float
    growth_rate: float
    time_to_steady: float
    peak_velocity: float
    trough_velocity: float
    min_creepage: float
    max_creepage: float
    reverse_sliding: bool
    contact_loss: bool
    settled: bool
    steps: int
    rejected_steps: int
    status: str
    wall_time: float

    def channel(self, name: str) -> Array:
        result: Array = self.history[:, CHANNELS.index(name)]
        return result


_STATUS = {
    OK: "ok",
    STEP_TOO_SMALL: "step_too_small",
    NON_FINITE: "non_finite",
    STEP_BUDGET: "step_budget",
    TIME_BUDGET: "time_budget",
}


def simulate(
    case: CaseBatch,
    duration: float = 3.0,
    initial_velocity: float = 0.02,
    sample_rate: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    chunk: float = DEFAULT_CHUNK,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    max_steps: int | None = None,
    max_wall_time: float | None = None,
) -> SimulationResult | None:
    r"""Integrate equations (1)–(6) for one case.

    Parameters
    ----------
    case : CaseBatch
        One case (size 1).
    duration : float
        Physical time [s].
    initial_velocity : float
        ẏ_w at t = 0 [m/s]; y_w = y_r = ẏ_r = 0.
    sample_rate : float, optional
        Output rate [Hz]; default 20 √(k_w/m_w)/2π.
    rtol, atol : float
        Error control of the Dormand–Prince 8(5,3) steps (scaled as in Hairer's DOP853).
    chunk : float
        Spacing of the times the steps end on [s] (:data:`DEFAULT_CHUNK`).
    progress : callable, optional
        Called with the completed fraction after each round of at most
        :data:`ATTEMPTS_PER_CALL` step attempts.
    should_stop : callable, optional
        Polled after each such round; True stops the run and returns None.
    max_steps : int, optional
        Step attempts (accepted and rejected) the run may take; past them it ends with status
        ``"step_budget"``.
    max_wall_time : float, optional
        Wall time the run may take [s]; past it it ends with status ``"time_budget"``.

    Returns
    -------
    SimulationResult or None
        None when stopped.

    Notes
    -----
    .. math::

        m_w \ddot y_w + c_w \dot y_w + k_w y_w = -F_N \sin q - F_f \cos q,\quad
        m_r \ddot y_r + c_r \dot y_r + k_r y_r = F_N   \quad (1), (2)

    with F_N = k_H (y_w sin q − y_r) (3), F_f = d_w μ(ξ)(N + F_N) (4), the de Beer μ (5) and
    ξ = (V_c/cos θ_c + d_w ẏ_w / cos q)/V_0 (6), written once in
    :mod:`domain.equations_of_motion`.

    Examples
    --------
    Table 1 at the contact angle 0.16 rad squeals at 1102 Hz in the paper's simulation
    (§3.1, Fig. 6a):

    >>> from domain.parameters import MEEHAN2020_VISCOUS
    >>> run = simulate(CaseBatch.from_case(MEEHAN2020_VISCOUS), duration=1.5)
    >>> print(f"{run.frequency:.0f} Hz, settled: {run.settled}")
    1102 Hz, settled: True

    References
    ----------
    .. [1] Meehan (2020), eqs. (1)–(6), §3.
    """
    if case.wheel_mass.size != 1:
        raise ValueError("simulate takes one case; use simulate_batch for many")
    results = simulate_batch(
        case,
        duration,
        initial_velocity,
        sample_rate,
        rtol,
        atol,
        chunk,
        progress,
        should_stop,
        max_steps,
        max_wall_time,
    )
    return None if results is None else results[0]


def simulate_batch(
    case: CaseBatch,
    duration: float = 3.0,
    initial_velocity: float = 0.02,
    sample_rate: float | Array | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    chunk: float = DEFAULT_CHUNK,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    max_steps: int | None = None,
    max_wall_time: float | None = None,
    initial_displacement: ArrayLike | None = None,
) -> list[SimulationResult] | None:
    """Integrate every case of a batch, the cases in parallel over the cores.

    The same as :func:`simulate` case by case; returns None when stopped.
    ``initial_displacement`` (shape (n, 2), y_w and y_r [m]; default 0) starts the runs
    elsewhere than at rest, for instance at the steady sliding state of
    :attr:`domain.operating_point.OperatingPoint.static_displacement`, so that a small
    initial velocity is all that excites the modes.

    Examples
    --------
    Table 1 at 0.16 rad and two angles of attack: the larger creepage settles louder, while
    the smaller one, nearer the friction peak where the curve falls more steeply, grows faster:

    >>> from domain.parameters import MEEHAN2020_VISCOUS
    >>> batch = CaseBatch.from_case(MEEHAN2020_VISCOUS, angle_of_attack=[0.012, 0.016])
    >>> runs = simulate_batch(batch, duration=1.5)
    >>> [round(r.velocity_amplitude, 2) for r in runs], [round(r.growth_rate, 1) for r in runs]
    ([0.2, 0.28], [6.4, 5.0])
    """
    rate = run_sample_rate(case, duration, sample_rate)
    params = kernel_parameters(case)
    n = params.shape[0]
    sample_dt = 1.0 / rate
    n_samples = math.floor(duration * rate.max() + 1e-9) + 1
    counts = np.floor(duration * rate + 1e-9).astype(np.int64) + 1
    samples = np.empty((n, n_samples, N_CHANNELS))
    states = np.zeros((n, N_STATE))
    states[:, State.WHEEL_VELOCITY] = initial_velocity
    if initial_displacement is not None:
        origin = np.broadcast_to(np.asarray(initial_displacement, float).reshape(-1, 2), (n, 2))
        states[:, State.WHEEL_DISPLACEMENT] = origin[:, 0]
        states[:, State.RAIL_DISPLACEMENT] = origin[:, 1]
    d = State.DERIVATIVE
    for i in range(n):
        y = states[i]
        states[i, d : d + 4] = rhs(
            y[State.WHEEL_DISPLACEMENT],
            initial_velocity,
            y[State.RAIL_DISPLACEMENT],
            0.0,
            params[i],
        )
    # First step: a twentieth of the wheel period, refined at once by the error control.
    states[:, State.STEP] = 0.05 / np.sqrt(
        params[:, Param.WHEEL_STIFFNESS] / params[:, Param.WHEEL_MASS]
    )
    status = np.zeros(n, dtype=np.int64)
    # The chunk boundaries, summed as a run of its own would sum them: a run's steps end on
    # them, so a case steps alike alone and in a batch.
    edges = [min(duration, chunk)]
    while edges[-1] < duration:
        edges.append(min(duration, edges[-1] + chunk))
    boundaries = np.array(edges)
    next_boundary = np.zeros(n, dtype=np.int64)
    start = time.perf_counter()
    while True:
        going = (status == OK) & (next_boundary < boundaries.size)
        n_going = int(np.count_nonzero(going))
        if n_going == 0:
            break
        # A round of about ATTEMPTS_PER_CALL attempts per core, shared by the going runs:
        # rounds of equal work per run, so that they end together, and short enough that
        # a stop request or a budget is seen within a fraction of a second.
        attempts = max(1_000, ATTEMPTS_PER_CALL * numba.get_num_threads() // n_going)
        if n == 1:  # one run: no thread-pool dispatch
            _advance_run(
                states[0], boundaries, next_boundary, 0, sample_dt[0], params[0], rtol, atol,
                samples[0], status, min(attempts, ATTEMPTS_PER_CALL),
            )  # fmt: skip
        else:
            # Cases handed out one at a time (chunk size 1): a thread that is done takes the
            # next case instead of waiting for its fixed share's slowest.
            with PARALLEL_LOCK, numba.parallel_chunksize(1):
                _advance_round_parallel(
                    states, boundaries, next_boundary, sample_dt, params, rtol, atol,
                    samples, status, attempts,
                )  # fmt: skip
        status[status == PAUSED] = OK
        if progress is not None:
            reached = np.where(going & (status == OK), states[:, State.TIME], duration)
            progress(float(np.mean(np.minimum(reached, duration))) / duration)
        if should_stop is not None and should_stop():
            return None
        _check_budgets(states, status, max_steps, max_wall_time, start)
    elapsed = time.perf_counter() - start
    reached = states[:, State.NEXT_SAMPLE].astype(np.int64)
    for i in range(n):
        samples[i, reached[i] :] = np.nan  # not reached: a run that stopped early
    _derive(samples, params, reached)
    return [
        _measure(
            samples[i, : counts[i]],
            sample_dt[i],
            params[i],
            case,
            i,
            int(status[i]),
            int(states[i, State.STEPS]),
            int(states[i, State.REJECTED]),
            elapsed,
        )
        for i in range(n)
    ]


def _check_budgets(
    states: Array,
    status: NDArray[np.int64],
    max_steps: int | None,
    max_wall_time: float | None,
    start: float,
) -> None:
    """End the runs still going that have spent their step or wall-clock budget."""
    going = status == OK
    if max_steps is not None:
        attempts = states[:, State.STEPS] + states[:, State.REJECTED]
        status[going & (attempts > max_steps)] = STEP_BUDGET
    if max_wall_time is not None and time.perf_counter() - start > max_wall_time:
        status[status == OK] = TIME_BUDGET


def simulate_reference(
    batch: CaseBatch,
    duration: float = 3.0,
    initial_velocity: float = 0.02,
    rtol: float = 1e-10,
    atol: float = 1e-13,
) -> SimulationResult:
    """The same run as :func:`simulate` by SciPy's ``solve_ivp(method="DOP853")``.

    The cross-check of the engine: an independent integrator on the same equations of
    motion (the compiled right-hand side, called from Python once per stage), sampled at the
    same times and measured by the same function. Many times slower than :func:`simulate`.

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020_VISCOUS
    >>> batch = CaseBatch.from_case(MEEHAN2020_VISCOUS)
    >>> ref = simulate_reference(batch, duration=0.3, rtol=1e-8, atol=1e-11)
    >>> run = simulate(batch, duration=0.3)
    >>> bool(abs(run.history[-1, 1] - ref.history[-1, 1]) < 1e-6)
    True
    """
    from scipy.integrate import solve_ivp  # the engine itself never needs SciPy's integrator

    p = kernel_parameters(batch)[0]
    rate = float(run_sample_rate(batch, duration)[0])
    times = np.arange(math.floor(duration * rate + 1e-9) + 1) / rate

    def derivative(t: float, y: Array) -> tuple[float, float, float, float]:
        return rhs(y[0], y[1], y[2], y[3], p)

    start = time.perf_counter()
    solution = solve_ivp(
        derivative,
        (0.0, times[-1]),
        [0.0, initial_velocity, 0.0, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=atol,
        t_eval=times,
    )
    wall = time.perf_counter() - start
    samples = np.empty((times.size, N_CHANNELS))
    samples[:, :4] = solution.y.T
    _derive(samples[None], p[None], np.array([times.size]))
    status = OK if solution.success else STEP_TOO_SMALL
    return _measure(samples, 1.0 / rate, p, batch, 0, status, int(solution.nfev), 0, wall)


def measure_history(
    history: Array, sample_rate: float, case: CaseBatch, index: int = 0
) -> SimulationResult:
    """The squeal measures of a sampled history of case ``index`` (from any integrator).

    ``history`` has the :data:`CHANNELS` as columns, sampled from t = 0 at ``sample_rate``.
    The engine's own results are measured by this same function, so that a reference
    integration can be compared measure for measure.

    Examples
    --------
    A steady 0.1 m/s oscillation at 1000 Hz:

    >>> from domain.parameters import MEEHAN2020
    >>> rate = 20_000.0
    >>> t = np.arange(20_001) / rate
    >>> history = np.zeros((t.size, len(CHANNELS)))
    >>> history[:, CHANNELS.index("wheel_velocity")] = 0.1 * np.sin(2 * np.pi * 1000 * t)
    >>> m = measure_history(history, rate, CaseBatch.from_case(MEEHAN2020))
    >>> print(f"{m.velocity_amplitude:.4f} m/s, {m.frequency:.2f} Hz, {m.spl:.1f} dB")
    0.1000 m/s, 1000.00 Hz, 110.0 dB
    """
    params = kernel_parameters(case)[index]
    return _measure(
        np.asarray(history, float), 1.0 / sample_rate, params, case, index, OK, 0, 0, 0.0
    )


def _refined_extrema(v: Array, sign: float) -> tuple[Array, Array]:
    """Indices' refined positions and values of the local maxima of ``sign * v`` (parabola
    through the three samples around each)."""
    w = sign * v
    i = np.flatnonzero((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:])) + 1
    a, b, c = w[i - 1], w[i], w[i + 1]
    denom = a - 2 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(denom != 0, 0.5 * (a - c) / denom, 0.0)
    shift = np.clip(shift, -0.5, 0.5)
    value = b - 0.25 * (a - c) * shift
    position: Array = i.astype(float) + shift
    return position, sign * value


def _measure(
    samples: Array,
    dt: float,
    p: Array,
    case: CaseBatch,
    index: int,
    status: int,
    steps: int,
    rejected: int,
    wall_time: float,
) -> SimulationResult:
    valid = np.isfinite(samples[:, 1])
    samples = samples[valid] if not valid.all() else samples
    t = np.arange(samples.shape[0]) * dt
    v = samples[:, 1]
    nan = float("nan")
    period = 2 * np.pi / math.sqrt(p[Param.WHEEL_STIFFNESS] / p[Param.WHEEL_MASS])
    first_cycle = t >= period
    xi = samples[first_cycle, 6] if first_cycle.any() else samples[:, 6]
    spl_offset = float(case.spl_offset.ravel()[index])
    xi_c = float(case.critical_creep.ravel()[index])
    min_xi, max_xi = (float(xi.min()), float(xi.max())) if xi.size else (nan, nan)
    nominal_sign = 1.0 if p[Param.NOMINAL_CREEPAGE] >= 0 else -1.0
    reverse = bool(xi.size and (nominal_sign * xi).min() < -xi_c)
    contact_loss = bool(np.any(p[Param.NORMAL_LOAD] + samples[:, 4] < 0))
    peaks_at, peaks = _refined_extrema(v, 1.0)
    troughs_at, troughs = _refined_extrema(v, -1.0)
    cycles = min(peaks.size, troughs.size)
    base: dict[str, Any] = dict(
        time=t,
        history=samples,
        steps=steps,
        rejected_steps=rejected,
        status=_STATUS.get(status, "error"),
        wall_time=wall_time,
        min_creepage=min_xi,
        max_creepage=max_xi,
        reverse_sliding=reverse,
        contact_loss=contact_loss,
    )
    if cycles < 8:
        return SimulationResult(
            velocity_amplitude=nan,
            spl=nan,
            frequency=nan,
            growth_rate=nan,
            time_to_steady=nan,
            peak_velocity=nan,
            trough_velocity=nan,
            settled=False,
            **base,
        )
    peaks_at, peaks = peaks_at[:cycles], peaks[:cycles]
    troughs_at, troughs = troughs_at[:cycles], troughs[:cycles]
    cycle_time = 0.5 * (peaks_at + troughs_at) * dt
    cycle_amplitude = 0.5 * (peaks - troughs)
    # The final settled cycles: the last 10 % of the run, at least 10 cycles.
    window = max(10, cycles // 10)
    final = slice(cycles - window, cycles)
    amplitude = float(0.5 * (peaks[final].mean() - troughs[final].mean()))
    tail = cycle_amplitude[final]
    settled = bool(np.ptp(tail) <= 0.01 * max(abs(amplitude), 1e-300))
    # Frequency from upward crossings of the final window's mean, linearly interpolated.
    start = int(peaks_at[cycles - window]) if window < cycles else 0
    seg = v[start:] - v[start:].mean()
    up = np.flatnonzero((seg[:-1] < 0) & (seg[1:] >= 0))
    if up.size >= 2:
        crossing = up + seg[up] / (seg[up] - seg[up + 1])
        frequency = float((up.size - 1) / ((crossing[-1] - crossing[0]) * dt))
    else:
        frequency = nan
    growth = _growth_rate(cycle_time, cycle_amplitude, amplitude, period)
    reached = np.flatnonzero(cycle_amplitude >= 0.9 * amplitude)
    time_to_steady = float(cycle_time[reached[0]]) if reached.size else nan
    return SimulationResult(
        velocity_amplitude=amplitude,
        spl=float(sound_pressure_level(amplitude, spl_offset)),
        frequency=frequency,
        growth_rate=growth,
        time_to_steady=time_to_steady,
        peak_velocity=float(peaks[final].max()),
        trough_velocity=float(troughs[final].min()),
        settled=settled,
        **base,
    )


def _growth_rate(times: Array, amplitude: Array, steady: float, period: float) -> float:
    """Least-squares slope of ln(amplitude) over the exponential phase [1/s].

    The phase starts after the initial transient (10 wheel periods) and ends where the
    amplitude first reaches a third of its steady value; a decaying run is fitted whole.
    """
    start = np.flatnonzero(times >= 10 * period)
    if start.size == 0:
        return float("nan")
    a = amplitude[start[0] :]
    tt = times[start[0] :]
    if a.size and a[-1] > a[0]:
        above = np.flatnonzero(a >= steady / 3)
        end = above[0] if above.size else a.size
        a, tt = a[:end], tt[:end]
    ok = a > 0
    if ok.sum() < 5:
        return float("nan")
    # Closed-form least squares (no LAPACK call, whose thread pool would then spin).
    x = tt[ok] - tt[ok].mean()
    z = np.log(a[ok])
    return float(np.dot(x, z - z.mean()) / np.dot(x, x))


__all__ = [
    "CHANNELS",
    "MAX_DURATION",
    "MAX_SAMPLES",
    "MIN_SAMPLES_PER_PERIOD",
    "SAMPLES_PER_PERIOD",
    "SimulationInputError",
    "SimulationResult",
    "State",
    "check_case",
    "default_sample_rate",
    "estimated_attempts",
    "kernel_parameters",
    "measure_history",
    "run_sample_rate",
    "simulate",
    "simulate_batch",
    "simulate_reference",
    "wheel_frequency",
]
