"""How the domain's equations are compiled.

Every equation of the model is a scalar function of one case, compiled with numba and
inlined into the batch loops that call it (:mod:`domain.prediction`, :mod:`domain.stability`,
the simulation's right-hand side), so that a batch runs as one loop over its cases with no
temporary arrays. Division follows IEEE arithmetic (a zero divisor gives ±inf or NaN, as in
numpy), not Python's ZeroDivisionError: a case whose inputs meet a singularity gets a value
that the batch's finiteness checks refuse, instead of stopping the batch.
"""

from __future__ import annotations

import math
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


@equation
def modulus(z: complex) -> float:
    """|z| without hypot's overflow guard [the unit of z].

    hypot, which numba's abs of a complex calls, is several times slower than a square root;
    the equations' complex values (exponents scaled to order one, eigenvalues of up to about
    1e12 rad²/s²) are far from where squaring overflows.
    """
    return math.sqrt(z.real * z.real + z.imag * z.imag)


@equation
def complex_sqrt(z: complex) -> complex:
    """The principal square root of z, from one real square root and a division.

    The half whose square root is taken, (|z| ± x)/2, is the one without cancellation; the
    other part follows from y / (2 t).
    """
    x, y = z.real, z.imag
    r = modulus(z)
    if x >= 0:
        t = math.sqrt(0.5 * (r + x))
        return complex(t, y / (2.0 * t)) if t > 0 else 0j
    t = math.sqrt(0.5 * (r - x))
    return complex(abs(y) / (2.0 * t), math.copysign(t, y))


#: The most threads a parallel kernel can use (numba's pool size, the cores by default).
MAX_THREADS: int = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]

#: Held while a parallel kernel runs. numba's workqueue threading layer, which a machine
#: without OpenMP or TBB gets, aborts the process when two threads enter parallel kernels at
#: once; one at a time is safe on every layer. A caller that finds it held runs its loop in
#: its own thread instead (:func:`domain.prediction.predict`) or waits for it
#: (:func:`domain.simulation.simulate_batch`).
PARALLEL_LOCK = threading.Lock()


def run_batch(
    parallel: Callable[..., None],
    serial: Callable[..., None],
    cases: int,
    threshold: int,
    workers: int | None,
    *args: Any,
) -> None:
    """Run a batch loop over every core (``parallel``, a :func:`parallel_kernel`) where the
    batch has at least ``threshold`` cases, ``workers`` (default: every core) allows more
    than one thread and no other parallel kernel runs (:data:`PARALLEL_LOCK`); else in the
    calling thread (``serial``), which never starts numba's thread pool (a process that forks
    afterwards must not have started it)."""
    threads = MAX_THREADS if workers is None else workers
    if cases >= threshold and threads > 1 and PARALLEL_LOCK.acquire(blocking=False):
        try:
            previous = numba.get_num_threads()
            numba.set_num_threads(min(threads, MAX_THREADS))
            try:
                parallel(*args)
            finally:
                numba.set_num_threads(previous)  # the calling thread's setting, as it was
        finally:
            PARALLEL_LOCK.release()
    else:
        serial(*args)
