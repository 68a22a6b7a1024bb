"""Speed of the master with the plant as an FMU, beside fmpy's own single-FMU loop (issue 4 (c), (e)).

The plant is the kinematic DDR as an FMI 2 CS FMU (tests/fmus_src/ddr.c, RK4 inside), built here
with gcc. In the same run, over 10^5 communication steps of 1 ms:

  (c) the closed loop field -> synchronizing controller -> DDR FMU (paper 7.2 on the centerline
      field), Jacobi master, native part compiled, FMU stepped through fmi2DoStep (run_fmu_loop);
      and the same loop through the Python block-by-block master (simulate(compiled=False));
  (e) fmpy.simulate_fmu of the plant FMU alone (constant wheel speeds), recording every step;
  and one FMUBlock's advance + outputs_at against fmpy's FMU2Slave setReal + doStep + getReal.

    python benchmarks/master_fmu.py [--steps 100000]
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

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402

from cosim.blocks.field_block import FieldBlock  # noqa: E402
from cosim.blocks.fmu_block import FMUBlock  # noqa: E402
from cosim.blocks.fmu_loop import run_fmu_loop  # noqa: E402
from cosim.blocks.model_block import ModelBlock  # noqa: E402
from cosim.simulate import Settings, simulate  # noqa: E402
from cosim.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STEP = 1e-3


def build_ddr(out: Path) -> Path:
    spec = importlib.util.spec_from_file_location("fmus_src_build", ROOT / "tests" / "fmus_src" / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_fmu("ddr", out)


def closed_loop(fmu: Path) -> System:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    field = FieldBlock("field", ca.Function("centerline", [x, y], [-x + 0.5 * y**2, 1.0 + 0 * x, -y]))
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr", params={"K1": 1.0, "K2": 4.0})
    robot = FMUBlock("robot", fmu, params={"r": 1.0, "W": 1.0}, start={"x": 0.0, "y": -1.0, "theta": np.pi / 2})
    return System("loop", [robot, field, ctrl], [
        ("robot.x", "field.x"), ("robot.y", "field.y"), ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"),
        ("robot.theta", "ctrl.theta"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
        ("ctrl.omega_R", "robot.omega_R"), ("ctrl.omega_L", "robot.omega_L")])


def best_rate(run, steps: int, repeats: int) -> float:
    """Steps per second of the fastest of ``repeats`` runs."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return steps / min(times)


def block_steps(fmu: Path, n: int) -> None:
    """n steps of the plant alone through the FMUBlock's own step API."""
    from cosim.blocks.base import RunInfo

    block = FMUBlock("robot", fmu)
    state = block.initialize(RunInfo(0.0, n * STEP, STEP))
    u = {"omega_R": 1.0, "omega_L": 0.5}
    for k in range(n):
        state = block.advance(k * STEP, STEP, state, u)
        block.outputs_at((k + 1) * STEP, state, u)
    block.terminate(state)


def fmpy_steps(fmu: Path, n: int) -> None:
    """n steps of the plant alone through fmpy's FMU2Slave (setReal, doStep, getReal)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    unzip = extract(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    ins, outs = [vr["omega_R"], vr["omega_L"]], [vr["x"], vr["y"], vr["theta"]]
    for k in range(n):
        slave.setReal(ins, [1.0, 0.5])
        slave.doStep(k * STEP, STEP)
        slave.getReal(outs)
    slave.terminate()
    slave.freeInstance()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--python-steps", type=int, default=10_000, help="steps for the Python block loop")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_ddr(Path(tmp))
        system = closed_loop(fmu)
        n, stop = args.steps, args.steps * STEP
        compiled = Settings(stop_time=stop, step=STEP)
        result = run_fmu_loop(system, compiled)  # warm-up: code generation and compilation (cached)
        assert result.completed and len(result.frame) == n + 1
        print(f"closed loop over {n} steps: robot.y {result['robot.y'].iloc[0]:.3f} -> "
              f"{result['robot.y'].iloc[-1]:.2e} (centerline y = 0)")
        ours = best_rate(lambda: run_fmu_loop(system, compiled), n, args.repeats)
        m = args.python_steps
        python = best_rate(lambda: simulate(system, Settings(stop_time=m * STEP, step=STEP, compiled=False)), m, 1)
        ref = simulate_fmu(str(fmu), stop_time=stop, output_interval=STEP, start_values={"omega_R": 1.0, "omega_L": 0.5})
        assert len(ref) == n + 1
        fmpy_rate = best_rate(lambda: simulate_fmu(str(fmu), stop_time=stop, output_interval=STEP,
                                                   start_values={"omega_R": 1.0, "omega_L": 0.5}), n, 2)
        block_rate = best_rate(lambda: block_steps(fmu, n), n, 2)
        slave_rate = best_rate(lambda: fmpy_steps(fmu, n), n, 2)
    print(f"(c) compiled Jacobi loop, plant as FMU ({n} steps): {ours:.3g} steps/s")
    print(f"(c') Python block-by-block master, plant as FMU ({m} steps): {python:.3g} steps/s")
    print(f"(e) fmpy.simulate_fmu, plant FMU alone ({n} steps): {fmpy_rate:.3g} steps/s")
    print(f"FMUBlock advance + outputs_at, plant alone ({n} steps): {block_rate:.3g} steps/s")
    print(f"fmpy FMU2Slave setReal + doStep + getReal, plant alone ({n} steps): {slave_rate:.3g} steps/s")
    print(f"FMU block step: ours {block_rate:.3g} steps/s vs fmpy FMU2Slave {slave_rate:.3g} steps/s "
          f"= {block_rate / slave_rate:.2f}x")
    print(f"plant-as-FMU master: ours {ours:.3g} steps/s vs fmpy.simulate_fmu {fmpy_rate:.3g} steps/s "
          f"= {ours / fmpy_rate:.2f}x")
    print(f"plant-as-FMU Python block master: ours {python:.3g} steps/s vs fmpy.simulate_fmu {fmpy_rate:.3g} "
          f"steps/s = {python / fmpy_rate:.2f}x")


if __name__ == "__main__":
    main()
