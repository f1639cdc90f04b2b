"""Benchmark of the time-domain engine against SciPy, and of a 100-case batch.

Run: ``.venv/bin/python bench/simulate.py``. In one run: the engine and
``solve_ivp(method="DOP853", rtol=1e-8, atol=1e-11)`` on the same compiled equations of
motion, on the Table-1 case (θ_c = 0) for 3 s of
physical time, both measured by the same function (their amplitudes must agree); the engine
after warm-up; a 100-case creepage sweep on all cores against the same cases one by one.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.predict import machine  # noqa: E402
from domain.batch import CaseBatch  # noqa: E402
from domain.parameters import MEEHAN2020  # noqa: E402
from domain.simulation import simulate, simulate_batch, simulate_reference  # noqa: E402

DURATION = 3.0


def scipy_reference(case: CaseBatch) -> tuple[float, float]:
    """(wall time, amplitude) of SciPy's DOP853 on the engine's own equations of motion."""
    ref = simulate_reference(case, duration=DURATION, rtol=1e-8, atol=1e-11)
    return ref.wall_time, ref.velocity_amplitude


def timed(fn) -> float:  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    case = CaseBatch.from_case(MEEHAN2020)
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
    batch = CaseBatch.from_arrays(**values)
    singles = [
        CaseBatch.from_arrays(**{k: v[i : i + 1] for k, v in values.items()}) for i in range(sweep)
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
