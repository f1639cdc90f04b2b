"""The generated integrator kernel and its coefficients are what they claim to be."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate._ivp import dop853_coefficients as scipy_dop853

from domain import _dop853

ROOT = Path(__file__).resolve().parents[1]


def test_committed_kernel_is_what_the_generator_writes(tmp_path: Path) -> None:
    # tools/gen_dop853_kernel.py with the pinned ruff (pyproject's test extra) must reproduce
    # domain/_dop853_kernel.py byte for byte: nobody edits the generated file by hand.
    spec = importlib.util.spec_from_file_location("gen", ROOT / "tools" / "gen_dop853_kernel.py")
    assert spec is not None and spec.loader is not None
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    target = tmp_path / "_dop853_kernel.py"
    generator.main(target)
    committed = (ROOT / "domain" / "_dop853_kernel.py").read_text(encoding="utf-8")
    assert target.read_text(encoding="utf-8") == committed, (
        "domain/_dop853_kernel.py differs from the generator's output; regenerate it with "
        "python tools/gen_dop853_kernel.py"
    )


@pytest.mark.parametrize("name", ["A", "B", "C", "D", "E3", "E5"])
def test_coefficients_equal_scipy(name: str) -> None:
    # Hairer's DOP853 tableau as SciPy tabulates it: exactly the same doubles.
    ours, theirs = getattr(_dop853, name), getattr(scipy_dop853, name)
    assert ours.shape == theirs.shape
    np.testing.assert_array_equal(ours, theirs)


def test_stage_counts_equal_scipy() -> None:
    for name in ("N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER"):
        assert getattr(_dop853, name) == getattr(scipy_dop853, name)
