"""Field solver speed: our GMG-PCG beside scipy's spsolve and pyamg's Ruge-Stuben solver,
measured in the same run on the same assembled problems, to relative residual 1e-8.

Problems: a square workspace with 14 circular obstacles (fixed seed), the Dirichlet HPF
and the gamma-harmonic field (eq 6) on a smooth random fitness map with gamma = 0 blobs.
Also: a 50x50 Dirichlet grid, and the incremental obstacle update (section 2.2).
Thread counts are set explicitly: BLAS/OpenMP 1 thread for the baselines (spsolve and
pyamg are single-threaded), numba 2 threads for ours (2 cores); ours on 1 thread is
printed too.  Times are the best of a few repeats (noisy shared machine).

Usage: python benchmarks/fields.py [--sizes 64 256 1024 2048] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
import pyamg  # noqa: E402
import scipy.sparse.linalg as spl  # noqa: E402
from scipy import ndimage  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, add_obstacle, assemble, build_problem, solve  # noqa: E402
from cosim.fields import solve_multigrid  # noqa: E402
from cosim.fields.workspace import Circle  # noqa: E402

SPSOLVE_MAX = 1024  # beyond this spsolve takes minutes and many GB; not run


def circles(seed: int = 5, count: int = 14) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        c, r = rng.uniform(0.12, 0.88, 2), rng.uniform(0.03, 0.08)
        if np.hypot(*(c - [0.2, 0.2])) > r + 0.05 and np.hypot(*(c - [0.8, 0.8])) > r + 0.05:
            out.append({"type": "circle", "center": c.tolist(), "radius": float(r)})
    return out


def workspace(n: int, gamma: bool, tmp: str) -> Workspace:
    spec = dict(extent=[0, 1, 0, 1], resolution=1.0 / n, start=[0.2, 0.2], target=[0.8, 0.8], obstacles=circles())
    if gamma:
        rng = np.random.default_rng(3)
        g = ndimage.zoom(ndimage.gaussian_filter(rng.standard_normal((128, 128)), 6, mode="wrap"), n / 128, order=1)
        g = 0.05 + 0.95 * (g - g.min()) / np.ptp(g)
        path = os.path.join(tmp, f"gamma{n}.npy")
        np.save(path, g)
        spec["map"] = {"file": path, "extent": [0, 1, 0, 1], "kind": "gamma"}
    return Workspace(WorkspaceSpec(**spec), source=f"bench{n}")


def best(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def rel_res(a, b, x) -> float:
    return float(np.linalg.norm(b - a @ x) / np.linalg.norm(b))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 256, 1024, 2048])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    import tempfile

    tmp = tempfile.mkdtemp()
    lines = []
    solve_multigrid(build_problem(workspace(64, False, tmp), SolverSpec(method="dirichlet")))  # JIT warm-up
    print(f"{'case':<22}{'ours 2 thr':>12}{'ours 1 thr':>12}{'spsolve':>12}{'pyamg RS':>12}  iters  residuals (ours/sps/amg)")
    for kind in ("dirichlet", "gamma"):
        for n in args.sizes:
            ws = workspace(n, kind == "gamma", tmp)
            problem = build_problem(ws, SolverSpec(method=kind))
            a, b, cells = assemble(problem)
            reps = args.repeats if n <= 1024 else 1
            numba.set_num_threads(2)
            t2, (u, info) = best(lambda: solve_multigrid(problem, tol=1e-8), reps)
            numba.set_num_threads(1)
            t1, _ = best(lambda: solve_multigrid(problem, tol=1e-8), reps)
            numba.set_num_threads(2)
            ours_res = rel_res(a, b, u.ravel()[cells])
            with threadpool_limits(1):
                if n <= SPSOLVE_MAX:
                    ts, x = best(lambda: spl.spsolve(a.tocsc(), b), 1 if n >= 1024 else reps)
                    sps_res = rel_res(a, b, x)
                else:
                    ts, sps_res = float("nan"), float("nan")
                ta, x = best(lambda: pyamg.ruge_stuben_solver(a).solve(b, tol=1e-8, maxiter=500), 1 if n >= 1024 else reps)
                amg_res = rel_res(a, b, x)
            name = f"{kind} {n}^2"
            print(f"{name:<22}{t2:>12.4f}{t1:>12.4f}{ts:>12.4f}{ta:>12.4f}  {info.iterations:>5}  "
                  f"{ours_res:.1e}/{sps_res:.1e}/{amg_res:.1e}")
            lines.append(f"{name} solve [s]: ours {t2:.4g} vs pyamg RS {ta:.4g} = {ta / t2:.2f}x")
            if n <= SPSOLVE_MAX:
                lines.append(f"{name} solve [s]: ours {t2:.4g} vs spsolve {ts:.4g} = {ts / t2:.2f}x")

    # the paper's 50x50 figure (FPGA: 100 us): ours, best of many, beside spsolve on the same system
    ws = workspace(50, False, tmp)
    problem = build_problem(ws, SolverSpec(method="dirichlet"))
    a, b, _ = assemble(problem)
    numba.set_num_threads(1)
    t50, _ = best(lambda: solve_multigrid(problem, tol=1e-8), 50)
    td50, _ = best(lambda: solve(ws, SolverSpec(method="dirichlet", backend="direct")), 50)
    ts50, _ = best(lambda: spl.spsolve(a.tocsc(), b), 50)
    numba.set_num_threads(2)
    print(f"50x50 Dirichlet: ours GMG {t50 * 1e3:.3f} ms, ours direct (assembly + splu) {td50 * 1e3:.3f} ms, "
          f"spsolve alone {ts50 * 1e3:.3f} ms")
    lines.append(f"50x50 dirichlet solve [ms]: ours {t50 * 1e3:.3g} vs spsolve {ts50 * 1e3:.3g} = {ts50 / t50:.2f}x")

    # incremental update: a new obstacle re-solved locally (warm, old values on the box edge) vs a full solve
    ws = workspace(512, False, tmp)
    spec = SolverSpec(method="dirichlet", backend="multigrid")
    sol = solve(ws, spec)
    shape = Circle(type="circle", center=(0.45, 0.62), radius=0.02)
    tl, (local, info) = best(lambda: add_obstacle(sol, shape, backend="multigrid"), args.repeats)
    tf, full = best(lambda: solve(local.workspace, spec), args.repeats)
    err = float(np.abs(local.V - full.V).max())
    print(f"incremental 512^2: local box {info.cells} cells {tl:.4f} s vs full {tf:.4f} s, max |V_local - V_full| {err:.2e}")
    lines.append(f"incremental obstacle 512^2 [s]: ours local {tl:.4g} vs full re-solve {tf:.4g} = {tf / tl:.2f}x")
    print()
    for line in lines:
        print(line)


if __name__ == "__main__":
    main()
