"""A compiled scalar function of the domain evaluated over arrays.

The equations are compiled scalar functions, which the batch loops of
:mod:`domain.prediction` and :mod:`domain.stability` call case by case. Outside those loops (a
creep curve over a range of creepages, a rail parameter per case of a batch, the tests) this
evaluates one over broadcast arrays, a call per element (about a microsecond each): the same
function, not a second, vectorised copy of its equation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def elementwise(function: Callable[..., Any], *args: ArrayLike) -> Any:
    """``function`` of every element of the broadcast ``args``.

    Returns
    -------
    numpy.ndarray, or the function's tuple type of arrays
        An array of the broadcast shape; for a function that returns a (named) tuple, that
        tuple of arrays, one per member.

    Examples
    --------
    >>> from domain.creep import bilinear_slopes, de_beer_friction
    >>> elementwise(de_beer_friction, [0.007, 0.016], 0.478, 2.733e5, 1000.0, 17.8).round(4)
    array([0.3801, 0.3308])
    >>> slopes = elementwise(bilinear_slopes, [0.016, 0.02], 0.007, 0.478, 2.733e5, 1000.0, 17.8)
    >>> slopes.sliding_slope.round(4)
    array([-0.0301, -0.0245])
    """
    arrays = np.broadcast_arrays(*(np.asarray(a) for a in args))
    shape = arrays[0].shape
    columns = [a.ravel().tolist() for a in arrays]
    results = [function(*values) for values in zip(*columns, strict=True)]
    if not results:
        return np.empty(shape)
    first = results[0]
    if isinstance(first, tuple):
        members = []
        for column in zip(*results, strict=True):
            values = np.array(column)  # a member that is itself a tuple adds a trailing axis
            members.append(values.reshape(shape + values.shape[1:]))
        return type(first)(*members) if hasattr(first, "_fields") else tuple(members)
    return np.array(results).reshape(shape)
