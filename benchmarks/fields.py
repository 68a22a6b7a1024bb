"""Field solver speed and memory: ours beside pyamg smoothed aggregation (SA), pyamg Ruge-Stuben (RS)
and scipy's sparse LU, on the same assembled problems in the same run, to relative residual 1e-8.

Problems (all generated deterministically):
- open: a square with 14 circles (the original benchmark map);
- cluttered: 120 obstacles of every shape (rectangles, circles, polygons, segments);
- maze: studies/fields/maze.png (12 x 12 rooms) at resolution 49 / n;
- thin: a maze of (n - 1) / 3 rooms a side at one cell a pixel (2-cell corridors, 1-cell walls: thinner than
  the coarse cells, where geometric coarsening would merge corridors), eq 1.
Dirichlet fields are solved for log U by the rescaled solve (guidance in every free cell); the
baselines solve for U to 1e-8 and leave the cells below their resolved level flat (counted).
Also: the 50x50 Dirichlet grid, real-time replanning (a target move and a new obstacle on 50x50 and
128x128 from one factorization, beside a full re-solve), the incremental obstacle update, and cost against grid size
(``--cost``: a table and a log-log plot, 256^2 .. 4096^2).

Thread counts: BLAS/OpenMP 1 thread for the baselines (single-threaded), numba 2 threads for ours.
Times are the best of ``--repeats`` (noisy shared machine); memory is the peak resident set size of a
fresh process that builds the workspace and solves it once (interpreter and libraries included, 0.4 GB).

Usage: python benchmarks/fields.py [--smoke] [--cost 256 512 1024 2048 4096] [--plot cost.png]
(the cost table sets COSIM_MAX_MEMORY = 16 GiB unless set: the budget estimate of 4096^2, 5 GiB, is over the default
quarter of the available memory on machines with less than 20 GiB free)
"""

from __future__ import annotations

import argparse
import os
import pathlib
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
import pyamg  # noqa: E402
import scipy.sparse.linalg as spl  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from cosim.fields import SolverSpec, Workspace, WorkspaceSpec, add_obstacle, assemble, build_problem, solve  # noqa: E402
from cosim.fields import solve_multigrid  # noqa: E402
from cosim.fields.kernels import ensure_compiled  # noqa: E402
from cosim.fields.replan import Replanner  # noqa: E402
from cosim.fields.workspace import Circle  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SPLU_MAX = 1_100_000  # free cells beyond which sparse LU needs many GB (9 GB at 2048^2): not run


def circles(seed: int = 5, count: int = 14) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        c, r = rng.uniform(0.12, 0.88, 2), rng.uniform(0.03, 0.08)
        if np.hypot(*(c - [0.2, 0.2])) > r + 0.05 and np.hypot(*(c - [0.8, 0.8])) > r + 0.05:
            out.append({"type": "circle", "center": c.tolist(), "radius": float(r)})
    return out


