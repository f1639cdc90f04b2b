"""Simulation requests: validation before a job exists, and the run behind a job."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic import ValidationError

from domain.prediction import SquealCase
from domain.simulation import (
    CHANNELS,
    SAMPLES_PER_PERIOD,
    SimulationResult,
    simulate,
    wheel_frequency,
)
from service import cases
from service.problems import ProblemError, from_validation_errors
from service.schemas import Case, SimulationRequest, SimulationSettings

#: Most samples a run may hold (7 channels of float64: about 110 MB).
MAX_SAMPLES = 2_000_000
#: Least samples per period of the bare wheel mode for the measures to hold.
MIN_SAMPLES_PER_PERIOD = 8


def _field_error(field: str, message: str) -> ProblemError:
    return ProblemError(
        422, f"{field}: {message}", [{"field": field, "message": message, "type": "value_error"}]
    )


def prepare(body: bytes) -> dict[str, Any]:
    """Validate a POST /simulate body completely; the job request to store.

    The stored request holds the case with its preset applied, so that a job never depends
    on a preset's later values.
    """
    try:
        request = SimulationRequest.model_validate_json(body)
    except ValidationError as exc:
        raise from_validation_errors(exc.errors()) from None
    case = Case.model_validate(request.model_dump(exclude={"simulation"}))
    batch = cases.resolve([case])
    settings = request.simulation or SimulationSettings()
    if np.cos(batch.contact_angle[0]) <= 1e-9:
        raise _field_error("contact.angle", "the simulation needs a contact angle below π/2")
    if np.cos(batch.mode_angle[0]) <= 1e-9:
        raise _field_error("wheel.mode_angle", "the simulation needs a mode angle below π/2")
    natural = float(wheel_frequency(batch)[0])
    rate = (
        settings.sample_rate if settings.sample_rate is not None else SAMPLES_PER_PERIOD * natural
    )
    if rate < MIN_SAMPLES_PER_PERIOD * natural:
        raise _field_error(
            "simulation.sample_rate",
            f"at least {MIN_SAMPLES_PER_PERIOD} "
            f"samples per wheel period are needed: >= "
            f"{MIN_SAMPLES_PER_PERIOD * natural:.6g} Hz",
        )
    if settings.duration * rate > MAX_SAMPLES:
        raise _field_error(
            "simulation.sample_rate", f"duration x sample_rate exceeds {MAX_SAMPLES:,} samples"
        )
    return {
        "case": cases.merged_case(case),
        "simulation": {**settings.model_dump(), "sample_rate": rate},
    }


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def decimate(result: SimulationResult, max_points: int) -> np.ndarray[Any, Any]:
    """Sample indices that keep each bucket's wheel-velocity minimum and maximum, so that a
    plot of the decimated history keeps the squeal envelope."""
    n = result.time.size
    if n <= max_points:
        return np.arange(n)
    buckets = max(1, (max_points - 2) // 2)
    size = math.ceil(n / buckets)
    v = np.full(buckets * size, np.nan)
    v[:n] = result.channel("wheel_velocity")
    rows = v.reshape(buckets, size)
    valid = ~np.all(np.isnan(rows), axis=1)
    base = np.arange(buckets)[valid] * size
    lo = base + np.nanargmin(rows[valid], axis=1)
    hi = base + np.nanargmax(rows[valid], axis=1)
    return np.unique(np.concatenate([[0, n - 1], lo, hi]))


def outcome(result: SimulationResult, sample_rate: float, max_points: int) -> dict[str, Any]:
    keep = decimate(result, max_points)
    history = {"time": result.time[keep].tolist()}
    for j, name in enumerate(CHANNELS):
        history[name] = result.history[keep, j].tolist()
    return {
        "velocity_amplitude": _finite(result.velocity_amplitude),
        "spl": _finite(result.spl),
        "frequency": _finite(result.frequency),
        "growth_rate": _finite(result.growth_rate),
        "time_to_steady": _finite(result.time_to_steady),
        "peak_velocity": _finite(result.peak_velocity),
        "trough_velocity": _finite(result.trough_velocity),
        "min_creepage": _finite(result.min_creepage),
        "max_creepage": _finite(result.max_creepage),
        "reverse_sliding": result.reverse_sliding,
        "contact_loss": result.contact_loss,
        "settled": result.settled,
        "sample_rate": sample_rate,
        "steps": result.steps,
        "rejected_steps": result.rejected_steps,
        "cpu_time": result.cpu_time,
        "history": history,
    }


def request_case(request: dict[str, Any]) -> SquealCase:
    return cases.resolve([Case.model_validate(request["case"])])


def run_request(
    request: dict[str, Any],
    progress: Callable[[float], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, Any] | None:
    """Run a stored job request; None when stopped."""
    sim = request["simulation"]
    result = simulate(
        request_case(request),
        duration=sim["duration"],
        initial_velocity=sim["initial_velocity"],
        sample_rate=sim["sample_rate"],
        progress=progress,
        should_stop=should_stop,
    )
    if result is None:
        return None
    if result.status != "ok":
        raise RuntimeError(
            f"the integration stopped early ({result.status}) at "
            f"t = {result.time[-1] if result.time.size else 0.0:.6g} s"
        )
    return outcome(result, sim["sample_rate"], sim["max_points"])
