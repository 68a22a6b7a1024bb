"""Asserts for users' own pytest suites: stability by linearization and Lyapunov decrease.

    from cosim.testing import assert_hurwitz, assert_lyapunov_decreasing

    def test_my_loop_tracks_the_centerline():
        assert_hurwitz(loop, at={"robot.v": 1.0}, states=["robot.y", "robot.theta", "robot.v", "robot.omega"])

    def test_my_loop_energy_falls():
        xi = cosim.lyapunov.prop5(loop, field, x="robot.x", ...)
        assert_lyapunov_decreasing(loop, xi, trajectory=result)

Each raises AssertionError with the stability or monotonicity report in its message,
and returns that report when the claim holds.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from cosim.linearize import linearize
from cosim.lyapunov import Lyapunov, MonotonicityReport, as_model, check_decreasing, xidot_at
from cosim.stability import StabilityReport, stability_report


def _report(system: Any, at: Any, trajectory: Any, states: Sequence[str] | str | None,
            params: Mapping[str, float] | None, tolerance: float) -> StabilityReport:
    lin = linearize(system, at=at, trajectory=trajectory, params=params)
    return stability_report(lin, states=states, tolerance=tolerance)


def assert_hurwitz(system: Any, at: Mapping[str, float] | float | None = None, *, trajectory: Any = None,
                   states: Sequence[str] | str | None = None, params: Mapping[str, float] | None = None,
                   tolerance: float = 1e-9) -> StabilityReport:
    """Assert that the judged ``states`` block of the linearization at ``at`` has all eigenvalues
    with real part < -tolerance. ``states``: a list (must not depend on the others), None (all),
    or "auto" (all but the states nothing depends on); see :func:`cosim.stability.stability_report`."""
    rep = _report(system, at, trajectory, states, params, tolerance)
    if not rep.hurwitz:
        unstable = [z for z in rep.eigenvalues if z.real >= -tolerance]
        raise AssertionError(f"not Hurwitz: {len(unstable)} eigenvalue(s) with real part >= {-tolerance:g}: "
                             f"{', '.join(f'{z:.6g}' for z in unstable)}\n{rep}")
    return rep


def assert_not_hurwitz(system: Any, at: Mapping[str, float] | float | None = None, *, trajectory: Any = None,
                       states: Sequence[str] | str | None = None, params: Mapping[str, float] | None = None,
                       tolerance: float = 1e-9) -> StabilityReport:
    """Assert that some judged eigenvalue has real part >= -tolerance (e.g. paper 7.5 without damping)."""
    rep = _report(system, at, trajectory, states, params, tolerance)
    if rep.hurwitz:
        raise AssertionError(f"expected an eigenvalue on or right of the imaginary axis, but the loop is "
                             f"Hurwitz (max real part {rep.max_real_part:.6g})\n{rep}")
    return rep


def assert_lyapunov_decreasing(system: Any, xi: Lyapunov, *, trajectory: Any = None, states: Any = None,
                               params: Mapping[str, float] | None = None,
                               tolerance: float = 1e-6) -> MonotonicityReport | np.ndarray:
    """Assert that ``xi`` does not rise: along ``trajectory`` (a Result: Xi(t) never exceeds its running
    minimum by more than ``tolerance``) or at sampled ``states`` (dXi/dt <= tolerance at each sample:
    an (n, n_states) array or a mapping state -> values). Returns the report (or the dXi/dt samples)."""
    if (trajectory is None) == (states is None):
        raise ValueError("assert_lyapunov_decreasing: give exactly one of trajectory= or states=")
    model = as_model(system)
    if tuple(model.states) != tuple(xi.model.states):
        raise ValueError(f"{xi.name} is built on states {list(xi.model.states)}, the system has {list(model.states)}")
    if trajectory is not None:
        rep = check_decreasing(xi, trajectory, params=params, tolerance=tolerance)
        if not rep.non_increasing:
            raise AssertionError(str(rep))
        return rep
    values = xidot_at(xi, states, params)
    bad = np.flatnonzero(values > tolerance)
    if bad.size:
        X = np.asarray(states) if isinstance(states, np.ndarray) else np.column_stack(
            [np.asarray(states[n], dtype=float).ravel() for n in model.states])
        k = bad[np.argmax(values[bad])]
        where = ", ".join(f"{n}={v:.4g}" for n, v in zip(model.states, X[k]))
        raise AssertionError(f"{xi.name}: dXi/dt > {tolerance:g} at {bad.size} of {len(values)} sampled states; "
                             f"largest {values[k]:.6g} at {where}")
    return values
