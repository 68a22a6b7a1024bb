"""Speed of the master with FMU plants, beside fmpy, ecos and libcosim measured in the same run.

The plant is the kinematic DDR (tests/fmus_src/ddr.c, built here with gcc) as FMI 2.0 and FMI 3.0,
co-simulation (RK4 inside) and model exchange (integrated by the master). Figures:

  FMI 2 CS / FMI 3 CS: the closed loop field -> synchronizing controller -> DDR FMU (paper 7.2 on
      the centerline field) in the compiled Jacobi loop (run_fmu_loop) against fmpy.simulate_fmu of
      the plant FMU alone (constant wheel speeds), both recording every step;
  FMI 2 ME / FMI 3 ME: the plant alone (constant wheel speeds), integrated with RK4 at the
      communication step in the compiled loop (and, for reference, in the Python block loop, whose
      model-exchange integration runs in the same C engine), against fmpy.simulate_fmu's CVode
      (rtol 1e-10) and its fixed-step Euler at the same step; the final-position error against the
      exact circular arc is printed beside each (RK4 is the most accurate of the three, so the
      CVode/Euler ratios are at equal or better accuracy for us);
  FMI 2 CS plant alone in our compiled loop against ecos (ecospy) and libcosim (libcosimpy) stepping
      the same FMU (they record nothing; we record every step);
  the paper 7.2 study exported as an SSP (robot, controller and guidance field, three FMI 2 CS FMUs
      of ours, a feedthrough chain guidance -> controller) run by `read_ssp` in our compiled loop
      against ecos and libcosim loading the same .ssp (they record nothing; we record every step);
  the pure-Python block loop (the fallback for FMUs the C loop does not take).

    python benchmarks/master_fmu.py [--steps 100000] [--smoke]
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
from cosim.blocks.signals import Constant  # noqa: E402
from cosim.simulate import Settings, simulate  # noqa: E402
from cosim.system import System  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STEP = 1e-3
WHEELS = {"omega_R": 1.0, "omega_L": 0.5}
R, W = 0.05, 0.3  # the plant's default wheel radius and track


def build(name: str, out: Path) -> Path:
    spec = importlib.util.spec_from_file_location("fmus_src_build", ROOT / "tests" / "fmus_src" / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_fmu(name, out)


def closed_loop(fmu: Path) -> System:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    field = FieldBlock("field", ca.Function("centerline", [x, y], [-x + 0.5 * y**2, 1.0 + 0 * x, -y]))
    ctrl = ModelBlock("ctrl", "sync_kinematic_ddr", params={"K1": 1.0, "K2": 4.0})
    robot = FMUBlock("robot", fmu, params={"r": 1.0, "W": 1.0}, start={"x": 0.0, "y": -1.0, "theta": np.pi / 2})
    return System("loop", [robot, field, ctrl], [
        ("robot.x", "field.x"), ("robot.y", "field.y"), ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"),
        ("robot.theta", "ctrl.theta"), ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
        ("ctrl.omega_R", "robot.omega_R"), ("ctrl.omega_L", "robot.omega_L")])


def plant_alone(fmu: Path) -> System:
    return System("plant", [FMUBlock("robot", fmu), Constant("w", WHEELS)],
                  [("w.omega_R", "robot.omega_R"), ("w.omega_L", "robot.omega_L")])


def arc(t: float) -> np.ndarray:
    """Exact (x, y) of the plant from the origin, heading 0, at constant wheel speeds."""
    v, w = R / 2 * (WHEELS["omega_R"] + WHEELS["omega_L"]), R / W * (WHEELS["omega_R"] - WHEELS["omega_L"])
    return np.array([v / w * np.sin(w * t), v / w * (1 - np.cos(w * t))])


def best_time(run, repeats: int) -> float:
    """Seconds of the fastest of ``repeats`` runs."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return min(times)


