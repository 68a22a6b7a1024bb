"""cosim.testing: the asserts pass on stable loops and raise AssertionError with a useful message otherwise."""

import numpy as np
import pytest

from cosim import lyapunov as ly
from cosim.linearize import LinearizationError
from cosim.testing import assert_hurwitz, assert_lyapunov_decreasing, assert_not_hurwitz
from stability_loops import centerline, closed_loop, point_attractor, simulate, uniform_direction
from test_linearize_loops import CONSTRAINED, paper_loop

AT = {"robot.y": 0.0, "robot.theta": 0.0, "robot.v": 1 / 3}
DYN = dict(x="robot.x", y="robot.y", theta="robot.theta", v="robot.v", omega="robot.omega",
           K1="ctrl.K1", K2="ctrl.K2", M="robot.M", I="robot.I")


def test_assert_hurwitz_passes_on_the_damped_loop_and_returns_the_report():
    rep = assert_hurwitz(paper_loop(2.0), at=AT, states=CONSTRAINED)
    assert rep.hurwitz and rep.judged == tuple(CONSTRAINED)


def test_assert_hurwitz_fails_on_the_undamped_loop_with_the_unstable_eigenvalues():
    with pytest.raises(AssertionError) as err:
        assert_hurwitz(paper_loop(0.0), at={**AT, "robot.v": 1.0}, states=CONSTRAINED)
    msg = str(err.value)
    assert "not Hurwitz: 2 eigenvalue(s)" in msg and "0.423854" in msg and "judged states: robot.y" in msg


def test_assert_hurwitz_fails_with_x_included_because_of_its_zero_eigenvalue():
    with pytest.raises(AssertionError, match="not Hurwitz: 1 eigenvalue"):
        assert_hurwitz(paper_loop(2.0), at=AT)


def test_assert_not_hurwitz_both_ways():
    assert_not_hurwitz(paper_loop(0.0), at={**AT, "robot.v": 1.0}, states=CONSTRAINED)
    with pytest.raises(AssertionError, match="expected an eigenvalue on or right of the imaginary axis"):
        assert_not_hurwitz(paper_loop(2.0), at=AT, states=CONSTRAINED)


def test_assert_hurwitz_refuses_a_coupled_subset():
    with pytest.raises(LinearizationError, match="cannot judge"):
        assert_hurwitz(paper_loop(2.0), at=AT, states=["robot.v", "robot.omega"])


def test_assert_lyapunov_decreasing_on_samples_passes_and_fails():
    field = uniform_direction(0.2)
    samples = np.random.default_rng(2).uniform([-2, -2, -3, -2, -2], [2, 2, 3, 2, 2], size=(2000, 5))
    good = closed_loop("ddr_dynamic", "sync_dynamic_ddr", field, ctrl_params={"KD1": 2.0})
    values = assert_lyapunov_decreasing(good, ly.prop5(good, field, **DYN), states=samples)
    assert values.shape == (2000,) and values.max() <= 0
    bad = closed_loop("ddr_dynamic", "sync_dynamic_ddr", field, ctrl_params={"KD1": 0.2})  # KD1 < K1
    with pytest.raises(AssertionError, match=r"dXi/dt > 1e-06 at \d+ of 2000 sampled states; largest .* robot.theta="):
        assert_lyapunov_decreasing(bad, ly.prop5(bad, field, **DYN), states=samples)


def test_assert_lyapunov_decreasing_along_a_run_passes_and_fails():
    m = closed_loop("fsr_kinematic", "sync_kinematic_fsr", centerline(), start={"y": -1.0, "theta": np.pi / 2})
    assert_lyapunov_decreasing(m, ly.prop1(m, centerline(), x="robot.x", y="robot.y", theta="robot.theta"),
                               trajectory=simulate(m, 10.0, samples=401))
    field = point_attractor((1.0, 0.0))
    p = closed_loop("fsr_kinematic", "sync_kinematic_fsr", field, ctrl_params={"K1": 4.0},
                    start={"y": -1.0, "theta": np.pi / 2})
    with pytest.raises(AssertionError, match=r"RISES.*\n  rises by 0.28"):
        assert_lyapunov_decreasing(p, ly.prop1(p, field, x="robot.x", y="robot.y", theta="robot.theta"),
                                   trajectory=simulate(p, 20.0, samples=801))


def test_custom_candidate_on_a_system_and_argument_errors():
    """A user's own Xi (kinetic energy + heading error^2 stand-in) on a System, through flatten."""
    loop = paper_loop(2.0)
    xi = ly.custom(loop, lambda s: 0.5 * s["robot.v"] ** 2 + 0.5 * s["robot.omega"] ** 2, "kinetic")
    assert xi.model.states[0] == "robot.x"
    # d/dt (v^2/2) = v vdot: at v = 1, straight on the centerline, vdot = -KD1 v = -2 (omni, |g| = 1)
    val = assert_lyapunov_decreasing(loop, xi, states={"robot.x": [0.0], "robot.y": [0.0], "robot.theta": [0.0],
                                                       "robot.v": [1.0], "robot.omega": [0.0]})
    assert val[0] == pytest.approx(-2.0)
    with pytest.raises(ValueError, match="exactly one of trajectory= or states="):
        assert_lyapunov_decreasing(loop, xi)
    other = closed_loop("ddr_kinematic", "sync_kinematic_ddr", centerline())
    with pytest.raises(ValueError, match="built on states"):
        assert_lyapunov_decreasing(other, xi, states=np.zeros((1, 3)))


def test_auto_states_leave_out_what_nothing_depends_on():
    rep = assert_hurwitz(paper_loop(2.0), at=AT, states="auto")
    assert rep.judged == tuple(CONSTRAINED) and rep.excluded == ("robot.x",)
    with pytest.raises(AssertionError, match="not Hurwitz"):
        assert_hurwitz(paper_loop(0.0), at={**AT, "robot.v": 1.0}, states="auto")
