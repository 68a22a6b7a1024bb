"""Memory of a large Dirichlet solve (log U by rescaled multigrid), measured in a fresh process: the
benchmark's 2048^2 cluttered map (120 obstacles) costs 20-50 s on this 2-core machine, too much for
CI, so the test measures the same map at 512^2 and asserts the per-cell growth that keeps 2048^2
under 1.5 GB and 4096^2 under 8 GB (benchmarks/fields.py measures those sizes themselves)."""

import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[3] / "benchmarks"


def test_solve_memory_per_cell_keeps_2048_and_4096_within_their_budgets():
    code = (f"import json, sys; sys.path.insert(0, {str(BENCH)!r}); import fields; "
            "print(json.dumps(fields.one_solve('cluttered', 512)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["cells"] == 512 ** 2 and r["flat"] == 0
    per_cell = (r["peak"] - r["before"]) / r["cells"]
    assert 50 < per_cell < 320  # measured 248 B/cell at 512^2 (223 at 1024^2): a few arrays of doubles per cell
    assert r["before"] < 0.6 * 2**30  # interpreter, numba, casadi, scipy and the workspace: measured 0.27 GB
    assert r["before"] + per_cell * 2048 ** 2 < 1.5 * 2**30
    assert r["before"] + per_cell * 4096 ** 2 < 8 * 2**30
