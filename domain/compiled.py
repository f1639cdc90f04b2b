"""How the domain's equations are compiled.

Every equation of the model is a scalar function of one case, compiled with numba and
inlined into the batch loops that call it (:mod:`domain.prediction`, :mod:`domain.stability`,
the simulation's right-hand side), so that a batch runs as one loop over its cases with no
temporary arrays. Division follows IEEE arithmetic (a zero divisor gives ±inf or NaN, as in
numpy), not Python's ZeroDivisionError: a case whose inputs meet a singularity gets a value
that the batch's finiteness checks refuse, instead of stopping the batch.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])

_EQUATION = numba.njit(cache=True, inline="always", error_model="numpy")
_KERNEL = numba.njit(cache=True, error_model="numpy")
_PARALLEL_KERNEL = numba.njit(cache=True, error_model="numpy", parallel=True)


def equation(function: F) -> F:
    """An equation: compiled, cached on disk, inlined into its callers, IEEE division.

    Called from Python it runs compiled too (a scalar in, a scalar out), which the doctests
    and :func:`domain.elementwise.elementwise` do.
    """
    return cast(F, _EQUATION(function))


def kernel(function: F) -> F:
    """A batch loop (or a function called from Python): compiled, cached, IEEE division."""
    return cast(F, _KERNEL(function))


def parallel_kernel(function: F) -> F:
    """A batch loop over the cores (``numba.prange``): compiled, cached, IEEE division."""
    return cast(F, _PARALLEL_KERNEL(function))


#: The most threads a parallel kernel can use (numba's pool size, the cores by default).
MAX_THREADS: int = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]

#: Held while a parallel kernel runs. numba's workqueue threading layer, which a machine
#: without OpenMP or TBB gets, aborts the process when two threads enter parallel kernels at
#: once; one at a time is safe on every layer. A caller that finds it held runs its loop in
#: its own thread instead (:func:`domain.prediction.predict`) or waits for it
#: (:func:`domain.simulation.simulate_batch`).
PARALLEL_LOCK = threading.Lock()
