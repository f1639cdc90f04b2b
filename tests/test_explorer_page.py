"""The explorer's page and assets as the service serves them (in process; the browser test,
tests/test_explorer_browser.py, drives the page itself)."""

from __future__ import annotations

import re
from importlib import resources

import httpx
import pytest

from conftest import Setting

pytestmark = pytest.mark.anyio


async def test_page_and_assets_with_their_media_types(client: httpx.AsyncClient) -> None:
    page = await client.get("/")
    assert page.status_code == 200
    assert page.headers["content-type"] == "text/html; charset=utf-8"
    assert "default-src 'none'" in page.headers["content-security-policy"]
    # Everything the page loads is the service's own: no CDN.
    links = re.findall(r'(?:src|href)="([^"]+)"', page.text)
    assert "/explorer/explorer.js" in links and "/explorer/explorer.css" in links
    assert all(link.startswith("/") for link in links), links
    for asset, media in (("explorer.js", "text/javascript"), ("explorer.css", "text/css")):
        r = await client.get(f"/explorer/{asset}")
        assert r.status_code == 200 and r.headers["content-type"].startswith(media)
        assert r.content == resources.files("service").joinpath("static", asset).read_bytes()


async def test_unknown_asset_is_a_404_problem(client: httpx.AsyncClient) -> None:
    for path in ("/explorer/nope.js", "/explorer/..%2Fmain.py", "/explorer/explorer.html"):
        r = await client.get(path)
        assert r.status_code == 404, path
        assert r.headers["content-type"] == "application/problem+json"


async def test_page_open_where_keys_are_required(
    client: httpx.AsyncClient, setting: Setting
) -> None:
    setting("api_keys", "alpha-key")
    for path in ("/", "/explorer/explorer.js", "/explorer/explorer.css"):
        assert (await client.get(path)).status_code == 200, path
    # The data is not: the page sends the key its visitor gives.
    assert (await client.get("/presets")).status_code == 401
    assert (await client.get("/presets", headers={"x-api-key": "alpha-key"})).status_code == 200


async def test_page_in_the_spec_assets_not(client: httpx.AsyncClient) -> None:
    spec = (await client.get("/openapi.json")).json()
    operation = spec["paths"]["/"]["get"]
    assert operation["operationId"] == "explorer" and operation["tags"] == ["meta"]
    assert "text/html" in operation["responses"]["200"]["content"]
    assert "security" not in operation  # open, as the probes are
    assert not [p for p in spec["paths"] if p.startswith("/explorer")]
