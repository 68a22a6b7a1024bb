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
                mgmod._PROLONG[parallel](ec, pe, fine.inv_w, fine.links, *fine.transfer[:4],
                                         mgmod._partition(fine.ptr, fine.runs, 1 + 2 * parallel))
                rc = np.full(coarse.free.shape, np.nan)  # stale values must not survive
                mgmod._RESTRICT[parallel](r, rc, fine.inv_w, fine.links, *fine.transfer[4:],
                                          mgmod._partition(coarse.ptr, coarse.runs, 1 + 2 * parallel))
                free_c = coarse.free != 0
                assert np.isfinite(rc[free_c]).all()
                lhs, rhs = float((pe * r).sum()), float((ec[free_c] * rc[free_c]).sum())
                assert abs(lhs - rhs) <= 1e-12 * (np.abs(pe * r).sum() + 1.0)


def _cells(runs: np.ndarray, shape: tuple[int, int], ptr: np.ndarray) -> np.ndarray:
    out = np.zeros(shape, bool)
    for i in range(shape[0]):
        for a, b in runs[ptr[i]:ptr[i + 1]]:
            out[i, a:b] = True
    return out


@pytest.mark.parametrize("method", ["dirichlet", "neumann"])
def test_regular_transfer_paths_match_the_general_ones(studies, method):
    """The transfers' regular cells (all links, inv_w 1: no links or weights loaded) give the numbers the
    general code gives them, bit for bit; the regular and irregular runs split the free cells exactly, and a
    regular cell is one the definition admits (checked here cell by cell, not by the code under test)."""
    rng = np.random.default_rng(3)
    for ws in workspaces(studies):
        mg = mgmod.MultigridPreconditioner(build_problem(ws, SolverSpec(method=method)))
        seen_regular = seen_irregular = 0
        for fine, coarse in zip(mg.levels, mg.levels[1:]):
            ptr, runs, rptr, rruns, ptrc, runsc, rptrc, rrunsc = fine.transfer
            free, free_c = fine.free != 0, coarse.free != 0
            reg, irr = _cells(rruns, free.shape, rptr), _cells(runs, free.shape, ptr)
            assert not (reg & irr).any() and np.array_equal(reg | irr, free)
            assert np.array_equal(reg, free & (fine.links == 7) & (fine.inv_w == 1.0))
            reg_c, irr_c = _cells(rrunsc, free_c.shape, rptrc), _cells(runsc, free_c.shape, ptrc)
            assert not (reg_c & irr_c).any() and np.array_equal(reg_c | irr_c, free_c)
            ny, nx = free.shape
            for ic, jc in zip(*np.nonzero(free_c)):
                rows, cols = slice(2 * ic - 1, 2 * ic + 3), slice(2 * jc - 1, 2 * jc + 3)
                inside = 2 * ic - 1 >= 0 and 2 * jc - 1 >= 0 and 2 * ic + 2 < ny and 2 * jc + 2 < nx
                expected = inside and not (free[rows, cols] & ~reg[rows, cols]).any()
                assert reg_c[ic, jc] == expected
            seen_regular += int(reg.sum())
            seen_irregular += int(irr.sum())
            none_f = (np.zeros(fine.ptr.size, np.int64), np.zeros((0, 2), np.int64))
            none_c = (np.zeros(coarse.ptr.size, np.int64), np.zeros((0, 2), np.int64))
            for parallel in (0, 1):
                parts_f = mgmod._partition(fine.ptr, fine.runs, 1 + parallel)
                parts_c = mgmod._partition(coarse.ptr, coarse.runs, 1 + parallel)
                ec = np.where(free_c, rng.normal(size=free_c.shape), 0.0)
                e0 = np.where(free, rng.normal(size=free.shape), 0.0)
                split, general = e0.copy(), e0.copy()
                mgmod._PROLONG[parallel](ec, split, fine.inv_w, fine.links, *fine.transfer[:4], parts_f)
                mgmod._PROLONG[parallel](ec, general, fine.inv_w, fine.links, fine.ptr, fine.runs, *none_f, parts_f)
                assert np.array_equal(split, general) and not np.array_equal(split, e0)
                r = np.where(free, rng.normal(size=free.shape), 0.0)
                rc_split, rc_general = np.full(free_c.shape, np.nan), np.full(free_c.shape, np.nan)
                mgmod._RESTRICT[parallel](r, rc_split, fine.inv_w, fine.links, *fine.transfer[4:], parts_c)
                mgmod._RESTRICT[parallel](r, rc_general, fine.inv_w, fine.links, coarse.ptr, coarse.runs, *none_c, parts_c)
                assert np.array_equal(rc_split[free_c], rc_general[free_c])
        assert seen_regular > 0 and seen_irregular > 0  # both paths ran


@pytest.mark.parametrize("method", ["dirichlet", "neumann"])
def test_prolongation_fused_into_the_sweeps_equals_the_two_kernels(studies, method):
    """The post-smoothing's pair of sweeps with the coarse correction added in the same pass gives, bit for
    bit, what the prolongation followed by the pair gives, on every level, for any split of the rows (chunks of
    one row and empty ones too)."""
    rng = np.random.default_rng(4)
    for ws in workspaces(studies):
        mg = mgmod.MultigridPreconditioner(build_problem(ws, SolverSpec(method=method)))
        for fine, coarse in zip(mg.levels, mg.levels[1:]):
            free, ny = fine.free != 0, fine.free.shape[0]
            cx, cy = fine.uniform if fine.uniform is not None else (fine.cx, fine.cy)
            ec = np.where(coarse.free != 0, rng.normal(size=coarse.free.shape), 0.0)
            e0 = np.where(free, rng.normal(size=free.shape), 0.0)
            f = np.where(free, rng.normal(size=free.shape), 0.0)
            splits = [np.array([0, ny]), mgmod._partition(fine.ptr, fine.runs, 2), mgmod._partition(fine.ptr, fine.runs, 5),
                      np.array([0, 1, 1, 2, ny // 2, ny // 2 + 1, ny])]
            for parallel, parts in [(0, splits[0])] + [(1, p) for p in splits]:
                expected, got = e0.copy(), e0.copy()
                mgmod._PROLONG[parallel](ec, expected, fine.inv_w, fine.links, *fine.transfer[:4], parts)
                mgmod._SWEEP2[parallel](expected, f, cx, cy, fine.inv_diag, 1, False, fine.ptr, fine.runs, parts,
                                        expected, fine.inv_w, fine.links, *fine.transfer[:4], False)
                mgmod._SWEEP2[parallel](got, f, cx, cy, fine.inv_diag, 1, False, fine.ptr, fine.runs, parts,
                                        ec, fine.inv_w, fine.links, *fine.transfer[:4], True)
                assert np.array_equal(got, expected) and not np.array_equal(got, e0)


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
