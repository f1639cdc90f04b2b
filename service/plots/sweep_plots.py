"""Plots of a sweep: the squeal level over one field (a line) or two (a map), and the two
coupled modes over a field.

A line plot shades the stretches without squeal and those without an answer, and marks where
the coupling regime changes; a map draws the squeal boundary (the dominant growth rate's zero)
and the regime boundaries over the SPL.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from service.plots.rendering import field_label, new_figure
from service.schemas import REGIME_LABELS
from service.sweep_answers import SweepAnswer

#: The outputs each plot reads (the router asks the sweep for these).
LEVEL_OUTPUTS = ("squeal", "spl", "growth_rate", "regime", "unpredictable")
MODES_OUTPUTS = (
    "modes.0.growth_rate",
    "modes.1.growth_rate",
    "modes.0.frequency",
    "modes.1.frequency",
    "exact.0.growth_rate",
    "exact.1.growth_rate",
    "exact.0.frequency",
    "exact.1.frequency",
    "uncoupled_frequencies.wheel",
    "uncoupled_frequencies.rail",
    "unpredictable",
)
_NO_SQUEAL = "#d9ead3"
_NO_ANSWER = "#e0e0e0"
_NO_LEVEL = "///"  # hatched: squeals, but (23) gives no level (scope.amplitude_status)
_REGIME_CODES = {label: code for code, label in REGIME_LABELS.items()}


def _runs(mask: np.ndarray[Any, Any]) -> list[tuple[int, int]]:
    """The (first, last) index of each run of True in a one-dimensional mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _shade(
    ax: Axes,
    x: np.ndarray[Any, Any],
    mask: np.ndarray[Any, Any],
    color: str,
    hatch: str | None = None,
) -> None:
    """Shade the stretches where ``mask`` holds, each to halfway to its neighbours."""
    style: dict[str, Any] = {"lw": 0, "zorder": 0, "hatch": hatch}
    style |= {"facecolor": "none", "edgecolor": "0.5"} if hatch else {"color": color}
    if x.size == 1:
        if mask[0]:
            ax.axvspan(x[0] - 0.5, x[0] + 0.5, **style)
        return
    mids = np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]])
    for first, last in _runs(mask):
        ax.axvspan(mids[first], mids[last + 1], **style)


