"""Memory of a large Dirichlet solve (log U by rescaled multigrid), measured in a fresh process: the
benchmark's 2048^2 cluttered map (120 obstacles) costs 20-50 s on this 2-core machine, too much for
CI, so the test measures the same map at 512^2 and asserts the per-cell growth that keeps 2048^2
under 1.5 GB and 4096^2 under 8 GB (benchmarks/fields.py measures those sizes themselves)."""

import json
import subprocess
import sys
from pathlib import Path

from cosim import limits

BENCH = Path(__file__).resolve().parents[3] / "benchmarks"


def _measure(kind: str, n: int, command: bool = False) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(BENCH)!r}); import fields; "
            f"print(json.dumps(fields.one_solve({kind!r}, {n}, command={command})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_solve_memory_per_cell_keeps_2048_and_4096_within_their_budgets():
    r = _measure("cluttered", 512)
    assert r["cells"] == 512 ** 2 and r["flat"] == 0
    per_cell = (r["peak"] - r["before"]) / r["cells"]
    assert 50 < per_cell < 320  # measured 248 B/cell at 512^2 (223 at 1024^2): a few arrays of doubles per cell
    assert r["before"] < 0.6 * 2**30  # interpreter, numba, casadi, scipy and the workspace: measured 0.27 GB
    assert r["before"] + per_cell * 2048 ** 2 < 1.5 * 2**30
    assert r["before"] + per_cell * 4096 ** 2 < 8 * 2**30


def test_budget_estimate_per_cell_is_what_the_field_command_measures():
    """cosim.limits.BYTES_PER_CELL (the estimate that admits or refuses a grid) against the measured growth
    of everything `cosim field` does (solve, path, V.npy, plot) and the CasADi function a study builds,
    between two sizes of the cluttered map, in fresh processes: above it, by at most the margin the
    estimate states (1.5x, so at most 1.6x)."""
    small, large = _measure("cluttered", 384, command=True), _measure("cluttered", 768, command=True)
    assert small["flat"] == large["flat"] == 0
    per_cell = (large["peak"] - small["peak"]) / (large["cells"] - small["cells"])
    assert 100 < per_cell < limits.BYTES_PER_CELL <= 1.6 * per_cell  # measured 210 B/cell (estimate 320)
    assert large["before"] + per_cell * 4096 ** 2 < 8 * 2**30  # 4096^2 within 8 GB: measured 3.95 GB at 4096^2
    assert 4096 ** 2 * limits.BYTES_PER_CELL < 8 * 2**30  # ... and the estimate admits it within 8 GB
