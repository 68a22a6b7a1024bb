"""SSP export: FMPy's SSP reader validates, loads and simulates the composition."""

from __future__ import annotations

import zipfile

import casadi as ca
import fmpy
import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

from cosim.blocks.field_block import FieldBlock
from cosim.blocks.model_block import ModelBlock
from cosim.blocks.signals import Delay, Saturation, UniformNoise
from cosim.export.description import Experiment, ExportError
from cosim.export.reference import rk4
from cosim.export.ssp import block_model, export_ssp
from cosim.system import System

STEP, STOP = 0.01, 3.0


def loop(extra=()) -> System:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    field = ca.Function("centerline", [x, y], [-x + y**2 / 2, ca.SX(1.0) + 0 * x, -y])
    blocks = [ModelBlock("robot", "fsr_kinematic", start={"y": -1.0, "theta": np.pi / 2}),
              FieldBlock("field", field), ModelBlock("ctrl", "sync_kinematic_fsr", params={"K1": 1.0, "K2": 4.0}),
              UniformNoise("noise", -0.2, 0.2, seed=3, channels=["omega_h", "phi"]),
              Saturation("sat", -0.5, 0.5, channels=["omega_h", "phi"]), *extra]
    return System("loop", blocks, [
        ("robot.x", "field.x"), ("robot.y", "field.y"),
        ("robot.x", "ctrl.x"), ("robot.y", "ctrl.y"), ("robot.theta", "ctrl.theta"),
        ("field.gx", "ctrl.gx"), ("field.gy", "ctrl.gy"),
        ("ctrl.omega_h", "noise.u_omega_h"), ("ctrl.phi", "noise.u_phi"),
        ("noise.y_omega_h", "sat.u_omega_h"), ("noise.y_phi", "sat.u_phi"),
        ("sat.y_omega_h", "robot.omega_h"), ("sat.y_phi", "robot.phi")])


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    system = loop()
    return system, export_ssp(system, tmp_path_factory.mktemp("ssp") / "loop.ssp", Experiment(stop_time=STOP,
                                                                                               step_size=STEP))


def fmpy_scheme(system: System, n: int) -> dict[str, np.ndarray]:
    """FMPy's SSP loop natively: every component steps with the connector values of the previous
    step (all zero at first), then connections copy outputs to inputs. A noise FMU integrates over
    step k with sample row k and reports its outputs at the step's end with row k + 1."""
    experiment = Experiment(stop_time=STOP, step_size=STEP)
    built = {b: block_model(blk, experiment) for b, blk in system.blocks.items()}
    states = {b: m.x0 for b, (m, _) in built.items()}
    values = {f"{b}.{v}": 0.0 for b, (m, _) in built.items() for v in (*m.inputs, *m.outputs)}
    rows = []
    for k in range(n):
        for b, (m, samples) in built.items():
            nw = 0 if samples is None else samples.table.shape[1]
            free = [values[f"{b}.{i}"] for i in m.inputs[:len(m.inputs) - nw]]

            def row(j: int) -> list[float]:
                return [] if samples is None else list(samples.table[min(j, len(samples.table) - 1)])

            xs, _ = rk4(m, states[b], free + row(k), m.p0, STEP, 1, STEP)
            states[b] = xs[-1]
            y = np.array(m.h(states[b], free + row(k + 1), m.p0)).ravel()
            values.update({f"{b}.{o}": float(v) for o, v in zip(m.outputs, y)})
        for src, dst in system.connections:
            values[dst] = values[src]
        rows.append(dict(values))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def test_ssd_validates_and_every_fmu_validates(ssp, tmp_path):
    system, path = ssp
    ssd = read_ssd(str(path), validate=True)
    assert [c.name for c in ssd.system.elements] == list(system.blocks)
    with zipfile.ZipFile(path) as zf:
        for block in system.blocks:
            (tmp_path / f"{block}.fmu").write_bytes(zf.read(f"resources/{block}.fmu"))
            assert validate_fmu(str(tmp_path / f"{block}.fmu")) == []


