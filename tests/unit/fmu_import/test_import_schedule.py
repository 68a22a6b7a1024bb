"""Tunable parameters changed during a run (``FMUBlock(schedule=...)``, the study key
``blocks.<name>.schedule``): model exchange in a parameter event, co-simulation before doStep;
the compiled loop and the Python loop agree row for row, and fmpy agrees on the same FMUs."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description
from fmpy import extract

from cosim.blocks.fmu_block import FMUBlock
from cosim.blocks.fmu_loop import fmu_loop_unsupported
from cosim.blocks.signals import Constant
from cosim.simulate import Settings
from cosim.study.loader import StudyError
from cosim.study.run import run_study
from cosim.system import System

from test_import_me_loop import both

H = 0.1


@pytest.mark.parametrize("fmu", ["sampler", "sampler3"])
def test_a_scheduled_me_parameter_changes_in_an_event_like_fmpys_input_event(fmus, fmu, monkeypatch):
    block = FMUBlock("s", fmus[fmu], schedule=[(0.5, {"k": 2.0}), (0.25, {"k": 3.0})], logging=True)
    ours = both(System("s", [block]), Settings(stop_time=1.0, step=H), monkeypatch)
    t = ours["time"].to_numpy()
    # k = 1 until the step at 0.3 (the first point at or after 0.25), 3 until 0.5, then 2 (der(x) = k*g, g = 1)
    exact = np.where(t <= 0.3, t, np.where(t <= 0.5, 0.3 + 3 * (t - 0.3), 0.9 + 2 * (t - 0.5)))
    np.testing.assert_allclose(ours["s.x"], exact, rtol=0, atol=1e-14)
    assert [(round(te, 12), kind) for te, kind in ours.events["s"]] == [(0.3, "parameter"), (0.5, "parameter")]
    assert [m.text for m in ours.messages if m.category == "logEvents"][-1] == "event 3 at t=0.5: g=1 n=0 k=2"
    # fmpy cannot change a parameter mid-run; on this FMU k*g is what counts, so the same change of g
    signal = np.array([(0.0, 1.0), (0.3, 1.0), (0.3, 3.0), (0.5, 3.0), (0.5, 2.0), (1.0, 2.0)],
                      dtype=[("time", float), ("g", float)])
    ref = simulate_fmu(str(fmus[fmu]), stop_time=1.0, output_interval=H, input=signal, output=["x"],
                       record_events=False, relative_tolerance=1e-10)
    np.testing.assert_allclose(ours["s.x"], ref["x"], rtol=0, atol=1e-9)


def test_a_scheduled_cs_parameter_is_set_before_the_step_like_a_manual_fmpy_loop(fmus, tmp_path, monkeypatch):
    path = fmus["feedthrough"]
    block = FMUBlock("ft", path, inputs={"u1": 1.5}, schedule=[(0.3, {"gain": 4.0})])
    system = System("s", [block, Constant("c", {"v": 2.0})], [("c.v", "ft.u2")])
    assert fmu_loop_unsupported(system) is None
    ours = both(system, Settings(stop_time=0.6, step=H), monkeypatch)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "x")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ref")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["u1"], vr["u2"]], [1.5, 2.0])
    fmu.exitInitializationMode()
    ref = []
    for k in range(7):
        ref.append(fmu.getReal([vr["y"], vr["z"], vr["w"]]))
        if k == 3:
            fmu.setReal([vr["gain"]], [4.0])
        fmu.doStep(k * H, H)
    fmu.terminate()
    fmu.freeInstance()
    np.testing.assert_array_equal(ours.frame[["ft.y", "ft.z", "ft.w"]].to_numpy(), np.array(ref))
    assert ours["ft.y"].tolist()[3:5] == [ref[0][0], 6.0]  # the old gain at 0.3 (set before the step), 4 * u1 after


def test_schedule_errors_name_the_block_and_parameter(fmus):
    with pytest.raises(ValueError, match=r"FMU block 't' \(terminator.fmu\): parameter 'a' is fixed, not tunable"):
        FMUBlock("t", fmus["terminator"], kind="me", schedule=[(0.5, {"a": 1.0})])
    with pytest.raises(ValueError, match=r"no tunable parameter 'kk'; did you mean 'k'"):
        FMUBlock("s", fmus["sampler"], schedule=[(0.5, {"kk": 1.0})])


STUDY = """\
name: scheduled gain
blocks:
  s:
    fmu: sampler.fmu
    schedule:
      - {at: 0.5, parameters: {k: 2.0}}
simulation: {stop_time: 1.0, step: 0.1, fused: false}
checks:
  - name: x after the change
    measure: {type: extreme, signal: s.x, kind: max}
    min: 1.499999
    max: 1.500001
"""


def test_a_study_schedules_a_tunable_parameter(fmus, tmp_path):
    (tmp_path / "sampler.fmu").write_bytes(fmus["sampler"].read_bytes())
    study = tmp_path / "study.yaml"
    study.write_text(STUDY)
    outcome = run_study(study, None)
    frame = outcome.runs["base"].frame
    t = frame["time"].to_numpy()
    np.testing.assert_allclose(frame["s.x"], np.where(t <= 0.5, t, 0.5 + 2 * (t - 0.5)), rtol=0, atol=1e-14)
    assert outcome.passed and outcome.checks[0].measured == pytest.approx(1.5, abs=1e-14)
    study.write_text(STUDY.replace("k: 2.0", "kk: 2.0"))
    with pytest.raises(StudyError, match=r"study.yaml:6: blocks.s.schedule\[0\].parameters: .*no tunable parameter 'kk'"):
        run_study(study, None)
