"""Real-time replanning (cosim.fields.replan): a target move and new obstacles re-solved from one
factorization (normalized Green's columns, Sherman-Morrison-Woodbury) agree with a fresh sparse-LU
solve of the changed workspace to roundoff."""

import numpy as np
import pytest

from cosim.fields import FieldError, SolverSpec, Workspace, WorkspaceSpec, solve
from cosim.fields.replan import Replanner
from cosim.fields.workspace import Circle, Rectangle, Segment

OBSTACLES = [{"type": "circle", "center": [0.45, 0.55], "radius": 0.08},
             {"type": "rectangle", "min": [0.6, 0.2], "max": [0.7, 0.45]}]


def workspace(n: int, target=(0.8, 0.8), extra=()) -> Workspace:
    return Workspace(WorkspaceSpec(extent=[0, 1, 0, 1], resolution=1.0 / n, start=[0.2, 0.2], target=list(target),
                                   obstacles=OBSTACLES + list(extra)), source="replan")


def fresh_u(n: int, target, extra=()) -> np.ndarray:
    return 1.0 - solve(workspace(n, target, extra), SolverSpec(backend="direct")).V


@pytest.mark.parametrize("n, dense", [(50, True), (40, False)])
def test_target_moves_and_new_obstacles_match_a_fresh_solve(n, dense):
    rp = Replanner(workspace(n), dense=dense)
    assert rp.dense is dense
    u = rp.move_target((0.3, 0.75))
    assert np.abs(u - fresh_u(n, (0.3, 0.75))).max() < 1e-13  # measured 5.6e-16
    disc = Circle(type="circle", center=(0.5, 0.3), radius=0.06)
    u = rp.add_obstacle(disc)
    assert 0 < rp.removed.size < rp._is_removed[:-1].sum()  # only the disc's rim enters the low-rank update
    assert np.abs(u - fresh_u(n, (0.3, 0.75), [disc])).max() < 1e-13
    # a second obstacle overlapping the first and one that cuts off a corner (U = 0 there, as a fresh
    # solve fixes cells that cannot reach the target)
    bar = Rectangle(type="rectangle", min=(0.52, 0.25), max=(0.62, 0.3))
    cut = Segment(type="segment", start=(0.0, 0.3), end=(0.3, 0.0), width=0.06)
    rp.add_obstacle(bar)
    u = rp.add_obstacle(cut)
    expected = fresh_u(n, (0.3, 0.75), [disc, bar, cut])
    assert expected[2, 2] == 0.0 and abs(u[2, 2]) < 1e-15  # measured 2.4e-19 (roundoff of the update)
    assert np.abs(u - expected).max() < 1e-13
    u = rp.move_target((0.85, 0.4))  # and the target moves again with every obstacle in place
    assert np.abs(u - fresh_u(n, (0.85, 0.4), [disc, bar, cut])).max() < 1e-13


def test_replanner_bad_targets_and_obstacles_are_clear_errors():
    rp = Replanner(workspace(30))
    with pytest.raises(FieldError, match="target .* not in free space"):
        rp.move_target((0.45, 0.55))  # inside the circle
    rp.add_obstacle(Circle(type="circle", center=(0.2, 0.8), radius=0.05))
    with pytest.raises(FieldError, match="not in free space"):
        rp.move_target((0.2, 0.8))  # inside the added obstacle
    with pytest.raises(FieldError, match="covers the target"):
        rp.add_obstacle(Circle(type="circle", center=(0.8, 0.8), radius=0.05))


@pytest.mark.parametrize("dense", [True, False])
def test_a_rim_beyond_the_first_buffers_grows_them(dense):
    """More than 64 rim cells (the update's first buffer rows) over two obstacles: the buffers grow and keep
    the first obstacle's rows; the field is still the fresh solve's."""
    rp = Replanner(workspace(50), dense=dense)
    first = Circle(type="circle", center=(0.25, 0.75), radius=0.15)
    second = Rectangle(type="rectangle", min=(0.3, 0.05), max=(0.9, 0.12))
    rp.add_obstacle(first)
    assert 30 < rp.removed.size <= 64  # measured 40
    u = rp.add_obstacle(second)
    assert rp.removed.size > 64 and rp._rows.shape[0] >= rp.removed.size
    assert np.abs(u - fresh_u(50, (0.8, 0.8), [first, second])).max() < 1e-13
