"""Nonlinear time-domain squeal simulation of Meehan (2020) §2.1, equations (1)–(6).

A compiled (numba) adaptive Dormand–Prince 8(5,3) integrator with its 7th-order dense output
at the requested sample rate, advanced in chunks of physical time so that a caller can report
progress and stop a run between chunks; a batch of cases runs in parallel over the cores.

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
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from domain._dop853_kernel import attempt, dense
from domain._squeal_ode import (
    _COSQ,
    _CR,
    _CW,
    _DW,
    _INV_MR,
    _INV_MW,
    _KH,
    _KR,
    _KW,
    _KZ3,
    _MR,
    _MUS,
    _MW,
    _N,
    _SINQ,
    _U_PER_XI,
    _V0,
    _XI0,
    _XI_PER_V,
    N_PARAMS,
    friction,
    rhs,
)
from domain.amplitude import sound_pressure_level
from domain.prediction import SquealCase

Array = NDArray[np.float64]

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
#: Physical time advanced between progress reports and stop checks [s].
DEFAULT_CHUNK = 0.05

_SAFETY = 0.9
_EPS = float(np.finfo(float).eps)
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0

# Kernel status codes: OK means the chunk reached its stop time.
OK, STEP_TOO_SMALL, NON_FINITE = 0, 1, 2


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
            f_n = p[_KH] * (row[0] * p[_SINQ] - row[2])
            xi = p[_XI0] + p[_XI_PER_V] * row[1]
            row[4] = f_n
            row[5] = p[_DW] * friction(xi, p) * (p[_N] + f_n)
            row[6] = xi


@numba.njit(cache=True, fastmath={"contract"})
def _advance(
    state: NDArray[np.float64],  # (y(4), f(4), t, h, next sample, steps, rejected, error)
    t_stop: float,
    sample_dt: float,
    p: NDArray[np.float64],
    rtol: float,
    atol: float,
    samples: NDArray[np.float64],
) -> int:
    """Advance one run to ``t_stop``, writing every sample time passed into ``samples``.

    Hairer's DOP853 step-size control (as SciPy's ``DOP853``) around the unrolled step of
    :mod:`domain._dop853_kernel`; samples come from the 7th-order dense output.
    """
    y0, y1, y2, y3 = state[0], state[1], state[2], state[3]
    f0, f1, f2, f3 = state[4], state[5], state[6], state[7]
    t = state[8]
    h_abs = state[9]
    k_next = int(state[10])
    steps = state[11]
    rejected = state[12]
    n_samples = samples.shape[0]
    K = np.empty((16, 4))
    F = np.empty((7, 4))
    yv = np.empty(4)
    status = OK
    error_before = state[13]
    while t < t_stop:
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
            d = (n0 - y0, n1 - y1, n2 - y2, n3 - y3)
            fo = (f0, f1, f2, f3)
            fn = (g0, g1, g2, g3)
            for j in range(4):
                F[0, j] = d[j]
                F[1, j] = h * fo[j] - d[j]
                F[2, j] = 2.0 * d[j] - h * (fn[j] + fo[j])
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
    state[0], state[1], state[2], state[3] = y0, y1, y2, y3
    state[4], state[5], state[6], state[7] = f0, f1, f2, f3
    state[8] = t
    state[9] = h_abs
    state[10] = k_next
    state[11] = steps
    state[12] = rejected
    state[13] = error_before
    return status


@numba.njit(cache=True, parallel=True, fastmath={"contract"})
def _advance_batch(
    states: NDArray[np.float64],
    t_stop: float,
    sample_dt: NDArray[np.float64],
    params: NDArray[np.float64],
    rtol: float,
    atol: float,
    samples: NDArray[np.float64],
    status: NDArray[np.int64],
) -> None:
    for i in numba.prange(states.shape[0]):
        if status[i] == OK:
            status[i] = _advance(states[i], t_stop, sample_dt[i], params[i], rtol, atol, samples[i])


def kernel_parameters(case: SquealCase) -> Array:
    """The kernel's parameter rows, shape (n, 19), of a one-dimensional batch.

    Raises
    ------
    ValueError
        Where cos q or cos θ_c vanishes: the creepage (6) divides by both.
    """
    c = case
    if np.any(np.cos(c.mode_angle) <= 1e-9) or np.any(np.cos(c.contact_angle) <= 1e-9):
        raise ValueError("the simulation needs mode and contact angles below π/2")
    p = np.empty((c.wheel_mass.size, N_PARAMS))
    p[:, _MW] = c.wheel_mass.ravel()
    p[:, _CW] = c.wheel_damping.ravel()
    p[:, _KW] = c.wheel_stiffness.ravel()
    p[:, _MR] = c.rail_mass.ravel()
    p[:, _CR] = c.rail_damping.ravel()
    p[:, _KR] = c.rail_stiffness.ravel()
    p[:, _KH] = c.contact_stiffness.ravel()
    p[:, _SINQ] = np.sin(c.mode_angle).ravel()
    p[:, _COSQ] = np.cos(c.mode_angle).ravel()
    p[:, _DW] = c.sliding_direction.ravel()
    p[:, _N] = c.normal_load.ravel()
    p[:, _MUS] = c.static_friction.ravel()
    p[:, _KZ3] = c.contact_parameter.ravel()
    p[:, _V0] = c.rolling_speed.ravel()
    p[:, _XI0] = (c.angle_of_attack / np.cos(c.contact_angle)).ravel()
    p[:, _INV_MW] = 1.0 / p[:, _MW]
    p[:, _INV_MR] = 1.0 / p[:, _MR]
    p[:, _XI_PER_V] = p[:, _DW] / (p[:, _COSQ] * p[:, _V0])
    p[:, _U_PER_XI] = p[:, _KZ3] / p[:, _N]
    return p


#: Default output rate in samples per period of the bare wheel mode (the paper's, §3).
SAMPLES_PER_PERIOD = 20


def wheel_frequency(case: SquealCase) -> Array:
    """Natural frequency of the bare wheel mode, √(k_w/m_w)/2π [Hz]."""
    result: Array = np.sqrt(case.wheel_stiffness / case.wheel_mass) / (2 * np.pi)
    return result


def default_sample_rate(case: SquealCase) -> Array:
    """:data:`SAMPLES_PER_PERIOD` samples per period of the bare wheel mode [Hz]."""
    result: Array = SAMPLES_PER_PERIOD * wheel_frequency(case)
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
        ``"ok"``, ``"step_too_small"`` or ``"non_finite"`` (the run diverged).
    cpu_time : float
        Wall time of the integration [s].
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
    cpu_time: float

    def channel(self, name: str) -> Array:
        result: Array = self.history[:, CHANNELS.index(name)]
        return result


_STATUS = {OK: "ok", STEP_TOO_SMALL: "step_too_small", NON_FINITE: "non_finite"}


def simulate(
    case: SquealCase,
    duration: float = 3.0,
    initial_velocity: float = 0.02,
    sample_rate: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    chunk: float = DEFAULT_CHUNK,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> SimulationResult | None:
    r"""Integrate equations (1)–(6) for one case.

    Parameters
    ----------
    case : SquealCase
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
        Physical time between calls of ``progress`` and ``should_stop`` [s].
    progress : callable, optional
        Called with the completed fraction after each chunk.
    should_stop : callable, optional
        Polled after each chunk; True stops the run and returns None.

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
    ξ = (V_c/cos θ_c + d_w ẏ_w / cos q)/V_0 (6).

    References
    ----------
    .. [1] Meehan (2020), eqs. (1)–(6), §3.
    """
    if case.wheel_mass.size != 1:
        raise ValueError("simulate takes one case; use simulate_batch for many")
    results = simulate_batch(
        case, duration, initial_velocity, sample_rate, rtol, atol, chunk, progress, should_stop
    )
    return None if results is None else results[0]


def simulate_batch(
    case: SquealCase,
    duration: float = 3.0,
    initial_velocity: float = 0.02,
    sample_rate: float | Array | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    chunk: float = DEFAULT_CHUNK,
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> list[SimulationResult] | None:
    """Integrate every case of a batch, the cases in parallel over the cores.

    The same as :func:`simulate` case by case; returns None when stopped.
    """
    if duration <= 0 or not math.isfinite(duration):
        raise ValueError("duration must be positive and finite")
    params = kernel_parameters(case)
    n = params.shape[0]
    rate = (
        default_sample_rate(case).ravel()
        if sample_rate is None
        else np.broadcast_to(np.asarray(sample_rate, float), (n,))
    )
    sample_dt = 1.0 / rate
    n_samples = math.floor(duration * rate.max() + 1e-9) + 1
    counts = np.floor(duration * rate + 1e-9).astype(np.int64) + 1
    samples = np.empty((n, n_samples, N_CHANNELS))
    states = np.zeros((n, 14))
    states[:, 1] = initial_velocity
    for i in range(n):
        states[i, 4:8] = rhs(states[i, 0], states[i, 1], states[i, 2], states[i, 3], params[i])
    # First step: a twentieth of the wheel period, refined at once by the error control.
    states[:, 9] = 0.05 / np.sqrt(params[:, _KW] / params[:, _MW])
    status = np.zeros(n, dtype=np.int64)
    start = time.perf_counter()
    t = 0.0
    while t < duration:
        t = min(duration, t + chunk)
        if n == 1:  # one run: no thread-pool dispatch per chunk
            if status[0] == OK:
                status[0] = _advance(states[0], t, sample_dt[0], params[0], rtol, atol, samples[0])
        else:
            _advance_batch(states, t, sample_dt, params, rtol, atol, samples, status)
        if progress is not None:
            progress(t / duration)
        if should_stop is not None and should_stop():
            return None
        if np.all(status != OK):
            break
    elapsed = time.perf_counter() - start
    reached = states[:, 10].astype(np.int64)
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
            int(states[i, 11]),
            int(states[i, 12]),
            elapsed / n,
        )
        for i in range(n)
    ]


def measure_history(
    history: Array, sample_rate: float, case: SquealCase, index: int = 0
) -> SimulationResult:
    """The squeal measures of a sampled history of case ``index`` (from any integrator).

    ``history`` has the :data:`CHANNELS` as columns, sampled from t = 0 at ``sample_rate``.
    The engine's own results are measured by this same function, so that a reference
    integration can be compared measure for measure.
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
    case: SquealCase,
    index: int,
    status: int,
    steps: int,
    rejected: int,
    cpu_time: float,
) -> SimulationResult:
    valid = np.isfinite(samples[:, 1])
    samples = samples[valid] if not valid.all() else samples
    t = np.arange(samples.shape[0]) * dt
    v = samples[:, 1]
    nan = float("nan")
    period = 2 * np.pi / math.sqrt(p[_KW] / p[_MW])
    first_cycle = t >= period
    xi = samples[first_cycle, 6] if first_cycle.any() else samples[:, 6]
    spl_offset = float(case.spl_offset.ravel()[index])
    xi_c = float(case.critical_creep.ravel()[index])
    min_xi, max_xi = (float(xi.min()), float(xi.max())) if xi.size else (nan, nan)
    nominal_sign = 1.0 if p[_XI0] >= 0 else -1.0
    reverse = bool(xi.size and (nominal_sign * xi).min() < -xi_c)
    contact_loss = bool(np.any(p[_N] + samples[:, 4] < 0))
    peaks_at, peaks = _refined_extrema(v, 1.0)
    troughs_at, troughs = _refined_extrema(v, -1.0)
    cycles = min(peaks.size, troughs.size)
    base: dict[str, Any] = dict(
        time=t,
        history=samples,
        steps=steps,
        rejected_steps=rejected,
        status=_STATUS.get(status, "error"),
        cpu_time=cpu_time,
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
    "SAMPLES_PER_PERIOD",
    "SimulationResult",
    "default_sample_rate",
    "kernel_parameters",
    "measure_history",
    "simulate",
    "simulate_batch",
    "wheel_frequency",
]
