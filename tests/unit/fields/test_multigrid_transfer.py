"""The multigrid's restriction is the transpose of its prolongation (<P e_c, r> = <e_c, R r>), on a maze
whose link-aware interpolation skips walls inside coarse cells and on a cluttered map."""

import numpy as np
import pytest

from cosim.fields import SolverSpec, Workspace, WorkspaceSpec
from cosim.fields import multigrid as mgmod
from cosim.fields.solvers import build_problem


def workspaces(studies):
    import yaml

    data = yaml.safe_load((studies / "maze.yaml").read_text())["workspace"]
    yield Workspace(WorkspaceSpec(**{**data, "resolution": 0.25}), base=studies, source="maze")
    rng = np.random.default_rng(1)
    obstacles = [{"type": "circle", "center": rng.uniform(0.1, 0.9, 2).tolist(), "radius": float(rng.uniform(0.01, 0.05))}
                 for _ in range(30)]
    yield Workspace(WorkspaceSpec(extent=[0, 1, 0, 1], resolution=1 / 301, target=[0.95, 0.95], start=[0.03, 0.03],
                                  obstacles=[o for o in obstacles if np.hypot(*(np.array(o["center"]) - 0.95)) > 0.1]))


@pytest.mark.parametrize("method", ["dirichlet", "neumann"])
def test_restriction_is_the_transpose_of_the_prolongation(studies, method):
    rng = np.random.default_rng(0)
    for ws in workspaces(studies):
        mg = mgmod.MultigridPreconditioner(build_problem(ws, SolverSpec(method=method)))
        assert len(mg.levels) >= 3
        for fine, coarse in zip(mg.levels, mg.levels[1:]):
            for parallel in (0, 1):
                r = np.where(fine.free != 0, rng.normal(size=fine.free.shape), 0.0)
                ec = np.where(coarse.free != 0, rng.normal(size=coarse.free.shape), 0.0)
                pe = np.zeros(fine.free.shape)
                mgmod._PROLONG[parallel](ec, pe, fine.inv_w, fine.links, fine.ptr, fine.runs,
                                         mgmod._partition(fine.ptr, fine.runs, 1 + 2 * parallel))
                rc = np.full(coarse.free.shape, np.nan)  # stale values must not survive
                mgmod._RESTRICT[parallel](r, rc, fine.inv_w, fine.links, coarse.ptr, coarse.runs,
                                          mgmod._partition(coarse.ptr, coarse.runs, 1 + 2 * parallel))
                free_c = coarse.free != 0
                assert np.isfinite(rc[free_c]).all()
                lhs, rhs = float((pe * r).sum()), float((ec[free_c] * rc[free_c]).sum())
                assert abs(lhs - rhs) <= 1e-12 * (np.abs(pe * r).sum() + 1.0)


def test_serial_and_threaded_stencil_kernels_agree(studies):
    """The serial sweep and residual (compiled without reference counting, see multigrid._compiled) give
    the threaded kernels' numbers bit for bit, on every level of a maze, however the rows are split into
    chunks: balanced by free cells (multigrid._partition), or with chunks of one row and empty ones."""
    rng = np.random.default_rng(2)
    ws = next(workspaces(studies))
    mg = mgmod.MultigridPreconditioner(build_problem(ws, SolverSpec(method="dirichlet")))
    for lv in mg.levels[:-1]:
        cx, cy = lv.uniform if lv.uniform is not None else (lv.cx, lv.cy)
        ny = lv.free.shape[0]
        f = np.where(lv.free != 0, rng.normal(size=lv.free.shape), 0.0)
        e0 = np.where(lv.free != 0, rng.normal(size=lv.free.shape), 0.0)
        splits = [np.array([0, ny]), mgmod._partition(lv.ptr, lv.runs, 2), mgmod._partition(lv.ptr, lv.runs, 5),
                  np.array([0, 1, 1, 2, ny // 2, ny // 2 + 1, ny])]
        sweeps, residuals = [], []
        for k, parts in [(0, splits[0])] + [(1, p) for p in splits]:
            e = e0.copy()
            mgmod._SWEEP[k](e, f, cx, cy, lv.inv_diag, 0, False, lv.ptr, lv.runs, parts)
            r = np.zeros(lv.free.shape)
            mgmod._RESIDUAL[k](e0, f, cx, cy, lv.diag, r, lv.ptr, lv.runs, parts)
            sweeps.append(e)
            residuals.append(r)
        assert not np.array_equal(sweeps[0], e0) and np.abs(residuals[0]).max() > 0
        for e, r in zip(sweeps[1:], residuals[1:]):
            assert np.array_equal(sweeps[0], e) and np.array_equal(residuals[0], r)


def test_partition_balances_free_cells():
    """Chunks of rows hold nearly equal numbers of free cells, wherever the free cells lie."""
    free = np.zeros((64, 40), np.uint8)
    free[40:, :] = 1  # the free cells on one side of the box
    free[50, 3:7] = 0
    ptr, runs = mgmod._free_runs(free)
    for chunks in (1, 2, 3, 8):
        parts = mgmod._partition(ptr, runs, chunks)
        assert parts[0] == 0 and parts[-1] == 64 and (np.diff(parts) >= 0).all() and parts.size == chunks + 1
        above = np.array([int(free[:b].sum()) for b in parts])  # free cells above each bound
        shares = free.sum() * np.arange(chunks + 1) / chunks
        assert (above >= shares).all() and (above - shares < 40).all()  # each bound within one row of an equal share
