"""A study whose ``system:`` is an SSP (relative to the study file): its components and connections
join the study's blocks and connections, the DefaultExperiment is the default ``simulation``,
variants set the components' parameters, and checks apply to its columns; the same closed loop
written with an ``fmu:`` block gives the same rows."""

from __future__ import annotations

import importlib.util
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.export.ssp_read import read_ssp
from cosim.simulate import Settings, simulate
from cosim.study.loader import StudyError
from cosim.study.run import run_study
from cosim.study.schema import load_study

_BUILD = Path(__file__).resolve().parents[2] / "fmus_src" / "build.py"

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="plant">
  <ssd:System name="plant">
    <ssd:Elements>
      <ssd:Component name="robot" source="resources/ddr.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="robot">
                <ssv:Parameters>
                  <ssv:Parameter name="r"><ssv:Real value="1.0"/></ssv:Parameter>
                  <ssv:Parameter name="W"><ssv:Real value="1.0"/></ssv:Parameter>
                  <ssv:Parameter name="y"><ssv:Real value="-1.0"/></ssv:Parameter>
                  <ssv:Parameter name="theta"><ssv:Real value="1.5707963267948966"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="3.0">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""

LOOP = """\
name: ddr loop
field: {type: centerline, speed: 1.0, gain: 1.0}
PLANT
blocks:
  ROBOT
  controller:
    model: sync_kinematic_ddr
    parameters: {K1: 1.0, K2: 4.0}
  guidance: {field: field}
connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_R -> robot.omega_R
  - controller.omega_L -> robot.omega_L
SIMULATION
variants:
  small_wheels:
    parameters: {robot.r: 0.5}
checks:
  - name: approaches the centerline
    measure: {type: band, signal: robot.y, after: 2.5}
    max: 0.1
  - name: smaller wheels approach slower
    measure: {type: band, signal: robot.y, after: 2.5, variant: small_wheels}
    min: 0.1
"""
FMU_BLOCK = ("robot: {fmu: ddr.fmu, parameters: {r: 1.0, W: 1.0}, start: {y: -1.0, theta: 1.5707963267948966}}")


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """A study folder with the DDR test FMU, its SSP archive (``plant.ssp``) and the FMU beside it."""
    spec = importlib.util.spec_from_file_location("fmus_src_build", _BUILD)
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    tmp = tmp_path_factory.mktemp("ssp_study")
    fmu = build.build_fmu("ddr", tmp / "build")
    shutil.copy(fmu, tmp / "ddr.fmu")
    (tmp / "systems").mkdir()
    with zipfile.ZipFile(tmp / "systems" / "plant.ssp", "w") as zf:
        zf.writestr("SystemStructure.ssd", SSD)
        zf.write(fmu, "resources/ddr.fmu")
    return tmp


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_a_study_of_an_ssp_system_runs_its_checks_like_the_same_fmu_study(folder, tmp_path):
    ssp = write(folder, "ssp_loop.yaml", LOOP.replace("PLANT", "system: systems/plant.ssp")
                .replace("  ROBOT\n", "").replace("SIMULATION\n", ""))
    fmu = write(folder, "fmu_loop.yaml", LOOP.replace("PLANT\n", "").replace("ROBOT", FMU_BLOCK)
                .replace("SIMULATION", "simulation: {stop_time: 3.0, step: 0.01, fused: false}"))
    loaded = load_study(ssp)
    assert loaded.config.simulation.stop_time == 3.0 and loaded.config.simulation.step == 0.01  # DefaultExperiment
    assert loaded.config.simulation.fused is False
    ours, ref = run_study(ssp, tmp_path / "ssp"), run_study(fmu, tmp_path / "fmu")
    assert ours.passed and [c.name for c in ours.checks] == [c.name for c in ref.checks]
    for v in ("base", "small_wheels"):
        a, b = ours.runs[v].frame, ref.runs[v].frame
        assert sorted(a.columns) == sorted(b.columns)
        np.testing.assert_array_equal(a[b.columns].to_numpy(), b.to_numpy(), err_msg=v)
    np.testing.assert_allclose([c.measured for c in ours.checks], [c.measured for c in ref.checks], rtol=0, atol=0)
    y = ours.runs["base"].frame["robot.y"]
    assert y.iloc[0] == -1.0 and abs(y.iloc[-1]) < 0.1  # the SSP's bound start, then the centerline
    assert not np.array_equal(ours.runs["small_wheels"].frame["robot.y"], y)  # the variant changed r
    assert (tmp_path / "ssp" / "trajectory.png").is_file()  # the robot is found among the SSP's components


def test_a_study_of_an_ssp_alone_matches_cosim_run_of_the_ssp(folder, tmp_path):
    study = write(folder, "ssp_alone.yaml", """\
name: plant alone
system: systems/plant.ssp
checks:
  - name: stays at its start without wheel speeds
    measure: {type: band, signal: robot.y, center: -1.0}
    max: 1e-12
""")
    outcome = run_study(study, tmp_path / "out")
    assert outcome.passed and outcome.checks[0].measured == 0.0
    system, experiment = read_ssp(folder / "systems" / "plant.ssp")
    ref = simulate(system, Settings(stop_time=experiment.stop_time, step=experiment.step_size))
    np.testing.assert_array_equal(outcome.runs["base"].frame.to_numpy(), ref.frame.to_numpy())


@pytest.mark.parametrize("edit, line, message", [
    (lambda s: s.replace("robot.r: 0.5", "rbot.r: 0.5"), 21, "no component 'rbot' to set values of; components: robot"),
    (lambda s: s.replace("robot.r: 0.5", "robot.rr: 0.5"), 21, "component 'robot' binds ['rr'], which its FMU does not have"),
    (lambda s: s.replace("systems/plant.ssp", "systems/missing.ssp"), 3, "missing.ssp: no such file"),
    (lambda s: s.replace("  controller:", "  robot: {model: ddr_kinematic}\n  controller:"), 5,
     "block 'robot' is also a component of the system 'systems/plant.ssp'"),
])
def test_mistakes_name_the_study_line(folder, edit, line, message):
    text = LOOP.replace("PLANT", "system: systems/plant.ssp").replace("  ROBOT\n", "").replace("SIMULATION\n", "")
    study = write(folder, "bad.yaml", edit(text))
    with pytest.raises(StudyError) as err:
        run_study(study, None)
    assert message in str(err.value) and f"bad.yaml:{line}:" in str(err.value)
