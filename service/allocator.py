"""The glibc allocator setting the service runs with (large batches reuse heap pages)."""

from __future__ import annotations

import ctypes
import ctypes.util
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
