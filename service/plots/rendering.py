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


def image_type(request: Request) -> str | None:
    """The image type Accept names (SVG first where it names both), or None for data."""
    accept = request.headers.get("accept", "").lower()
    for media in IMAGE_TYPES:
        if media in accept:
            return media
    return None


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


def field_label(path: str, relative: bool = False) -> str:
    """An axis label of a case field: its name and unit (a factor of it where relative)."""
    name = QUANTITY_NAMES.get(path, path)
    if len(name) > 36:  # the long descriptions: the field's path says it in fewer words
        name = name.split(" between ")[0].split(" of ")[0]
    if path.startswith(("rail.vertical.", "rail.lateral.")):
        name = f"{name}, {path.split('.')[1]}"
    if relative:
        return f"{name}: factor of the case's [-]"
    return f"{name} [{QUANTITIES[path][0]}]" if path in QUANTITIES else path
