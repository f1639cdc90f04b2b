"""A figure to the bytes of an answer (SVG or PNG), and which of them a request accepts.

matplotlib is imported here without pyplot: a :class:`~matplotlib.figure.Figure` drawn on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg` needs no backend, no figure manager
and no global "current figure", so that requests in different threads never share a figure.
"""

from __future__ import annotations

import io

import matplotlib
from fastapi import Request
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from service.schemas import QUANTITIES, QUANTITY_NAMES

SVG = "image/svg+xml"
PNG = "image/png"
IMAGE_TYPES = (SVG, PNG)

# Set once at import, before any request: texts stay text in an SVG (searchable, smaller,
# and what a reader's screen reader reads), and the ids inside it derive from a fixed salt,
# so that the same plot is the same bytes.
matplotlib.rcParams["svg.fonttype"] = "none"
matplotlib.rcParams["svg.hashsalt"] = "squeal"

#: Width of every plot [px] at its PNG resolution, the width the plots are made legible at.
WIDTH_PX = 800
_DPI = 100


def _ranges(accept: str) -> list[tuple[str, float]]:
    """The media ranges of an Accept header with their q values, in the order given."""
    found = []
    for part in accept.lower().split(","):
        media, *params = (p.strip() for p in part.split(";"))
        q = 1.0
        for param in params:
            if param.startswith("q="):
                try:
                    q = float(param[2:])
                except ValueError:
                    q = 0.0
        if media and q > 0:
            found.append((media, q))
    return found


def image_type(request: Request) -> str | None:
    """The image type Accept asks for (the higher q first, then the first named; ``image/*``
    is SVG), or None where it names none: the answer is data."""
    ranges = _ranges(request.headers.get("accept", ""))
    named = sorted(
        ((q, -k, m) for k, (m, q) in enumerate(ranges) if m in IMAGE_TYPES), reverse=True
    )
    if named:
        return named[0][2]
    return SVG if any(m == "image/*" for m, _ in ranges) else None


def takes_any(request: Request) -> bool:
    """Accept is absent or takes anything (``*/*``, as a browser's navigation does)."""
    accept = request.headers.get("accept", "")
    return not accept.strip() or any(m == "*/*" for m, _ in _ranges(accept))


def new_figure(height_px: int) -> Figure:
    """A figure :data:`WIDTH_PX` wide and ``height_px`` high, its layout made at drawing."""
    figure = Figure(figsize=(WIDTH_PX / _DPI, height_px / _DPI), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def render(figure: Figure, media: str) -> bytes:
    """The figure as ``media`` (:data:`SVG` or :data:`PNG`)."""
    out = io.BytesIO()
    kind = "svg" if media == SVG else "png"
    metadata = {"Date": None} if kind == "svg" else {"Software": None}
    figure.savefig(out, format=kind, dpi=_DPI, metadata=metadata)
    return out.getvalue()


#: Shorter names where the schema's description says more than an axis can hold.
_SHORT_NAMES = {"wheel.mode_angle": "Wheel mode angle q", "operation.wheelbase": "Wheelbase b"}


def field_label(path: str, relative: bool = False) -> str:
    """An axis label of a case field: its name and unit (a factor of it where relative)."""
    name = _SHORT_NAMES.get(path) or QUANTITY_NAMES.get(path, path)
    name = name.split(" between ")[0].split(" (")[0]
    if path.startswith(("rail.vertical.", "rail.lateral.")):
        name = f"{name}, {path.split('.')[1]}"
    if relative:
        return f"{name}, factor of the case's [-]"
    return f"{name} [{QUANTITIES[path][0]}]" if path in QUANTITIES else path