def clutter(seed: int = 7, count: int = 120) -> list[dict]:
    """Obstacles of every shape, none within 0.06 of the start (0.1, 0.1) or the target (0.9, 0.9)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        c = rng.uniform(0.03, 0.97, 2)
        s = rng.uniform(0.01, 0.04)
        if min(np.hypot(*(c - [0.1, 0.1])), np.hypot(*(c - [0.9, 0.9]))) < s + 0.08:
            continue
        kind = len(out) % 4
        if kind == 0:
            out.append({"type": "circle", "center": c.tolist(), "radius": float(s)})
        elif kind == 1:
            out.append({"type": "rectangle", "min": (c - s).tolist(), "max": (c + [s, 0.5 * s]).tolist()})
        elif kind == 2:
            a = rng.uniform(0, 2 * np.pi) + np.array([0, 2.1, 4.2])
            out.append({"type": "polygon", "points": (c + s * np.column_stack([np.cos(a), np.sin(a)])).tolist()})
        else:
            d = rng.normal(size=2)
            d = 2 * s * d / np.linalg.norm(d)
            out.append({"type": "segment", "start": (c - d).tolist(), "end": (c + d).tolist(), "width": 0.004})
    return out


_MAPS = tempfile.TemporaryDirectory(prefix="hpf-cosim-bench-")  # generated maps, removed when the process ends


def thin_map(n: int) -> pathlib.Path:
    """The occupancy file of the thin-walled maze with n x n pixels (written once per process)."""
    from cosim.fields.mazes import maze_occupancy

    path = pathlib.Path(_MAPS.name) / f"thin-{n}.npy"
    if not path.exists():
        occ = np.ones((n, n))
        m = maze_occupancy((n - 1) // 3, 2, 1, seed=4)
        occ[:m.shape[0], :m.shape[1]] = m
        np.save(path, occ)
    return path


def workspace_spec(kind: str, n: int) -> dict:
    """The workspace section of the benchmark map ``kind`` (maze, cluttered, open, thin) at n x n cells."""
    if kind == "thin":
        rooms = (n - 1) // 3  # start in the last room (image rows and columns 3 rooms - 2 ..), target in the first
        spec = dict(extent=[0, n, 0, n], resolution=1.0, start=[3 * rooms - 1.5, n - 3 * rooms + 1.5], target=[1.5, n - 1.5],
                    map={"file": str(thin_map(n)), "extent": [0, n, 0, n], "kind": "occupancy"})
    elif kind == "maze":
        spec = dict(extent=[0, 49, 0, 49], resolution=49.0 / n, start=[46.5, 46.5], target=[2.5, 2.5],
                    map={"file": str(ROOT / "studies/fields/maze.png"), "extent": [0, 49, 0, 49], "kind": "occupancy"})
    elif kind == "cluttered":
        spec = dict(extent=[0, 1, 0, 1], resolution=1.0 / n, start=[0.1, 0.1], target=[0.9, 0.9], obstacles=clutter())
    else:
        spec = dict(extent=[0, 1, 0, 1], resolution=1.0 / n, start=[0.2, 0.2], target=[0.8, 0.8], obstacles=circles())
    return spec


def workspace(kind: str, n: int) -> Workspace:
    return Workspace(WorkspaceSpec(**workspace_spec(kind, n)), source=f"{kind}{n}")


def best(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def baselines(problem, method: str, with_splu: bool) -> dict[str, tuple[float, int]]:
    """{name: (seconds, flat cells)}: flat = free cells whose U the baseline leaves below 1e-11 (Dirichlet)."""
    a, b, _ = assemble(problem)
    out = {}
    solvers = {"pyamg SA": lambda: pyamg.smoothed_aggregation_solver(a).solve(b, tol=1e-8, accel="cg", maxiter=500),
               "pyamg RS": lambda: pyamg.ruge_stuben_solver(a).solve(b, tol=1e-8, accel="cg", maxiter=500)}
    if with_splu:
        solvers["splu"] = lambda: spl.splu(a.tocsc()).solve(b)
    with threadpool_limits(1):
        for name, fn in solvers.items():
            t, x = best(fn, 1)
            out[name] = (t, int((x < 1e-11).sum()) if method == "dirichlet" else 0)
    return out


def case(kind: str, n: int, method: str, repeats: int, lines: list[str], with_splu: bool = True,
         memory: bool = False) -> float:
    ws = workspace(kind, n)
    spec = SolverSpec(method=method, backend="multigrid")
    numba.set_num_threads(2)
    t, sol = best(lambda: solve(ws, spec), repeats)
    free = ~sol.problem.fixed
    flat = int((~np.isfinite(sol.log_u[free])).sum()) if sol.log_u is not None else 0
    fresh = measured(kind, n) if memory else None  # the same solve alone in a fresh process
    mem = fresh["peak"] if memory else 0
    base = baselines(sol.problem, method, with_splu and int(free.sum()) <= SPLU_MAX)
    name = f"{kind} {ws.nx}^2 {method}"
    extra = f", peak resident memory {mem / 2**30:.2f} GB in a fresh process" if memory else ""
    print(f"{name}: ours {t:.3f} s ({sol.info.method}, {sol.info.iterations} iterations in {sol.info.solves} solves, "
          f"{flat} flat cells{extra}); " + ", ".join(f"{k} {v[0]:.3f} s ({v[1]} flat cells)" for k, v in base.items()))
    if sol.info.note:
        print(f"  note: {sol.info.note}")
    for k, v in base.items():
        lines.append(f"{name} solve [s]: ours {t:.4g} vs {k} {v[0]:.4g} = {v[0] / t:.2f}x")
    if memory:
        lines.append(f"{name} peak memory [GB]: ours {mem / 2**30:.3g} vs target 1.5 = {1.5 * 2**30 / mem:.2f}x")
        # alternated, as the cost of huge pages depends on how fragmented the machine's memory is (a process
        # that just freed a lot leaves contiguous memory behind for the next one)
        runs = {True: [], False: [fresh["seconds"]]}  # the memory run above is the first without the advice
        for on in (True, False, True):
            runs[on].append(measured(kind, n, huge_pages=on)["seconds"])
        off, on = (float(np.mean(runs[k])) for k in (False, True))
        print(f"{name}: first solve in a fresh process {off:.3f} s, {on:.3f} s with numpy's huge-page advice on "
              f"(means of {', '.join(f'{t:.2f}' for t in runs[False])} and {', '.join(f'{t:.2f}' for t in runs[True])} s)")
        lines.append(f"{name} first solve in a fresh process [s]: ours {off:.4g} vs numpy huge-page advice on "
                     f"{on:.4g} = {on / off:.2f}x")
    return t


def _status(key: str) -> int | None:
    """A /proc/self/status memory figure in bytes (Linux), None elsewhere."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _field_command(kind: str, n: int):
    """What ``cosim field`` does with the map: load and solve the field, write V.npy, the gradient path and
    the plot (into a temporary folder), then build the field's CasADi function as a study run does (the
    command itself never needs it); returns the solution."""
    import contextlib
    import io

    from cosim.fields.block import load_field
    from cosim.fields.command import _solve_and_write

    field = load_field({"name": f"{kind}{n}", "workspace": workspace_spec(kind, n),
                        "solver": {"method": "dirichlet", "backend": "multigrid"}})
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        _solve_and_write(field, pathlib.Path(tmp), no_plot=False)
    field.function.map(2)([0.5, 0.6], [0.5, 0.6])  # the CasADi spline and its derivatives (a study's field block)
    return field.solution


