"""The array types of the domain."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Float arrays: every physical quantity of the model, in SI units.
Array = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: Small integer codes (the enums of :mod:`domain.coupling` and :mod:`domain.prediction`).
CodeArray = NDArray[np.int8]
