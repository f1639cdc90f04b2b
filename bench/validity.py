"""Validity of the analytical verdicts and levels against the nonlinear simulation.

Run: ``.venv/bin/python bench/validity.py [N]`` (default 400 cases). Draws N random
plausible cases with a fixed seed (:func:`plausible_cases`, ranges below), predicts each
analytically and simulates each for :data:`DURATION` s, and prints Markdown tables for the
README and docs/MODEL.md:

- the confusion matrix of each verdict (the operating point's, the closed form's) against the
  simulation (squeal: the simulated amplitude grows, its fitted growth rate above zero);
- the growth rate of the operating point against the simulated growth;
- the SPL error of the energy balance (23) against the settled simulated level, by scope
  class (in scope, each warning, each amplitude status).

The ranges (uniform unless said): wheel modal mass 40–150 kg, stiffness 1.5–6 GN/m (log),
damping 10–400 N·s/m; rail vertical and lateral modes of 10–60 kg and 0.3–3 GN/m (log),
dampings 2–30 kN·s/m, with a third of the cases tuned to within ±8 % of the wheel's
frequency and their dampings divided by 10 (mode coupling); contact stiffness 0.8–1.5 GN/m;
contact angle 0–0.45 rad (axial wheel mode, q = θ_c); angle of attack 1.6 ξ_c–35 mrad;
rolling speed 8–25 m/s; both wheel positions; Table 1's load, friction and creep constants.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from domain.batch import CaseBatch  # noqa: E402
from domain.parameters import MEEHAN2020  # noqa: E402
from domain.prediction import AmplitudeStatus, ScopeWarning, SquealPrediction, predict  # noqa: E402
from domain.simulation import SimulationResult, simulate_batch  # noqa: E402

SEED = 20_200_115_025
#: The growth run: from the steady sliding state (the operating point's static displacement;
#: the engine's rest, 0.1 µm away, would start it at about 5e-4 m/s) and a wheel velocity
#: small enough [m/s] that the exponential phase lasts, its fitted growth rate the verdict
#: (above zero: squeal).
GROWTH_START = 1e-5
GROWTH_DURATION = 1.5
#: The level run [s], from the engine's 0.02 m/s: long enough for most squealing cases to
#: settle on their limit cycle.
DURATION = 3.0
#: |SPL error| within which the energy balance counts as right [dB] (the paper's measure).
SPL_TOLERANCE = 3.0


def plausible_cases(n: int, seed: int = SEED) -> CaseBatch:
    """``n`` random plausible cases (the module's ranges), reproducible by ``seed``."""
    rng = np.random.default_rng(seed)
    wheel_mass = rng.uniform(40, 150, n)
    wheel_stiffness = np.exp(rng.uniform(np.log(1.5e9), np.log(6e9), n))
    contact = rng.uniform(0.8e9, 1.5e9, n)
    rail = {}
    for direction in ("vertical", "lateral"):
        rail[f"rail_{direction}_mass"] = rng.uniform(10, 60, n)
        rail[f"rail_{direction}_stiffness"] = np.exp(rng.uniform(np.log(3e8), np.log(3e9), n))
        rail[f"rail_{direction}_damping"] = rng.uniform(2e3, 3e4, n)
    # A third near the wheel: (k_r + k_H)/m_r within ±8 % of (k_w/m_w), dampings / 10.
    tuned = rng.random(n) < 1 / 3
    target = wheel_stiffness / wheel_mass * rng.uniform(0.92, 1.08, n)
    for direction in ("vertical", "lateral"):
        mass = (rail[f"rail_{direction}_stiffness"] + contact) / target
        rail[f"rail_{direction}_mass"] = np.where(tuned, mass, rail[f"rail_{direction}_mass"])
        damping = rail[f"rail_{direction}_damping"]
        rail[f"rail_{direction}_damping"] = np.where(tuned, damping / 10, damping)
    angle = rng.uniform(0, 0.45, n)
    critical = MEEHAN2020["creep"]["critical_creep"]
    return CaseBatch.from_case(
        MEEHAN2020,
        wheel_mass=wheel_mass,
        wheel_stiffness=wheel_stiffness,
        wheel_damping=rng.uniform(10, 400, n),
        sliding_direction=rng.choice([-1.0, 1.0], n),
        contact_stiffness=contact,
        contact_angle=angle,
        mode_angle=angle,
        angle_of_attack=rng.uniform(1.6 * critical, 0.035, n),
        rolling_speed=rng.uniform(8, 25, n),
        **rail,
    )


@dataclass(frozen=True)
class Validity:
    """The analytical prediction and the simulation of the same cases."""

    prediction: SquealPrediction
    growth_runs: list[SimulationResult]
    runs: list[SimulationResult]

    wheel_frequency: np.ndarray
    seed: int

    @property
    def simulated_growth(self) -> np.ndarray:
        return np.array(
            [
                linear_growth(r, f)
                for r, f in zip(self.growth_runs, self.wheel_frequency, strict=True)
            ]
        )

    @property
    def simulated_squeal(self) -> np.ndarray:
        """The growth run grows: its fitted rate above zero (its final amplitude above its
        start where too few cycles were fitted)."""
        grown = np.array([r.velocity_amplitude > GROWTH_START for r in self.growth_runs])
        g = self.simulated_growth
        return np.where(np.isfinite(g), g > 0, grown)

    @property
    def settled(self) -> np.ndarray:
        """Runs whose level is steady: settled, or 90 % of it reached in the first half."""
        return np.array(
            [
                r.status == "ok" and (r.settled or r.time_to_steady <= DURATION / 2)
                for r in self.runs
            ]
        )

    @property
    def simulated_spl(self) -> np.ndarray:
        return np.array([r.spl for r in self.runs])


def measure(n: int, seed: int = SEED) -> Validity:
    """Predict and simulate ``n`` cases of :func:`plausible_cases` drawn with ``seed``."""
    batch = plausible_cases(n, seed)
    prediction = predict(batch)
    # From the steady sliding state: the start's velocity alone excites the modes.
    growth = simulate_batch(
        batch,
        duration=GROWTH_DURATION,
        initial_velocity=GROWTH_START,
        initial_displacement=prediction.static_displacement,
    )
    runs = simulate_batch(batch, duration=DURATION)
    assert growth is not None and runs is not None
    wheel = np.sqrt(batch.wheel_stiffness / batch.wheel_mass) / (2 * np.pi)
    return Validity(prediction, growth, runs, wheel, seed)


#: Wheel-velocity envelope up to which the growth run is linear [m/s]: a hundred times its
#: start, far below any limit cycle of the creep curve.
LINEAR_CEILING = 1e-3
#: Wheel-velocity peak down to which a decaying growth run is fitted [m/s]: seven e-folds
#: below its start, far above the integrator's noise (atol 1e-11).
DECAY_FLOOR = 1e-3 * GROWTH_START
#: Wheel periods skipped before the fit: the start excites both modes, and the envelope
#: follows the dominant one once the other has faded.
SKIPPED_PERIODS = 20


def linear_growth(run: SimulationResult, wheel_frequency: float) -> float:
    """Growth rate of the wheel-velocity peaks in the linear phase of a growth run [1/s].

    The peaks are the local maxima of ẏ_w. The linear phase runs from SKIPPED_PERIODS wheel
    periods until a peak reaches LINEAR_CEILING or falls to DECAY_FLOOR; its second half is
    fitted, by least squares on ln(peak), so that the mode that fades fastest is gone. NaN
    with fewer than 5 peaks to fit.
    """
    v = run.history[:, 1]
    inner = v[1:-1]
    at = np.flatnonzero((inner > v[:-2]) & (inner >= v[2:]) & (inner > 0)) + 1
    t, peak = run.time[at], v[at]
    linear = t >= SKIPPED_PERIODS / wheel_frequency
    beyond = np.flatnonzero(linear & ((peak >= LINEAR_CEILING) | (peak <= DECAY_FLOOR)))
    if beyond.size:
        linear &= np.arange(t.size) < beyond[0]
    index = np.flatnonzero(linear)
    index = index[index.size // 2 :]
    if index.size < 5:
        return float("nan")
    x, z = t[index] - t[index].mean(), np.log(peak[index])
    return float(np.dot(x, z - z.mean()) / np.dot(x, x))


def confusion(verdict: np.ndarray, truth: np.ndarray) -> dict[str, int]:
    return {
        "squeal, simulated squeal": int((verdict & truth).sum()),
        "missed squeal": int((~verdict & truth).sum()),
        "false alarm": int((verdict & ~truth).sum()),
        "no squeal, simulated none": int((~verdict & ~truth).sum()),
    }


def scope_classes(p: SquealPrediction) -> dict[str, np.ndarray]:
    """Cases in scope (no warning) and each warning and amplitude status."""
    classes = {"in scope (no warning)": p.warnings == 0}
    for flag in ScopeWarning:
        if flag.value:
            classes[f"warning {flag.name.lower()}"] = (p.warnings & flag) != 0
    for status in AmplitudeStatus:
        classes[f"status {status.name.lower()}"] = p.amplitude_status == status
    return classes


def report(v: Validity) -> str:
    p, truth = v.prediction, v.simulated_squeal
    n = truth.size
    lines = [
        f"{n} cases, seed {v.seed}; each simulated twice: {GROWTH_DURATION:g} s from "
        f"{GROWTH_START:g} m/s (the growth and the verdict), {DURATION:g} s from 0.02 m/s "
        "(the level).",
        "",
    ]
    lines += [
        "| verdict | agrees | squeal, simulated squeal | missed squeal | false alarm | "
        "no squeal, simulated none |",
        "|---|---|---|---|---|---|",
    ]
    for name, verdict in (
        ("operating point", p.squeal),
        ("closed form (19)", p.closed_form_squeal),
    ):
        c = confusion(verdict, truth)
        agree = (verdict == truth).sum()
        lines.append(
            f"| {name} | {agree} of {n} ({agree / n:.1%}) | "
            + " | ".join(str(x) for x in c.values())
            + " |"
        )
    both = (p.growth_rate > 0.5) & (v.simulated_growth > 0.5)
    rel = np.abs(p.growth_rate[both] / v.simulated_growth[both] - 1)
    closed = np.abs(p.closed_form_growth_rate[both] / v.simulated_growth[both] - 1)
    lines += [
        "",
        "| growth rate against the simulated growth (both above 0.5/s) | cases | "
        "median error | 95th percentile | within 5 % |",
        "|---|---|---|---|---|",
    ]
    for name, err in (("operating point", rel), ("closed form (19)", closed)):
        lines.append(
            f"| {name} | {err.size} | {np.median(err):.2%} | {np.percentile(err, 95):.2%} | "
            f"{(err <= 0.05).mean():.1%} |"
        )
    level = np.isfinite(p.spl) & v.settled & np.isfinite(v.simulated_spl)
    error = p.spl - v.simulated_spl
    lines += [
        "",
        "| SPL of (23) against the settled simulation, by scope class | cases with both levels "
        "| median abs. error | within 3 dB | squealing cases without a level from (23) "
        "| of those, settled in the simulation |",
        "|---|---|---|---|---|---|",
    ]
    simulated = v.settled & np.isfinite(v.simulated_spl)
    for name, members in scope_classes(p).items():
        if not members.any():
            continue
        with_level = members & level
        without = members & p.squeal & ~np.isfinite(p.spl)
        squealing = (members & p.squeal).sum()
        counts = f"{without.sum()} of {squealing} | {(without & simulated).sum()} |"
        if with_level.any():
            e = np.abs(error[with_level])
            lines.append(
                f"| {name} | {with_level.sum()} | {np.median(e):.2f} dB | "
                f"{(e <= SPL_TOLERANCE).mean():.0%} | {counts}"
            )
        else:
            lines.append(f"| {name} | 0 | | | {counts}")
    return "\n".join(lines)


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    started = time.perf_counter()
    v = measure(n)
    print(report(v))
    print(f"\n({time.perf_counter() - started:.1f} s)")


if __name__ == "__main__":
    main()
