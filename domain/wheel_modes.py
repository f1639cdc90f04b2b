"""A wheel of several axial modes: each coupled with the rail as the paper couples its one,
the wheel's squeal that of the mode that grows fastest.

Meehan (2020) couples one wheel mode with one rail mode. A real wheel has several axial
modes that can squeal, at well-separated frequencies; each is then a case of its own (the
wheel mode's mass, damping, stiffness and mode angle with the rail's modal parameters at
that mode's frequency), and the wheel squeals at the frequency of the mode whose steady
sliding state is the most unstable (docs/MODEL.md §10). A batch of wheels is a batch of
cases, one row per wheel mode, the modes of each wheel in consecutive rows.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, §2 (one wheel mode, one rail mode).
.. [2] D. J. Thompson, *Railway Noise and Vibration*, Elsevier, 2009, §5.5 (squeal occurs
   in the wheel's axial modes of zero nodal circles, each at its own frequency).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def mode_starts(counts: ArrayLike) -> NDArray[np.intp]:
    """First row of each wheel in a batch whose wheels have ``counts`` modes each.

    Examples
    --------
    >>> mode_starts([3, 1, 2])
    array([0, 3, 4])
    """
    n = np.asarray(counts, dtype=np.intp)
    if n.ndim != 1 or (n < 1).any():
        raise ValueError("every wheel has at least one mode")
    starts: NDArray[np.intp] = np.concatenate(([0], np.cumsum(n)[:-1])).astype(np.intp)
    return starts


def dominant_modes(growth_rate: ArrayLike, counts: ArrayLike) -> NDArray[np.intp]:
    """The row of each wheel's dominant mode: the largest growth rate of its modes (the first
    of equal ones).

    The growth rate is Re s of the fastest exponent at each mode's operating point
    (:attr:`domain.prediction.SquealPrediction.growth_rate`), so the wheel squeals where its
    dominant mode does, which is where any of its modes does, and at that mode's frequency.

    Parameters
    ----------
    growth_rate : array_like
        Growth rate of every row, the modes of each wheel consecutive [1/s]; a row without
        a finite growth rate is never dominant unless all of its wheel's are so.
    counts : array_like of int
        Modes of each wheel, each at least 1; they sum to the rows.

    Returns
    -------
    numpy.ndarray of intp
        The row of each wheel's dominant mode (subtract :func:`mode_starts` for its index
        within the wheel).

    Examples
    --------
    Two wheels, of three modes and of one: the first squeals in its second mode.

    >>> dominant_modes([-4.0, 12.5, 3.0, -1.0], [3, 1])
    array([1, 3])
    """
    g = np.asarray(growth_rate, dtype=float)
    n = np.asarray(counts, dtype=np.intp)
    if g.ndim != 1 or n.sum() != g.size:
        raise ValueError("the modes of all wheels are the rows of growth_rate")
    starts = mode_starts(n)
    ranked = np.where(np.isfinite(g), g, -np.inf)
    best = np.maximum.reduceat(ranked, starts)
    rows = np.arange(g.size, dtype=np.intp)
    # The first row of each wheel that reaches its best: the smallest such row.
    at_best = np.where(ranked == np.repeat(best, n), rows, g.size)
    dominant: NDArray[np.intp] = np.minimum.reduceat(at_best, starts).astype(np.intp)
    return dominant