def _regime_codes(labels: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """Regime labels as their codes (NaN where a point has none)."""
    flat = [np.nan if v is None else _REGIME_CODES[v] for v in labels.reshape(-1).tolist()]
    return np.array(flat, dtype=float).reshape(labels.shape)


def _scale(ax: Axes, scale: str, axis: str = "x") -> None:
    if scale == "log":
        (ax.set_xscale if axis == "x" else ax.set_yscale)("log")


def level_plot(answer: SweepAnswer) -> Figure:
    """The squeal level over the sweep: a line plot of one axis, a map of two."""
    if len(answer.sweep.axes) == 2:
        return _level_map(answer)
    return _level_line(answer)


def _level_line(answer: SweepAnswer) -> Figure:
    sweep, out = answer.sweep, answer.outputs
    axis = sweep.axes[0]
    x = sweep.grid.axes[0]
    figure = new_figure(560)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    quiet = ~out["squeal"].astype(bool) & (out["unpredictable"] == None)  # noqa: E711
    unanswered = out["unpredictable"] != None  # noqa: E711
    unlevelled = out["squeal"].astype(bool) & ~np.isfinite(out["spl"].astype(float))
    for ax in (top, bottom):
        _shade(ax, x, quiet, _NO_SQUEAL)
        _shade(ax, x, unanswered, _NO_ANSWER)
        _shade(ax, x, unlevelled, "none", _NO_LEVEL)
    top.plot(x, out["spl"], color="C3", lw=2, marker="." if x.size <= 40 else None)
    top.set_ylabel("SPL [dB]")
    top.set_title(f"{sweep.title}: squeal level against {field_label(axis.field)}", loc="left")
    bottom.plot(x, out["growth_rate"], color="C0", lw=1.5)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_ylabel("Growth rate Re s [1/s]")
    bottom.set_xlabel(field_label(axis.field, axis.relative))
    codes = _regime_codes(out["regime"])
    changes = np.flatnonzero(np.diff(codes) != 0)
    for k in changes:
        if np.isfinite(codes[k]) and np.isfinite(codes[k + 1]):
            for ax in (top, bottom):
                ax.axvline((x[k] + x[k + 1]) / 2, color="0.3", ls=":", lw=1)
    handles = [
        Line2D([], [], color="C3", lw=2, label="SPL (9) of the limit cycle"),
        Line2D([], [], color="C0", lw=1.5, label="growth rate at the operating point"),
        Patch(color=_NO_SQUEAL, label="no squeal"),
        Line2D([], [], color="0.3", ls=":", label="regime change"),
    ]
    if unlevelled.any():
        handles.append(Patch(fill=False, hatch=_NO_LEVEL, label="squeals; (23) gives no level"))
    if unanswered.any():
        handles.append(Patch(color=_NO_ANSWER, label="no answer (unpredictable)"))
    top.legend(handles=handles, fontsize="small", loc="best")
    _regime_names(bottom, x, codes)
    _scale(bottom, axis.scale)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    return figure


def _regime_names(ax: Axes, x: np.ndarray[Any, Any], codes: np.ndarray[Any, Any]) -> None:
    """The regime's name over each stretch of one regime (those wide enough to hold it)."""
    finite = np.isfinite(codes)
    starts = np.flatnonzero(np.diff(np.concatenate([[np.nan], codes])) != 0)
    ends = np.concatenate([starts[1:], [codes.size]]) - 1
    for first, last in zip(starts, ends, strict=True):
        if not finite[first] or last - first < max(2, codes.size // 12):
            continue
        name = REGIME_LABELS[int(codes[first])].replace("_", " ")
        ax.annotate(
            name,
            ((x[first] + x[last]) / 2, 0.03),
            xycoords=("data", "axes fraction"),
            ha="center",
            va="bottom",
            fontsize="small",
            color="0.3",
        )


def _level_map(answer: SweepAnswer) -> Figure:
    sweep, out = answer.sweep, answer.outputs
    rows, columns = sweep.axes
    y, x = sweep.grid.axes
    figure = new_figure(640)
    ax = figure.subplots()
    spl = np.ma.masked_invalid(out["spl"].astype(float))
    # Rasterised: a map of many points as one image inside the SVG, not a path per cell.
    mesh = ax.pcolormesh(x, y, spl, shading="nearest", cmap="magma", rasterized=True)
    figure.colorbar(mesh, ax=ax, label="SPL [dB] (blank: no squeal)")
    handles: list[Artist] = []
    growth = out["growth_rate"].astype(float)
    finite = growth[np.isfinite(growth)]
    if min(x.size, y.size) > 1 and finite.size and finite.min() < 0 < finite.max():
        ax.contour(x, y, growth, levels=[0.0], colors="k", linewidths=1.8)
        handles.append(Line2D([], [], color="k", lw=1.8, label="squeal boundary (Re s = 0)"))
    unlevelled = out["squeal"].astype(bool) & spl.mask
    if unlevelled.any() and min(x.size, y.size) > 1:
        ax.contourf(
            x, y, unlevelled.astype(float), levels=[0.5, 1.5], colors="none", hatches=[_NO_LEVEL]
        )
        handles.append(Patch(fill=False, hatch=_NO_LEVEL, label="squeals; (23) gives no level"))
    codes = _regime_codes(out["regime"])
    present = np.unique(codes[np.isfinite(codes)])
    if min(x.size, y.size) > 1 and present.size > 1:
        halves = (present[1:] + present[:-1]) / 2
        ax.contour(x, y, codes, levels=halves, colors="C0", linewidths=1.2, linestyles="--")
        names = ", ".join(REGIME_LABELS[int(c)].replace("_", " ") for c in present)
        handles.append(Line2D([], [], color="C0", ls="--", label=f"regime boundary ({names})"))
    if handles:
        ax.legend(handles=handles, fontsize="small", loc="upper right", framealpha=0.85)
    ax.set_xlabel(field_label(columns.field, columns.relative))
    ax.set_ylabel(field_label(rows.field, rows.relative))
    _scale(ax, columns.scale, "x")
    _scale(ax, rows.scale, "y")
    ax.set_title(f"{sweep.title}: squeal level (SPL) map", loc="left")
    return figure


def modes_plot(answer: SweepAnswer) -> Figure:
    """The two coupled modes over the sweep: growth rate and frequency of each against one
    field (the closed form beside the exact eigenvalues), or the larger growth rate over a
    map of two."""
    sweep, out = answer.sweep, answer.outputs
    if len(sweep.axes) == 2:
        return _modes_map(answer)
    axis = sweep.axes[0]
    x = sweep.grid.axes[0]
    figure = new_figure(620)
    top, bottom = figure.subplots(2, 1, sharex=True)
    # The exact eigenvalues as open markers, a few along the line: where they sit on the
    # closed form's line the two agree.
    exact = {"ls": "none", "marker": "o", "mfc": "none", "markevery": max(1, x.size // 15)}
    for k, color in ((0, "C0"), (1, "C1")):
        top.plot(x, out[f"modes.{k}.growth_rate"], color=color, lw=2, label=f"mode {k + 1} (19)")
        top.plot(x, out[f"exact.{k}.growth_rate"], color=color, label="exact", **exact)
        bottom.plot(x, out[f"modes.{k}.frequency"], color=color, lw=2, label=f"mode {k + 1}")
        bottom.plot(x, out[f"exact.{k}.frequency"], color=color, **exact)
    bottom.plot(x, out["uncoupled_frequencies.wheel"], color="0.4", ls=":", label="wheel alone")
    bottom.plot(x, out["uncoupled_frequencies.rail"], color="0.6", ls="-.", label="rail alone")
    top.axhline(0.0, color="k", lw=0.8)
    top.set_ylabel("Growth rate σ [1/s]")
    top.legend(fontsize="small", ncols=2)
    top.set_title(f"{sweep.title}: coupled modes against {field_label(axis.field)}", loc="left")
    bottom.set_ylabel("Frequency [Hz]")
    bottom.set_xlabel(field_label(axis.field, axis.relative))
    bottom.legend(fontsize="small", ncols=2)
    _scale(bottom, axis.scale)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    return figure


def _modes_map(answer: SweepAnswer) -> Figure:
    sweep, out = answer.sweep, answer.outputs
    rows, columns = sweep.axes
    y, x = sweep.grid.axes
    growth = np.fmax(out["modes.0.growth_rate"], out["modes.1.growth_rate"]).astype(float)
    figure = new_figure(640)
    ax = figure.subplots()
    finite = growth[np.isfinite(growth)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    norm = TwoSlopeNorm(0.0, min(low, -1e-9), max(high, 1e-9))
    mesh = ax.pcolormesh(x, y, growth, shading="nearest", cmap="RdBu_r", norm=norm, rasterized=True)
    figure.colorbar(mesh, ax=ax, label="Larger modal growth rate σ [1/s]")
    if min(x.size, y.size) > 1 and low < 0 < high:
        ax.contour(x, y, growth, levels=[0.0], colors="k", linewidths=1.8)
        ax.legend(
            handles=[Line2D([], [], color="k", lw=1.8, label="σ = 0 (squeal boundary, (19))")],
            fontsize="small",
            loc="upper right",
        )
    ax.set_xlabel(field_label(columns.field, columns.relative))
    ax.set_ylabel(field_label(rows.field, rows.relative))
    _scale(ax, columns.scale, "x")
    _scale(ax, rows.scale, "y")
    ax.set_title(f"{sweep.title}: growth rate of the coupled modes", loc="left")
    return figure
