"""Random occupancy maps (fuzzed): whatever the map, the solve either gives the field or a clear workspace
error.  Dirichlet: log U finite in every reachable free cell, a strictly higher neighbour everywhere but the
target (gradient ascent reaches it), and the direct solve's log U; eq 1: the direct solve's V.  The coarse
factorization limit is lowered so that these small maps also take the AMG-corrected coarse level wherever
2 x 2 coarsening would merge regions apart (the path of a large thin-walled map).  A random map's corner
cell once gave 'a sub-domain solve returned no positive U' (an enclosed target): now a workspace error."""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st
from scipy import ndimage

from cosim.fields import FieldError, SolverSpec, Workspace, WorkspaceSpec, solve
from cosim.fields import multigrid, solvers


def _workspace(tmp_path, occ: np.ndarray, rng: np.random.Generator, start: bool) -> Workspace:
    n = occ.shape[0]
    free = np.argwhere(occ == 0)
    ti, tj = free[rng.integers(len(free))]
    spec = dict(extent=[0, n, 0, n], resolution=1.0, target=[tj + 0.5, n - ti - 0.5])
    if start:  # a free cell of the target's region (image rows from the top)
        labels, _ = ndimage.label(occ == 0)
        region = np.argwhere(labels == labels[ti, tj])
        si, sj = region[rng.integers(len(region))]
        spec["start"] = [sj + 0.5, n - si - 0.5]
    path = tmp_path / f"occ{rng.integers(1 << 30)}.npy"
    np.save(path, occ)
    spec["map"] = {"file": str(path), "extent": [0, n, 0, n], "kind": "occupancy"}
    return Workspace(WorkspaceSpec(**spec), source="random map")


def _occupancy(seed: int, n: int, density: float, blobs: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if blobs:  # smoothed noise: caves with thin walls
        g = ndimage.gaussian_filter(rng.standard_normal((n, n)), 1.5)
        return (g > np.quantile(g, 1 - density)).astype(float)
    return (rng.random((n, n)) < density).astype(float)


MAPS = (st.integers(0, 2**31 - 1), st.integers(16, 72), st.floats(0.0, 0.42), st.booleans())  # seed, side, density, caves


def _solved(tmp_path_factory, seed, n, density, blobs, spec: SolverSpec, **limits):
    """The solution on the random map (``limits``: multigrid constants patched for the solve), or None when
    the map has too little free space or earns one of the workspace errors a random map can earn."""
    occ = _occupancy(seed, n, density, blobs)
    if (occ == 0).sum() < 3:
        return None
    with mock.patch.object(multigrid, "COARSE_DIRECT_MAX", 32), \
            mock.patch.object(solvers, "PIECE_DIRECT", limits.get("piece_direct", solvers.PIECE_DIRECT)):
        try:  # the workspace checks the target when it is built, the solver the start
            ws = _workspace(tmp_path_factory.mktemp("m"), occ, np.random.default_rng(seed), start=spec.method != "dirichlet")
            return solve(ws, spec)
        except FieldError as exc:
            assert "is enclosed" in str(exc) or "share one grid cell" in str(exc), str(exc)
            return None


@settings(max_examples=50, deadline=None)
@given(*MAPS)
@example(137883, 64, 0.3203125, False)  # a stale guess 1e24 above a band's data: true residual 2 (restart, clipped guess)
@example(275766, 64, 0.32421875, False)  # the same, log U off by 0.014
@example(1540024858, 23, 0.2555270849865302, False)  # an enclosed target: the workspace's error
def test_dirichlet_guidance_everywhere_on_random_maps(tmp_path_factory, seed, n, density, blobs):
    sol = _solved(tmp_path_factory, seed, n, density, blobs, SolverSpec(backend="multigrid"), piece_direct=16)
    if sol is None:
        return
    ws = sol.workspace
    free = ~sol.problem.fixed
    assert np.isfinite(sol.log_u[free]).all()
    level = np.where(free, sol.log_u, -np.inf)
    level[sol.problem.anchor] = np.inf
    pad = np.pad(level, 1, constant_values=-np.inf)
    best = np.maximum.reduce([pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]])
    assert (best > level)[free].all()  # no local maximum: ascent reaches the target
    ref = solve(ws, SolverSpec(backend="direct"))
    both = free & np.isfinite(ref.log_u)
    assert np.abs(sol.log_u[both] - ref.log_u[both]).max(initial=0.0) < 1e-3  # bound 1e-4 a stage, few stages


@settings(max_examples=40, deadline=None)
@given(*MAPS)
def test_eq1_converges_on_random_maps(tmp_path_factory, seed, n, density, blobs):
    sol = _solved(tmp_path_factory, seed, n, density, blobs, SolverSpec(method="neumann", backend="multigrid"))
    if sol is None:
        return
    ws = sol.workspace
    assert sol.info.residual <= 1e-8 and sol.info.iterations <= 40
    ref = solve(ws, SolverSpec(method="neumann", backend="direct"))
    free = ~sol.problem.fixed
    assert np.abs(sol.V[free] - ref.V[free]).max(initial=0.0) < 1e-5  # tol 1e-8 of a field of range 1


def test_an_enclosed_target_is_a_workspace_error(tmp_path):
    occ = np.zeros((12, 12))
    occ[4:7, 4:7] = 1.0
    occ[5, 5] = 0.0  # a free cell walled in on all four sides
    spec = dict(extent=[0, 12, 0, 12], resolution=1.0, target=[5.5, 6.5],
                map={"file": str(tmp_path / "o.npy"), "extent": [0, 12, 0, 12], "kind": "occupancy"})
    np.save(tmp_path / "o.npy", occ)
    with pytest.raises(FieldError, match=r"workspace.target.*target \[5.5, 6.5\] is enclosed"):
        Workspace(WorkspaceSpec(**spec), source="o.yaml")