def one_solve(kind: str, n: int, command: bool = False) -> dict:
    """One Dirichlet solve in this process (run in a fresh subprocess by :func:`measured`): seconds, the
    resident memory before the solve (interpreter, libraries, workspace) and the peak during it (Linux:
    the peak is reset just before the solve, so compiling or loading the kernels does not count).
    ``command``: all that ``cosim field`` does (solve, gradient path, V.npy and the plot), from the
    workspace on; "before" is then the interpreter and the libraries, warmed on a small maze."""
    import resource

    ensure_compiled()
    numba.set_num_threads(2)
    if command:
        _field_command("maze", 98)  # warm: every kernel and matplotlib loaded
    else:
        solve(workspace("maze", 98), SolverSpec(backend="multigrid"))  # warm: every kernel loaded
    ws = workspace(kind, n)
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # reset the peak (VmHWM) to the current resident size
        before = _status("VmRSS")
    except OSError:
        before = None
    t0 = time.perf_counter()
    sol = _field_command(kind, n) if command else solve(ws, SolverSpec(backend="multigrid"))
    t = time.perf_counter() - t0
    peak = _status("VmHWM") if before is not None else None
    if peak is None:  # no /proc: the process's high-water mark (may include the kernels' compilation)
        before = peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    free = ~sol.problem.fixed
    return {"seconds": t, "before": before, "peak": peak, "cells": ws.nx * ws.ny,
            "flat": int((~np.isfinite(sol.log_u[free])).sum()), "note": sol.info.note}


