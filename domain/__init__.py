"""Wheel squeal under mode coupling: the model of Meehan, J. Sound Vib. 465 (2020) 115025.

numpy, scipy and numba only; nothing here imports the web layer. Modules by physical topic:
:mod:`domain.batch` (the batch of cases), :mod:`domain.creep`, :mod:`domain.rail`,
:mod:`domain.coupling`, :mod:`domain.amplitude`, :mod:`domain.operating_point`,
:mod:`domain.linearisation`, :mod:`domain.prediction`, :mod:`domain.stability`,
:mod:`domain.equations_of_motion` and :mod:`domain.simulation`, and the published parameter
sets in :mod:`domain.parameters`. The equations are written out in docs/MODEL.md.

Every equation is a compiled scalar function (numba, :mod:`domain.compiled`), written once;
the batch loops of :mod:`domain.prediction` and :mod:`domain.linearisation` call them case by
case.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

import numba

#: Where the cache directories of every version of the sources go: NUMBA_CACHE_DIR as the
#: process found it (kept in SQUEAL_NUMBA_CACHE_BASE for its children), else domain's
#: __pycache__.
CACHE_BASE = Path(
    os.environ.get("SQUEAL_NUMBA_CACHE_BASE")
    or os.environ.get("NUMBA_CACHE_DIR")
    or Path(__file__).parent / "__pycache__"
)


def _cache_directory() -> Path:
    """The cache directory of this version of the domain's sources.

    numba invalidates a cached function only when its own file changes, not when a function
    it inlines from another file does (a kernel of :mod:`domain.prediction` inlines the
    equations of :mod:`domain.creep`); keying the directory on every source of the package
    makes any edit a fresh cache.
    """
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return CACHE_BASE / f"numba-{digest.hexdigest()[:16]}"


CACHE_DIRECTORY = _cache_directory()
# Through the environment, not numba.config alone: numba re-reads its configuration from the
# environment whenever that changes, which would drop a setting made only in numba.config.
os.environ["SQUEAL_NUMBA_CACHE_BASE"] = str(CACHE_BASE)
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIRECTORY)
numba.config.reload_config()  # type: ignore[no-untyped-call]


def prune_caches() -> list[Path]:
    """Remove the cache directories of other versions of the sources; the ones removed."""
    removed = []
    for path in CACHE_BASE.glob("numba-*"):
        if path.is_dir() and path != CACHE_DIRECTORY:
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed
