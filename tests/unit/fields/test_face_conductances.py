"""Face conductances of div(k grad V) (eq 6) on a grid of non-square cells: harmonic means of the two
cells' k times the aspect ratio, Dirichlet edge faces at twice that (half a cell to the edge); a scalar
k gives the same faces as the array of that constant."""

import numpy as np
import pytest

from cosim.fields import Workspace, WorkspaceSpec
from cosim.fields.solvers import face_conductances


@pytest.fixture
def ws():
    return Workspace(WorkspaceSpec(extent=[0, 2.06, 0, 1], resolution=0.1, target=[1.5, 0.5]))


def test_scalar_k_is_the_constant_array(ws):
    for edges in (True, False):
        for k in (1.0, 2.5):
            scalar, array = face_conductances(ws, k, edges), face_conductances(ws, np.full((ws.ny, ws.nx), k), edges)
            assert all(np.array_equal(a, b) for a, b in zip(scalar, array))


def test_faces_are_harmonic_means_scaled_by_the_aspect(ws):
    rx, ry = ws.hy / ws.hx, ws.hx / ws.hy
    assert abs(ws.hx - ws.hy) > 1e-3  # non-square cells
    k = np.random.default_rng(3).uniform(0.5, 3.0, (ws.ny, ws.nx))
    cx, cy = face_conductances(ws, k, dirichlet_edges=True)
    i, j = 4, 2
    assert cx[i, j + 1] == pytest.approx(rx * 2 / (1 / k[i, j] + 1 / k[i, j + 1]), rel=1e-14)
    assert cy[i + 1, j] == pytest.approx(ry * 2 / (1 / k[i, j] + 1 / k[i + 1, j]), rel=1e-14)
    assert cx[i, 0] == pytest.approx(2 * rx * k[i, 0]) and cy[-1, j] == pytest.approx(2 * ry * k[-1, j])
    uniform_x, uniform_y = face_conductances(ws, 1.0, dirichlet_edges=False)
    assert (uniform_x[:, 1:-1] == rx).all() and (uniform_x[:, [0, -1]] == 0).all() and (uniform_y[1:-1] == ry).all()
