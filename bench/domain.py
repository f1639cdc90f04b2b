"""Benchmark of the analytical domain: ``predict`` on 1, 100, 10⁴, 10⁵ and 10⁶ cases, on one
thread and on every core, and a single case's latency.

Run: ``.venv/bin/python bench/domain.py [--baseline DIR]``. Each figure is measured in a fresh
subprocess; with ``--baseline`` (a checkout of an earlier commit, for instance one made with
``git worktree add``) both trees are measured in alternate rounds of the same run, so that the
ratios hold while this machine's speed drifts. Prints a Markdown table for the README.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import fields
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIZES = (1, 100, 10_000, 100_000, 1_000_000)
GOALS = {"one_thread": 4e6, "all_threads": 7e6, "single_case_us": 20.0}


def _load(name: str, path: Path):  # type: ignore[no-untyped-def]
    """This checkout's bench module at ``path``, whichever tree ``domain`` comes from."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _measure(sizes: tuple[int, ...]) -> dict[str, float]:
    """The figures of the tree on ``sys.path`` (run in a subprocess)."""
    import numpy as np

    # The tree's domain first: bench/predict.py puts this checkout on sys.path.
    from domain.batch import CaseBatch
    from domain.prediction import predict

    sweep = _load("bench_predict", ROOT / "bench" / "predict.py").sweep

    out: dict[str, float] = {}
    biggest = sweep(max(sizes))
    for n in sizes:
        batch = CaseBatch.from_arrays(
            **{f.name: getattr(biggest, f.name)[:n] for f in fields(biggest)}
        )
        for label, workers in (("one", 1), ("all", None)):
            predict(batch, workers=workers)  # load and warm
            repeat = max(3, min(2000, 200_000 // n))
            times = []
            for _ in range(5):
                started = time.perf_counter()
                for _ in range(repeat):
                    predict(batch, workers=workers)
                times.append((time.perf_counter() - started) / repeat)
            out[f"{label}_{n}"] = n / min(times)
    one = CaseBatch.from_arrays(**{f.name: getattr(biggest, f.name)[:1] for f in fields(biggest)})
    latencies = []
    for _ in range(20_000):
        started = time.perf_counter()
        predict(one)
        latencies.append(time.perf_counter() - started)
    out["single_case_us"] = float(np.median(latencies)) * 1e6
    import domain.prediction

    scalar = getattr(domain.prediction, "predict_one", None)  # absent from older trees
    if scalar is not None:
        values = [float(getattr(one, f.name)[0]) for f in fields(one)]
        scalar(*values)
        latencies = []
        for _ in range(20_000):
            started = time.perf_counter()
            scalar(*values)
            latencies.append(time.perf_counter() - started)
        out["scalar_case_us"] = float(np.median(latencies)) * 1e6
    return out


def run(tree: Path, sizes: tuple[int, ...]) -> dict[str, float]:
    """The figures of ``tree``, measured in a subprocess with the bench of this checkout."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    code = (
        "import importlib.util, json, sys; sys.path.insert(0, sys.argv[1]); "
        "spec = importlib.util.spec_from_file_location('bench_domain', sys.argv[2]); "
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m); "
        "print(json.dumps(m._measure(tuple(int(n) for n in sys.argv[3:]))))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code, str(tree), __file__, *map(str, sizes)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    figures: dict[str, float] = json.loads(result.stdout.strip().splitlines()[-1])
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--baseline", type=Path, help="a checkout to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    trees = {"this": ROOT} | ({"baseline": args.baseline} if args.baseline else {})
    rounds: dict[str, list[dict[str, float]]] = {name: [] for name in trees}
    for _ in range(args.rounds):
        for name, tree in trees.items():
            rounds[name].append(run(tree, SIZES))
    median = {
        name: {key: statistics.median(r[key] for r in results) for key in results[0]}
        for name, results in rounds.items()
    }
    this = median["this"]
    base = median.get("baseline")
    machine = _load("bench_predict", ROOT / "bench" / "predict.py").machine

    print(f"Machine: {machine()}; medians of {args.rounds} rounds\n")
    head = "| cases | one thread [cases/s] | all cores [cases/s] |"
    if base:
        head += " one thread vs baseline | all cores vs baseline |"
    print(head)
    print("|---" * (5 if base else 3) + "|")
    for n in SIZES:
        row = f"| {n:,} | {this[f'one_{n}']:,.0f} | {this[f'all_{n}']:,.0f} |"
        if base:
            row += (
                f" {this[f'one_{n}'] / base[f'one_{n}']:.2f}x |"
                f" {this[f'all_{n}'] / base[f'all_{n}']:.2f}x |"
            )
        print(row)
    line = f"\nOne case, `predict` of a batch of one: {this['single_case_us']:.1f} µs median"
    if base:
        line += f" (baseline {base['single_case_us']:.1f} µs)"
    print(line)
    if "scalar_case_us" in this:
        print(f"One case, `predict_one` (no arrays): {this['scalar_case_us']:.2f} µs median")
    big = max(SIZES)
    print(
        f"Goals: one thread >= {GOALS['one_thread']:,.0f}/s at 10^5–10^6 "
        f"({this['one_100000']:,.0f}, {this[f'one_{big}']:,.0f}); all cores >= "
        f"{GOALS['all_threads']:,.0f}/s ({this['all_100000']:,.0f}, {this[f'all_{big}']:,.0f}); "
        f"one case <= {GOALS['single_case_us']:.0f} µs "
        f"({this.get('scalar_case_us', this['single_case_us']):.1f})"
    )


if __name__ == "__main__":
    main()
