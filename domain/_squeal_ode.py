"""The squeal equations of motion (1)–(6) as compiled scalar functions for the integrator.

Parameter vector layout: see the index constants; the last four entries are derived once per
run so that the right-hand side needs no division. The kernels allow fused multiply-adds
(``fastmath={"contract"}``) and nothing else of fast-math: IEEE semantics otherwise, results
bit-for-bit repeatable on one machine.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from domain.creep import DE_BEER_VELOCITY_1, DE_BEER_VELOCITY_2

_MW, _CW, _KW, _MR, _CR, _KR, _KH, _SINQ, _COSQ, _DW, _N, _MUS, _KZ3, _V0, _XI0 = range(15)
_INV_MW, _INV_MR, _XI_PER_V, _U_PER_XI = range(15, 19)
N_PARAMS = 19

#: exp(−6.9/v) = exp(−0.138/v)^50: one exponential and six products instead of two.
_VELOCITY_RATIO = 50
assert DE_BEER_VELOCITY_2 == _VELOCITY_RATIO * DE_BEER_VELOCITY_1


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def friction(xi: float, p: NDArray[np.float64]) -> float:
    """de Beer μ(ξ) (5), the same curve as :func:`domain.creep.de_beer_friction`."""
    a = abs(xi)
    u = a * p[_U_PER_XI]
    g = u * (1.0 - u * (1.0 / 3.0 - u * (1.0 / 27.0))) if u <= 3.0 else 1.0
    v = a * p[_V0]
    h = 1.0
    if v > 0.0:
        e1 = math.exp(-DE_BEER_VELOCITY_1 / v)
        e2 = e1 * e1
        e4 = e2 * e2
        e8 = e4 * e4
        e16 = e8 * e8
        e32 = e16 * e16
        h = 1.0 - 0.5 * e1 - 0.5 * (e32 * e16 * e2)  # e1**50
    mu: float = p[_MUS] * g * h
    return mu if xi >= 0.0 else -mu


@numba.njit(cache=True, inline="always", fastmath={"contract"})
def rhs(
    y0: float, y1: float, y2: float, y3: float, p: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """Equations (1)–(6) for the state (y_w, ẏ_w, y_r, ẏ_r)."""
    f_n = p[_KH] * (y0 * p[_SINQ] - y2)
    xi = p[_XI0] + p[_XI_PER_V] * y1
    f_f = p[_DW] * friction(xi, p) * (p[_N] + f_n)
    a_w = (-p[_CW] * y1 - p[_KW] * y0 - f_n * p[_SINQ] - f_f * p[_COSQ]) * p[_INV_MW]
    a_r = (-p[_CR] * y3 - p[_KR] * y2 + f_n) * p[_INV_MR]
    return y1, a_w, y3, a_r
