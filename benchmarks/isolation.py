"""Per-step cost of FMU process isolation (``isolation: process``) against the same FMU in process.

The FMU is the kinematic DDR (tests/fmus_src/ddr.c, FMI 2.0 CS, built here with gcc), alone with
constant wheel speeds; per step one fmi2SetReal, one fmi2DoStep and one fmi2GetReal. Two loops:
- the compiled C loop (the default): isolated, it runs in a forked child that the master watches
  (cosim.blocks.fmu_loop_process), against the same loop in process;
- the Python block loop (``compiled=False``, or what an isolated model-exchange FMU runs in):
  isolated, one socket round trip per step to the FMU's process (cosim.blocks.fmu_process),
  against the FMU in process.
Each figure is microseconds per step, isolated against in-process (the ratio is the slowdown),
best of a few repetitions, each set-up (the child's start included) timed and taken out.

    python benchmarks/isolation.py [--steps 20000] [--smoke]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from cosim.blocks.fmu_block import FMUBlock  # noqa: E402
from cosim.blocks.signals import Constant  # noqa: E402
from cosim.simulate import Settings, simulate  # noqa: E402
from cosim.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STEP = 1e-3


def build(name: str, out: Path) -> Path:
    spec = importlib.util.spec_from_file_location("fmus_src_build", ROOT / "tests" / "fmus_src" / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_fmu(name, out)


def plant(fmu: Path, isolation: str) -> System:
    return System("plant", [FMUBlock("robot", fmu, isolation=isolation), Constant("w", {"omega_R": 1.0, "omega_L": 0.5})],
                  [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])


def per_step(fmu: Path, isolation: str, steps: int, reps: int, compiled: bool = False) -> tuple[float, np.ndarray, int]:
    """Microseconds per step: the fastest of ``reps`` long runs minus the fastest of ``reps`` one-step
    runs (the set-up, the child's start included, taken out by its own best time), the last long run's
    final row, and the steps timed. The long runs grow (x4, up to 64 x ``steps``) until the steps take
    longer than the set-up, so that the set-up's noise cannot make the difference small or negative."""
    start = Settings(stop_time=STEP, step=STEP, compiled=compiled)  # set-up and one step
    simulate(plant(fmu, isolation), start)  # warm-up (the compiled loop is compiled and cached here)
    for _ in range(4):
        settings = Settings(stop_time=steps * STEP, step=STEP, compiled=compiled)
        setup, run, row = float("inf"), float("inf"), None
        for _ in range(reps):
            t0 = time.perf_counter()
            simulate(plant(fmu, isolation), start)
            t1 = time.perf_counter()
            result = simulate(plant(fmu, isolation), settings)
            t2 = time.perf_counter()
            assert result.completed, result.stopped
            setup, run = min(setup, t1 - t0), min(run, t2 - t1)
            row = result.frame.iloc[-1].to_numpy(dtype=float)
        if run - setup > max(setup, 0.02):
            break
        steps *= 4
    return max(run - setup, 0.0) / (steps - 1) * 1e6, row, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes (a few seconds)")
    args = parser.parse_args()
    steps, reps = (2000, 3) if args.smoke else (args.steps, args.reps)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build("ddr", Path(tmp))
        isolated, row_p, n_p = per_step(fmu, "process", steps, reps)
        inside, row_n, n_n = per_step(fmu, "none", steps, reps)
        loop, row_c, n_c = per_step(fmu, "none", 20 * steps, reps, compiled=True)  # ~0.2 us/step: longer runs
        watched, row_w, n_w = per_step(fmu, "process", 20 * steps, reps, compiled=True)
    same = []
    for (n_a, row_a), (n_b, row_b) in (((n_p, row_p), (n_n, row_n)), ((n_c, row_c), (n_w, row_w))):
        if n_a == n_b:  # the same steps: the same numbers either way
            assert np.array_equal(row_a, row_b), (row_a, row_b)
            same.append(True)
    print(f"DDR FMU (FMI 2 CS) alone, best of {reps}" + ("; final rows identical isolated and in process" if same else ""))
    print(f"  compiled C loop: isolated (forked, watched child; {n_w} steps) {watched:.3f} us/step, "
          f"in process ({n_c} steps) {loop:.3f} us/step")
    print(f"  Python block loop: isolated (socket; {n_p} steps) {isolated:.1f} us/step, "
          f"in process ({n_n} steps) {inside:.1f} us/step")
    print(f"per-step time, isolated vs in process (compiled loop): ours {watched:.3f} us vs in-process {loop:.3f} us "
          f"= {ratio(watched, loop):.2f}x")
    print(f"per-step time, isolated vs in process (Python block loop): ours {isolated:.1f} us vs "
          f"in-process {inside:.1f} us = {ratio(isolated, inside):.2f}x")


def ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("inf")


if __name__ == "__main__":
    main()