def test_fmpy_simulates_the_ssp_like_the_native_blocks(ssp):
    system, path = ssp
    result = simulate_ssp(str(path), stop_time=STOP, step_size=STEP)
    native = fmpy_scheme(system, len(result))
    for column, values in native.items():
        if column.split(".", 1)[1].startswith("w"):  # noise samples are FMU-internal, not connectors
            continue
        np.testing.assert_allclose(result[column], values, rtol=1e-9, atol=1e-12, err_msg=column)
    assert np.max(np.abs(result["sat.y_omega_h"])) == 0.5  # the saturation acts
    added = result["noise.y_phi"][1:] - result["noise.u_phi"][:-1]  # output of step k - its input
    assert 0.1 < np.max(np.abs(added)) <= 0.2  # and the noise
    assert result["robot.y"][-1] > -0.5  # and the robot heads for the centerline


def test_parameters_are_bound_and_carried_by_the_fmus(ssp):
    _, path = ssp
    ctrl = next(c for c in read_ssd(str(path)).system.elements if c.name == "ctrl")
    values = {p.name: float(p.value) for p in ctrl.parameterBindings[0].parameterValues[0].parameters}
    assert values["K1"] == 1.0 and values["K2"] == 4.0
    model, samples = block_model(loop().blocks["robot"])
    assert model.variables["theta"].start == np.pi / 2 and samples is None


def test_delay_blocks_are_refused_with_the_block_name(tmp_path):
    delay = Delay("late", 0.1)
    with pytest.raises(ExportError, match="block 'late'.*delay"):
        export_ssp(System("delayed", [delay], [], inputs=["late.u"]), tmp_path / "delayed.ssp")
    assert not list(tmp_path.iterdir())


def test_state_starts_are_bound_through_fixed_start_parameters(ssp, tmp_path):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    _, path = ssp
    robot = next(c for c in read_ssd(str(path)).system.elements if c.name == "robot")
    bound = {p.name: float(p.value) for p in robot.parameterBindings[0].parameterValues[0].parameters}
    assert bound["x0_y"] == -1.0 and bound["x0_theta"] == np.pi / 2 and "y" not in bound  # never the state itself
    with zipfile.ZipFile(path) as zf:
        (tmp_path / "robot.fmu").write_bytes(zf.read("resources/robot.fmu"))
    md = fmpy.read_model_description(str(tmp_path / "robot.fmu"))
    variables = {v.name: v for v in md.modelVariables}
    assert (variables["x0_y"].causality, variables["x0_y"].variability) == ("parameter", "fixed")
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(tmp_path / "robot.fmu")),
                    modelIdentifier=md.coSimulation.modelIdentifier)
    vr = {n: v.valueReference for n, v in variables.items()}
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["x0_y"]], [0.25])  # as an SSP importer applies the binding
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert fmu.getReal([vr["y"], vr["x0_y"]]) == [0.25, 0.25]
    with pytest.raises(FMICallException):
        fmu.setReal([vr["x0_y"]], [0.5])  # fixed: not after initialization
    fmu.freeInstance()


def test_the_default_experiment_carries_the_step_as_libcosim_reads_it(ssp):
    import xml.etree.ElementTree as ET

    _, path = ssp
    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    osp = "{http://opensimulationplatform.com/SSP/OSPAnnotations}"
    default = root.find("{http://ssp-standard.org/SSP1/SystemStructureDescription}DefaultExperiment")
    (algorithm,) = default.iter(f"{osp}FixedStepAlgorithm")
    assert (default.get("startTime"), default.get("stopTime"), algorithm.get("baseStepSize")) == ("0.0", "3.0", "0.01")
    read_ssd(str(path), validate=True)  # and the .ssd stays valid against the SSP 1.0 schema


def test_our_master_runs_the_ssp_in_its_compiled_loop_as_in_python(ssp):
    """The SSP's five FMUs (field and controller with direct feedthrough, a chain robot -> field ->
    controller -> noise -> saturation -> robot) take the compiled loop: each FMU's inputs are set after
    the FMUs whose feedthrough outputs they read; the rows equal the Python master's to the last bit."""
    from cosim.blocks.fmu_loop import fmu_loop_unsupported
    from cosim.export.ssp_read import read_ssp
    from cosim.simulate import Settings, simulate

    system, experiment = read_ssp(ssp[1])
    assert fmu_loop_unsupported(system) is None
    settings = Settings(stop_time=experiment.stop_time, step=experiment.step_size)
    compiled, python = simulate(system, settings), simulate(system, settings.model_copy(update={"compiled": False}))
    assert compiled.completed and len(compiled.frame) == round(STOP / STEP) + 1
    np.testing.assert_array_equal(compiled.frame.to_numpy(), python.frame.to_numpy())
