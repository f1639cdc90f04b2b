"""A simulated run as a job result: the squeal measures and a decimated history."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from domain.simulation import CHANNELS, SimulationResult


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
    """The job result (:class:`service.schemas.SimulationOutcome`) of a run."""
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
        "wall_time": result.wall_time,
        "history": history,
    }
