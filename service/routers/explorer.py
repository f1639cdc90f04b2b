"""The case explorer: a small page, shipped with the package, that calls the API from a browser.

``GET /`` answers ``service/static/explorer.html``; ``GET /explorer/{asset}`` its script and
style sheet. The files are read once from the installed package (no CDN, no build step), and
only the names listed here are served, so that no path reaches the file system.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from fastapi import APIRouter
from fastapi.responses import Response

from service.problems import ProblemError

router = APIRouter(tags=["meta"])

#: The page's assets by name, with their media types.
ASSETS = {
    "explorer.js": "text/javascript; charset=utf-8",
    "explorer.css": "text/css; charset=utf-8",
}
HTML = "text/html; charset=utf-8"

#: The page talks to this origin alone and loads nothing else: plots arrive as blob: images.
_CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
_HEADERS = {
    "Content-Security-Policy": _CSP,
    "X-Content-Type-Options": "nosniff",
    # Small files, revalidated on every load: a new install is seen at once.
    "Cache-Control": "no-cache",
}


@cache
def _read(name: str) -> bytes:
    return resources.files("service").joinpath("static", name).read_bytes()


@router.get(
    "/",
    operation_id="explorer",
    response_class=Response,
    responses={200: {"content": {"text/html": {"schema": {"type": "string"}}}}},
)
async def explorer() -> Response:
    """The case explorer, a page for a browser: pick a preset, edit its fields, and see the
    prediction, the stability modes, a sweep and a simulation of the case."""
    return Response(_read("explorer.html"), media_type=HTML, headers=_HEADERS)


@router.get("/explorer/{asset}", include_in_schema=False)
async def explorer_asset(asset: str) -> Response:
    """The explorer's script or style sheet."""
    media = ASSETS.get(asset)
    if media is None:
        raise ProblemError(404, f"No explorer asset {asset!r}.")
    return Response(_read(asset), media_type=media, headers=_HEADERS)
