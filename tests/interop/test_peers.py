"""Our FMUs and SSPs in other tools: every FMI 2 CS model, the field FMU, a study's loop FMU and a study's SSP
run in libcosim (libcosimpy), ecos (ecospy) and fmpy and agree with our master (the SSP up to the peers'
one-step transfer lag, see its test); FMI 3 CS runs in fmpy and ecos. libcosim has no FMI 3 support
(libcosim issue #741, open; libcosimpy 0.0.6): loading an FMI 3 FMU crashes its process, which a test
pins in a child process, so a libcosimpy that gains FMI 3 fails it and joins the FMI 3 comparison.

All peers call the same compiled doStep with the same communication points, so they agree to rounding:
the tolerance is a few ulps of the values (libcosim's integer-nanosecond clock can move a point by 1e-16)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import cosim.models
from peers import FMU_RUNNERS, ecos_ssp, libcosim_ssp, master_fmu, need

STEP, STOP = 0.02, 1.0
TOL = 1e-13  # relative to max(1, |value|): a few ulps, far below any one-step difference (> 1e-6 here)


def agree(reference, got, what):
    scale = max(1.0, float(np.max(np.abs(reference))))
    np.testing.assert_allclose(got, reference, rtol=0, atol=TOL * scale, err_msg=what)


def inputs_of(model) -> dict[str, float]:
    return {n: float(v) for n, v in zip(model.inputs, np.linspace(0.3, 0.7, len(model.inputs)))}


@pytest.mark.parametrize("peer", list(FMU_RUNNERS))
def test_every_fmi2_cs_model_runs_in_the_peer_like_in_the_master(built, peer):
    moved = 0
    for name in [*cosim.models.names(), "centerline_field"]:
        model = cosim.models.get(name) if name != "centerline_field" else None
        path = built(name, "fmi2_cs")
        values = inputs_of(model) if model else {"x": 0.4, "y": -0.3}
        outputs = list(model.outputs) if model else ["V", "gx", "gy"]
        ours = master_fmu(path, values, outputs, STEP, STOP)
        agree(ours, FMU_RUNNERS[peer](path, values, outputs, STEP, STOP), f"{name} in {peer}")
        if model and len(model.states) and not np.allclose(ours[:len(model.states)], model.x0[:len(outputs)]):
            moved += 1
    assert moved >= 5  # the robots move: the comparison is not of start values


def test_the_field_fmu_evaluates_the_closed_form_in_every_peer(built):
    path = built("centerline_field", "fmi2_cs")
    x, y = 0.4, -0.3  # paper 7.2: V = -x + y^2/2, guidance (1, -y)
    for peer, run in FMU_RUNNERS.items():
        got = run(path, {"x": x, "y": y}, ["V", "gx", "gy"], STEP, STOP)
        agree([-x + y**2 / 2, 1.0, -y], got, peer)


@pytest.fixture(scope="module")
def study_exports(tmp_path_factory):
    """The paper 7.2 study (robot, controller, guidance field) as one loop FMU and as an SSP."""
    from cosim.export.fmi2_cs import export_fmi2_cs
    from cosim.export.ssp import export_ssp
    from cosim.export.targets import resolve, study_system

    out = tmp_path_factory.mktemp("study")
    study = "studies/paper/7_2_guidance_tracking.yaml"
    target = resolve(study)
    fmu = export_fmi2_cs(target.model, out / "loop.fmu", target.experiment, **target.fmi2_options())
    system, experiment, _ = study_system(Path(study))
    ssp = export_ssp(system, out / "loop.ssp", experiment)
    folder = out / "unzipped"
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(folder)
    return target, fmu, system, experiment, ssp, folder


def test_a_study_loop_fmu_runs_in_every_peer_like_in_the_master(study_exports):
    target, fmu, *_ = study_exports
    outputs = [n for n in target.model.outputs if n.startswith("robot")][:3]
    ours = master_fmu(fmu, {}, outputs, target.experiment.step_size, STOP)
    for peer, run in FMU_RUNNERS.items():
        agree(ours, run(fmu, {}, outputs, target.experiment.step_size, STOP), peer)
    assert abs(ours[1] - (-1.0)) > 0.05  # the robot has left its start (y = -1)


def test_a_study_ssp_runs_in_libcosim_and_ecos_alike_and_like_the_master_up_to_their_scheme(study_exports):
    """libcosim and ecos read the step from the .ssd and agree to rounding. They transfer values once per
    step, so a feedthrough chain (robot -> guidance -> controller -> robot) lags one step behind our master,
    which evaluates the chain at each communication point: the first step is identical, later ones differ
    by O(h) (measured 6.0e-3 in x at t = 1 s with h = 0.01). fmpy's SSP reader is checked in
    tests/unit/export/test_ssp.py against a transcription of its own scheme."""
    from cosim.export.ssp_read import read_ssp
    from cosim.simulate import Settings, simulate

    _, _, system, experiment, ssp, folder = study_exports
    names = ["robot.x", "robot.y", "robot.theta"]
    read, exp = read_ssp(ssp)
    assert exp == experiment  # start, stop and step come back from the .ssd
    for stop in (exp.step_size, STOP):
        result = simulate(read, Settings(stop_time=stop, step=exp.step_size))
        ours = np.array([float(result[n].iloc[-1]) for n in names])
        lib = np.array(libcosim_ssp(folder, names, stop))
        agree(lib, ecos_ssp(ssp, names, exp.step_size, stop), f"ecos vs libcosim at t = {stop}")
        if stop == exp.step_size:
            agree(ours, lib, "the first step")
        else:
            assert np.max(np.abs(ours - lib)) == pytest.approx(6.05e-3, rel=0.02)  # the one-step lag, pinned
    assert abs(ours[1] - (-1.0)) > 0.5  # the robot has left its start (y = -1)


@pytest.mark.parametrize("peer", ["ecos", "fmpy"])
def test_fmi3_co_simulation_runs_in_the_peers_supporting_fmi3(built, peer):
    for name in ("ddr_kinematic", "ddr_dynamic", "sync_kinematic_fsr", "centerline_field"):
        path = built(name, "fmi3_cs")
        model = cosim.models.get(name) if name != "centerline_field" else None
        values = inputs_of(model) if model else {"x": 0.4, "y": -0.3}
        outputs = list(model.outputs) if model else ["V", "gx", "gy"]
        reference = master_fmu(built(name, "fmi2_cs"), values, outputs, STEP, STOP)  # the same RK4
        agree(reference, FMU_RUNNERS[peer](path, values, outputs, STEP, STOP), f"{name} (FMI 3 CS) in {peer}")


def test_libcosim_cannot_load_fmi3_fmus_yet(built):
    """The peer's limitation, asserted rather than silently skipped: libcosimpy 0.0.6 dies with a signal
    (SIGSEGV here) in add_local_slave on an FMI 3 co-simulation FMU (libcosim issue #741). When this
    fails, libcosim loads FMI 3: add "libcosim" to the FMI 3 test above."""
    import subprocess
    import sys

    need("libcosimpy")
    path = built("ddr_kinematic", "fmi3_cs")
    script = ("import sys\n"
              "from libcosimpy.CosimExecution import CosimExecution\n"
              "from libcosimpy.CosimSlave import CosimLocalSlave\n"
              "ex = CosimExecution.from_step_size(10_000_000)\n"
              "index = ex.add_local_slave(CosimLocalSlave(fmu_path=sys.argv[1], instance_name='m'))\n"
              "print('loaded', index, ex.simulate_until(1_000_000_000))\n")
    done = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True, text=True, timeout=120)
    assert done.returncode < 0 and "loaded" not in done.stdout, (done.returncode, done.stdout, done.stderr[-500:])
