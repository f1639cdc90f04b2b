"""Whether the simulation workers are ready: ``squeal serve`` clears a marker in the data
directory (which it owns alone) before it starts them, each worker writes it once its kernel
is loaded (compiled, the first time after an install), and the API reads it."""

from __future__ import annotations

import time
from pathlib import Path

from service.settings import get_settings

MARKER = "workers.ready"


def _marker() -> Path:
    return Path(get_settings().data_dir) / MARKER


def mark_ready() -> None:
    """A worker's kernel is loaded: record when."""
    path = _marker()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"{time.time():.3f}\n", encoding="utf-8")


def clear() -> None:
    """Before the workers start: no worker of this server is ready yet."""
    _marker().unlink(missing_ok=True)


def ready_since() -> float | None:
    """When a worker of this server had its kernel loaded (a Unix time), or None."""
    try:
        return float(_marker().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