def ecos_time(fmu: Path, n: int) -> float:
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("robot", str(fmu))
    structure.add_parameter_set("init", {f"robot::{k}": v for k, v in WHEELS.items()})
    with EcosSimulation(structure=structure, step_size=STEP) as sim:
        sim.init(parameter_set="init")
        t = time.perf_counter()
        sim.step(n)
        elapsed = time.perf_counter() - t
        assert abs(sim.get_time() - n * STEP) < 1e-6
    return elapsed


def libcosim_time(fmu: Path, n: int, vrs: dict[str, int]) -> float:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=int(round(STEP * 1e9)))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="robot"))
    for k, v in WHEELS.items():
        execution.real_initial_value(index, vrs[k], v)
    t = time.perf_counter()
    execution.step(n)
    return time.perf_counter() - t


def study_ssp(out: Path) -> Path:
    """The paper 7.2 study as an SSP archive (three FMI 2 CS FMUs)."""
    from cosim.export.ssp import export_ssp
    from cosim.export.targets import study_system

    system, experiment, _ = study_system(ROOT / "studies" / "paper" / "7_2_guidance_tracking.yaml")
    return export_ssp(system, out / "loop.ssp", experiment)


def ssp_rates(ssp: Path, n: int, reps: int) -> list[tuple[str, float]]:
    """Steps per second of the study SSP: ours (compiled loop), ecos, libcosim (both read the step of the
    .ssd, 0.01 s; ours is given the same)."""
    import zipfile

    from cosim.blocks.fmu_loop import fmu_loop_unsupported
    from cosim.export.ssp_read import read_ssp

    system, experiment = read_ssp(ssp)
    assert fmu_loop_unsupported(system) is None, fmu_loop_unsupported(system)
    settings = Settings(stop_time=n * experiment.step_size, step=experiment.step_size)
    simulate(system, settings)  # compiles (cached) once
    rates = [("ours", n / best_time(lambda: simulate(system, settings), reps))]

    def ecos() -> float:
        import ecospy

        with ecospy.EcosSimulation(ssp_path=str(ssp), step_size=experiment.step_size) as sim:
            sim.init()
            t = time.perf_counter()
            sim.step(n)
            return time.perf_counter() - t

    def libcosim() -> float:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

        log_output_level(CosimLogLevel.ERROR)
        folder = ssp.with_suffix("")
        if not folder.exists():
            with zipfile.ZipFile(ssp) as zf:
                zf.extractall(folder)
        execution = CosimExecution.from_ssp_file(str(folder))
        t = time.perf_counter()
        execution.step(n)
        return time.perf_counter() - t

    for peer, timed in (("ecos", ecos), ("libcosim", libcosim)):
        try:
            rates.append((peer, n / min(timed() for _ in range(reps))))
        except ImportError as err:
            print(f"{peer}: not installed ({err}); pip install ecospy libcosimpy")
    return rates


