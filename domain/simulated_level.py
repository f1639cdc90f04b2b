"""Squeal levels from the nonlinear simulation where the energy balance (23) gives none.

(23) has no bounded amplitude for every squealing case: not in the slip region, not where
R ≤ −π, not where the closed form (19) calls the case stable while the operating point
squeals, and its amplitude under stiffness coupling can lie beyond the creep model. There the
time-domain engine (:mod:`domain.simulation`) integrates (1)–(6) until the limit cycle
settles, and its amplitude is the level.

Bounded: at most ``max_cases`` runs, each at most ``max_duration`` of physical time and
:data:`SAMPLE_BUDGET` samples in memory at once, all within one wall-clock budget.
"""

from __future__ import annotations

import math
import time
from dataclasses import fields, replace

import numpy as np
from numpy.typing import NDArray

from domain.amplitude import sound_pressure_level
from domain.batch import CaseBatch
from domain.coupling import Regime
from domain.prediction import AmplitudeSource, ScopeWarning, SquealPrediction
from domain.simulation import (
    MAX_DURATION,
    MAX_SAMPLES,
    MIN_SAMPLES_PER_PERIOD,
    SimulationResult,
    integrable,
    simulate_batch,
    wheel_frequency,
)

#: Growth e-folds a run lasts: from the engine's 0.02 m/s start, e⁶ ≈ 400 times louder, past
#: any limit cycle of the model, with the settling after it.
GROWTH_E_FOLDS = 6.0
#: Least run [wheel periods]: the measures need settled cycles after the growth.
MIN_PERIODS = 1000
#: Initial wheel velocity of a run [m/s] (the engine's default).
INITIAL_VELOCITY = 0.02
#: Samples per period of the fastest of the wheel and the squealing mode (the measures refine
#: peaks by a parabola through three samples).
SAMPLES_PER_PERIOD = 10
#: Samples held in memory at once (a 7-channel history of float64: 56 bytes a sample), so
#: that runs go to the engine in groups whose histories fit about 220 MB.
SAMPLE_BUDGET = 4_000_000
#: Relative change of the mean wheel-velocity peak between the last two tenths of a run
#: below which its level is steady.
STEADY_CHANGE = 0.02


def needs_simulation(prediction: SquealPrediction) -> NDArray[np.bool_]:
    """Squealing cases without a level from (23), or whose level (23) places beyond the
    bilinear creep model under stiffness coupling."""
    result: NDArray[np.bool_] = prediction.squeal & (_no_level(prediction) | _beyond(prediction))
    return result


def _no_level(p: SquealPrediction) -> NDArray[np.bool_]:
    result: NDArray[np.bool_] = p.amplitude_source == AmplitudeSource.NONE
    return result


def _beyond(p: SquealPrediction) -> NDArray[np.bool_]:
    result: NDArray[np.bool_] = (p.regime == Regime.STIFFNESS_COUPLING) & ~p.within_creep_model
    return result


def steady(run: SimulationResult) -> bool:
    """The run's level is its limit cycle's: the engine's 1 % criterion, or (a cycle that
    beats, as under stiffness coupling) the mean wheel-velocity peak of its last tenth within
    STEADY_CHANGE of the tenth before."""
    if run.status != "ok" or not math.isfinite(run.velocity_amplitude):
        return False
    if run.settled:
        return True
    v = run.history[:, 1]
    inner = v[1:-1]
    peaks = np.flatnonzero((inner > v[:-2]) & (inner >= v[2:])) + 1
    tenth = v.size // 10
    last = v[peaks[peaks >= v.size - tenth]]
    before = v[peaks[(peaks >= v.size - 2 * tenth) & (peaks < v.size - tenth)]]
    if last.size < 5 or before.size < 5:
        return False
    return bool(abs(last.mean() / before.mean() - 1) <= STEADY_CHANGE)


