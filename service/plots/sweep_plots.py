"""Plots of a sweep: the squeal level over one field (a line) or two (a map), and the two
coupled modes over a field.

A line plot shades the stretches without squeal and those without an answer, and marks where
the coupling regime changes; a map draws the squeal boundary (the dominant growth rate's zero)
and the regime boundaries over the SPL.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap, TwoSlopeNorm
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


#: Points a line keeps at most: a plot 800 px wide shows no more, and drawing more costs.
_MOST_LINE_POINTS = 4000
#: Artists beyond this many stretches or changes are drawn as one image inside an SVG.
_MANY = 500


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
    """Shade the stretches where ``mask`` holds, each to halfway to its neighbours, as one
    collection (a point alone is not shaded: it has no neighbours to reach halfway to)."""
    if x.size < 2 or not mask.any():
        return
    mids = np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]])
    runs = _runs(mask)
    spans = [(mids[first], mids[last + 1] - mids[first]) for first, last in runs]
    style: dict[str, Any] = {"lw": 0, "zorder": 0, "hatch": hatch}
    style |= {"facecolor": "none", "edgecolor": "0.5"} if hatch else {"facecolor": color}
    bars = ax.broken_barh(spans, (0, 1), transform=ax.get_xaxis_transform(), **style)
    bars.set_rasterized(len(runs) > _MANY)


def _thin(x: np.ndarray[Any, Any], y: np.ndarray[Any, Any]) -> tuple[Any, Any]:
    """A line of many points as the points a plot can show: in each of about
    :data:`_MOST_LINE_POINTS` / 2 stretches its lowest and highest point and its first gap
    (NaN), so that the envelope and the gaps stay."""
    n = x.size
    if n <= _MOST_LINE_POINTS:
        return x, y
    size = math.ceil(n / (_MOST_LINE_POINTS // 2))
    buckets = math.ceil(n / size)
    padded = np.full(buckets * size, np.nan)
    padded[:n] = y
    rows = padded.reshape(buckets, size)
    finite = np.isfinite(rows)
    base = np.arange(buckets) * size
    low = base + np.argmin(np.where(finite, rows, np.inf), axis=1)
    high = base + np.argmax(np.where(finite, rows, -np.inf), axis=1)
    gap = base + np.argmax(~finite, axis=1)
    keep = np.concatenate([low[finite.any(1)], high[finite.any(1)], gap[(~finite).any(1)]])
    keep = np.unique(np.concatenate([[0, n - 1], keep[keep < n]]))
    return x[keep], y[keep]


def _sorted(answer: SweepAnswer) -> tuple[list[Any], dict[str, Any]]:
    """The axes' values in ascending order, and each output reordered along them (listed
    values may come in any order; a plot draws them in order)."""
    values = list(answer.sweep.grid.axes)
    outputs = dict(answer.outputs)
    for k, v in enumerate(values):
        order = np.argsort(v, kind="stable")
        if (order != np.arange(v.size)).any():
            values[k] = v[order]
            outputs = {name: np.take(o, order, axis=k) for name, o in outputs.items()}
    return values, outputs


def _title(ax: Axes, text: str) -> None:
    # A case's id is the caller's text: never read as mathtext ($…$).
    ax.set_title(text, loc="left", parse_math=False)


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


def _against(answer: SweepAnswer) -> str:
    axis = answer.sweep.axes[0]
    return field_label(axis.field, axis.relative)


def _level_line(answer: SweepAnswer) -> Figure:
    sweep = answer.sweep
    axis = sweep.axes[0]
    (x,), out = _sorted(answer)
    figure = new_figure(560)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    unanswered = out["unpredictable"] != None  # noqa: E711
    squeal = out["squeal"] == True  # noqa: E712  (None where a point has no answer)
    quiet = (out["squeal"] == False) & ~unanswered  # noqa: E712
    unlevelled = squeal & ~np.isfinite(out["spl"].astype(float))
    for ax in (top, bottom):
        _shade(ax, x, quiet, _NO_SQUEAL)
        _shade(ax, x, unanswered, _NO_ANSWER)
        _shade(ax, x, unlevelled, "none", _NO_LEVEL)
    top.plot(
        *_thin(x, out["spl"].astype(float)), color="C3", lw=2, marker="." if x.size <= 40 else None
    )
    top.set_ylabel("SPL [dB]")
    _title(top, f"{sweep.title}: squeal level against {_against(answer)}")
    bottom.plot(*_thin(x, out["growth_rate"].astype(float)), color="C0", lw=1.5)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_ylabel("Growth rate Re s [1/s]")
    bottom.set_xlabel(field_label(axis.field, axis.relative))
    codes = _regime_codes(out["regime"])
    changes = np.flatnonzero(np.diff(codes) != 0)
    changes = changes[np.isfinite(codes[changes]) & np.isfinite(codes[changes + 1])]
    if changes.size:
        at = (x[changes] + x[changes + 1]) / 2
        for ax in (top, bottom):
            lines = ax.vlines(at, 0, 1, transform=ax.get_xaxis_transform(), colors="0.3", lw=1)
            lines.set_linestyle(":")
            lines.set_rasterized(changes.size > _MANY)
    handles: list[Artist] = [
        Line2D([], [], color="C3", lw=2, label="SPL (9) of the limit cycle"),
        Line2D([], [], color="C0", lw=1.5, label="growth rate at the operating point"),
        Patch(color=_NO_SQUEAL, label="no squeal"),
        Line2D([], [], color="0.3", ls=":", label="regime change"),
    ]
    if unlevelled.any():
        handles.append(Patch(fill=False, hatch=_NO_LEVEL, label="squeals; (23) gives no level"))
    if unanswered.any():
        handles.append(Patch(color=_NO_ANSWER, label="no answer (unpredictable)"))
    # A fixed place: "best" searches every point of every line (seconds for a million).
    top.legend(handles=handles, fontsize="small", loc="lower center", framealpha=0.85)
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
    wide = [(a, b) for a, b in zip(starts, ends, strict=True) if b - a >= max(2, codes.size // 12)]
    for first, last in wide[:12]:
        if not finite[first]:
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


def _axes_of_map(answer: SweepAnswer, ax: Axes) -> None:
    rows, columns = answer.sweep.axes
    ax.set_xlabel(field_label(columns.field, columns.relative))
    ax.set_ylabel(field_label(rows.field, rows.relative))
    _scale(ax, columns.scale, "x")
    _scale(ax, rows.scale, "y")


def _level_map(answer: SweepAnswer) -> Figure:
    (y, x), out = _sorted(answer)
    figure = new_figure(640)
    ax = figure.subplots()
    spl = np.ma.masked_invalid(out["spl"].astype(float))
    # Rasterised: a map of many points as one image inside the SVG, not a path per cell.
    mesh = ax.pcolormesh(x, y, spl, shading="nearest", cmap="magma", rasterized=True)
    figure.colorbar(mesh, ax=ax, label="SPL [dB] (blank: no squeal)")
    handles: list[Artist] = []
    unanswered = out["unpredictable"] != None  # noqa: E711
    if unanswered.any():
        grey = np.ma.masked_where(~unanswered, np.ones(unanswered.shape))
        ax.pcolormesh(
            x, y, grey, shading="nearest", cmap=ListedColormap([_NO_ANSWER]), rasterized=True
        )
        handles.append(Patch(color=_NO_ANSWER, label="no answer (unpredictable)"))
    both = min(x.size, y.size) > 1  # a contour needs two points along each axis
    growth = out["growth_rate"].astype(float)
    finite = growth[np.isfinite(growth)]
    if both and finite.size and finite.min() < 0 < finite.max():
        ax.contour(x, y, growth, levels=[0.0], colors="k", linewidths=1.8)
        handles.append(Line2D([], [], color="k", lw=1.8, label="squeal boundary (Re s = 0)"))
    unlevelled = (out["squeal"] == True) & spl.mask  # noqa: E712
    if both and unlevelled.any():
        ax.contourf(
            x, y, unlevelled.astype(float), levels=[0.5, 1.5], colors="none", hatches=[_NO_LEVEL]
        )
        handles.append(Patch(fill=False, hatch=_NO_LEVEL, label="squeals; (23) gives no level"))
    codes = _regime_codes(out["regime"])
    present = np.unique(codes[np.isfinite(codes)])
    if both and present.size > 1:
        # Each regime's edge (its indicator's half level): regimes whose codes are not
        # neighbours meet on one line, not on two.
        for code in present:
            ax.contour(
                x,
                y,
                (codes == code).astype(float),
                levels=[0.5],
                colors="C0",
                linewidths=1.2,
                linestyles="--",
            )
        names = ", ".join(REGIME_LABELS[int(c)].replace("_", " ") for c in present)
        handles.append(Line2D([], [], color="C0", ls="--", label=f"regime boundary ({names})"))
    if handles:
        ax.legend(handles=handles, fontsize="small", loc="upper right", framealpha=0.85)
    _axes_of_map(answer, ax)
    _title(ax, f"{answer.sweep.title}: squeal level (SPL) map")
    return figure


def modes_plot(answer: SweepAnswer) -> Figure:
    """The two coupled modes over the sweep: growth rate and frequency of each against one
    field (the closed form beside the exact eigenvalues), or the larger growth rate over a
    map of two."""
    if len(answer.sweep.axes) == 2:
        return _modes_map(answer)
    axis = answer.sweep.axes[0]
    (x,), out = _sorted(answer)
    figure = new_figure(620)
    top, bottom = figure.subplots(2, 1, sharex=True)
    # The exact eigenvalues as open markers, a few along the line: where they sit on the
    # closed form's line the two agree.
    every = max(1, x.size // 15)
    exact = {"ls": "none", "marker": "o", "mfc": "none"}
    for k, color in ((0, "C0"), (1, "C1")):
        for ax, name, label in (
            (top, "growth_rate", f"mode {k + 1} (19)"),
            (bottom, "frequency", f"mode {k + 1}"),
        ):
            ax.plot(
                *_thin(x, out[f"modes.{k}.{name}"].astype(float)), color=color, lw=2, label=label
            )
            marked = out[f"exact.{k}.{name}"].astype(float)
            ax.plot(
                x[::every],
                marked[::every],
                color=color,
                label="exact" if ax is top else None,
                **exact,
            )
    bottom.plot(
        *_thin(x, out["uncoupled_frequencies.wheel"].astype(float)),
        color="0.4",
        ls=":",
        label="wheel alone",
    )
    bottom.plot(
        *_thin(x, out["uncoupled_frequencies.rail"].astype(float)),
        color="0.6",
        ls="-.",
        label="rail alone",
    )
    top.axhline(0.0, color="k", lw=0.8)
    top.set_ylabel("Growth rate σ [1/s]")
    top.legend(fontsize="small", ncols=2, loc="lower right")
    _title(top, f"{answer.sweep.title}: coupled modes against {_against(answer)}")
    bottom.set_ylabel("Frequency [Hz]")
    bottom.set_xlabel(field_label(axis.field, axis.relative))
    bottom.legend(fontsize="small", ncols=2, loc="lower right")
    _scale(bottom, axis.scale)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    return figure


def _modes_map(answer: SweepAnswer) -> Figure:
    (y, x), out = _sorted(answer)
    # The larger of the two modes' growth rates: the closed form's verdict at each point.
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
    _axes_of_map(answer, ax)
    _title(ax, f"{answer.sweep.title}: growth rate of the coupled modes")
    return figure
