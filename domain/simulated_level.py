"""Squeal levels from the nonlinear simulation where the energy balance (23) gives none.

(23) has no bounded amplitude for every squealing case: not in the slip region, not where
R ≤ −π, not where the closed form (19) calls the case stable while the operating point
squeals, and its amplitude under stiffness coupling can lie beyond the creep model. There the
time-domain engine (:mod:`domain.simulation`) integrates (1)–(6) until the limit cycle
settles and its amplitude is the level.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
from numpy.typing import NDArray

from domain.amplitude import sound_pressure_level
from domain.batch import CaseBatch
from domain.coupling import Regime
from domain.prediction import AmplitudeSource, ScopeWarning, SquealPrediction
from domain.simulation import MAX_DURATION, simulate_batch

#: Growth e-folds a run lasts: from the engine's 0.02 m/s start, e⁶ ≈ 400 times louder, past
#: any limit cycle of the model, with the settling after it.
GROWTH_E_FOLDS = 6.0
#: Least run [wheel periods]: the measures need settled cycles after the growth.
MIN_PERIODS = 1000
#: Initial wheel velocity of a run [m/s] (the engine's default).
INITIAL_VELOCITY = 0.02


def needs_simulation(prediction: SquealPrediction) -> NDArray[np.bool_]:
    """Squealing cases without a level from (23), or whose level (23) places beyond the
    bilinear creep model under stiffness coupling."""
    no_level = prediction.amplitude_source == AmplitudeSource.NONE
    beyond = (prediction.regime == Regime.STIFFNESS_COUPLING) & ~prediction.within_creep_model
    result: NDArray[np.bool_] = prediction.squeal & (no_level | beyond)
    return result


def run_duration(growth_rate: float, wheel_frequency: float, longest: float) -> float:
    """Physical time [s] for a run growing at ``growth_rate`` [1/s] to settle: GROWTH_E_FOLDS
    e-folds or MIN_PERIODS wheel periods, whichever is longer, at most ``longest``.

    Examples
    --------
    >>> round(run_duration(5.0, 1100.0, 10.0), 3), run_duration(0.1, 1100.0, 10.0)
    (1.2, 10.0)
    """
    wanted = max(GROWTH_E_FOLDS / growth_rate, MIN_PERIODS / wheel_frequency)
    return min(wanted, longest, MAX_DURATION)


def with_simulated_levels(
    prediction: SquealPrediction,
    case: CaseBatch,
    max_cases: int,
    max_duration: float,
    max_wall_time: float | None = None,
) -> SquealPrediction:
    """The prediction with a simulated level for every case that needs one
    (:func:`needs_simulation`), the first ``max_cases`` of them in batch order.

    Parameters
    ----------
    prediction : SquealPrediction
        Of the one-dimensional batch ``case``.
    case : CaseBatch
    max_cases : int
        Most cases simulated; the others keep no level, flagged
        :attr:`ScopeWarning.LEVEL_NOT_SIMULATED`.
    max_duration : float
        Longest run [s]: one all the chosen cases share, set by the slowest growth.
    max_wall_time : float, optional
        The engine's wall-clock budget for the whole batch [s].

    Returns
    -------
    SquealPrediction
        ``velocity_amplitude``, ``spl`` and ``amplitude_source`` (SIMULATION) where a run
        settled (the engine's criterion, or 90 % of its final level within the first half of
        the run); :attr:`ScopeWarning.SIMULATION_UNSETTLED` where it did not, which keeps no
        level.

    Examples
    --------
    The paper's stiffness-coupling case (§3.2), where (23) has no bounded amplitude:

    >>> from domain.parameters import MEEHAN2020_STIFFNESS
    >>> from domain.prediction import predict
    >>> batch = CaseBatch.from_case(MEEHAN2020_STIFFNESS)
    >>> p = with_simulated_levels(predict(batch), batch, max_cases=4, max_duration=3.0)
    >>> AmplitudeSource(int(p.amplitude_source[0])).name, round(float(p.spl[0]), 1)
    ('SIMULATION', 121.9)
    """
    wanted = np.flatnonzero(needs_simulation(prediction))
    chosen, skipped = wanted[:max_cases], wanted[max_cases:]
    amplitude = prediction.velocity_amplitude.copy()
    spl = prediction.spl.copy()
    source = prediction.amplitude_source.copy()
    warnings = prediction.warnings.copy()
    warnings[skipped] |= ScopeWarning.LEVEL_NOT_SIMULATED
    if chosen.size:
        wheel = np.sqrt(case.wheel_stiffness / case.wheel_mass) / (2 * math.pi)
        duration = max(
            run_duration(float(prediction.growth_rate[i]), float(wheel[i]), max_duration)
            for i in chosen
        )
        runs = simulate_batch(
            _take(case, chosen),
            duration=duration,
            initial_velocity=INITIAL_VELOCITY,
            max_wall_time=max_wall_time,
        )
        assert runs is not None  # no stop callback
        for i, run in zip(chosen.tolist(), runs, strict=True):
            level = run.velocity_amplitude
            # Settled: the engine's 1 % criterion, or (a limit cycle that beats, as under
            # stiffness coupling) 90 % of the final level reached in the run's first half.
            steady = run.settled or run.time_to_steady <= duration / 2
            if run.status == "ok" and steady and math.isfinite(level):
                amplitude[i] = level
                spl[i] = sound_pressure_level(level, case.spl_offset[i])
                source[i] = AmplitudeSource.SIMULATION
            else:
                amplitude[i], spl[i], source[i] = math.nan, math.nan, AmplitudeSource.NONE
                warnings[i] |= ScopeWarning.SIMULATION_UNSETTLED
    return replace(
        prediction,
        velocity_amplitude=amplitude,
        spl=spl,
        amplitude_source=source,
        warnings=warnings,
    )


def _take(case: CaseBatch, index: NDArray[np.intp]) -> CaseBatch:
    return CaseBatch(**{f.name: getattr(case, f.name)[index] for f in fields(case)})
