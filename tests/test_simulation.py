"""The nonlinear time-domain engine: the equations against the linearised structure, the
integrator against SciPy, convergence, and the paper's runs."""

from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import stiffness_case, table1
from domain.batch import CaseBatch
from domain.creep import de_beer_friction, nominal_creepage
from domain.elementwise import elementwise
from domain.equations_of_motion import Param, friction, rhs
from domain.linearisation import linearise
from domain.prediction import predict
from domain.simulation import (
    CHANNELS,
    kernel_parameters,
    simulate,
    simulate_batch,
    simulate_reference,
)

# Every test here runs the compiled engine (about 20 s to compile on a fresh clone).
pytestmark = pytest.mark.slow


def _assert_jacobian_is(
    state: np.ndarray, p: np.ndarray, M: np.ndarray, C: np.ndarray, K: np.ndarray
) -> None:
    """The compiled right-hand side's Jacobian at ``state``, by central differences, is the
    first-order system of M ÿ + C ẏ + K y = 0."""
    first_order = np.block(
        [[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]]
    )
    order = [0, 2, 1, 3]  # (y_w, y_r, ẏ_w, ẏ_r) to the engine's (y_w, ẏ_w, y_r, ẏ_r)
    expected = first_order[np.ix_(order, order)]
    steps = np.array([1e-9, 1e-6, 1e-9, 1e-6])  # displacement [m], velocity [m/s]
    jacobian = np.empty((4, 4))
    for j in range(4):
        dy = np.zeros(4)
        dy[j] = steps[j]
        forward, backward = np.array(rhs(*(state + dy), p)), np.array(rhs(*(state - dy), p))
        jacobian[:, j] = (forward - backward) / (2 * steps[j])
    # Displacement and velocity columns each to their own scale: the creep damping is a
    # small number beside the stiffness terms.
    for columns in ([0, 2], [1, 3]):
        np.testing.assert_allclose(
            jacobian[:, columns],
            expected[:, columns],
            rtol=1e-6,
            atol=1e-7 * np.abs(expected[:, columns]).max(),
        )


@pytest.mark.parametrize(
    "case",
    [table1(), table1(contact_angle=0.16), stiffness_case(), table1(sliding_direction=1.0)],
    ids=["table1", "viscous", "stiffness", "inner"],
)
def test_equations_linearise_to_the_structure_of_14(case: CaseBatch) -> None:
    # The Jacobian of (1)–(6) at y = 0 is the linearised structure (14) with μ(ξ_o) in K and
    # the creep slope N μ'(ξ_o)/V_0 on the wheel damping (docs/MODEL.md §4a): an identity
    # between the compiled equations and the closed-form matrices of domain.coupling.
    p = kernel_parameters(case)[0]
    xi_o = nominal_creepage(float(case.angle_of_attack[0]), float(case.contact_angle[0]))
    de_beer = (0.478, 2.733e5, 1000.0, 17.8)
    mu = de_beer_friction(xi_o, *de_beer)
    step = 1e-7 * xi_o
    slope = (de_beer_friction(xi_o + step, *de_beer) - de_beer_friction(xi_o - step, *de_beer)) / (
        2 * step
    )
    lin = linearise(case)  # K with μ(ξ_o) of (5)
    assert float(lin.friction[0]) == mu
    M, _, K = (x[0] for x in lin.matrices())
    C = np.diag([float(case.wheel_damping[0]) + 1000.0 * slope / 17.8, lin.rail_damping[0]])
    _assert_jacobian_is(np.zeros(4), p, M, C, K)


@pytest.mark.parametrize(
    "case",
    [
        table1(),
        table1(contact_angle=0.16),
        stiffness_case(),
        table1(sliding_direction=1.0, contact_angle=0.3),
    ],
    ids=["table1", "viscous", "stiffness", "inner"],
)
def test_the_operating_point_is_the_steady_state_of_the_equations(case: CaseBatch) -> None:
    # The compiled equations of motion (the de Beer curve) are the oracle: at the operating
    # point's static displacement they are at rest, and their Jacobian there, by central
    # differences, is the operating point's first-order system.
    op = linearise(case).operating_point
    p = kernel_parameters(case)[0]
    y_w, y_r = op.static_displacement[0]
    rest = np.array(rhs(y_w, 0.0, y_r, 0.0, p))
    np.testing.assert_allclose(
        rest, 0.0, atol=1e-9 * float(p[Param.NORMAL_LOAD] / p[Param.WHEEL_MASS])
    )
    state = np.array([y_w, 0.0, y_r, 0.0])
    _assert_jacobian_is(state, p, op.mass[0], op.damping[0], op.stiffness[0])


@pytest.mark.parametrize(
    ("attack", "closed_form"),
    [(0.012, 1.327), (0.0281, 0.259)],
    ids=["12-mrad", "28.1-mrad"],
)
def test_operating_point_growth_is_the_simulated_growth(attack: float, closed_form: float) -> None:
    # Table 1 at θ_c = 0 (docs/MODEL.md §4a): the simulated growth is the oracle; the
    # closed form (19) gives 1.327/s and +0.259/s there (the latter calls squeal).
    case = table1(angle_of_attack=attack)
    p = predict(case)
    run = simulate(case, duration=6.0)
    assert run is not None and run.status == "ok"
    assert float(p.growth_rate[0]) == pytest.approx(run.growth_rate, rel=0.02, abs=0.005)
    assert float(p.closed_form_growth_rate[0]) == pytest.approx(closed_form, abs=0.001)
    assert bool(p.squeal[0]) == (run.growth_rate > 0) == (attack < 0.02)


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
    ref = simulate_reference(case, duration=duration)  # rtol 1e-10, atol 1e-13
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
    ours = np.array([friction(x, p) for x in xi])
    np.testing.assert_allclose(
        ours,
        elementwise(de_beer_friction, xi, 0.478, 2.733e5, 1000.0, 17.8),
        rtol=1e-13,
        atol=1e-16,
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
    expected = -elementwise(de_beer_friction, xi, 0.478, 2.733e5, 1000.0, 17.8) * (
        1000.0 + run.channel("normal_force")
    )
    np.testing.assert_allclose(run.channel("friction_force"), expected, rtol=1e-12)
    assert p[Param.SLIDING_DIRECTION] == -1.0


def test_angles_at_pi_over_2_are_refused() -> None:
    with pytest.raises(ValueError, match="π/2"):
        simulate(table1(contact_angle=np.pi / 2), duration=0.01)


def test_budgets_end_a_run_with_a_status() -> None:
    run = simulate(table1(), duration=1.0, max_steps=5_000)
    assert run is not None and run.status == "step_budget"
    assert 5_000 < run.steps + run.rejected_steps <= 5_000 + 50_000
    run = simulate(table1(), duration=1.0, max_wall_time=1e-9)
    assert run is not None and run.status == "time_budget"
    assert run.time[-1] < 1.0  # ended early, history cut where it stopped


def test_a_stop_is_seen_within_a_chunk() -> None:
    # A stiff wheel (225 kHz) takes about 120,000 step attempts per 0.05 s chunk: the kernel
    # returns every ATTEMPTS_PER_CALL attempts so that a stop request is seen at once.
    stiff = table1(wheel_stiffness=1e12, wheel_mass=0.5)
    polls: list[float] = []

    def should_stop() -> bool:
        polls.append(time.perf_counter())
        return len(polls) >= 3

    started = time.perf_counter()
    assert simulate(stiff, duration=0.05, chunk=0.05, should_stop=should_stop) is None
    assert len(polls) == 3  # stopped inside the first chunk
    assert polls[0] - started < 0.5
