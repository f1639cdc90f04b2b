"""The array types of the domain and the one conversion every function applies to its inputs."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Float arrays: every physical quantity of the model, in SI units.
Array = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: Small integer codes (the enums of :mod:`domain.coupling` and :mod:`domain.prediction`).
CodeArray = NDArray[np.int8]


def floats(x: ArrayLike) -> Array:
    """``x`` as a float array (no copy when it already is one).

    Examples
    --------
    >>> floats([1, 2])
    array([1., 2.])
    """
    return np.asarray(x, dtype=float)
