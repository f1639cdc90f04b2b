"""The committed OpenAPI document is the app's."""

from __future__ import annotations

import json
from pathlib import Path

from service.export_openapi import render

SPEC = Path(__file__).resolve().parents[1] / "openapi" / "openapi.json"


def test_committed_spec_matches_the_app() -> None:
    committed = json.loads(SPEC.read_text(encoding="utf-8")) if SPEC.exists() else None
    assert committed == json.loads(render()), (
        "openapi/openapi.json is out of date; regenerate it with: make openapi"
    )
