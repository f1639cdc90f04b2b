"""Benchmark of the time-domain engine against SciPy, and of a 100-case batch.

Run: ``.venv/bin/python bench/simulate.py``. In one run: the engine and
``solve_ivp(method="DOP853", rtol=1e-8, atol=1e-11)`` on the Table-1 case (θ_c = 0) for 3 s of
physical time, both measured by the same function (their amplitudes must agree); the engine
after warm-up; a 100-case creepage sweep on all cores against the same cases one by one.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import fields
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.predict import machine  # noqa: E402
from domain.prediction import SquealCase  # noqa: E402
from domain.simulation import (  # noqa: E402
    default_sample_rate,
    kernel_parameters,
    measure_history,
    simulate,
    simulate_batch,
)
from service import cases  # noqa: E402

DURATION = 3.0


def table1() -> SquealCase:
    return cases.resolve([cases.preset("meehan2020")])


def scipy_reference(case: SquealCase) -> tuple[float, float]:
    """(wall time, amplitude) of SciPy's DOP853 on a plain-Python right-hand side."""
    p = kernel_parameters(case)[0]
    mw, cw, kw, mr, cr, kr, kH, sq, cq, dw, N, mus, kz3, V0, xi0 = (float(x) for x in p[:15])

    def mu(xi: float) -> float:
        a = abs(xi)
        u = a * kz3 / N
        g = u - u * u / 3 + u**3 / 27 if u <= 3 else 1.0
        v = a * V0
        h = 1 - 0.5 * math.exp(-0.138 / v) - 0.5 * math.exp(-6.9 / v) if v > 0 else 1.0
        return math.copysign(mus * g * h, xi)

    def rhs(t: float, y: np.ndarray) -> list[float]:
        yw, vw, yr, vr = y
        fn = kH * (yw * sq - yr)
        ff = dw * mu(xi0 + dw * vw / (cq * V0)) * (N + fn)
        return [
            vw,
            (-cw * vw - kw * yw - fn * sq - ff * cq) / mw,
            vr,
            (-cr * vr - kr * yr + fn) / mr,
        ]

    rate = float(default_sample_rate(case)[0])
    times = np.arange(math.floor(DURATION * rate + 1e-9) + 1) / rate
    start = time.perf_counter()
    sol = solve_ivp(
        rhs,
        (0, times[-1]),
        [0.0, 0.02, 0.0, 0.0],
        method="DOP853",
        rtol=1e-8,
        atol=1e-11,
        t_eval=times,
    )
    wall = time.perf_counter() - start
    y = sol.y
    fn = kH * (y[0] * sq - y[2])
    xi = xi0 + dw * y[1] / (cq * V0)
    ff = np.array([dw * mu(x) for x in xi]) * (N + fn)
    return wall, measure_history(np.column_stack([y.T, fn, ff, xi]), rate, case).velocity_amplitude


def timed(fn) -> float:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    case = table1()
    warm = timed(lambda: simulate(case, duration=1e-3))
    run = simulate(case, duration=DURATION)
    assert run is not None
    # The machine's speed drifts by +-20 % over minutes: best of three reference runs, and of
    # thirty engine runs interleaved with them.
    engine: list[float] = []
    refs = []
    for _ in range(3):
        engine += [timed(lambda: simulate(case, duration=DURATION)) for _ in range(10)]
        refs.append(scipy_reference(case))
    ref_wall, ref_amplitude = min(refs)
    best, median = min(engine), sorted(engine)[len(engine) // 2]
    agree = abs(run.velocity_amplitude - ref_amplitude) / ref_amplitude

    sweep = 100
    values = {f.name: np.repeat(getattr(case, f.name), sweep) for f in fields(case)}
    values["angle_of_attack"] = np.linspace(0.008, 0.03, sweep)
    batch = SquealCase.from_arrays(**values)
    singles = [
        SquealCase.from_arrays(**{k: v[i : i + 1] for k, v in values.items()}) for i in range(sweep)
    ]
    batch_wall = min(timed(lambda: simulate_batch(batch, duration=DURATION)) for _ in range(2))
    one_by_one = sum(timed(lambda c=c: simulate(c, duration=DURATION)) for c in singles)

    def ok(good: bool) -> str:
        return "yes" if good else "**no**"

    print(f"Machine: {machine()}\n")
    print("| measure | result | goal | met |")
    print("|---|---|---|---|")
    print(
        f"| first call in a fresh process (kernel loaded from the on-disk JIT cache) | "
        f"{warm:.2f} s | | |"
    )
    print(
        f"| engine, Table 1, 3 s physical, best / median of 30 | {1000 * best:.1f} / "
        f"{1000 * median:.1f} ms ({run.steps:,} steps, {run.rejected_steps:,} rejected) | "
        f"<= 50 ms | {ok(median <= 0.05)} |"
    )
    print(
        f"| `solve_ivp` DOP853 rtol 1e-8 atol 1e-11, same case, best of 3 | {ref_wall:.2f} s | | |"
    )
    print(
        f"| speed-up, best against best (against the median) | {ref_wall / best:,.0f}x "
        f"({ref_wall / median:,.0f}x) | >= 200x | {ok(ref_wall / best >= 200)} |"
    )
    print(
        f"| amplitude, engine / SciPy | {run.velocity_amplitude:.6f} / {ref_amplitude:.6f} "
        f"m/s (differ by {100 * agree:.4f} %) | same | {ok(agree < 1e-3)} |"
    )
    print(
        f"| 100-case creepage sweep (8–30 mrad), 3 s each, on {os.cpu_count()} cores | "
        f"{batch_wall:.2f} s ({1000 * batch_wall / sweep:.1f} ms/case); one by one "
        f"{one_by_one:.2f} s: {one_by_one / batch_wall:.2f}x | all cores | "
        f"{ok(one_by_one / batch_wall > 1.5)} |"
    )


if __name__ == "__main__":
    main()
