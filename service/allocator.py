"""The memory settings the service runs with: glibc's allocator (large batches reuse heap
pages) and Python's cyclic garbage collector (a batch's many young objects do not make it
scan the heap over and over)."""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import sys

# glibc mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def tune_memory_allocator() -> bool:
    """Keep freed array buffers in the heap instead of unmapping them (glibc only).

    By default glibc serves each allocation above 128 KiB with a fresh mmap and unmaps it on
    free, so every large array of a batch (its columns, the prediction's results, a decoded
    body) pays page faults on first touch. Raising the mmap and trim thresholds lets the heap
    reuse those pages. Returns whether it took effect.
    """
    if not sys.platform.startswith("linux"):
        return False
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        ok = libc.mallopt(_M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1
        return bool(ok and libc.mallopt(_M_TRIM_THRESHOLD, 512 * 1024 * 1024) == 1)
    except (OSError, AttributeError):
        return False


#: Allocations of container objects between two collections of the youngest generation
#: (CPython's default is 700).
YOUNG_COLLECTION_THRESHOLD = 50_000


def tune_garbage_collector() -> None:
    """Collect less often, and never scan what was there at start-up.

    A block of 5,000 CSV rows makes some hundred thousand dicts, lists and structs that live
    until its answer is written; with the default threshold each 700 of them start a
    collection, and the survivors soon a full one, which walks every object the imports
    made (numba's, pydantic's, numpy's). Measured on a network of 100,000 curves, in the
    process: 1.72 s with the defaults, 1.55 s with this threshold, 1.59 s with the
    collector off. The service's objects hold no reference cycles worth collecting sooner;
    the collector still runs. ``gc.freeze`` moves the start-up objects to a generation the
    collector never scans.
    """
    gc.freeze()
    _, middle, old = gc.get_threshold()
    gc.set_threshold(YOUNG_COLLECTION_THRESHOLD, middle, old)
