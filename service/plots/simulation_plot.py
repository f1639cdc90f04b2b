"""The plot of a simulation job: how its squeal grew and settled, beside the analytical
prediction of the same case, and where its operating point moved on the creep curve.

Three panels: the wheel velocity with its envelope, the analytical limit-cycle amplitude (23)
and the analytical growth from the initial velocity; the creepage against time with the
nominal creepage and the reverse-sliding limit; the friction coefficient against the creepage
over the case's creep curves (de Beer (5), which the simulation uses, and the bilinear fit
(15)), the run's final cycles drawn on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from domain.batch import CaseBatch
from domain.creep import bilinear_friction, de_beer_friction
from domain.elementwise import elementwise
from domain.prediction import SquealPrediction, predict
from service.jobs.store import Job
from service.plots.rendering import new_figure
from service.simulation_request import request_case

#: Bins of the envelope drawn over the wheel velocity.
_ENVELOPE_BINS = 200
#: The share of the run, at its end, drawn as the operating loop on the creep curve.
_FINAL_SHARE = 0.1


def _envelope(time: np.ndarray[Any, Any], v: np.ndarray[Any, Any]) -> tuple[Any, Any, Any]:
    """The upper and lower envelope of a signal: its extremes in equal bins of time."""
    edges = np.linspace(time[0], time[-1], _ENVELOPE_BINS + 1)
    which = np.clip(np.searchsorted(edges, time, side="right") - 1, 0, _ENVELOPE_BINS - 1)
    upper = np.full(_ENVELOPE_BINS, np.nan)
    lower = np.full(_ENVELOPE_BINS, np.nan)
    np.fmax.at(upper, which, v)
    np.fmin.at(lower, which, v)
    centres = (edges[1:] + edges[:-1]) / 2
    keep = np.isfinite(upper)
    return centres[keep], upper[keep], lower[keep]


def _number(value: Any, unit: str, digits: int = 3) -> str:
    if value is None or not np.isfinite(value):
        return "none"
    return f"{value:.{digits}g} {unit}"


def simulation_plot(
    title: str,
    history: dict[str, list[float]],
    result: dict[str, Any],
    initial_velocity: float,
    case: CaseBatch,
    prediction: SquealPrediction,
) -> Figure:
    """The plot of a succeeded run.

    Parameters
    ----------
    title : str
        What the title names (the job and its case).
    history : dict
        The run's decimated history (:class:`service.schemas.History`), SI units.
    result : dict
        The run's measures (:class:`service.schemas.SimulationOutcome`).
    initial_velocity : float
        ẏ_w(0) of the run [m/s].
    case : CaseBatch
        The case run, a batch of one.
    prediction : SquealPrediction
        The analytical prediction of that case.
    """
    t = np.asarray(history["time"])
    v = np.asarray(history["wheel_velocity"])
    xi = np.asarray(history["creepage"])
    figure = new_figure(900)
    grid = figure.add_gridspec(3, 1, height_ratios=(3, 2, 3))
    velocity = figure.add_subplot(grid[0])
    creepage = figure.add_subplot(grid[1], sharex=velocity)
    loop = figure.add_subplot(grid[2])

    velocity.plot(t, v, color="C0", lw=0.4, alpha=0.6, label="wheel velocity ẏ_w")
    centres, upper, lower = _envelope(t, v)
    velocity.plot(centres, upper, color="C0", lw=1.6, label="envelope")
    velocity.plot(centres, lower, color="C0", lw=1.6)
    amplitude = float(prediction.velocity_amplitude.flat[0])
    growth = float(prediction.growth_rate.flat[0])
    if np.isfinite(amplitude) and amplitude > 0:
        for sign in (1, -1):
            velocity.axhline(
                sign * amplitude,
                color="C3",
                ls="--",
                lw=1.2,
                label="analytical amplitude (23)" if sign > 0 else None,
            )
    if np.isfinite(growth) and growth > 0 and initial_velocity != 0:
        cap = amplitude if np.isfinite(amplitude) and amplitude > 0 else np.abs(v).max()
        grown = np.minimum(abs(initial_velocity) * np.exp(growth * t), cap)
        velocity.plot(
            t, grown, color="C2", ls=":", lw=1.6, label=f"growth e^(σt), σ = {growth:.3g} 1/s"
        )
    velocity.set_ylabel("Wheel velocity ẏ_w [m/s]")
    velocity.legend(fontsize="small", loc="lower right", ncols=2)
    spl = float(prediction.spl.flat[0])
    velocity.set_title(
        f"{title}: simulated {_number(result.get('velocity_amplitude'), 'm/s')}, "
        f"{_number(result.get('spl'), 'dB', 4)}"
        f"{'' if result.get('settled') else ' (not settled)'}; "
        f"analytical {_number(amplitude, 'm/s')}, "
        f"{_number(spl, 'dB', 4)}",
        loc="left",
        fontsize="medium",
        parse_math=False,  # the case's id is the caller's text, never mathtext
    )

    nominal = float(prediction.nominal_creepage.flat[0])
    critical = float(case.critical_creep.flat[0])
    creepage.plot(t, xi, color="C1", lw=0.5)
    creepage.axhline(nominal, color="k", ls="--", lw=1, label=f"nominal ξ_o = {nominal:.4g}")
    creepage.axhline(-critical, color="C3", ls=":", lw=1, label="reverse sliding −ξ_c")
    creepage.set_ylabel("Creepage ξ [-]")
    creepage.set_xlabel("Time t [s]")
    creepage.legend(fontsize="small", loc="lower right", ncols=2)

    row = (
        float(case.static_friction.flat[0]),
        float(case.contact_parameter.flat[0]),
        float(case.normal_load.flat[0]),
        float(case.rolling_speed.flat[0]),
    )
    low, high = min(xi.min(), -critical, 0.0), max(xi.max(), nominal * 1.5, critical * 2)
    span = np.linspace(low - 0.05 * (high - low), high + 0.05 * (high - low), 400)
    loop.plot(
        span, elementwise(de_beer_friction, span, *row), color="k", lw=1.4, label="de Beer (5)"
    )
    slopes = (
        float(prediction.slip_slope.flat[0]),
        float(prediction.sliding_slope.flat[0]),
        critical,
    )
    loop.plot(
        span,
        elementwise(bilinear_friction, span, *slopes),
        color="0.5",
        ls="--",
        lw=1,
        label="bilinear (15)",
    )
    # The run's final cycles on the curve: every sample of them sits on it (the creep law is
    # memoryless), so the range they sweep is drawn, with the samples as dots (lines between
    # decimated samples would cut across the curve).
    final = xi[t >= t[-1] - _FINAL_SHARE * (t[-1] - t[0])]
    swept = np.linspace(final.min(), final.max(), 200)
    loop.plot(
        swept,
        elementwise(de_beer_friction, swept, *row),
        color="C1",
        lw=5,
        alpha=0.6,
        label=f"operating range, last {_FINAL_SHARE:.0%} of the run",
    )
    loop.plot(final, elementwise(de_beer_friction, final, *row), ".", color="C1", ms=2)
    loop.plot([nominal], [float(prediction.friction.flat[0])], "o", color="C3", label="μ(ξ_o)")
    loop.axhline(0.0, color="k", lw=0.5)
    loop.set_xlabel("Creepage ξ [-]")
    loop.set_ylabel("Friction coefficient μ [-]")
    loop.legend(fontsize="small", loc="lower right")
    for ax in (velocity, creepage, loop):
        ax.grid(True, alpha=0.3)
    return figure


def job_plot(job: Job) -> Figure:
    """The plot of a succeeded job: its stored case predicted again, beside its run."""
    assert job.result is not None
    case = request_case(job.request)
    prediction = predict(case)
    named = job.request.get("case_id")
    mode = job.request.get("wheel_mode")
    title = f"job {job.id[:8]}" + (f", case {named}" if named else "")
    if mode:
        title += f", wheel mode {mode}"
    return simulation_plot(
        title,
        job.result["history"],
        job.result,
        float(job.request["simulation"]["initial_velocity"]),
        case,
        prediction,
    )
