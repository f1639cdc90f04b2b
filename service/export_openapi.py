"""Print the service's OpenAPI document: ``python -m service.export_openapi``."""

from __future__ import annotations

import json
import sys

from service.main import app


def render() -> str:
    return json.dumps(app.openapi(), indent=2, sort_keys=False, ensure_ascii=False) + "\n"


if __name__ == "__main__":
    sys.stdout.write(render())