def measured(kind: str, n: int, command: bool = False, huge_pages: bool = False) -> dict:
    """:func:`one_solve` in a fresh process (the peak memory of that solve alone); ``huge_pages``: with
    numpy's transparent-huge-page advice kept on (``COSIM_HUGE_PAGES=on``, see cosim.hugepages)."""
    import json
    import subprocess
    import sys

    # the workspace check budgets cosim.limits.BYTES_PER_CELL (5 GiB at 4096^2), over a quarter of the
    # available memory on a smaller machine: allow 16 GiB unless set, and report the measured peak
    env = {**os.environ, "COSIM_MAX_MEMORY": os.environ.get("COSIM_MAX_MEMORY", str(16 << 30)),
           "COSIM_HUGE_PAGES": "on" if huge_pages else "off"}
    out = subprocess.run([sys.executable, __file__, "--one", kind, str(n)] + ["command"] * command,
                         capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def cost_table(sizes: list[int], plot: str | None) -> None:
    print("\ncost against grid size (Dirichlet, log U everywhere; ours, 2 threads; each solve in a fresh process)")
    print(f"{'n':>6}" + "".join(f"{k:>36}" for k in ("open", "cluttered", "maze")))
    rows: dict[str, list[dict]] = {}
    for n in sizes:
        cells = []
        for kind in ("open", "cluttered", "maze"):
            r = measured(kind, n)
            rows.setdefault(kind, []).append(r)
            cells.append(f"{r['seconds']:8.2f} s {r['seconds'] / r['cells'] * 1e6:6.2f} us {r['peak'] / 2**30:6.2f} GB")
        print(f"{n:>6}" + "".join(f"{c:>36}" for c in cells), flush=True)
    print("(seconds, microseconds per cell, peak resident memory of the process)")
    if plot:
        plot_cost(sizes, rows, plot)


def plot_cost(sizes: list[int], rows: dict[str, list[dict]], path: str) -> None:
    """The log-log plot of solve time and peak memory against grid cells."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    fig.subplots_adjust(wspace=0.35)
    cells = np.asarray(sizes, float) ** 2
    for kind, rs in rows.items():
        ax.loglog(cells, [r["seconds"] for r in rs], "o-", label=kind)
        bx.loglog(cells, [r["peak"] / 2**30 for r in rs], "o-", label=kind)
    ref = rows["open"][0]["seconds"]
    ax.loglog(cells, ref * cells / cells[0], "k--", lw=0.8, label="O(N)")
    for a, label in ((ax, "solve time [s]"), (bx, "peak resident memory [GB]")):
        a.set_xlabel("grid cells N")
        a.set_ylabel(label)
        a.grid(True, which="both", lw=0.3)
        a.legend(loc="upper left", fontsize=8)
    fig.suptitle("Dirichlet HPF, log U by rescaled multigrid (benchmarks/fields.py --cost)", fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"wrote {path}")


def replanning(lines: list[str], smoke: bool) -> None:
    """Target moves and new obstacles on small grids (cosim.fields.replan) beside a full re-solve
    (``solve`` with sparse LU) of the changed workspace; best of many (microsecond timings)."""
    many = 5 if smoke else 200
    disc = Circle(type="circle", center=(0.5, 0.45), radius=0.04)
    for n in (50,) if smoke else (50, 128):
        ws = workspace("open", n)
        setup, rp = best(lambda: Replanner(ws), 1)
        moved = Workspace(ws.spec.model_copy(update={"target": (0.3, 0.7)}), source=f"open{n}")
        t_move, u = best(lambda: rp.move_target((0.3, 0.7)), many)
        t_full, full = best(lambda: solve(moved, SolverSpec(backend="direct")), max(3, many // 20))
        err = float(np.abs((1 - u) - full.V).max())

        def add():
            rp.reset()
            return rp.add_obstacle(disc)

        t_obs, u = best(add, many)
        blocked = moved.with_obstacle(disc)
        t_full_obs, full = best(lambda: solve(blocked, SolverSpec(backend="direct")), max(3, many // 20))
        err = max(err, float(np.abs((1 - u) - full.V).max()))
        kind = "dense inverse" if rp.dense else "sparse LU"
        print(f"replan {n}x{n} ({kind}, set up in {setup:.3f} s): target move {t_move * 1e3:.4f} ms, new obstacle "
              f"({rp.removed.size} rim cells) {t_obs * 1e3:.4f} ms; full re-solve {t_full * 1e3:.3f} ms / "
              f"{t_full_obs * 1e3:.3f} ms; largest difference in V {err:.1e}")
        lines.append(f"replan {n}x{n} target move [ms]: ours {t_move * 1e3:.3g} vs full re-solve {t_full * 1e3:.3g} "
                     f"= {t_full / t_move:.2f}x")
        lines.append(f"replan {n}x{n} new obstacle [ms]: ours {t_obs * 1e3:.3g} vs full re-solve "
                     f"{t_full_obs * 1e3:.3g} = {t_full_obs / t_obs:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, one repeat (under ~10 s)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cost", type=int, nargs="*", default=None, help="grid sizes of the cost table")
    ap.add_argument("--plot", help="write the cost log-log plot here")
    ap.add_argument("--one", nargs="+", metavar="KIND N [command]", help=argparse.SUPPRESS)  # one solve (subprocess)
    args = ap.parse_args()
    if args.one:
        import json

        print(json.dumps(one_solve(args.one[0], int(args.one[1]), command=args.one[2:] == ["command"])))
        return
    t0 = time.perf_counter()
    compile_s = ensure_compiled()
    print(f"kernels ready in {compile_s:.1f} s (not part of any solve time)")
    lines: list[str] = []
    reps = 1 if args.smoke else args.repeats
    maze_n, clutter_n = (98, 128) if args.smoke else (980, 2048)
    case("maze", maze_n, "dirichlet", reps, lines)
    case("maze", maze_n, "neumann", reps, lines)
    case("cluttered", clutter_n, "dirichlet", min(reps, 2), lines, memory=True)  # best of 2 (the first touches fresh memory)
    case("open", 128 if args.smoke else 1024, "dirichlet", reps, lines)
    case("thin", 130 if args.smoke else 1024, "neumann", min(reps, 2), lines)  # the AMG-corrected coarse level

    # the paper's 50x50 figure (FPGA: 100 us): ours, best of many, beside spsolve on the same system
    ws = workspace("open", 50)
    problem = build_problem(ws, SolverSpec(method="dirichlet"))
    a, b, _ = assemble(problem)
    numba.set_num_threads(1)
    many = 5 if args.smoke else 50
    t50, _ = best(lambda: solve_multigrid(problem, tol=1e-8), many)
    ts50, _ = best(lambda: spl.spsolve(a.tocsc(), b), many)
    numba.set_num_threads(2)
    print(f"50x50 Dirichlet: ours GMG {t50 * 1e3:.3f} ms, spsolve {ts50 * 1e3:.3f} ms")
    lines.append(f"50x50 dirichlet solve [ms]: ours {t50 * 1e3:.3g} vs spsolve {ts50 * 1e3:.3g} = {ts50 / t50:.2f}x")

    replanning(lines, args.smoke)

    # incremental update: a new obstacle re-solved locally vs a full solve
    n = 128 if args.smoke else 512
    ws = workspace("open", n)
    spec = SolverSpec(method="dirichlet", backend="multigrid")
    sol = solve(ws, spec)
    shape = Circle(type="circle", center=(0.45, 0.62), radius=0.02)
    tl, (local, info) = best(lambda: add_obstacle(sol, shape, backend="multigrid"), reps)
    tf, full = best(lambda: solve(local.workspace, spec), reps)
    print(f"incremental {n}^2: local box {info.cells} cells {tl:.4f} s vs full {tf:.4f} s")
    lines.append(f"incremental obstacle {n}^2 [s]: ours local {tl:.4g} vs full re-solve {tf:.4g} = {tf / tl:.2f}x")

    if args.cost is not None:
        cost_table(args.cost or [256, 512, 1024, 2048, 4096], args.plot)
    print(f"\n(total {time.perf_counter() - t0:.1f} s)")
    for line in lines:
        print(line)


if __name__ == "__main__":
    main()
