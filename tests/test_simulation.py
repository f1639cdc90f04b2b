"""The nonlinear time-domain engine: accuracy against SciPy, convergence, the paper's runs."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import stiffness_case, table1
from scipy.integrate import solve_ivp

from domain._squeal_ode import friction as _friction
from domain.creep import de_beer_friction
from domain.prediction import SquealCase, predict
from domain.simulation import (
    CHANNELS,
    default_sample_rate,
    kernel_parameters,
    measure_history,
    simulate,
    simulate_batch,
)


def reference(case: SquealCase, duration: float):  # type: ignore[no-untyped-def]
    """SciPy's DOP853 at rtol 1e-10, atol 1e-13, sampled at the same times and measured by
    the same function as the engine's own runs."""
    p = kernel_parameters(case)[0]
    mw, cw, kw, mr, cr, kr, kH, sq, cq, dw, N, mus, kz3, V0, xi0 = p[:15]

    def forces(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fn = kH * (y[0] * sq - y[2])
        xi = xi0 + dw * y[1] / (cq * V0)
        return fn, dw * de_beer_friction(xi, mus, kz3, N, V0) * (N + fn), xi

    def rhs(t: float, y: np.ndarray) -> list[float]:
        fn, ff, _ = forces(y)
        return [
            y[1],
            (-cw * y[1] - kw * y[0] - fn * sq - ff * cq) / mw,
            y[3],
            (-cr * y[3] - kr * y[2] + fn) / mr,
        ]

    rate = float(default_sample_rate(case)[0])
    times = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
    sol = solve_ivp(
        rhs, (0, times[-1]), [0, 0.02, 0, 0], method="DOP853", rtol=1e-10, atol=1e-13, t_eval=times
    )
    fn, ff, xi = forces(sol.y)
    return measure_history(np.column_stack([sol.y.T, fn, ff, xi]), rate, case)


# The paper's cases, each run long enough to settle: θ_c = 0 needs the whole 3 s.
CASES = {
    "table1": (table1, 3.0),
    "viscous": (lambda: table1(contact_angle=0.16), 1.5),
    "stiffness": (stiffness_case, 0.6),
}


@pytest.mark.parametrize("name", list(CASES))
def test_engine_matches_scipy_dop853_at_tight_tolerance(name: str) -> None:
    # Required: amplitude within 0.5 %, frequency within 0.05 % of solve_ivp(DOP853,
    # rtol=1e-10, atol=1e-13). Measured: both agree to about 1e-5 or better.
    build, duration = CASES[name]
    case = build()
    ours = simulate(case, duration=duration)
    ref = reference(case, duration)
    assert ours is not None and ours.status == "ok"
    assert ours.velocity_amplitude == pytest.approx(ref.velocity_amplitude, rel=5e-3)
    assert ours.frequency == pytest.approx(ref.frequency, rel=5e-4)
    assert ours.peak_velocity == pytest.approx(ref.peak_velocity, rel=5e-3)
    assert ours.trough_velocity == pytest.approx(ref.trough_velocity, rel=5e-3)


@pytest.mark.parametrize("name", list(CASES))
def test_tightening_the_tolerance_tenfold_moves_the_amplitude_below_0_1_percent(
    name: str,
) -> None:
    build, duration = CASES[name]
    case = build()
    default = simulate(case, duration=duration)
    tight = simulate(case, duration=duration, rtol=1e-9, atol=1e-12)
    assert default is not None and tight is not None
    assert tight.velocity_amplitude == pytest.approx(default.velocity_amplitude, rel=1e-3)
    assert tight.frequency == pytest.approx(default.frequency, rel=1e-4)


def test_no_coupling_reaches_0_23_only_after_2_5_s() -> None:
    # Source: Meehan (2020) §3.2 and Fig. 4a: θ_c = 0 "takes over 2.5 s to reach ... 0.23 m/s";
    # squeal near 1102 Hz. Tolerances: 0.01 m/s on the amplitude read off the figure, 1 Hz.
    run = simulate(table1(), duration=3.0)
    assert run is not None
    assert run.velocity_amplitude == pytest.approx(0.23, abs=0.01)
    v = run.channel("wheel_velocity")
    assert np.abs(v[run.time <= 2.5]).max() < 0.225
    assert run.frequency == pytest.approx(1102, abs=1.0)
    assert not run.reverse_sliding and not run.contact_loss


def test_viscous_coupling_run_at_1102_hz() -> None:
    # Source: Meehan (2020) §3.1, Fig. 6a zoom: 1102 Hz at θ_c = 0.16.
    run = simulate(table1(contact_angle=0.16), duration=1.5)
    assert run is not None and run.settled
    assert run.frequency == pytest.approx(1102, abs=1.0)


def test_stiffness_case_approaches_0_4_by_0_4_s_with_asymmetric_bounds() -> None:
    # Source: Meehan (2020) §3.2, Fig. 7a: "an offset amplitude approaching 0.4 m/s in
    # approximately 0.4 s", non-symmetric upper and lower bounds. Tolerance: 10 %.
    run = simulate(stiffness_case(), duration=0.45)
    assert run is not None
    assert run.velocity_amplitude == pytest.approx(0.4, rel=0.1)
    assert abs(run.trough_velocity) > 1.3 * run.peak_velocity  # offset, not symmetric
    assert run.growth_rate > 100  # stiffness coupling: far faster than falling friction


@pytest.mark.parametrize(
    "overrides",
    [
        {"contact_angle": 0.08},
        {"contact_angle": 0.12},
        {"contact_angle": 0.16},
        {"contact_angle": 0.20},
        {"contact_angle": 0.0, "mode_angle": np.radians(2.5)},
    ],
)
def test_analytical_growth_rate_matches_the_simulation(overrides: dict[str, float]) -> None:
    # Required: (19) within 5 % of the simulated growth on viscous-coupling cases (the paper's
    # 16 mrad, θ_c up to ½ atan μ and the q = 2.5° wheel mode). Measured: 0.7–2 %. At larger
    # creepage the bilinear secant slope departs from the local one (25 mrad: -7.6 %).
    case = table1(**overrides)
    analytical = predict(case)
    assert analytical.regime[0] == 1  # viscous coupling
    run = simulate(case, duration=2.0)
    assert run is not None
    assert run.growth_rate == pytest.approx(analytical.growth_rate[0], rel=0.05)


def test_kernel_friction_is_the_de_beer_curve() -> None:
    case = table1()
    p = kernel_parameters(case)[0]
    xi = np.concatenate([-np.geomspace(1e-6, 0.5, 300), [0.0], np.geomspace(1e-6, 0.5, 300)])
    ours = np.array([_friction(x, p) for x in xi])
    np.testing.assert_allclose(
        ours, de_beer_friction(xi, 0.478, 2.733e5, 1000.0, 17.8), rtol=1e-13, atol=1e-16
    )


def test_batch_runs_equal_single_runs() -> None:
    attack = np.linspace(0.010, 0.024, 4)
    batch = table1(contact_angle=0.16, angle_of_attack=attack)
    runs = simulate_batch(batch, duration=0.3)
    assert runs is not None and len(runs) == 4
    for i, run in enumerate(runs):
        one = simulate(table1(contact_angle=0.16, angle_of_attack=attack[i : i + 1]), duration=0.3)
        assert one is not None
        np.testing.assert_array_equal(run.history, one.history)


def test_progress_and_stop() -> None:
    seen: list[float] = []
    run = simulate(table1(), duration=0.2, progress=seen.append)
    assert run is not None and seen[-1] == 1.0 and seen == sorted(seen)
    assert simulate(table1(), duration=0.2, should_stop=lambda: True) is None


def test_history_channels_and_sampling() -> None:
    case = table1(contact_angle=0.16)
    run = simulate(case, duration=0.1, sample_rate=50_000.0)
    assert run is not None
    assert run.history.shape == (5001, len(CHANNELS))
    np.testing.assert_allclose(run.time[:3], [0, 2e-5, 4e-5])
    assert run.channel("wheel_velocity")[0] == pytest.approx(0.02)
    # The friction channel is (4) of the recorded state.
    p = kernel_parameters(case)[0]
    xi = run.channel("creepage")
    expected = -de_beer_friction(xi, 0.478, 2.733e5, 1000.0, 17.8) * (
        1000.0 + run.channel("normal_force")
    )
    np.testing.assert_allclose(run.channel("friction_force"), expected, rtol=1e-12)
    assert p[9] == -1.0


def test_angles_at_pi_over_2_are_refused() -> None:
    with pytest.raises(ValueError, match="π/2"):
        simulate(table1(contact_angle=np.pi / 2), duration=0.01)
