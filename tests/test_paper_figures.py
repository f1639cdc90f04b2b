"""The paper's figures regenerated (tools/paper_figures.py): the quick variant writes every
figure as searchable SVG, and its key numbers agree with Meehan (2020)'s published values.

The quick variant has fewer points and shorter runs than ``make figures``; its numbers are
compared with the paper's, not with the committed docs/figures/key_numbers.json.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tools import paper_figures
from tools.paper_figures import KeyNumber

SVG = "{http://www.w3.org/2000/svg}"

#: Axis labels each figure must carry, as <text> elements (svg.fonttype "none").
LABELS: dict[int, tuple[str, ...]] = {
    3: ("Lateral creepage ξ [mrad]", "Adhesion ratio μ [-]"),
    4: (
        "Time t [s]",
        "Wheel velocity ẏw [m/s]",
        "Friction force Ff [N], axis reversed",
        "Nominal lateral creepage ξo [mrad]",
        "Sound pressure level SPL [dB]",
    ),
    5: (
        "Contact angle θc [rad]",
        "Sound pressure level SPL [dB]",
        "System modal damping cs1 [N·s/m]",
    ),
    6: ("Time t [s]", "Wheel velocity ẏw [m/s]", "Nominal lateral creepage ξo [mrad]"),
    7: ("Time t [s]", "Wheel velocity ẏw [m/s]", "Nominal lateral creepage ξo [mrad]"),
    8: (
        "Contact angle θc [rad]",
        "Uncoupled frequency ratio ωr/ωw [-]",
        "System modal damping cs1 [kN·s/m]",
    ),
    9: (
        "Nominal lateral creepage ξo [mrad]",
        "Sound pressure level SPL [dB]",
        "Contact angle θc [rad]",
        "System modal damping cs1 [N·s/m] (symmetric log scale)",
    ),
    10: ("Non-proportionality factor |fnp| [-]", "SPL error, analytical − simulated [dB]"),
}


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, KeyNumber]]:
    """The quick variant, written once into a temporary directory, and its key numbers."""
    out = tmp_path_factory.mktemp("figures")
    result = paper_figures.generate(out, quick=True)
    return out, {k.key: k for k in result["keys"]}


def texts(path: Path) -> set[str]:
    """Every <text> of an SVG file (which must parse as XML)."""
    root = ET.parse(path).getroot()
    assert root.tag == f"{SVG}svg"
    return {"".join(t.itertext()).strip() for t in root.iter(f"{SVG}text")}


@pytest.mark.slow
@pytest.mark.parametrize("number", range(3, 11))
def test_figure_written_with_its_labels(
    quick: tuple[Path, dict[str, KeyNumber]], number: int
) -> None:
    out, _ = quick
    found = texts(out / f"fig{number}.svg")
    for label in LABELS[number]:
        assert label in found, f"fig{number}.svg lacks the axis label {label!r}"
    assert any(t.startswith(f"Fig. {number} —") for t in found), "no title naming the figure"


@pytest.mark.slow
def test_document_and_numbers_written(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    out, keys = quick
    numbers = json.loads((out / "key_numbers.json").read_text(encoding="utf-8"))
    assert numbers["settings"] == "quick"
    assert {n["key"] for n in numbers["numbers"]} == set(keys)
    readme = (out / "README.md").read_text(encoding="utf-8")
    for number in range(3, 11):
        assert f"![Fig. {number}](fig{number}.svg)" in readme


@pytest.mark.slow
def test_creep_slopes(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    _, k = quick
    # Source: Table 1 / docs/MODEL.md §8, θ_c = 0: k_z1 = 0.380, k_z2 = −0.030 (3 digits).
    assert k["fig3.kz1"].value == pytest.approx(0.380, abs=5e-4)
    assert k["fig3.kz2"].value == pytest.approx(-0.030, abs=5e-4)


@pytest.mark.slow
def test_viscous_coupling_numbers(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    _, k = quick
    # Source: docs/MODEL.md §8: c_s1 = 103 = c_w at θ_c = 0; −490.3 N·s/m at 0.16 rad (the
    # reading −484.7: 1.5 % on the paper); ω_w/2π = 1097 Hz, ω_r/2π = 1309 Hz.
    assert k["fig4.cs1_uncoupled"].value == pytest.approx(103.0, abs=0.01)
    assert k["fig4.cs1_viscous"].value == pytest.approx(-490.3, rel=0.015)
    assert k["fig4.wheel_frequency"].value == pytest.approx(1097.0, abs=0.5)
    assert k["fig4.rail_frequency"].value == pytest.approx(1309.0, abs=0.5)
    # Source: docs/MODEL.md §8: q = ½ atan μ ≈ 9.15° for maximum viscous amplification.
    assert k["fig5.optimum"].value == pytest.approx(0.1597, abs=0.001)
    # Source: docs/MODEL.md §8: "Viscous coupling amplifies the leading outer wheel's squeal by
    # up to about 5 dB (analytical, Figs 4–5)"; about: ±0.5 dB.
    assert k["fig4.gain"].value == pytest.approx(5.0, abs=0.5)
    assert k["fig5.gain"].value == pytest.approx(5.0, abs=0.5)


@pytest.mark.slow
def test_simulated_numbers(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    _, k = quick
    # Source: docs/MODEL.md §8 (the paper's §3.2): θ_c = 0 settles at 0.23 m/s after > 2.5 s
    # (the quick run lasts 3 s); tolerance: the paper's last digit.
    assert k["fig4.amplitude"].value == pytest.approx(0.23, abs=0.005)
    # Source: docs/MODEL.md §8 (§3.1): θ_c = 0.16 rad squeals at 1102 Hz (to 1 Hz).
    assert k["fig4.frequency"].value == pytest.approx(1102.0, abs=1.0)
    # Source: docs/MODEL.md §8 (§3.2): the stiffness case's amplitude is "approaching 0.4 m/s";
    # tolerance 5 %.
    assert k["fig7.amplitude"].value == pytest.approx(0.4, rel=0.05)


@pytest.mark.slow
def test_stiffness_coupling_numbers(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    _, k = quick
    # Source: docs/MODEL.md §8, stiffness case: c_s1− = −3.05×10⁴ N·s/m; at matched
    # frequencies min c_s1− = −51.2 kN·s/m and (30) = 52.4 kN·s/m; the paper's 3 digits,
    # within the reading's stated 1 %.
    assert k["fig7.cs1"].value == pytest.approx(-3.05e4, rel=0.01)
    assert k["fig8.matched"].value == pytest.approx(-51.2, rel=0.01)
    assert k["fig8.minimum"].value == pytest.approx(-51.2, rel=0.01)
    assert k["fig8.bound"].value == pytest.approx(52.4, rel=0.01)


@pytest.mark.slow
def test_single_rail_parameter_numbers(quick: tuple[Path, dict[str, KeyNumber]]) -> None:
    _, k = quick
    # Source: docs/MODEL.md §8: the rail mass only, tuned to ω_w at q ≈ ½ atan μ, has
    # min c_s1− = −9.43×10⁴ N·s/m (the reading −9.39×10⁴: within 1 %).
    assert k["fig9.tuned_min"].value == pytest.approx(-9.43e4, rel=0.01)
    # Source: the paper's Fig. 9 caption: the mass-only rail of 22.356 kg matches ω_r.
    assert k["fig9.rail_mass"].value == pytest.approx(22.356, abs=1e-3)
