"""Wheel squeal under mode coupling: the model of Meehan, J. Sound Vib. 465 (2020) 115025.

numpy, scipy and numba only; nothing here imports the web layer. Modules by physical topic:
:mod:`domain.batch` (the batch of cases), :mod:`domain.creep`, :mod:`domain.rail`,
:mod:`domain.coupling`, :mod:`domain.amplitude`, :mod:`domain.operating_point`,
:mod:`domain.prediction`, :mod:`domain.stability`, :mod:`domain.equations_of_motion` and
:mod:`domain.simulation`, and the published parameter sets in :mod:`domain.parameters`. The
equations are written out in docs/MODEL.md.

Every equation is a compiled scalar function (numba), written once; the batch loops of
:mod:`domain.prediction` and :mod:`domain.stability` call them case by case.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _cache_directory() -> str:
    """Where numba caches the compiled kernels: one directory per version of the domain's
    sources.

    numba invalidates a cached function only when its own file changes, not when a function
    it inlines from another file does (a kernel of :mod:`domain.prediction` inlines the
    equations of :mod:`domain.creep`); keying the directory on every source of the package
    makes any edit a fresh cache.
    """
    sources = sorted(Path(__file__).parent.glob("*.py"))
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or str(Path(__file__).parent / "__pycache__")
    return str(Path(base) / f"numba-{digest.hexdigest()[:16]}")


numba.config.CACHE_DIR = _cache_directory()  # type: ignore[attr-defined]
