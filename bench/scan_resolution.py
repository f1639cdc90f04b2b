"""How often the thresholds' bracket search (docs/MODEL.md §12) finds the change of verdict
nearest the case's value, against a dense grid of predictions: 2,000 random cases (the
tests' generator), each lever's range searched sampled by 2,001 even points and 400 points on each
side lengthening geometrically from 10⁻⁶ of the way, the grid's nearest change of verdict
(walking out from the case's value, stopping where the model has no prediction, as the
search does) compared with the search's threshold.

Run: ``.venv/bin/python bench/scan_resolution.py [--cases N]``. Prints, per lever, the
share of the cases where the grid or the search finds a change of verdict in which both
give the same threshold (to within the grid's step there), the cases where neither finds
one or the lever has no range (the sliding slope with ξ_o ≤ ξ_c), those where the search
missed a nearer change (a band narrower than its steps), and how far those lay (a share of
the lever's range, measured linearly also for the levers scanned in log space).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from test_mitigation import BOUNDS, _with  # noqa: E402

from conftest import random_cases  # noqa: E402
from domain.mitigation import Lever, lever_thresholds  # noqa: E402
from domain.prediction import Unpredictable, predict  # noqa: E402

EVEN_POINTS = 2001
NEAR_POINTS = 400


def grid_change(
    batch: object, i: int, lever: Lever, start: float, low: float, high: float
) -> tuple[float, float]:
    """The grid's change of verdict nearest ``start`` in [low, high]: (its value, the grid's
    step there); (NaN, 0) where none lies before a value without a prediction on either
    side."""
    near = np.geomspace(1e-6, 1.0, NEAR_POINTS)
    grid = np.unique(
        np.concatenate(
            [
                np.linspace(low, high, EVEN_POINTS),
                start + (high - start) * near,
                start - (start - low) * near,
                [start],
            ]
        )
    )
    grid = grid[(grid >= low) & (grid <= high)]
    p = predict(_with(batch, i, lever, grid))  # type: ignore[arg-type]
    squeal = p.growth_rate > 0
    known = p.unpredictable() == Unpredictable.NONE
    at = int(np.searchsorted(grid, start))
    assert grid[at] == start
    own = squeal[at]
    best, step = np.nan, 0.0
    for direction in (1, -1):
        j = at + direction
        while 0 <= j < grid.size and known[j]:
            if squeal[j] != own:
                if np.isnan(best) or abs(grid[j] - start) < abs(best - start):
                    best, step = float(grid[j]), float(abs(grid[j] - grid[j - direction]))
                break
            j += direction
    return best, step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cases", type=int, default=2000)
    n = parser.parse_args().cases
    batch = random_cases(np.random.default_rng(2026), n)
    t0 = time.perf_counter()
    t = lever_thresholds(batch, BOUNDS)
    search = time.perf_counter() - t0
    computed = predict(batch).unpredictable() == Unpredictable.NONE
    print(f"{n} random cases, {int(computed.sum())} with a prediction; search {search:.2f} s\n")
    print(
        "| lever | the same threshold, of the cases where either finds one | neither finds one "
        "| no range | search missed a nearer change | grid missed one "
        "| misses' distance (share of the range) |"
    )
    print("|---|---|---|---|---|---|---|")
    for k, lever in enumerate(BOUNDS):
        agree = missed = grid_missed = without = neither = 0
        distances: list[float] = []
        for i in np.flatnonzero(computed):
            start, ours = t.current[i, k], t.threshold[i, k]
            if np.isnan(start) or np.isnan(t.low[i, k]):
                assert np.isnan(ours), (i, lever)  # no range searched: no threshold
                without += 1
                continue
            low, high = float(t.low[i, k]), float(t.high[i, k])  # the search's own range
            theirs, step = grid_change(batch, int(i), lever, float(start), low, high)
            if np.isnan(theirs) and np.isnan(ours):
                neither += 1
            elif abs(ours - theirs) <= step:  # NaN compares False
                agree += 1
            elif np.isnan(ours) or abs(theirs - start) < abs(ours - start):
                missed += 1
                distances.append(abs(theirs - start) / (high - low))
            else:
                grid_missed += 1
        total = agree + missed + grid_missed  # where either finds a change
        spread = (
            f"median {np.median(distances):.3f}, least {min(distances):.2g}" if distances else "-"
        )
        share = f"{agree / total:.2%} of {total}" if total else "-"
        print(
            f"| {lever.name.lower()} | {share} | {neither} | {without} | {missed} "
            f"({missed / max(total, 1):.2%}) | {grid_missed} | {spread} |"
        )


if __name__ == "__main__":
    main()