def figure(name: str, ours: float, base_name: str, base: float) -> str:
    return f"{name}: ours {ours:.3g} steps/s vs {base_name} {base:.3g} steps/s = {ours / base:.3g}x"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100_000, help="steps of the compiled loops and peers")
    parser.add_argument("--me-steps", type=int, default=10_000, help="steps of the model-exchange runs")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, one repeat (CI)")
    args = parser.parse_args()
    if args.smoke:
        args.steps, args.me_steps, args.repeats = 2000, 300, 1
    n, m, reps = args.steps, args.me_steps, args.repeats
    lines = []
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {v: build(name, Path(tmp)) for v, name in ((2, "ddr"), (3, "ddr3"))}
        for version, fmu in fmus.items():
            system, settings = closed_loop(fmu), Settings(stop_time=n * STEP, step=STEP)
            result = run_fmu_loop(system, settings)  # warm-up: code generation and compilation (cached)
            assert result.completed and len(result.frame) == n + 1
            print(f"FMI {version} CS closed loop over {n} steps: robot.y {result['robot.y'].iloc[0]:.3f} -> "
                  f"{result['robot.y'].iloc[-1]:.2e} (centerline y = 0)")
            ours = n / best_time(lambda: run_fmu_loop(system, settings), reps)
            ref = n / best_time(lambda: simulate_fmu(str(fmu), stop_time=n * STEP, output_interval=STEP,
                                                     fmi_type="CoSimulation", start_values=WHEELS), reps)
            lines.append(figure(f"FMI {version} CS closed loop (compiled loop)", ours, "fmpy.simulate_fmu plant alone",
                                ref))
        for version, fmu in fmus.items():
            block = FMUBlock("robot", fmu, kind="me", inputs=WHEELS)
            stop = m * STEP
            plant, settings = System("plant", [block]), Settings(stop_time=stop, step=STEP)
            result = run_fmu_loop(plant, settings)  # warm-up (the loop is compiled once, then cached)
            python = simulate(plant, settings.model_copy(update={"compiled": False}))
            assert result.completed and len(result.frame) == m + 1
            same = float(np.max(np.abs(result.frame.to_numpy() - python.frame.to_numpy())))
            err = float(np.hypot(*(result.frame[["robot.x", "robot.y"]].iloc[-1].to_numpy() - arc(stop))))
            ours = m / best_time(lambda: run_fmu_loop(plant, settings), reps)
            ours_python = m / best_time(lambda: simulate(plant, settings.model_copy(update={"compiled": False})), 1)
            for solver, opts in (("CVode", {"relative_tolerance": 1e-10}), ("Euler", {"step_size": STEP})):
                ref_run = lambda: simulate_fmu(str(fmu), stop_time=stop, output_interval=STEP, fmi_type="ModelExchange",
                                               solver=solver, start_values=WHEELS, **opts)  # noqa: E731
                out = ref_run()
                ref_err = float(np.hypot(out["x"][-1] - arc(stop)[0], out["y"][-1] - arc(stop)[1]))
                ref = m / best_time(ref_run, reps)
                print(f"FMI {version} ME plant over {m} steps: final position error ours (RK4) {err:.1e} m, "
                      f"fmpy {solver} {ref_err:.1e} m; compiled and Python loops differ by {same:.1e}")
                lines.append(figure(f"FMI {version} ME plant, RK4 (compiled loop)", ours, f"fmpy.simulate_fmu {solver}",
                                    ref))
                if solver == "Euler":
                    lines.append(figure(f"FMI {version} ME plant, RK4 (Python block loop)", ours_python,
                                        f"fmpy.simulate_fmu {solver}", ref))
        system, settings = plant_alone(fmus[2]), Settings(stop_time=n * STEP, step=STEP)
        run_fmu_loop(system, settings)
        ours = n / best_time(lambda: run_fmu_loop(system, settings), reps)
        vrs = {k: system.blocks["robot"].variables[k].valueReference for k in WHEELS}
        for peer, timed in (("ecos", lambda: ecos_time(fmus[2], n)), ("libcosim", lambda: libcosim_time(fmus[2], n, vrs))):
            try:
                rate = n / min(timed() for _ in range(reps))
            except ImportError as err:
                print(f"{peer}: not installed ({err}); pip install ecospy libcosimpy")
                continue
            lines.append(figure("FMI 2 CS plant alone (compiled loop)", ours, peer, rate))
        rates = ssp_rates(study_ssp(Path(tmp)), n, reps)
        for peer, rate in rates[1:]:
            lines.append(figure("paper 7.2 SSP, 3 FMUs with a feedthrough chain (compiled loop)", rates[0][1],
                                f"{peer} on the same .ssp", rate))
        python_steps = max(m, 300)
        python = python_steps / best_time(lambda: simulate(closed_loop(fmus[2]), Settings(
            stop_time=python_steps * STEP, step=STEP, compiled=False)), 1)
        ref = n / best_time(lambda: simulate_fmu(str(fmus[2]), stop_time=n * STEP, output_interval=STEP,
                                                 start_values=WHEELS), 1)
        lines.append(figure("FMI 2 CS closed loop (Python block loop)", python, "fmpy.simulate_fmu plant alone", ref))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
