"""A sweep: the model over the grid of one or two varied inputs of a case, in one call.

An engineer deciding about a curve asks how the squeal level moves with the contact angle or
the angle of attack, and where the squeal boundary lies. A sweep holds a case fixed but for
its varied inputs (:class:`domain.variation.VariedCase`), lays their values out as a grid
(the first axis slowest, as numpy's C order), and evaluates every grid point × wheel mode as
one batch of :func:`domain.prediction.predict` or :func:`domain.stability.stability_analysis`;
each grid point answers with its dominant wheel mode (:func:`domain.wheel_modes.dominant_modes`).

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, Figs 4–8 (the model over a contact angle, a creepage
   and a frequency ratio).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from domain.arrays import Array
from domain.batch import CaseBatch
from domain.prediction import SquealPrediction, Unpredictable, predict
from domain.stability import StabilityAnalysis, stability_analysis
from domain.variation import VariedCase
from domain.wheel_modes import dominant_modes

Result = TypeVar("Result", SquealPrediction, StabilityAnalysis)


@dataclass(frozen=True)
class SweepGrid:
    """The grid of a sweep: a varied case and the values of each of its inputs.

    Attributes
    ----------
    case : VariedCase
        The case; its ``inputs`` are the axes, in order.
    axes : tuple of numpy.ndarray
        The values of each input along its axis (one-dimensional), in the input's unit (a
        factor for a relative input).

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> from domain.variation import VariedInput
    >>> table1 = CaseBatch.from_case(MEEHAN2020)
    >>> base = {f: np.ravel(getattr(table1, f)) for f in table1.__dataclass_fields__}
    >>> base["mode_angle"] = np.array([np.nan])  # an axial mode: q follows θ_c
    >>> grid = SweepGrid(VariedCase(base, [VariedInput("contact_angle")]),
    ...                  (np.array([0.0, 0.16]),))
    >>> predict_sweep(grid).values(lambda p: p.spl).round(1)  # Meehan (2020): about 5 dB
    array([115.7, 121. ])
    """

    case: VariedCase
    axes: tuple[Array, ...]

    def __post_init__(self) -> None:
        if len(self.axes) != len(self.case.inputs) or not self.axes:
            raise ValueError("a sweep has one axis per varied input, at least one")
        if any(np.ndim(a) != 1 or np.size(a) == 0 for a in self.axes):
            raise ValueError("each axis is a non-empty one-dimensional array of values")

    @property
    def shape(self) -> tuple[int, ...]:
        """Points along each axis."""
        return tuple(int(np.size(a)) for a in self.axes)

    @property
    def size(self) -> int:
        """Grid points."""
        return math.prod(self.shape)

    @property
    def rows(self) -> int:
        """Cases evaluated: grid points × wheel modes."""
        return self.size * self.case.modes

    def points(self) -> Array:
        """The input values of every grid point, (points × inputs), in C order."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=-1)

    def batch(self) -> CaseBatch:
        """Every grid point × wheel mode as one flat batch, the modes of each point
        consecutive."""
        return CaseBatch.from_arrays(**self.case.fields(self.points()))


@dataclass(frozen=True)
class Swept(Generic[Result]):
    """A result over a sweep's grid: the flat result of every grid point × wheel mode, and
    the row of each point's dominant mode.

    Attributes
    ----------
    result : SquealPrediction or StabilityAnalysis
        Of the flat batch (:meth:`SweepGrid.batch`).
    shape : tuple of int
        The grid's shape.
    dominant : numpy.ndarray of intp
        The row of each grid point's dominant wheel mode, flat in C order.
    unpredictable_code : numpy.ndarray of int8
        :class:`domain.prediction.Unpredictable` of each grid point, of the grid's shape: a
        point has no answer where any of its wheel modes has none (as /predict refuses such
        a case), and gives the code of the first such mode.
    """

    result: Result
    shape: tuple[int, ...]
    dominant: NDArray[np.intp]
    unpredictable_code: NDArray[np.int8]

    def values(self, of: Callable[[Result], ArrayLike]) -> Array:
        """An array of the result (rows first, any trailing axes kept) at each grid point's
        dominant mode, of the grid's shape (and the trailing axes)."""
        flat = np.asarray(of(self.result))
        taken = flat.reshape(-1, *flat.shape[1:])[self.dominant]
        found: Array = taken.reshape(self.shape + flat.shape[1:])
        return found

    def dominant_mode(self) -> NDArray[np.intp]:
        """Each grid point's dominant wheel mode, its index among the case's modes (0 …),
        of the grid's shape."""
        modes = self.result.unpredictable_code.size // self.dominant.size
        index: NDArray[np.intp] = self.dominant % modes
        return index.reshape(self.shape)

    def computed(self) -> NDArray[np.bool_]:
        """Grid points with an answer."""
        found: NDArray[np.bool_] = self.unpredictable_code == Unpredictable.NONE
        return found


def _swept(
    grid: SweepGrid, result: Result, growth_rate: Array, codes: NDArray[np.int8]
) -> Swept[Result]:
    modes = grid.case.modes
    if modes == 1:
        dominant = np.arange(grid.size, dtype=np.intp)
        worst = codes.ravel()
    else:
        dominant = dominant_modes(growth_rate.ravel(), np.full(grid.size, modes))
        per_mode = codes.reshape(grid.size, modes)
        first = np.argmax(per_mode != Unpredictable.NONE, axis=1)  # as /predict names it
        worst = np.take_along_axis(per_mode, first[:, None], axis=1)[:, 0]
    return Swept(result, grid.shape, dominant, worst.astype(np.int8).reshape(grid.shape))


def predict_sweep(grid: SweepGrid, workers: int | None = None) -> Swept[SquealPrediction]:
    """:func:`domain.prediction.predict` at every point of a sweep's grid (one call).

    Parameters
    ----------
    grid : SweepGrid
    workers : int, optional
        As :func:`domain.prediction.predict`.

    Returns
    -------
    Swept of SquealPrediction
    """
    p = predict(grid.batch(), workers=workers)
    return _swept(grid, p, p.growth_rate, p.unpredictable_code)


def analyse_sweep(grid: SweepGrid) -> Swept[StabilityAnalysis]:
    """:func:`domain.stability.stability_analysis` at every point of a sweep's grid, each
    point's dominant wheel mode that of the fastest exponent at its operating point."""
    a = stability_analysis(grid.batch())
    op = a.linearisation.operating_point
    return _swept(grid, a, op.pick(op.growth_rates), a.unpredictable_code)