def with_simulated_levels(
    prediction: SquealPrediction,
    case: CaseBatch,
    max_cases: int,
    max_duration: float,
    max_wall_time: float,
) -> SquealPrediction:
    """The prediction with a simulated level for the cases that need one
    (:func:`needs_simulation`), the first ``max_cases`` the engine can run in batch order.

    Parameters
    ----------
    prediction : SquealPrediction
        Of the one-dimensional batch ``case``.
    case : CaseBatch
    max_cases : int
        Most cases simulated; the others without a level are flagged
        :attr:`ScopeWarning.LEVEL_NOT_SIMULATED`.
    max_duration : float
        Longest run [s]. A case whose growth is too slow to settle within it is not run
        (:attr:`ScopeWarning.SIMULATION_UNSETTLED`).
    max_wall_time : float
        Wall-clock budget of all the runs together [s].

    Returns
    -------
    SquealPrediction
        ``velocity_amplitude``, ``spl`` and ``amplitude_source`` (SIMULATION) where a run
        reached a steady level (:func:`steady`). A case the engine cannot run (an angle of
        π/2, more samples than it takes, or bilinear slopes, which it does not integrate) is
        flagged :attr:`ScopeWarning.SIMULATION_REFUSED`; one that did not settle
        :attr:`ScopeWarning.SIMULATION_UNSETTLED`. Either keeps (23)'s level where it had one.

    Examples
    --------
    The paper's stiffness-coupling case (§3.2), where (23) has no bounded amplitude:

    >>> from domain.parameters import MEEHAN2020_STIFFNESS
    >>> from domain.prediction import predict
    >>> batch = CaseBatch.from_case(MEEHAN2020_STIFFNESS)
    >>> p = with_simulated_levels(predict(batch), batch, 4, 3.0, 30.0)
    >>> AmplitudeSource(int(p.amplitude_source[0])).name, round(float(p.spl[0]), 1)
    ('SIMULATION', 122.0)
    """
    amplitude = prediction.velocity_amplitude.copy()
    spl = prediction.spl.copy()
    source = prediction.amplitude_source.copy()
    warnings = prediction.warnings.copy()
    W = ScopeWarning

    wheel = wheel_frequency(case).ravel()
    # The squealing mode may be faster than the wheel's own: sample for the faster.
    fastest = np.maximum(wheel, prediction.frequency)
    with np.errstate(divide="ignore", invalid="ignore"):
        duration = np.maximum(GROWTH_E_FOLDS / prediction.growth_rate, MIN_PERIODS / wheel)
    rate = np.maximum(
        MIN_SAMPLES_PER_PERIOD * wheel,
        np.minimum(SAMPLES_PER_PERIOD * fastest, MAX_SAMPLES / np.minimum(duration, max_duration)),
    )
    bilinear = ~np.isnan(case.slip_slope) & ~np.isnan(case.sliding_slope)
    wanted = needs_simulation(prediction)
    refused = wanted & (
        ~integrable(case) | bilinear | (np.minimum(duration, max_duration) * rate > MAX_SAMPLES)
    )
    too_slow = wanted & ~refused & (duration > min(max_duration, MAX_DURATION))
    candidates = np.flatnonzero(wanted & ~refused & ~too_slow)
    chosen, skipped = candidates[:max_cases], candidates[max_cases:]
    warnings[refused] |= W.SIMULATION_REFUSED
    warnings[too_slow] |= W.SIMULATION_UNSETTLED
    warnings[skipped[_no_level(prediction)[skipped]]] |= W.LEVEL_NOT_SIMULATED

    started = time.perf_counter()
    for group in _groups(chosen, duration, rate):
        remaining = max_wall_time - (time.perf_counter() - started)
        runs = None
        if remaining > 0:
            runs = simulate_batch(
                _take(case, group),
                duration=float(duration[group].max()),
                initial_velocity=INITIAL_VELOCITY,
                sample_rate=rate[group],
                max_wall_time=remaining,
            )
        for k, i in enumerate(group.tolist()):
            run = runs[k] if runs is not None else None
            if run is not None and steady(run):
                amplitude[i] = run.velocity_amplitude
                spl[i] = sound_pressure_level(run.velocity_amplitude, case.spl_offset[i])
                source[i] = AmplitudeSource.SIMULATION
            else:
                warnings[i] |= W.SIMULATION_UNSETTLED
    return replace(
        prediction,
        velocity_amplitude=amplitude,
        spl=spl,
        amplitude_source=source,
        warnings=warnings,
    )


def _groups(
    chosen: NDArray[np.intp], duration: NDArray[np.float64], rate: NDArray[np.float64]
) -> list[NDArray[np.intp]]:
    """The chosen cases in batch order, grouped so that each group's histories (at the
    group's longest duration) hold at most SAMPLE_BUDGET samples (a case alone may hold up to
    MAX_SAMPLES)."""
    groups: list[list[int]] = []
    for i in chosen.tolist():
        group = groups[-1] if groups else None
        if group is not None:
            longest = max(float(duration[j]) for j in [*group, i])
            if longest * sum(float(rate[j]) for j in [*group, i]) <= SAMPLE_BUDGET:
                group.append(i)
                continue
        groups.append([i])
    return [np.array(g, dtype=np.intp) for g in groups]


def _take(case: CaseBatch, index: NDArray[np.intp]) -> CaseBatch:
    return CaseBatch(**{f.name: getattr(case, f.name)[index] for f in fields(case)})
