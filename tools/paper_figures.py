"""Regenerate Figs 3–10 of Meehan (2020) from the project's domain functions.

Run from the repository root (``make figures`` runs the full set)::

    python -m tools.paper_figures [--quick] [--out docs/figures]

It writes ``fig3.svg`` … ``fig10.svg``, ``key_numbers.json`` (the numbers read off the
regenerated figures, beside the paper's) and ``README.md`` (each figure, the paper's caption and
the table of key numbers) into the output directory. Every number comes from :mod:`domain`:
the analytical curves from :func:`domain.prediction.predict` and
:func:`domain.stability.stability_analysis`, the simulated points from one
:func:`domain.simulation.simulate_batch` call per figure, measured by the engine's own
measures (:class:`domain.simulation.SimulationResult`, :func:`domain.simulated_level.steady`).
No equation of the model is written here (house rule: each equation once, in ``domain/``).

``--quick`` computes fewer points and shorter runs (the test's variant); its numbers differ
a little from the full run's.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, Figs 3–10, Table 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.typing import RcKeyType
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq, minimize_scalar

from domain import creep
from domain.amplitude import sound_pressure_level
from domain.arrays import Array
from domain.batch import CaseBatch, WheelPosition
from domain.coupling import Regime, single_rail_parameter_models
from domain.elementwise import elementwise
from domain.parameters import MEEHAN2020, MEEHAN2020_STIFFNESS
from domain.prediction import NON_PROPORTIONALITY_LIMIT, AmplitudeStatus, SquealPrediction, predict
from domain.simulated_level import (
    GROWTH_E_FOLDS,
    INITIAL_VELOCITY,
    MIN_PERIODS,
    SAMPLE_BUDGET,
    SAMPLES_PER_PERIOD,
    steady,
)
from domain.simulation import CHANNELS, SimulationResult, simulate_batch, wheel_frequency
from domain.stability import StabilityAnalysis, stability_analysis

#: Fixed salt of the SVG ids, so that a figure is the same bytes on every run.
SVG_HASH_SALT = "meehan2020-figures"
#: Samples per period of the bare wheel mode of the time histories shown, smooth zoom-ups;
#: the most the sweeps' points get (they get at least
#: :data:`domain.simulated_level.SAMPLES_PER_PERIOD`).
HISTORY_SAMPLES_PER_PERIOD = 40
#: The nominal angle of attack of the paper's time histories and contact-angle figures [rad].
NOMINAL_ATTACK = 0.016
#: Table 1's contact angle of maximum viscous coupling and of the §3.2 stiffness case [rad].
COUPLED_CONTACT_ANGLE = 0.16
#: Fig. 6's non-axial wheel mode, q = 2.5° [rad].
WHEEL_MODE_ANGLE = math.radians(2.5)
#: Fig. 10's contact angle of stiffness coupling, chosen by the paper near its D = 0 [rad].
FIG10_STIFFNESS_ANGLE = 0.266
#: The same, moved to 0.005 rad below this reading's D = 0 (0.285 rad), where (23) has
#: finite levels, as the paper meant its angle to have [rad].
FIG10_NEAR_BOUNDARY_ANGLE = 0.28
#: A rail without mass cannot be a case of the two-mass model (its equations divide by m_r):
#: the single-parameter rails of Fig. 9 keep a small mass, which puts their mode far above the
#: wheel's; (32) and (33) are the limits m_r → 0 (the README quotes the difference) [kg].
STIFFNESS_ONLY_RAIL_MASS = 0.5  # rail mode at 14 kHz; c_s1 = c_w at any mass (32)
#: ... and a token damping, 0.5 % of Table 1's, so that that rail mode does not sit undamped
#: on the stability margin (its exponent was 0.000/s, a spurious verdict) [N·s/m].
STIFFNESS_ONLY_RAIL_DAMPING = 100.0
DAMPING_ONLY_RAIL_MASS = 0.05  # rail mode at 24 kHz: c_s1 within 0.5 % of (33)
#: The paper's published rail mass of its mass-only model (Fig. 9 caption) [kg].
PAPER_MASS_ONLY_RAIL_MASS = 22.356

# Axis labels (SI units; the paper's creepages in mrad, its contact angles in rad).
TIME = "Time t [s]"
WHEEL_VELOCITY = "Wheel velocity ẏw [m/s]"
FRICTION_FORCE = "Friction force Ff [N]"
CREEPAGE = "Nominal lateral creepage ξo [mrad]"
LATERAL_CREEPAGE = "Lateral creepage ξ [mrad]"
ADHESION = "Adhesion ratio μ [-]"
SPL = "Sound pressure level SPL [dB]"
CONTACT_ANGLE = "Contact angle θc [rad]"
MODAL_DAMPING = "System modal damping cs1 [N·s/m]"
MODAL_DAMPING_KILO = "System modal damping cs1 [kN·s/m]"
FREQUENCY_RATIO = "Uncoupled frequency ratio ωr/ωw [-]"
NON_PROPORTIONALITY = "Non-proportionality factor |fnp| [-]"
SPL_ERROR = "SPL error, analytical − simulated [dB]"

MRAD = 1e3  # rad (and creepage) → mrad for display
KILO = 1e-3


@dataclass(frozen=True)
class Settings:
    """How finely the figures are computed.

    Attributes
    ----------
    name : str
        ``"full"`` or ``"quick"``.
    curve_points : int
        Points of each analytical curve.
    attack_angles : tuple of float
        Angles of attack θ_A simulated in the creepage sweeps (Figs 4, 6, 7) [rad].
    single_rail_attack_angles : tuple of float
        The same for Fig. 9 [rad].
    contact_angles : tuple of float
        Contact angles simulated in Fig. 5 [rad].
    damping_factors : tuple of float
        Factors on the rail dampings of Fig. 10 [-].
    max_duration : float
        Longest simulated run [s].
    """

    name: str
    curve_points: int
    attack_angles: tuple[float, ...]
    single_rail_attack_angles: tuple[float, ...]
    contact_angles: tuple[float, ...]
    damping_factors: tuple[float, ...]
    max_duration: float


FULL = Settings(
    name="full",
    curve_points=301,
    attack_angles=tuple(np.arange(2, 31, 2) * 1e-3),
    single_rail_attack_angles=tuple(np.arange(4, 29, 4) * 1e-3),
    contact_angles=tuple(np.linspace(0.0, 0.32, 9)),
    damping_factors=tuple(10 ** np.linspace(-1.0, 1.5, 11)),
    # The slowest squeal of the sweeps (no coupling near 26 mrad) settles in about 10 s.
    max_duration=12.0,
)
QUICK = Settings(
    name="quick",
    curve_points=61,
    attack_angles=(0.008, 0.012, 0.016, 0.020),
    single_rail_attack_angles=(0.012, 0.016),
    contact_angles=(0.0, 0.08, 0.16, 0.24),
    damping_factors=tuple(10 ** np.linspace(-1.0, 1.0, 5)),
    # Table 1 at 16 mrad settles by about 2.7 s (the engine's 3 s benchmark: 0.2302 m/s).
    max_duration=3.0,
)


class Reference(NamedTuple):
    """What the paper says of a key number, and how a regenerated value is checked against it.

    Attributes
    ----------
    figure : int
        The paper's figure number.
    quantity : str
        What the number is, with its case.
    unit : str
    paper : float or None
        The paper's value in ``unit``; None where it states none, or only in words (a value
        given to :func:`record` replaces it: a bound read off another curve).
    paper_text : str
        How the paper states it (``{name}`` fields are filled by :func:`record`).
    check : str
        ``"rel"`` or ``"abs"`` (within ``tolerance`` of ``paper``), ``"<"`` or ``">"`` (on
        that side of the paper's bound), ``""`` (no comparison).
    tolerance : float
        Relative or absolute tolerance of the check.
    note : str
        Why a number differs, or how it was read (``{name}`` fields as ``paper_text``'s).
    """

    figure: int
    quantity: str
    unit: str
    paper: float | None
    paper_text: str
    check: str = ""
    tolerance: float = 0.0
    note: str = ""


# The paper's numbers: Meehan (2020), §3 and the captions of Figs 3–10, as docs/MODEL.md §8
# pins them; a table reads better as rows than as ruff's one argument a line.
# fmt: off
REFERENCES: dict[str, Reference] = {
    "fig3.kz1": Reference(3, "slip slope kz1 (35), θc = 0, ξo = 16 mrad", "-", 0.380, "0.380",
                          "abs", 0.0005),
    "fig3.kz2": Reference(3, "sliding slope kz2 (35), θc = 0, ξo = 16 mrad", "-", -0.030,
                          "−0.030", "abs", 0.0005),
    "fig4.cs1_uncoupled": Reference(4, "cs1, θc = 0 (no coupling)", "N·s/m", 103.0, "103 (= cw)",
                                    "abs", 0.01),
    "fig4.cs1_viscous": Reference(4, "cs1, θc = 0.16 rad (viscous coupling, D > 0)", "N·s/m",
                                  -490.3, "−490.3", "rel", 0.015,
                                  "docs/MODEL.md §8's reading: −484.7, 1.1 % less negative"),
    "fig4.wheel_frequency": Reference(4, "ωw/2π, θc = 0.16 rad", "Hz", 1097.0, "1097", "abs",
                                      0.5),
    "fig4.rail_frequency": Reference(4, "ωr/2π, θc = 0.16 rad", "Hz", 1309.0, "1309", "abs", 0.5),
    "fig4.amplitude": Reference(4, "simulated amplitude, θc = 0, 16 mrad", "m/s", 0.23, "0.23",
                                "abs", 0.005),
    "fig4.time_to_steady": Reference(4, "simulated time to 90 % of it, θc = 0, 16 mrad", "s",
                                     None, "“over 2.5 s” to reach 0.23 m/s", "", 0.0,
                                     "ours reaches 90 % then and settles within 1 % by about 3 s"),
    "fig4.sim_spl_uncoupled": Reference(4, "simulated SPL, θc = 0, 16 mrad", "dB", None,
                                        "117.2 (0.23 m/s by (9))", "abs", 0.2),
    "fig4.spl_uncoupled": Reference(4, "SPL of (23), θc = 0, 16 mrad", "dB", None, "—", "", 0.0,
                                    "{difference:.1f} dB below the simulation: the paper puts "
                                    "such differences down to the bilinear slopes (35), §3.1"),
    "fig4.frequency": Reference(4, "simulated squeal frequency, θc = 0.16 rad", "Hz", 1102.0,
                                "1102", "abs", 1.0),
    "fig4.gain": Reference(4, "SPL amplification of θc = 0.16 rad over θc = 0, (23), 16 mrad",
                           "dB", 5.0, "“about 5 dB”", "abs", 1.0),
    "fig4.sim_gain": Reference(4, "SPL amplification, simulated, 16 mrad", "dB", 5.0,
                               "“about 5 dB”", "abs", 1.0,
                               "(23) lies {below:.1f} dB below the simulation at θc = 0 and "
                               "{above:.1f} dB above it at 0.16 rad"),
    "fig4.growth": Reference(4, "growth rate (19), θc = 0.16 rad, 16 mrad", "1/s", None,
                             "“well predicted”: simulated {simulated:.2f}", "rel", 0.1),
    "fig5.optimum": Reference(5, "½ atan μ (27), the angle of maximum amplification", "rad",
                              math.radians(9.15), "9.15° = 0.1597 rad", "abs", 0.001),
    "fig5.gain": Reference(5, "largest SPL amplification over θc, (23), outer, nominal cr", "dB",
                           4.2, "4.2", "abs", 0.3,
                           "the Taylor form (24) gives {taylor:.2f} dB, near the paper's 4.2: "
                           "its Fig. 5 was likely drawn with (24)"),
    "fig5.gain_angle": Reference(5, "θc of that maximum, (23)", "rad", None,
                                 "“slightly less than atan(μ)/2”", "<"),
    "fig5.gain_taylor": Reference(5, "largest SPL amplification over θc, Taylor form (24)", "dB",
                                  4.2, "4.2", "abs", 0.3),
    "fig5.gain_taylor_angle": Reference(5, "θc of that maximum, (24)", "rad", None,
                                        "“slightly less than atan(μ)/2”", "<"),
    "fig5.gain_low": Reference(5, "largest SPL amplification over θc, (23), outer, 10 % cr", "dB",
                               None, "smaller than at nominal cr ({nominal:.2f})", "<"),
    "fig5.sim_gain": Reference(5, "largest simulated SPL amplification, outer, nominal cr", "dB",
                               4.2, "4.2 (“simulated in Fig. 4”)", "abs", 0.3,
                               "best of the simulated angles; the simulation amplifies less "
                               "than (23) and (24)"),
    "fig5.cs_min": Reference(5, "least cs1, outer, nominal cr", "N·s/m", -490.3,
                             "−490.3 (the case of Fig. 4)", "rel", 0.015),
    "fig5.cs_min_angle": Reference(5, "θc of the least cs1", "rad", None, "½ atan μ (27)", "abs",
                                   0.005),
    "fig5.no_coupling": Reference(5, "θc of no coupling (f = 0): atan μ", "rad", None, "atan(μ)"),
    "fig5.outer_end": Reference(5, "largest θc with squeal, outer, nominal cr", "rad", None,
                                "suppressed beyond atan(μ)", ">"),
    "fig5.inner_end": Reference(5, "largest θc with squeal, inner, nominal cr", "rad", None,
                                "“reduced … then completely suppressed”"),
    "fig6.regime": Reference(6, "regime at q = 2.5°, θc = 0 (1: viscous coupling)", "code", 1.0,
                             "D > 0", "abs", 0.0),
    "fig6.cs1": Reference(6, "cs1 at q = 2.5°", "N·s/m", 103.0, "below cw = 103 (amplifying)",
                          "<"),
    "fig6.gain": Reference(6, "largest SPL amplification over the creepages, (23)", "dB", 4.0,
                           "“only a little higher (< 4 dB)”", "<"),
    "fig6.sim_gain_16": Reference(6, "simulated SPL amplification, 16 mrad", "dB", 4.0, "< 4 dB",
                                  "<"),
    "fig6.sim_gain": Reference(6, "largest simulated SPL amplification, simulated creepages",
                               "dB", 4.0, "< 4 dB", "<", 0.0,
                               "at ξo = {creepage:.0f} mrad, next to the critical creep, where "
                               "the uncoupled squeal is weakest; {rest:.1f} dB at most beyond"),
    "fig7.cs1": Reference(7, "cs1− of (21), θc = 0.16 rad, 16 mrad", "N·s/m", -3.05e4,
                          "−3.05×10⁴", "rel", 0.01),
    "fig7.amplitude": Reference(7, "simulated amplitude, 16 mrad", "m/s", 0.4,
                                "“approaching 0.4 m/s”", "abs", 0.02),
    "fig7.peak": Reference(7, "simulated peak wheel velocity, 16 mrad", "m/s", None,
                           "offset, not symmetric", "", 0.0, "trough {trough} m/s"),
    "fig7.time": Reference(7, "simulated time to 90 % of the amplitude", "s", 0.4,
                           "“in approximately 0.4 s”", "", 0.0,
                           "the paper's 0.4 s is where the slow drift of the offset ends"),
    "fig7.ratio": Reference(7, "amplitude over the no-coupling amplitude, 16 mrad", "-", 1.5,
                            "“at least 1.5 times”", ">"),
    "fig7.least_gain": Reference(7, "least simulated SPL gain over no coupling", "dB", 5.0,
                                 "“at least 5 dB higher”", ">", 0.0,
                                 "below 5 dB at the higher creepages, where the no-coupling "
                                 "squeal is loudest"),
    "fig7.growth": Reference(7, "growth rate (19), 16 mrad", "1/s", None,
                             "“very close”: simulated {simulated:.1f}", "rel", 0.1),
    "fig7.in_scope": Reference(7, "creepages with a level of (23) inside the creep model",
                               "points", 0.0, "none (arrows)", "abs", 0.0),
    "fig8.range": Reference(8, "largest θc of stiffness coupling (D < 0), outer, nominal cr",
                            "rad", None, "within 0 < tan θc < μ", "<", 0.0,
                            "D < 0 from {low:.3f} to {high:.3f} rad"),
    "fig8.matched": Reference(8, "cs1− at ωr = ωw, θc = 0.16 rad", "kN·s/m", -51.2, "−51.2",
                              "rel", 0.01),
    "fig8.minimum": Reference(8, "least cs1− over the closeness of the modes", "kN·s/m", -51.2,
                              "−51.2", "rel", 0.01, "at ωr/ωw = {ratio:.4f}"),
    "fig8.bound": Reference(8, "|cs|max of (30) at ωr = ωw", "kN·s/m", 52.4, "52.4", "rel", 0.01),
    "fig8.matched_10": Reference(8, "cs1− at ωr = ωw, 10 cr", "kN·s/m", -51.2,
                                 "“similar but smaller stabilising effect”", ">"),
    "fig9.rail_mass": Reference(9, "mass-only rail mass matching the stiffness case's ωr", "kg",
                                PAPER_MASS_ONLY_RAIL_MASS, "22.356", "abs", 0.001),
    "fig9.tuned_min": Reference(9, "least cs1− of the mass-only rail tuned to ωw", "N·s/m",
                                -9.43e4, "−9.43×10⁴", "rel", 0.01,
                                "at θc = {angle:.4f} rad; docs/MODEL.md §8's reading −9.39×10⁴"),
    "fig9.tuned_bound": Reference(9, "|cs|max of (30) there", "N·s/m", 9.43e4,
                                  "(31) matched the minimum within 1 %", "rel", 0.01),
    "fig9.mass_ratio_cw": Reference(9, "least cs1 of the mass-only rail (22.356 kg) over cw", "-",
                                    -275.0, "“275 times the wheel damping”", "rel", 0.1,
                                    "about 3 times the paper's; its two ratios (275 cw and 100 "
                                    "times the damping-only least) disagree with each other too"),
    "fig9.mass_vs_damping": Reference(9, "least cs1, mass only over damping only", "-", 100.0,
                                      "“approximately 100 times more negative”", "rel", 0.3),
    "fig9.damping_only": Reference(9, "damping-only cs1 at θc = 0.16 rad (rail of 0.05 kg)",
                                   "N·s/m", None, "(33) with m_r → 0", "rel", 0.01,
                                   "the engine needs a rail mass; 0.05 kg stands for none"),
    "fig9.mass_sim": Reference(9, "least simulated SPL of the mass-only rail", "dB", 130.0,
                               "“exceeded 130 dB”", ">", 0.0,
                               "at ξo = {creepage:.1f} mrad; {low:.0f} to {high:.0f} dB from "
                               "the next creepage on"),
    "fig9.damping_sim16": Reference(9, "simulated SPL at 16 mrad, rail damping only", "dB", None,
                                    "“very close to the full rail model”", "", 0.0,
                                    "complete rail: (23) {complete:.1f} dB, simulated "
                                    "{simulated:.1f} dB (Fig. 4)"),
    "fig9.stiffness_sim16": Reference(9, "simulated SPL at 16 mrad, rail stiffness only", "dB",
                                      None, "“very close to the full rail model”", "", 0.0,
                                      "as without coupling ({uncoupled:.1f} dB, Fig. 4): (32) "
                                      "leaves cs1 = cw"),
    "fig10.fnp_nominal": Reference(10, "|fnp| of (36), the viscous case at nominal cr", "-", None,
                                   "—"),
    "fig10.limit": Reference(10, "largest |fnp| with |error| ≤ 3 dB, viscous coupling", "-",
                             500.0, "500", "rel", 0.25,
                             "read off the sweep (interpolated in log |fnp|); the error passes "
                             "3 dB where (23) reaches reverse sliding"),
    "fig10.error_uncoupled": Reference(10, "error without coupling (fnp = 0)", "dB", 0.0,
                                       "within 3 dB, “unaffected”", "abs", 3.0),
    "fig10.stiffness_points": Reference(10, "rail dampings with (23) inside the creep model, "
                                        "stiffness coupling θc = 0.266 rad", "points", None,
                                        "“values not shown … beyond the scope”", "", 0.0,
                                        "of {total}: this reading's D = 0 lies at 0.285 rad"),
    "fig10.near_points": Reference(10, "the same at θc = 0.28 rad", "points", None, "—", "", 0.0,
                                   "of {total}"),
}
# fmt: on


@dataclass(frozen=True)
class KeyNumber:
    """A number read off a regenerated figure, beside the paper's (:class:`Reference`).

    Attributes
    ----------
    key : str
        Its name in :data:`REFERENCES` and ``key_numbers.json``.
    figure, quantity, unit, paper, paper_text, check, tolerance, note
        As :class:`Reference`'s, the ``{name}`` fields filled.
    value : float
        The regenerated value, in ``unit``.
    """

    key: str
    figure: int
    quantity: str
    value: float
    unit: str
    paper: float | None
    paper_text: str
    check: str
    tolerance: float
    note: str

    @property
    def agrees(self) -> bool | None:
        """The check against the paper; None without one."""
        if self.paper is None or not self.check:
            return None
        if not math.isfinite(self.value):
            return False
        if self.check == "rel":
            return abs(self.value - self.paper) <= self.tolerance * abs(self.paper)
        if self.check == "abs":
            return abs(self.value - self.paper) <= self.tolerance
        if self.check == "<":
            return self.value < self.paper
        return self.value > self.paper


def record(keys: list[KeyNumber], key: str, value: Any, paper: Any = None, **fill: Any) -> None:
    """Append the key number ``key`` of :data:`REFERENCES` with its regenerated ``value``.

    ``paper`` replaces the table's value (a bound read off another curve); ``fill`` fills the
    ``{name}`` fields of its texts.
    """
    r = REFERENCES[key]
    keys.append(
        KeyNumber(
            key=key,
            figure=r.figure,
            quantity=r.quantity,
            value=float(value),
            unit=r.unit,
            paper=float(paper) if paper is not None else r.paper,
            paper_text=r.paper_text.format(**fill),
            check=r.check,
            tolerance=r.tolerance,
            note=r.note.format(**fill),
        )
    )


class Style(NamedTuple):
    """How a series is drawn."""

    color: str
    linestyle: str
    marker: str


@dataclass
class Series:
    """One line of a figure: an analytical curve and, optionally, simulated points and one
    simulated time history.

    Attributes
    ----------
    label : str
    style : Style
    curve_case, curve : CaseBatch, SquealPrediction
        The analytical curve's cases and their prediction.
    point_case, points : CaseBatch, SquealPrediction, optional
        The simulated cases and their prediction.
    history_case, history_prediction : CaseBatch, SquealPrediction, optional
        The case whose time history is drawn.
    runs : list of SimulationResult
        The runs of ``point_case``, once simulated.
    history : SimulationResult, optional
        The run of ``history_case``, once simulated.
    """

    label: str
    style: Style
    curve_case: CaseBatch
    curve: SquealPrediction
    point_case: CaseBatch | None = None
    points: SquealPrediction | None = None
    history_case: CaseBatch | None = None
    history_prediction: SquealPrediction | None = None
    runs: list[SimulationResult] = field(default_factory=list)
    history: SimulationResult | None = None

    def simulated_levels(self) -> tuple[Array, NDArray[np.bool_]]:
        """SPL of each simulated run that squealed [dB] (NaN for one that did not) and
        whether it settled on its limit cycle."""
        levels = [simulated_level(run) for run in self.runs]
        return np.array([s for s, _ in levels]), np.array([k for _, k in levels], dtype=bool)


def make_series(
    label: str,
    style: Style,
    case: dict[str, Any],
    curve: Mapping[str, ArrayLike],
    points: Mapping[str, ArrayLike] | None = None,
    history: Mapping[str, ArrayLike] | None = None,
    **fixed: ArrayLike,
) -> Series:
    """A series of ``case`` with ``fixed`` overrides, its curve, points and history each
    overriding more fields (:meth:`domain.batch.CaseBatch.from_case`)."""
    curve_case = CaseBatch.from_case(case, **fixed, **curve)
    s = Series(label, style, curve_case, predict(curve_case))
    if points is not None:
        s.point_case = CaseBatch.from_case(case, **fixed, **points)
        s.points = predict(s.point_case)
    if history is not None:
        s.history_case = CaseBatch.from_case(case, **fixed, **history)
        s.history_prediction = predict(s.history_case)
    return s


def simulated_level(run: SimulationResult) -> tuple[float, bool]:
    """The SPL of a run that squealed [dB] and whether it settled.

    A run squeals when its final amplitude exceeds the initial wheel velocity (a decaying
    run's is below it); it settled when :func:`domain.simulated_level.steady` says so.
    """
    if run.status != "ok" or not run.velocity_amplitude > INITIAL_VELOCITY:
        return math.nan, False
    return run.spl, steady(run)


def concatenate(batches: Sequence[CaseBatch]) -> CaseBatch:
    """The cases of several batches as one flat batch."""
    return CaseBatch.from_arrays(
        **{
            f.name: np.concatenate([np.ravel(getattr(b, f.name)) for b in batches])
            for f in fields(CaseBatch)
        }
    )


def run_duration(case: CaseBatch, prediction: SquealPrediction, cap: float) -> float:
    """Physical time of a batch's runs [s]: :data:`domain.simulated_level.GROWTH_E_FOLDS`
    e-folds of the slowest predicted squeal and :data:`~domain.simulated_level.MIN_PERIODS`
    wheel periods, at most ``cap`` (the rule of :mod:`domain.simulated_level`)."""
    need = MIN_PERIODS / float(wheel_frequency(case).min())
    growth = prediction.growth_rate.ravel()
    growing = prediction.squeal.ravel() & (growth > 0)
    if growing.any():
        need = max(need, float((GROWTH_E_FOLDS / growth[growing]).max()))
    return min(cap, need)


def simulate(series: Sequence[Series], settings: Settings, at_least: float = 0.0) -> float:
    """Simulate every point and history case of ``series`` in one
    :func:`domain.simulation.simulate_batch` call, filling their runs; the wall time [s].

    The runs last :func:`run_duration`, and at least ``at_least`` [s] (a history shown).
    """
    parts: list[CaseBatch] = []
    fastest: list[Array] = []
    history: list[Array] = []
    for s in series:
        if s.point_case is not None and s.points is not None:
            parts.append(s.point_case)
            # The faster of the wheel and the squealing mode, as the service samples.
            fastest.append(np.fmax(wheel_frequency(s.point_case), s.points.frequency).ravel())
            history.append(np.zeros(s.point_case.wheel_mass.size, dtype=bool))
        if s.history_case is not None:
            parts.append(s.history_case)
            fastest.append(wheel_frequency(s.history_case).ravel())
            history.append(np.ones(1, dtype=bool))
    case = concatenate(parts)
    duration = max(at_least, run_duration(case, predict(case), settings.max_duration))
    # As finely as the service's memory budget allows, between 10 and 40 samples a period: a
    # limit cycle far from a sine (stiffness coupling) needs the finer rate for its peaks.
    frequency = np.concatenate(fastest)
    share = SAMPLE_BUDGET / (frequency.size * duration)
    rate = np.clip(share, SAMPLES_PER_PERIOD * frequency, HISTORY_SAMPLES_PER_PERIOD * frequency)
    rate = np.where(np.concatenate(history), HISTORY_SAMPLES_PER_PERIOD * frequency, rate)
    start = time.perf_counter()
    runs = simulate_batch(
        case,
        duration=duration,
        initial_velocity=INITIAL_VELOCITY,
        sample_rate=rate,
    )
    assert runs is not None  # only a stop request returns None
    wall = time.perf_counter() - start
    k = 0
    for s in series:
        if s.point_case is not None:
            n = s.point_case.wheel_mass.size
            s.runs = runs[k : k + n]
            k += n
        if s.history_case is not None:
            s.history = runs[k]
            k += 1
    return wall


def rail(
    case: dict[str, Any],
    mass: ArrayLike = 1.0,
    damping: ArrayLike = 1.0,
    stiffness: ArrayLike = 1.0,
) -> dict[str, Any]:
    """Overrides scaling both rail directions' mass, damping and stiffness of ``case`` by
    the given factors [-]."""
    out: dict[str, Any] = {}
    for direction in ("vertical", "lateral"):
        values = case["rail"][direction]
        for name, factor in (("mass", mass), ("damping", damping), ("stiffness", stiffness)):
            out[f"rail_{direction}_{name}"] = np.multiply(values[name], factor)
    return out


def rail_of(mass: ArrayLike, damping: ArrayLike, stiffness: ArrayLike) -> dict[str, Any]:
    """Overrides giving both rail directions the same mass [kg], damping [N·s/m] and
    stiffness [N/m]: a rail given in the contact direction."""
    out: dict[str, Any] = {}
    for direction in ("vertical", "lateral"):
        out[f"rail_{direction}_mass"] = mass
        out[f"rail_{direction}_damping"] = damping
        out[f"rail_{direction}_stiffness"] = stiffness
    return out


def mode_1_damping(analysis: StabilityAnalysis) -> Array:
    """(c_s1−, c_s1+) of every case, shape (..., 2) [N·s/m] (equal under viscous coupling)."""
    result: Array = analysis.linearisation.modes.system_modal_damping_pair[..., 0, :]
    return result


def no_coupling_angle(case: dict[str, Any]) -> float:
    """The contact angle (an axial mode) where the coupling factor f of (25) vanishes, tan θc = μ
    [rad]: found on the domain's f, not from its formula."""

    def coupling(theta: float) -> float:
        an = scalar_analysis(case, contact_angle=theta)
        return float(an.linearisation.modes.coupling_factor[0])

    return float(brentq(coupling, 0.1, 1.0, xtol=1e-12))


def scalar_analysis(case: dict[str, Any], **overrides: ArrayLike) -> StabilityAnalysis:
    """:func:`domain.stability.stability_analysis` of one case."""
    return stability_analysis(CaseBatch.from_case(case, **overrides))


# --- drawing ---------------------------------------------------------------------------------


def new_figure(height: float = 7.5) -> Figure:
    """A figure 10 in wide: 80 px an inch at 800 px wide, so that 10 pt text stays legible."""
    return Figure(figsize=(10.0, height), layout="constrained")


def save(fig: Figure, path: Path) -> None:
    """The figure as SVG, without a date, so that reruns give the same bytes."""
    fig.savefig(path, format="svg", metadata={"Date": None})


def plot_analytical(ax: Axes, x: Array, p: SquealPrediction, style: Style, label: str) -> None:
    """The analytical SPL over ``x``: solid inside the bilinear creep model (15), dotted where
    its amplitude reaches reverse full sliding, up-arrows from the model's scope limit where
    (23) has no bounded level (the paper's arrows in Figs 7b and 9a)."""
    spl = p.spl
    inside = p.within_creep_model & np.isfinite(spl)
    beyond = ~p.within_creep_model & np.isfinite(spl)
    # The dotted part takes its neighbours' ends, so that the line does not break between them.
    around = (np.convolve(beyond.astype(float), [1, 1, 1], "same") > 0) & np.isfinite(spl)
    ax.plot(
        x,
        np.where(inside, spl, np.nan),
        color=style.color,
        ls=style.linestyle,
        label=label if inside.any() else None,
    )
    if beyond.any():
        ax.plot(
            x,
            np.where(around, spl, np.nan),
            color=style.color,
            ls=":",
            lw=1.2,
            label=f"{label} beyond the creep model (15)",
        )
    unbounded = p.squeal & (p.amplitude_status == AmplitudeStatus.UNBOUNDED)
    if unbounded.any():
        limit = elementwise(sound_pressure_level, p.reverse_sliding_limit, p.case.spl_offset)
        ax.plot(
            x,
            np.where(unbounded, limit, np.nan),
            color=style.color,
            ls="-.",
            lw=1.0,
            label=f"{label} unbounded: arrows from the limit of (15)",
        )
        index = np.flatnonzero(unbounded)
        for i in index[:: max(1, index.size // 8)]:
            ax.annotate(
                "",
                xy=(x[i], limit[i] + 4.0),
                xytext=(x[i], limit[i]),
                arrowprops={"arrowstyle": "->", "color": style.color},
            )


def plot_simulated(ax: Axes, x: Array, series: Series, label: str) -> None:
    """Simulated levels: filled markers where the run settled, hollow where it did not."""
    spl, settled = series.simulated_levels()
    st = series.style
    ax.plot(x[settled], spl[settled], ls="none", marker=st.marker, color=st.color, label=label)
    if (~settled & np.isfinite(spl)).any():
        ax.plot(
            x[~settled],
            spl[~settled],
            ls="none",
            marker=st.marker,
            mfc="none",
            color=st.color,
            label=f"{label}, not settled in the run",
        )


def envelope(run: SimulationResult, until: float, bins: int = 1500) -> tuple[Array, Array, Array]:
    """Least and greatest wheel velocity in each of at most ``bins`` spans (of two periods at
    least) of the run up to ``until`` [s]: what a dense oscillation looks like, in few points."""
    if math.isfinite(run.frequency):
        bins = max(10, min(bins, int(until * run.frequency / 2)))
    keep = run.time <= until
    t, v = run.time[keep], run.channel("wheel_velocity")[keep]
    edges = np.unique(np.linspace(0, t.size, bins + 1).astype(int))[:-1]
    return t[edges], np.minimum.reduceat(v, edges), np.maximum.reduceat(v, edges)


def plot_history(
    ax: Axes, entries: Sequence[tuple[Series, bool]], until: float, scope: Series | None = None
) -> None:
    """Simulated wheel-velocity histories and, where asked, the analytical amplitude (23)
    (dashed) and initial growth (19) (dotted); with ``scope``, its creep-model limit."""
    top = 0.0
    for s, analytical in entries:
        assert s.history is not None and s.history_prediction is not None
        top = max(top, float(np.abs(s.history.channel("wheel_velocity")).max()))
        if analytical:
            top = max(top, float(np.nan_to_num(s.history_prediction.velocity_amplitude[0])))
    # The louder first, so that the quieter history stays visible on top of it.
    for s, analytical in sorted(entries, key=lambda e: -amplitude_of(e[0])):
        assert s.history is not None and s.history_prediction is not None
        t, lo, hi = envelope(s.history, until)
        ax.fill_between(
            t, lo, hi, color=s.style.color, alpha=0.45, lw=0, label=f"{s.label}, simulated"
        )
        if not analytical:
            continue
        p = s.history_prediction
        amplitude = float(p.velocity_amplitude[0])
        if math.isfinite(amplitude) and amplitude > 0:
            ax.axhline(amplitude, color=s.style.color, ls="--", lw=1.2, label=f"{s.label}, (23)")
            ax.axhline(-amplitude, color=s.style.color, ls="--", lw=1.2)
        sigma = float(p.closed_form_growth_rate[0])
        tg = np.linspace(0.0, until, 600)
        # The growth rate σ of (19) is, by its definition in 1/s, the envelope's slope of
        # ln amplitude from the engine's initial wheel velocity.
        grown = INITIAL_VELOCITY * np.exp(sigma * tg)
        grown[grown > 1.3 * top] = np.nan
        ax.plot(tg, grown, color=s.style.color, ls=":", lw=1.5, label=f"{s.label}, growth (19)")
        ax.plot(tg, -grown, color=s.style.color, ls=":", lw=1.5)
    if scope is not None and scope.history_prediction is not None:
        limit = float(scope.history_prediction.reverse_sliding_limit[0])
        ax.axhline(limit, color="0.3", ls="-.", lw=1.0, label="scope limit of (15)")
        ax.axhline(-limit, color="0.3", ls="-.", lw=1.0)
    ax.set_xlim(0.0, until)
    ax.set_ylim(-1.3 * top, 1.3 * top)
    ax.set_xlabel(TIME)
    ax.set_ylabel(WHEEL_VELOCITY)
    ax.legend(loc="upper left", fontsize=8, ncols=2)


def amplitude_of(s: Series) -> float:
    """The simulated amplitude of a series' history [m/s]."""
    assert s.history is not None
    return s.history.velocity_amplitude


def plot_zoom(ax: Axes, s: Series, at: float) -> None:
    """A few cycles of the wheel velocity and the friction force around ``at`` [s]."""
    run = s.history
    assert run is not None
    period = 1.0 / (run.frequency if math.isfinite(run.frequency) else 1000.0)
    keep = (run.time >= at - 2.5 * period) & (run.time <= at + 2.5 * period)
    t = run.time[keep]
    ax.plot(t, run.channel("wheel_velocity")[keep], color=s.style.color, label=WHEEL_VELOCITY)
    ax.set_xlabel(TIME)
    ax.set_ylabel(WHEEL_VELOCITY, color=s.style.color)
    right = ax.twinx()
    right.plot(
        t,
        run.history[keep, CHANNELS.index("friction_force")],
        color="tab:orange",
        ls="--",
        lw=1.2,
        label=FRICTION_FORCE,
    )
    # Reversed: the force on the wheel, −Ff cos q in (1), then rises with the velocity, as
    # the paper's zoom-ups show it in phase.
    right.invert_yaxis()
    right.set_ylabel(FRICTION_FORCE + ", axis reversed", color="tab:orange")
    ax.set_title(f"(b) zoom-up at t = {at:g} s")


def creepage_axis(series: Series) -> tuple[Array, Array]:
    """Nominal creepages ξ_o (7) of a sweep's curve and points [mrad]."""
    assert series.point_case is not None
    return series.curve_case.nominal_creepage * MRAD, series.point_case.nominal_creepage * MRAD


def history_figure() -> tuple[Figure, dict[str, Axes]]:
    """The layout of Figs 4, 6 and 7: (a) the histories across the width, (b) the zoom-up,
    (c) SPL against creepage, the legend of (c) below them."""
    fig = new_figure(9.0)
    axes = fig.subplot_mosaic(
        [["a", "a"], ["b", "c"], ["legend", "legend"]], height_ratios=[1.0, 1.0, 0.22]
    )
    return fig, axes


def legend_in(ax: Axes, *sources: Axes, ncols: int = 2) -> None:
    """The legend of the ``sources``' lines in an axes of its own: inside a crowded panel it
    would hide the curves."""
    handles: list[Any] = []
    labels: list[str] = []
    for source in sources:
        for handle, label in zip(*source.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    ax.axis("off")
    ax.legend(handles, labels, loc="upper center", ncols=ncols, fontsize=7.5, frameon=False)


def draw_history_figure(
    path: Path,
    entries: Sequence[tuple[Series, bool]],
    until: float,
    history_title: str,
    zoom: tuple[Series, float],
    sweeps: Sequence[Series],
    sweep_title: str,
    suptitle: str,
    scope: Series | None = None,
) -> None:
    """The layout of Figs 4, 6 and 7: (a) the simulated histories with the analytical
    predictions, (b) a zoom-up of one at a time [s], (c) the SPL against nominal creepage."""
    fig, axes = history_figure()
    plot_history(axes["a"], entries, until=until, scope=scope)
    axes["a"].set_title(history_title)
    plot_zoom(axes["b"], *zoom)
    plot_spl_sweep(axes["c"], sweeps, sweep_title)
    legend_in(axes["legend"], axes["c"])
    fig.suptitle(suptitle)
    save(fig, path)


def plot_spl_sweep(ax: Axes, sweeps: Sequence[Series], title: str) -> None:
    """SPL against nominal lateral creepage: analytical curves and simulated points."""
    for s in sweeps:
        x_curve, x_points = creepage_axis(s)
        plot_analytical(ax, x_curve, s.curve, s.style, f"{s.label}: (23)")
        plot_simulated(ax, x_points, s, f"{s.label}: simulated")
    ax.set_xlabel(CREEPAGE)
    ax.set_ylabel(SPL)
    ax.set_title(title)
    ax.grid(alpha=0.3)


# --- the figures -----------------------------------------------------------------------------

NO_COUPLING = Style("black", "--", "o")
COUPLED = Style("tab:blue", "-", "s")


def creepage_sweep(
    label: str, style: Style, case: dict[str, Any], settings: Settings, **fixed: ArrayLike
) -> Series:
    """Analytical curve over θ_A of 1 to 30 mrad, the settings' simulated angles of attack and
    the 16 mrad time history."""
    return make_series(
        label,
        style,
        case,
        curve={"angle_of_attack": np.linspace(0.001, 0.030, settings.curve_points)},
        points={"angle_of_attack": np.array(settings.attack_angles)},
        history={"angle_of_attack": NOMINAL_ATTACK},
        **fixed,
    )


def figure_3(settings: Settings, out: Path, keys: list[KeyNumber]) -> None:
    """Fig. 3: the de Beer creep curve (5) and its bilinear approximation (15) tuned by (35)."""
    case = CaseBatch.from_case(MEEHAN2020)
    p = predict(case)
    c = MEEHAN2020["creep"]
    xi = np.linspace(0.0, 0.050, 4 * settings.curve_points)
    load, speed = MEEHAN2020["contact"]["normal_load"], MEEHAN2020["operation"]["rolling_speed"]
    de_beer_args = (c["static_friction"], c["contact_parameter"], load, speed)
    de_beer = elementwise(creep.de_beer_friction, xi, *de_beer_args)
    kz1, kz2 = float(p.slip_slope[0]), float(p.sliding_slope[0])
    bilinear = elementwise(creep.bilinear_friction, xi, kz1, kz2, c["critical_creep"])
    xo = float(case.nominal_creepage[0])
    fig = new_figure(5.5)
    ax = fig.subplots()
    ax.plot(xi * MRAD, de_beer, color="black", label="de Beer curve (5), simulation")
    ax.plot(
        xi * MRAD,
        bilinear,
        color="tab:blue",
        ls=":",
        lw=2.0,
        label=f"bilinear curve (15), analytical: kz1 = {kz1:.3f}, kz2 = {kz2:.4f} (35)",
    )
    marks = [(c["critical_creep"], "critical creep ξc"), (xo, "nominal creepage ξo")]
    for value, name in marks:
        mu = float(elementwise(creep.de_beer_friction, value, *de_beer_args))
        ax.plot(value * MRAD, mu, "o", color="tab:red")
        ax.annotate(
            f"{name} = {value * MRAD:g} mrad",
            (value * MRAD, mu),
            textcoords="offset points",
            xytext=(6, 8),
        )
    ax.text(
        0.98,
        0.04,
        "measured curve of [23] not reproduced:\nthe paper gives no data",
        transform=ax.transAxes,
        ha="right",
        va="bottom",
        fontsize=9,
        color="0.3",
    )
    ax.set_xlabel(LATERAL_CREEPAGE)
    ax.set_ylabel(ADHESION)
    ax.set_xlim(0.0, xi[-1] * MRAD)
    ax.set_ylim(0.0, 0.5)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    fig.suptitle("Fig. 3 — dry creep curves of Table 1 at V0 = 17.8 m/s")
    save(fig, out / "fig3.svg")
    record(keys, "fig3.kz1", kz1)
    record(keys, "fig3.kz2", kz2)


def figure_4(settings: Settings, out: Path, keys: list[KeyNumber]) -> tuple[Series, Series, float]:
    """Fig. 4: no coupling (θc = 0) against maximum viscous coupling (θc = 0.16 rad).

    Returns the no-coupling and viscous sweeps (Figs 6, 7 and 9 refer to them) and the
    simulation's wall time.
    """
    none = creepage_sweep(
        "no coupling, θc = 0", NO_COUPLING, MEEHAN2020, settings, contact_angle=0.0
    )
    viscous = creepage_sweep(
        "viscous coupling, θc = 0.16 rad",
        COUPLED,
        MEEHAN2020,
        settings,
        contact_angle=COUPLED_CONTACT_ANGLE,
    )
    shown = min(3.0, settings.max_duration)
    wall = simulate([none, viscous], settings, at_least=shown)
    draw_history_figure(
        out / "fig4.svg",
        [(viscous, True), (none, True)],
        shown,
        "(a) simulated wheel velocity at ξo = 16 mrad, with the analytical predictions",
        (viscous, 0.3),
        [none, viscous],
        "(c) SPL against nominal creepage (paper's Fig. 4b)",
        "Fig. 4 — no mode coupling (θc = 0) and maximum viscous mode coupling (θc = 0.16 rad)\n"
        "Table 1, leading outer wheel, V0 = 17.8 m/s",
    )

    a0 = scalar_analysis(MEEHAN2020, contact_angle=0.0)
    a16 = scalar_analysis(MEEHAN2020, contact_angle=COUPLED_CONTACT_ANGLE)
    assert none.history is not None and viscous.history is not None
    assert none.history_prediction is not None and viscous.history_prediction is not None
    spl_none = float(none.history_prediction.spl[0])
    spl_viscous = float(viscous.history_prediction.spl[0])
    sim_none, sim_viscous = simulated_level(none.history)[0], simulated_level(viscous.history)[0]
    record(keys, "fig4.cs1_uncoupled", mode_1_damping(a0)[0, 0])
    record(keys, "fig4.cs1_viscous", mode_1_damping(a16)[0, 0])
    record(keys, "fig4.wheel_frequency", a16.wheel_frequency[0])
    record(keys, "fig4.rail_frequency", a16.rail_frequency[0])
    record(keys, "fig4.amplitude", none.history.velocity_amplitude)
    record(keys, "fig4.time_to_steady", none.history.time_to_steady)
    paper_amplitude = REFERENCES["fig4.amplitude"].paper
    assert paper_amplitude is not None
    paper_spl = sound_pressure_level(paper_amplitude, MEEHAN2020["acoustics"]["spl_offset"])
    record(keys, "fig4.sim_spl_uncoupled", sim_none, paper=paper_spl)
    record(keys, "fig4.spl_uncoupled", spl_none, difference=sim_none - spl_none)
    record(keys, "fig4.frequency", viscous.history.frequency)
    record(keys, "fig4.gain", spl_viscous - spl_none)
    record(
        keys,
        "fig4.sim_gain",
        sim_viscous - sim_none,
        below=sim_none - spl_none,
        above=spl_viscous - sim_viscous,
    )
    growth = viscous.history.growth_rate
    record(
        keys,
        "fig4.growth",
        viscous.history_prediction.closed_form_growth_rate[0],
        paper=growth,
        simulated=growth,
    )
    return none, viscous, wall


def figure_5(settings: Settings, out: Path, keys: list[KeyNumber]) -> float:
    """Fig. 5: SPL and c_s1 against contact angle for both wheels and two rail dampings."""
    angles = np.linspace(0.0, 0.5, settings.curve_points)
    sim = np.array(settings.contact_angles)
    styles = {
        ("outer", 1.0): Style("tab:blue", "-", "s"),
        ("inner", 1.0): Style("tab:red", "-.", "^"),
        ("outer", 0.1): Style("tab:blue", "--", "s"),
        ("inner", 0.1): Style("tab:red", ":", "^"),
    }
    series: dict[tuple[str, float], Series] = {}
    for (wheel, factor), style in styles.items():
        position = WheelPosition.LEADING_OUTER if wheel == "outer" else WheelPosition.LEADING_INNER
        label = f"leading {wheel}, {'nominal cr' if factor == 1.0 else '10 % cr'}"
        series[wheel, factor] = make_series(
            label,
            style,
            MEEHAN2020,
            curve={"contact_angle": angles},
            points={"contact_angle": sim} if factor == 1.0 else None,
            sliding_direction=float(position),
            **rail(MEEHAN2020, damping=factor),
        )
    wall = simulate([s for s in series.values() if s.point_case is not None], settings)
    analyses = {k: stability_analysis(s.curve_case) for k, s in series.items()}
    outer = analyses["outer", 1.0]
    # ½ atan μ (27) at the angle that is its own fixed point (μ(ξ_o) varies a little with θc).
    half = outer.optimum.amplification_angle
    optimum = float(half[np.argmin(np.abs(angles - half))])

    no_coupling = no_coupling_angle(MEEHAN2020)

    fig = new_figure(7.0)
    axes = fig.subplot_mosaic([["a", "b"], ["legend", "legend"]], height_ratios=[1.0, 0.22])
    a, b = axes["a"], axes["b"]
    floor = 100.0
    for k, s in series.items():
        spl = s.curve.spl
        x, y = angles, spl
        finite = np.flatnonzero(np.isfinite(spl))
        if finite.size and finite[-1] < spl.size - 1:  # squeal suppressed: the vertical descent
            x = np.append(angles[: finite[-1] + 1], angles[finite[-1]])
            y = np.append(spl[: finite[-1] + 1], floor)
        a.plot(x, y, color=s.style.color, ls=s.style.linestyle, label=f"{s.label}, analytical")
        if s.point_case is not None:
            plot_simulated(a, sim, s, f"{s.label}, simulated")
        b.plot(
            angles,
            mode_1_damping(analyses[k])[..., 0],
            color=s.style.color,
            ls=s.style.linestyle,
            label=s.label,
        )
    outer_curve = series["outer", 1.0].curve
    offset = MEEHAN2020["acoustics"]["spl_offset"]
    taylor = elementwise(sound_pressure_level, outer_curve.velocity_amplitude_taylor, offset)
    a.plot(
        angles,
        taylor,
        color="tab:blue",
        lw=0.8,
        alpha=0.6,
        label="leading outer, nominal cr, Taylor form (24)",
    )
    for ax in (a, b):
        ax.axvline(optimum, color="0.4", lw=0.8, ls="--")
        ax.axvline(no_coupling, color="0.4", lw=0.8, ls=":")
        ax.set_xlabel(CONTACT_ANGLE)
        ax.set_xlim(-0.01, angles[-1])
        ax.grid(alpha=0.3)
    a.text(optimum, floor + 0.5, " ½ atan μ", fontsize=8, color="0.3")
    a.text(no_coupling, floor + 0.5, " atan μ", fontsize=8, color="0.3")
    a.set_ylim(floor, 125.0)
    a.set_ylabel(SPL)
    a.set_title("(a) SPL, ξo = 16 mrad")
    legend_in(axes["legend"], a, ncols=3)
    b.set_ylabel(MODAL_DAMPING)
    b.set_ylim(-800.0, 3000.0)
    b.set_title("(b) system modal damping of the wheel mode")
    b.legend(fontsize=8, loc="upper left")
    fig.suptitle(
        "Fig. 5 — effect of contact angle for both wheels, nominal and 10 % rail damping\n"
        "Table 1, θA = 16 mrad, V0 = 17.8 m/s"
    )
    save(fig, out / "fig5.svg")

    def amplification(level: Callable[[float], float]) -> tuple[float, float]:
        result = minimize_scalar(
            lambda t: -level(t), bounds=(0.02, 0.3), method="bounded", options={"xatol": 1e-7}
        )
        return -float(result.fun) - level(0.0), float(result.x)

    def spl_at(factor: float, which: str = "spl") -> Callable[[float], float]:
        def level(theta: float) -> float:
            p = predict(
                CaseBatch.from_case(
                    MEEHAN2020, contact_angle=theta, **rail(MEEHAN2020, damping=factor)
                )
            )
            if which == "spl":
                return float(p.spl[0])
            return float(sound_pressure_level(float(p.velocity_amplitude_taylor[0]), offset))

        return level

    gain, at = amplification(spl_at(1.0))
    gain_taylor, at_taylor = amplification(spl_at(1.0, "taylor"))
    gain_low, _ = amplification(spl_at(0.1))
    sim_spl, settled = series["outer", 1.0].simulated_levels()
    sim_spl = np.where(settled, sim_spl, np.nan)
    inner_spl = series["inner", 1.0].curve.spl
    inner_end = angles[np.flatnonzero(np.isfinite(inner_spl))[-1]]
    outer_end = angles[np.flatnonzero(np.isfinite(outer_curve.spl))[-1]]
    cs_outer = mode_1_damping(outer)[..., 0]
    record(keys, "fig5.optimum", optimum)
    record(keys, "fig5.gain", gain, taylor=gain_taylor)
    record(keys, "fig5.gain_angle", at, paper=optimum)
    record(keys, "fig5.gain_taylor", gain_taylor)
    record(keys, "fig5.gain_taylor_angle", at_taylor, paper=optimum)
    record(keys, "fig5.gain_low", gain_low, paper=gain, nominal=gain)
    record(keys, "fig5.sim_gain", np.nanmax(sim_spl) - sim_spl[0])
    record(keys, "fig5.cs_min", cs_outer.min())
    record(keys, "fig5.cs_min_angle", angles[np.argmin(cs_outer)], paper=optimum)
    record(keys, "fig5.no_coupling", no_coupling)
    record(keys, "fig5.outer_end", outer_end, paper=no_coupling)
    record(keys, "fig5.inner_end", inner_end)
    return wall


def figure_6(settings: Settings, out: Path, keys: list[KeyNumber], none: Series) -> float:
    """Fig. 6: a non-axial wheel mode, q = 2.5° at θc = 0, against no coupling."""
    mode = creepage_sweep(
        "wheel mode angle q = 2.5°",
        Style("tab:green", "-", "D"),
        MEEHAN2020,
        settings,
        contact_angle=0.0,
        mode_angle=WHEEL_MODE_ANGLE,
    )
    shown = min(3.0, settings.max_duration)
    wall = simulate([mode], settings, at_least=shown)
    draw_history_figure(
        out / "fig6.svg",
        [(mode, True), (none, True)],
        shown,
        "(a) simulated wheel velocity at ξo = 16 mrad, with the analytical predictions",
        (mode, 0.6),
        [none, mode],
        "(c) SPL against nominal creepage (paper's Fig. 6b)",
        "Fig. 6 — non-axial wheel mode q = 2.5° against no mode coupling (q = 0)\n"
        "Table 1, θc = 0, leading outer wheel, V0 = 17.8 m/s",
    )
    assert mode.points is not None and none.points is not None
    assert mode.history is not None and none.history is not None
    gain = mode.curve.spl - none.curve.spl
    sim_mode, settled_mode = mode.simulated_levels()
    sim_none, settled_none = none.simulated_levels()
    both = settled_mode & settled_none
    analysis = scalar_analysis(MEEHAN2020, contact_angle=0.0, mode_angle=WHEEL_MODE_ANGLE)
    record(keys, "fig6.regime", analysis.linearisation.modes.regime[0])
    record(keys, "fig6.cs1", mode_1_damping(analysis)[0, 0])
    record(keys, "fig6.gain", np.nanmax(gain))
    record(
        keys,
        "fig6.sim_gain_16",
        simulated_level(mode.history)[0] - simulated_level(none.history)[0],
    )
    gains = np.where(both, sim_mode - sim_none, np.nan)
    largest = int(np.nanargmax(gains)) if both.any() else 0
    record(
        keys,
        "fig6.sim_gain",
        gains[largest],
        creepage=mode.point_case.nominal_creepage[largest] * MRAD if mode.point_case else math.nan,
        rest=np.nanmax(gains[largest + 1 :])
        if np.isfinite(gains[largest + 1 :]).any()
        else math.nan,
    )
    return wall


def figure_7(settings: Settings, out: Path, keys: list[KeyNumber], none: Series) -> float:
    """Fig. 7: stiffness coupling (§3.2 rail, θc = 0.16 rad) against no coupling."""
    stiff = creepage_sweep(
        "stiffness coupling, θc = 0.16 rad",
        Style("tab:purple", "-", "v"),
        MEEHAN2020_STIFFNESS,
        settings,
    )
    wall = simulate([stiff], settings, at_least=0.6)
    draw_history_figure(
        out / "fig7.svg",
        [(stiff, True), (none, False)],
        0.6,
        "(a) simulated wheel velocity at ξo = 16 mrad ((23) is unbounded here: no "
        "analytical amplitude)",
        (stiff, 0.016),
        [none, stiff],
        "(c) SPL against nominal creepage (paper's Fig. 7b)",
        "Fig. 7 — stiffness mode coupling (θc = 0.16 rad) against no mode coupling (θc = 0)\n"
        "rail masses ×1.35 and dampings ×0.05 (§3.2), leading outer wheel, V0 = 17.8 m/s",
        scope=stiff,
    )
    assert stiff.history is not None and none.history is not None
    assert stiff.history_prediction is not None
    assert stiff.history_case is not None
    analysis = stability_analysis(stiff.history_case)
    sim_stiff, settled_stiff = stiff.simulated_levels()
    sim_none, settled_none = none.simulated_levels()
    both = settled_stiff & settled_none
    run = stiff.history
    record(keys, "fig7.cs1", mode_1_damping(analysis)[0, 0])
    record(keys, "fig7.amplitude", run.velocity_amplitude)
    record(keys, "fig7.peak", run.peak_velocity, trough=format_number(run.trough_velocity, "m/s"))
    record(keys, "fig7.time", run.time_to_steady)
    record(keys, "fig7.ratio", run.velocity_amplitude / none.history.velocity_amplitude)
    least = np.min((sim_stiff - sim_none)[both]) if both.any() else math.nan
    record(keys, "fig7.least_gain", least)
    record(
        keys,
        "fig7.growth",
        stiff.history_prediction.closed_form_growth_rate[0],
        paper=run.growth_rate,
        simulated=run.growth_rate,
    )
    record(
        keys, "fig7.in_scope", np.count_nonzero(stiff.curve.within_creep_model & stiff.curve.squeal)
    )
    return wall


def figure_8(settings: Settings, out: Path, keys: list[KeyNumber]) -> None:
    """Fig. 8: c_s1± of the stiffness case against contact angle and against the closeness of
    the uncoupled modes (the rail stiffnesses scaled)."""
    case = MEEHAN2020_STIFFNESS
    angles = np.linspace(0.0, 0.6, 2 * settings.curve_points)
    factors = np.linspace(0.80, 1.25, 2 * settings.curve_points)
    fig = new_figure(5.5)
    a, b = fig.subplots(1, 2)
    lines = [
        (WheelPosition.LEADING_OUTER, 1.0, "tab:purple", "leading outer, nominal cr"),
        (WheelPosition.LEADING_OUTER, 10.0, "tab:orange", "leading outer, 10 cr"),
        (WheelPosition.LEADING_INNER, 1.0, "tab:red", "leading inner, nominal cr"),
    ]
    stiffness_range: tuple[float, float] = (math.nan, math.nan)
    for position, factor, color, label in lines:
        an = stability_analysis(
            CaseBatch.from_case(
                case,
                contact_angle=angles,
                sliding_direction=float(position),
                **rail(case, damping=factor),
            )
        )
        pair = mode_1_damping(an) * KILO
        a.plot(angles, pair[:, 0], color=color, label=f"{label}, negatively damped")
        a.plot(angles, pair[:, 1], color=color, ls="-.", label=f"{label}, positively damped")
        coupled = an.linearisation.modes.regime == Regime.STIFFNESS_COUPLING
        if position == WheelPosition.LEADING_OUTER and factor == 1.0 and coupled.any():
            stiffness_range = (float(angles[coupled].min()), float(angles[coupled].max()))
            a.axvspan(*stiffness_range, color="tab:purple", alpha=0.08, lw=0)
        if position != WheelPosition.LEADING_OUTER:
            continue
        sweep = stability_analysis(
            CaseBatch.from_case(case, **rail(case, damping=factor, stiffness=factors))
        )
        ratio = sweep.rail_frequency / sweep.wheel_frequency
        pair = mode_1_damping(sweep) * KILO
        b.plot(ratio, pair[:, 0], color=color, label=f"{label}, negatively damped")
        b.plot(ratio, pair[:, 1], color=color, ls="-.", label=f"{label}, positively damped")
    a.text(
        0.5 * sum(stiffness_range),
        -45.0,
        "D < 0\n(outer, nominal cr)",
        ha="center",
        fontsize=8,
        color="tab:purple",
    )
    a.set_xlabel(CONTACT_ANGLE)
    a.set_title("(a) against contact angle, ξo = 16 mrad")

    def matched(factor: float) -> tuple[float, StabilityAnalysis]:
        """The rail-stiffness factor giving ω_r = ω_w, and the analysis there."""

        def mismatch(k: float) -> float:
            an = scalar_analysis(case, **rail(case, damping=factor, stiffness=k))
            return float(an.rail_frequency[0] / an.wheel_frequency[0] - 1.0)

        k = float(brentq(mismatch, 0.8, 1.1, xtol=1e-14))
        return k, scalar_analysis(case, **rail(case, damping=factor, stiffness=k))

    k_match, at_match = matched(1.0)
    best = minimize_scalar(
        lambda k: float(mode_1_damping(scalar_analysis(case, **rail(case, stiffness=k)))[0, 0]),
        bounds=(k_match - 0.05, k_match + 0.05),
        method="bounded",
        options={"xatol": 1e-9},
    )
    at_best = scalar_analysis(case, **rail(case, stiffness=float(best.x)))
    bound = float(at_match.max_stiffness_coupling_damping[0])
    _, at_match_10 = matched(10.0)
    b.axhline(-bound * KILO, color="0.4", ls="--", lw=0.8, label="±|cs|max of (30)")
    b.axhline(bound * KILO, color="0.4", ls="--", lw=0.8)
    b.axvline(1.0, color="0.4", lw=0.6, ls=":")
    b.set_xlabel(FREQUENCY_RATIO)
    b.set_title("(b) against closeness of the modes, θc = 0.16 rad")
    for ax in (a, b):
        ax.set_ylabel(MODAL_DAMPING_KILO)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper right")
        ax.set_ylim(-70.0, 75.0)
    fig.suptitle(
        "Fig. 8 — system modal damping under stiffness mode coupling\n"
        "rail masses ×1.35 and dampings ×0.05 (§3.2), V0 = 17.8 m/s"
    )
    save(fig, out / "fig8.svg")
    record(
        keys,
        "fig8.range",
        stiffness_range[1],
        paper=no_coupling_angle(case),
        low=stiffness_range[0],
        high=stiffness_range[1],
    )
    record(keys, "fig8.matched", mode_1_damping(at_match)[0, 0] * KILO)
    ratio = at_best.rail_frequency[0] / at_best.wheel_frequency[0]
    record(keys, "fig8.minimum", best.fun * KILO, ratio=ratio)
    record(keys, "fig8.bound", bound * KILO)
    record(keys, "fig8.matched_10", mode_1_damping(at_match_10)[0, 0] * KILO)


def figure_9(
    settings: Settings, out: Path, keys: list[KeyNumber], none: Series, viscous: Series
) -> float:
    """Fig. 9: the single rail parameter models (31)–(33) at θc = 0.16 rad; ``none`` and
    ``viscous`` are Fig. 4's sweeps, whose simulated 16 mrad levels the table quotes."""
    case = MEEHAN2020
    reference = scalar_analysis(MEEHAN2020_STIFFNESS)

    def mass_only(mass: float) -> dict[str, Any]:
        return rail_of(mass, 0.0, 0.0)

    def rail_frequency_mismatch(mass: float, theta: float, target: float) -> float:
        an = scalar_analysis(case, contact_angle=theta, **mass_only(mass))
        return float(an.rail_frequency[0]) - target

    # The paper's mass-only rail matches the stiffness case's ω_r (Fig. 9 caption: 22.356 kg).
    target = float(reference.rail_frequency[0])
    rail_mass = float(
        brentq(
            rail_frequency_mismatch, 1.0, 200.0, xtol=1e-12, args=(COUPLED_CONTACT_ANGLE, target)
        )
    )

    def tuned(theta: float) -> StabilityAnalysis:
        """Mass only, its ω_r tuned to the wheel's ω_w at θc."""

        def mismatch(mass: float) -> float:
            an = scalar_analysis(case, contact_angle=theta, **mass_only(mass))
            return float(an.rail_frequency[0] - an.wheel_frequency[0])

        mass = float(brentq(mismatch, 1.0, 200.0, xtol=1e-12))
        return scalar_analysis(case, contact_angle=theta, **mass_only(mass))

    best = minimize_scalar(
        lambda t: float(mode_1_damping(tuned(t))[0, 0]),
        bounds=(0.05, 0.3),
        method="bounded",
        options={"xatol": 1e-8},
    )
    at_best = tuned(float(best.x))

    def masses(mass: float) -> dict[str, Any]:
        return {"rail_vertical_mass": mass, "rail_lateral_mass": mass}

    models: dict[str, tuple[Style, dict[str, Any]]] = {
        "stiffness only": (
            Style("tab:green", "-", "o"),
            {
                **rail_of(STIFFNESS_ONLY_RAIL_MASS, STIFFNESS_ONLY_RAIL_DAMPING, np.nan),
                **{k: v for k, v in rail(case).items() if k.endswith("stiffness")},
            },
        ),
        "damping only": (
            Style("tab:blue", "--", "s"),
            {**rail(case, stiffness=0.0), **masses(DAMPING_ONLY_RAIL_MASS)},
        ),
        "mass only": (Style("tab:red", "-.", "^"), mass_only(rail_mass)),
    }
    attack = np.linspace(0.001, 0.030, settings.curve_points)
    angles = np.linspace(0.0, 0.5, settings.curve_points)
    series = {
        name: make_series(
            f"rail {name}",
            style,
            case,
            curve={"angle_of_attack": attack},
            points={"angle_of_attack": np.array(settings.single_rail_attack_angles)},
            contact_angle=COUPLED_CONTACT_ANGLE,
            **overrides,
        )
        for name, (style, overrides) in models.items()
    }
    full = make_series(
        "complete rail (Table 1)",
        Style("0.5", ":", "."),
        case,
        curve={"angle_of_attack": attack},
        contact_angle=COUPLED_CONTACT_ANGLE,
    )
    wall = simulate(list(series.values()), settings)

    fig = new_figure(7.5)
    axes = fig.subplot_mosaic([["a", "b"], ["la", "lb"]], height_ratios=[1.0, 0.3])
    a, b = axes["a"], axes["b"]
    x_full = full.curve_case.nominal_creepage * MRAD
    a.plot(x_full, full.curve.spl, color="0.5", ls=":", lw=2.0, label="complete rail, analytical")
    damping: dict[str, Array] = {}
    limit_33 = np.full(angles.shape, np.nan)
    for name, s in series.items():
        x_curve, x_points = creepage_axis(s)
        plot_analytical(a, x_curve, s.curve, s.style, f"{s.label}, analytical")
        plot_simulated(a, x_points, s, f"{s.label}, simulated")
        an = stability_analysis(
            CaseBatch.from_case(
                case, contact_angle=angles, angle_of_attack=NOMINAL_ATTACK, **models[name][1]
            )
        )
        damping[name] = mode_1_damping(an)[..., 0]
        b.plot(angles, damping[name], color=s.style.color, ls=s.style.linestyle, label=s.label)
        if name == "damping only":
            w, lin = case["wheel"], an.linearisation
            limit_33 = elementwise(
                single_rail_parameter_models,
                w["mass"],
                w["damping"],
                w["stiffness"],
                lin.rail_mass,
                lin.rail_damping,
                0.0,
                case["contact"]["stiffness"],
                lin.modes.coupling_factor,
            ).damping_only_damping
            b.plot(
                angles, limit_33, color="black", lw=0.8, label="rail damping only, (33): cw + f cr"
            )
    for label, source, style in (
        ("complete rail (Table 1)", case, ":"),
        ("complete rail (§3.2 stiffness case)", MEEHAN2020_STIFFNESS, "--"),
    ):
        an = stability_analysis(CaseBatch.from_case(source, contact_angle=angles))
        b.plot(angles, mode_1_damping(an)[..., 0], color="0.5", ls=style, label=label)
    a.set_xlabel(CREEPAGE)
    a.set_ylabel(SPL)
    a.set_ylim(95.0, 160.0)
    a.set_title("(a) SPL, θc = 0.16 rad")
    legend_in(axes["la"], a, ncols=1)
    b.set_xlabel(CONTACT_ANGLE)
    b.set_ylabel(MODAL_DAMPING + " (symmetric log scale)")
    b.set_yscale("symlog", linthresh=100.0)
    b.set_title("(b) system modal damping, ξo = 16 mrad")
    legend_in(axes["lb"], b, ncols=1)
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(
        "Fig. 9 — single rail parameter models (31)–(33)\n"
        "Table 1, leading outer wheel, V0 = 17.8 m/s"
    )
    save(fig, out / "fig9.svg")

    at_16 = int(np.argmin(np.abs(angles - COUPLED_CONTACT_ANGLE)))
    sim_mass, _ = series["mass only"].simulated_levels()
    nominal_point = list(settings.single_rail_attack_angles).index(NOMINAL_ATTACK)
    levels16 = {name: float(s.simulated_levels()[0][nominal_point]) for name, s in series.items()}
    full_spl = float(full.curve.spl[np.argmin(np.abs(attack - NOMINAL_ATTACK))])
    record(keys, "fig9.rail_mass", rail_mass)
    record(keys, "fig9.tuned_min", best.fun, angle=best.x)
    record(keys, "fig9.tuned_bound", at_best.max_stiffness_coupling_damping[0])
    record(keys, "fig9.mass_ratio_cw", damping["mass only"].min() / case["wheel"]["damping"])
    record(keys, "fig9.mass_vs_damping", damping["mass only"].min() / damping["damping only"].min())
    record(keys, "fig9.damping_only", damping["damping only"][at_16], paper=limit_33[at_16])
    mass_points = series["mass only"].point_case
    assert mass_points is not None
    least = int(np.nanargmin(sim_mass))
    rest = sim_mass[least + 1 :]
    record(
        keys,
        "fig9.mass_sim",
        sim_mass[least],
        creepage=mass_points.nominal_creepage[least] * MRAD,
        low=np.nanmin(rest) if rest.size else math.nan,
        high=np.nanmax(rest) if rest.size else math.nan,
    )
    assert none.history is not None and viscous.history is not None
    record(
        keys,
        "fig9.damping_sim16",
        levels16["damping only"],
        complete=full_spl,
        simulated=simulated_level(viscous.history)[0],
    )
    record(
        keys,
        "fig9.stiffness_sim16",
        levels16["stiffness only"],
        uncoupled=simulated_level(none.history)[0],
    )
    return wall


def figure_10(settings: Settings, out: Path, keys: list[KeyNumber]) -> float:
    """Fig. 10: the analytical SPL error against the non-proportionality factor f_np (36), the
    rail damping scaled."""
    factors = np.array(settings.damping_factors)
    specs = [
        (
            "viscous coupling, θc = 0.16 rad",
            Style("tab:blue", "-", "s"),
            MEEHAN2020,
            COUPLED_CONTACT_ANGLE,
        ),
        (
            "stiffness coupling, θc = 0.266 rad",
            Style("tab:purple", "-", "v"),
            MEEHAN2020_STIFFNESS,
            FIG10_STIFFNESS_ANGLE,
        ),
        (
            "stiffness coupling, θc = 0.28 rad",
            Style("tab:orange", "--", "^"),
            MEEHAN2020_STIFFNESS,
            FIG10_NEAR_BOUNDARY_ANGLE,
        ),
    ]
    series = [
        make_series(
            label,
            style,
            case,
            curve={},
            points={},
            contact_angle=theta,
            angle_of_attack=NOMINAL_ATTACK,
            **rail(case, damping=factors),
        )
        for label, style, case, theta in specs
    ]
    none = make_series(
        "no coupling, θc = 0 (fnp = 0)",
        NO_COUPLING,
        MEEHAN2020,
        curve={},
        points={},
        contact_angle=0.0,
        angle_of_attack=NOMINAL_ATTACK,
    )
    wall = simulate([*series, none], settings)
    fig = new_figure(7.0)
    axes = fig.subplot_mosaic([["plot"], ["legend"]], height_ratios=[1.0, 0.25])
    ax = axes["plot"]
    errors: dict[str, tuple[Array, Array, NDArray[np.bool_]]] = {}
    for s in series:
        assert s.points is not None
        sim, settled = s.simulated_levels()
        error = np.where(settled, s.points.spl - sim, np.nan)  # settled runs only
        f_np = np.abs(s.points.non_proportionality)
        inside = s.points.within_creep_model & np.isfinite(error)
        errors[s.label] = (f_np, error, inside)
        ax.plot(
            f_np[inside],
            error[inside],
            color=s.style.color,
            ls=s.style.linestyle,
            marker=s.style.marker,
            label=f"{s.label}, inside the creep model" if inside.any() else None,
        )
        beyond = ~inside & np.isfinite(error)
        if beyond.any():
            ax.plot(
                f_np[beyond],
                error[beyond],
                ls="none",
                marker=s.style.marker,
                mfc="none",
                color=s.style.color,
                label=f"{s.label}, beyond its scope",
            )
    assert none.points is not None
    none_error = float(none.points.spl[0] - none.simulated_levels()[0][0])
    ax.axhline(none_error, color="black", ls="--", label="no coupling, θc = 0 (fnp = 0)")
    ax.axhspan(-3.0, 3.0, color="tab:green", alpha=0.08, lw=0, label="within 3 dB")
    ax.axvline(
        NON_PROPORTIONALITY_LIMIT,
        color="0.4",
        ls=":",
        lw=0.8,
        label=f"|fnp| = {NON_PROPORTIONALITY_LIMIT:g}, the paper's 3 dB limit",
    )
    ax.set_xscale("log")
    ax.set_xlabel(NON_PROPORTIONALITY)
    ax.set_ylabel(SPL_ERROR)
    ax.grid(alpha=0.3, which="both")
    legend_in(axes["legend"], ax)
    fig.suptitle(
        "Fig. 10 — analytical SPL error against non-proportional damping (rail damping scaled)\n"
        "θA = 16 mrad, leading outer wheel, V0 = 17.8 m/s"
    )
    save(fig, out / "fig10.svg")

    f_np, error, _ = errors[series[0].label]
    nominal = make_series(
        "",
        NO_COUPLING,
        MEEHAN2020,
        curve={},
        contact_angle=COUPLED_CONTACT_ANGLE,
        angle_of_attack=NOMINAL_ATTACK,
    ).curve
    record(keys, "fig10.fnp_nominal", abs(nominal.non_proportionality[0]))
    record(keys, "fig10.limit", within_error(f_np, error, 3.0))
    record(keys, "fig10.error_uncoupled", none_error)
    for key, label in (
        ("fig10.stiffness_points", series[1].label),
        ("fig10.near_points", series[2].label),
    ):
        inside = errors[label][2]
        record(keys, key, np.count_nonzero(inside), total=inside.size)
    return wall


def within_error(f_np: Array, error: Array, limit: float) -> float:
    """The largest |f_np| up to which |error| ≤ ``limit`` [dB], interpolated in log |f_np|
    between the sweep's points; NaN if the first point already exceeds it."""
    order = np.argsort(f_np)
    x, y = np.log(f_np[order]), np.abs(error[order])
    bad = np.flatnonzero(~(y <= limit))
    if bad.size == 0:
        return float(np.exp(x[-1]))
    j = int(bad[0])
    if j == 0:
        return math.nan
    if not math.isfinite(y[j]):
        return float(np.exp(x[j - 1]))
    return float(np.exp(np.interp(limit, [y[j - 1], y[j]], [x[j - 1], x[j]])))


# --- the document ----------------------------------------------------------------------------

#: The paper's captions, from the text in /work/shared/seed, with the symbols its conversion
#: lost restored (θc, μ, ξ, ≥, °, the minus signs; the units of damping as N·s/m) and its
#: legend glyphs, which the text lost, left out.
CAPTIONS = {
    3: "The simulated, analytical and experimentally measured [23] creep curve at a rolling "
    "speed of 17.8 m/s.",
    4: "a) Simulated time histories of squeal vibration growth under no mode coupling, θc = 0 "
    "and maximum viscous mode coupling, θc = 0.16 rad conditions with zoomup at 0.3 s including "
    "frictional force and corresponding analytical predictions of squeal amplitudes under no "
    "mode coupling and maximum viscous mode coupling conditions, and for initial amplitude "
    "growth under no mode coupling and maximum viscous mode coupling conditions, b) Sound "
    "pressure level vs nominal lateral creepage at a rolling speed of 17.8 m/s; under no mode "
    "coupling, θc = 0, analytical and simulated result and under maximum viscous mode coupling, "
    "θc = 0.16 rad, analytical, simulated result. Leading outer wheel.",
    5: "a) Change in squeal sound pressure level and b) the system modal damping contributed "
    "from the structural coupling due to contact angle for different wheels and rail damping "
    "levels, at nominal lateral creep of 16 mrads and rolling speed of 17.8 m/s. Leading outer "
    "and inner wheel at nominal cr = 2.21E4 N·s/m. Leading outer and inner wheel at 10% cr. No "
    "mode coupling occurs at θc = 0 and atan(μ).",
    6: "a) Simulated time histories of squeal vibration growth under no mode coupling, q = 0 and "
    "wheel mode angle, q = 2.5° with zoomup at 0.6 s including frictional force and "
    "corresponding analytical predictions of squeal amplitudes under no mode coupling and wheel "
    "mode angle, q = 2.5° and for initial amplitude growth under no mode coupling and wheel mode "
    "angle, q = 2.5° conditions, b) Sound pressure level vs nominal lateral creepage at a "
    "rolling speed of 17.8 m/s; under no mode coupling, q = 0, analytical and simulated result "
    "and under wheel mode angle, q = 2.5°, analytical, simulated result. The contact angle "
    "θc = 0 for both cases. Leading outer wheel.",
    7: "a) Simulated time histories of squeal vibration growth under no mode coupling, θc = 0 "
    "(identical result as Fig. 4 a) but on a smaller time scale) and stiffness mode coupling, "
    "θc = 0.16 rad conditions with zoomup at 0.016 s including frictional force. Corresponding "
    "analytical predictions of squeal amplitudes under stiffness mode coupling conditions, and "
    "for initial amplitude growth under stiffness mode coupling conditions, b) Sound pressure "
    "level vs nominal lateral creepage at a rolling speed of 17.8 m/s; under no mode coupling, "
    "θc = 0, analytical and simulated result and under stiffness mode coupling, θc = 0.16 rad, "
    "analytical, and simulated result which exceeded 130 dB. Leading outer wheel. Arrows "
    "indicate the analytical prediction exceeded the maximum limit of simplified creep model "
    "scope of applicability (15).",
    8: "a) Change in the system modal damping contributed from the structural coupling due to "
    "a) contact angle and b) closeness of the uncoupled modes for different wheels and rail "
    "damping levels, at nominal lateral creep of 16 mrads and rolling speed of 17.8 m/s. "
    "Negatively damped mode and positively damped mode at nominal cr = 1097 N·s/m and 10 cr "
    "respectively. No stiffness mode coupling occurs at D ≥ 0.",
    9: "a) Sound pressure level vs nominal lateral creepage at a rolling speed of 17.8 m/s and "
    "contact angle θc = 0.16; and b) the system modal damping contributed from the structural "
    "coupling due to contact angle at a nominal lateral creepage of 16 mrads under rail "
    "stiffness only, analytical and simulated results, rail damping only, analytical and "
    "simulated results and rail mass only, analytical and simulated results which exceeded "
    "130 dB. The previous complete rail model overlayed all single parameter results except for "
    "rail mass only which has a different rail mass mr = 22.356 kg to match ωr. All results are "
    "for the leading outer wheel unless specified otherwise. Arrows indicate the analytical "
    "prediction exceeded the maximum limit of simplified creep model scope of applicability "
    "(15).",
    10: "Sound pressure level error of analytical prediction compared with numerical simulation "
    "vs non-proportional damping factor at a nominal lateral creepage of 16 mrads and rolling "
    "speed of 17.8 m/s for squeal under no mode coupling, viscous mode coupling and contact "
    "angle θc = 0.16 rad; and stiffness mode coupling and contact angle θc = 0.266 rad. All "
    "results are for the leading outer wheel.",
}

#: What each regenerated figure shows beside the paper's, and what it cannot.
REMARKS = {
    3: "The de Beer curve (5) and the bilinear curve (15) with the slopes (35) tuned at "
    "ξo = 16 mrad. **Not reproduced:** the measured curve of de Beer et al. [23], whose data "
    "neither the paper nor docs/MODEL.md gives.",
    4: "Panels (a) and (b) are the paper's a) (the history and its zoom-up, with the friction "
    "force on the right axis); (c) is its b). Simulated points: one `simulate_batch` call, "
    "levels measured by `SimulationResult.spl`, filled where `domain.simulated_level.steady` "
    "holds, hollow where the run had not settled (the slow growth near the end of the "
    "no-coupling range); a run that decays has no point. Analytical curves are (23) (dotted "
    "where its amplitude reaches reverse full sliding, outside the creep model (15)); the "
    "growth lines are (19) from the initial 0.02 m/s.",
    5: "Analytical (23) for both wheels and both rail dampings, with the Taylor form (24) of "
    "the outer wheel at nominal damping (thin line) and simulated points for nominal damping. "
    "Where a curve ends, squeal is suppressed (the paper's vertical descents).",
    6: "As Fig. 4, for the wheel mode angle q = 2.5° at θc = 0; the no-coupling runs are Fig. 4's.",
    7: "As Fig. 4, for the §3.2 stiffness case. (23) has no bounded amplitude (R ≤ −π) at any "
    "creepage beyond the critical creep, so the analytical level is drawn as the scope limit of "
    "the bilinear curve (15) with the paper's arrows, and panel (a) shows that limit "
    "(dash-dot) and the growth (19) only.",
    8: "Closed-form c_s1− and c_s1+ of (21) (equal under viscous coupling, D ≥ 0) from "
    "`stability_analysis`. Panel (b) scales both rail stiffnesses to move ωr across ωw; the "
    "dashed lines are ±|cs|max of (30) at matched frequencies. The shaded band of (a) is where "
    "D < 0 for the leading outer wheel at nominal damping.",
    9: "The mass-only rail is a case of the model (rail stiffness and damping 0, mass 22.356 kg "
    "found by matching the stiffness case's ωr). A rail with no mass is not: the stiffness-only "
    "rail keeps 0.5 kg (its own mode at 14 kHz) and a token 100 N·s/m, without which that mode "
    "sits undamped on the margin of stability; the damping-only rail keeps 0.05 kg (24 kHz). "
    "The thin black line in (b) is the closed form (33) of the massless damper, which the "
    "0.05 kg rail follows within 0.5 %. (b) has a symmetric log scale, for the mass-only "
    "minimum is two orders of magnitude below the damping-only one.",
    10: "The rail dampings are scaled by {low:g} to {high:.3g} at ξo = 16 mrad; the error is "
    "the SPL of (23) less the settled simulated SPL. Filled points: (23) inside the creep "
    "model; hollow: its amplitude reaches reverse sliding. At the paper's θc = 0.266 rad this "
    "reading's (23) has no level inside the creep model at any damping: its D = 0 lies at "
    "0.285 rad, while the paper chose its angle “near D = 0” of its own Fig. 8a to keep the "
    "levels in scope; the series at 0.28 rad, as near this reading's D = 0, is drawn beside it "
    "(finite levels, most of them beyond the creep model). "
    "Without coupling fnp = 0: the horizontal line.",
}


def format_number(value: float | None, unit: str) -> str:
    """A number for the table, to four significant digits."""
    if value is None or not math.isfinite(value):
        return "—"
    if unit in ("code", "points"):
        return f"{value:.0f}"
    return f"{value:.4g}".replace("-", "−")


def write_document(out: Path, keys: Sequence[KeyNumber], settings: Settings) -> None:
    """``key_numbers.json`` and ``README.md`` of the output directory."""
    records = [{**asdict(k), "agrees": k.agrees} for k in keys]
    (out / "key_numbers.json").write_text(
        json.dumps(
            {"settings": settings.name, "numbers": records},
            indent=2,
            ensure_ascii=False,
            allow_nan=True,
        )
        + "\n",
        encoding="utf-8",
    )
    lines = [
        "# The paper's figures, regenerated",
        "",
        "Figs 3–10 of P. A. Meehan, *Prediction of wheel squeal noise under mode coupling*, "
        "J. Sound Vib. 465 (2020) 115025, drawn from this project's `domain` by "
        "`tools/paper_figures.py` (`make figures`; `python -m tools.paper_figures --quick` for "
        "fewer points and shorter runs). Every number on them is the domain's: analytical "
        "curves from `domain.prediction.predict` and `domain.stability.stability_analysis`, "
        "simulated points from one `domain.simulation.simulate_batch` call per figure. This "
        "file and `key_numbers.json` are written by the same run "
        f"(`{settings.name}` settings), so the tables below are what the code produced.",
        "",
        "Each table lists the numbers read off the figure beside the paper's (its text or "
        "captions, or docs/MODEL.md §8); *agrees* is the check stated in "
        "`key_numbers.json` (within the tolerance, or on the right side of the paper's bound). "
        "Captions are quoted from the paper's text with the symbols its conversion lost "
        "restored and its legend glyphs left out.",
        "",
    ]
    for number in range(3, 11):
        lines += [
            f"## Fig. {number}",
            "",
            f"![Fig. {number}](fig{number}.svg)",
            "",
            f"> **Fig. {number}.** {CAPTIONS[number]}",
            "",
            REMARKS[number].format(
                low=min(settings.damping_factors), high=max(settings.damping_factors)
            ),
            "",
            "| quantity | regenerated | paper | unit | agrees | note |",
            "|---|---|---|---|---|---|",
        ]
        for k in keys:
            if k.figure != number:
                continue
            paper = k.paper_text or format_number(k.paper, k.unit)
            agrees = {True: "yes", False: "**no**", None: ""}[k.agrees]
            cells = [k.quantity, format_number(k.value, k.unit), paper, k.unit, agrees, k.note]
            # A bar inside a cell (|fnp|) would end it.
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    differ = [k for k in keys if k.agrees is False]
    lines += [
        "## Where the regenerated figures differ from the paper",
        "",
        f"{len(differ)} of {sum(k.agrees is not None for k in keys)} checked numbers (the "
        "**no** rows above):",
        "",
    ]
    for k in differ:
        paper = k.paper_text or format_number(k.paper, k.unit)
        note = f": {k.note}" if k.note else ""
        unit = "" if k.unit == "-" else f" {k.unit}"
        lines.append(
            f"- Fig. {k.figure}, {k.quantity}: {format_number(k.value, k.unit)}{unit} "
            f"against {paper}{note}."
        )
    lines += [
        "",
        "Not reproduced at all: the measured creep curve of Fig. 3 (no data in the paper). "
        "Approximated: the massless rails of Fig. 9's stiffness-only and damping-only models "
        "(the two-mass model needs a rail mass; see Fig. 9).",
        "",
    ]
    (out / "README.md").write_text("\n".join(lines), encoding="utf-8")


def generate(out: Path, quick: bool = False) -> dict[str, Any]:
    """Write every figure, ``key_numbers.json`` and ``README.md`` into ``out``.

    Parameters
    ----------
    out : pathlib.Path
        Output directory (created).
    quick : bool
        Fewer points and shorter runs (:data:`QUICK`).

    Returns
    -------
    dict
        ``"keys"``: the :class:`KeyNumber` list; ``"simulation"``: the wall time of each
        figure's ``simulate_batch`` call [s].
    """
    settings = QUICK if quick else FULL
    out.mkdir(parents=True, exist_ok=True)
    keys: list[KeyNumber] = []
    walls: dict[str, float] = {}
    style: dict[RcKeyType, Any] = {
        "svg.hashsalt": SVG_HASH_SALT,
        "svg.fonttype": "none",  # text as <text>, searchable by tests and readers
        "font.size": 10.0,
        "axes.titlesize": 10.0,
        "figure.titlesize": 11.5,
        "legend.framealpha": 0.85,
    }
    with matplotlib.rc_context(style):
        figure_3(settings, out, keys)
        none, viscous, walls["fig4"] = figure_4(settings, out, keys)
        walls["fig5"] = figure_5(settings, out, keys)
        walls["fig6"] = figure_6(settings, out, keys, none)
        walls["fig7"] = figure_7(settings, out, keys, none)
        figure_8(settings, out, keys)
        walls["fig9"] = figure_9(settings, out, keys, none, viscous)
        walls["fig10"] = figure_10(settings, out, keys)
    write_document(out, keys, settings)
    return {"keys": keys, "simulation": walls}


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: ``python -m tools.paper_figures [--quick] [--out DIR]``."""
    parser = argparse.ArgumentParser(
        prog="python -m tools.paper_figures", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="fewer points, shorter runs")
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), help="output directory")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    result = generate(args.out, quick=args.quick)
    for k in result["keys"]:
        mark = {True: "ok ", False: "NO ", None: "   "}[k.agrees]
        paper = k.paper_text or format_number(k.paper, k.unit)
        print(
            f"{mark} Fig. {k.figure:<2} {k.quantity}: {format_number(k.value, k.unit)} {k.unit}"
            f" (paper {paper})"
        )
    sims = ", ".join(f"{name} {wall:.1f} s" for name, wall in result["simulation"].items())
    print(
        f"wrote {args.out}/fig3.svg … fig10.svg in {time.perf_counter() - start:.1f} s "
        f"(simulations: {sims})",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
