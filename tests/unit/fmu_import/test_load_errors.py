"""FMU failures before the first step (issue 10): a GUID / instantiation-token mismatch (the FMU's
Instantiate returns NULL), Error from EnterInitializationMode, ExitInitializationMode, or the first
doStep at t = 0 — each an FMUError naming the FMU file and the problem; in a study one `error:`
line with exit 2; no temporary folder left. In process and isolated alike."""

from __future__ import annotations

import gc
import zipfile
from pathlib import Path

import pytest

from cosim.blocks import fmu_block
from cosim.blocks.base import RunInfo
from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_block import FMUBlock
from cosim.cli import main
from cosim.simulate import Settings, simulate
from cosim.system import System

TOKEN = "{8c4e810f-0031-4a5b-9d2e-hazard000001}"
WRONG = "{8c4e810f-0031-4a5b-9d2e-hazard000002}"


def mismatched(src: Path, dst: Path) -> Path:
    """``src`` with another GUID / instantiationToken in its model description than in its binary."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            zout.writestr(info, data.replace(TOKEN.encode(), WRONG.encode()) if info.filename == "modelDescription.xml"
                          else data)
    return dst


def problem(fmu: str, case: str) -> str:
    """The expected message after ``FMU ...: block ...: `` / ``FMU block ... (file): `` for each case."""
    fmi = "fmi3" if fmu.endswith("3") else "fmi2"
    if case == "token":  # fmpy's words, then what the FMU logged
        return (f"cannot instantiate: Failed to instantiate {'FMU' if fmi == 'fmi3' else 'model'} (the FMU said: "
                f"wrong GUID / instantiation token {WRONG}, expected {TOKEN})")
    return {"enter": f"{fmi}EnterInitializationMode returned Error at t=0: EnterInitializationMode fails on purpose "
                     "(mode 6)",
            "exit": f"{fmi}ExitInitializationMode returned Error at t=0: ExitInitializationMode fails on purpose "
                    "(mode 7)",
            "step": f"{fmi}DoStep returned Error at t=0: doStep fails on purpose (mode 5)"}[case]


MODES = {"token": 0, "enter": 6, "exit": 7, "step": 5}


def _clean(private_tmp: Path) -> list[Path]:
    fmu_block._load.cache_clear()  # an extracted archive is cached for reuse; its folder goes with it
    gc.collect()
    return list(private_tmp.iterdir())


@pytest.mark.parametrize("isolation", ["none", "process"])
@pytest.mark.parametrize("fmu", ["hazard", "hazard3"])
@pytest.mark.parametrize("case", list(MODES))
def test_each_failure_at_t0_is_an_fmu_error_naming_the_file(fmus, tmp_path, private_tmp, case, fmu, isolation):
    path = mismatched(fmus[fmu], tmp_path / f"{fmu}.fmu") if case == "token" else fmus[fmu]
    text = problem(fmu, case)
    block = FMUBlock("plant", path, params={"mode": MODES[case], "at": 0.0}, isolation=isolation)
    if case == "step":  # the library's run stops at its first row; the error names the file (see the study test)
        result = simulate(System("s", [block], []), Settings(stop_time=1.0, step=0.1))
        assert result.statistics["steps"] == 0 and result.stopped.startswith(f"FMU block 'plant': {text}")
        assert isinstance(result.failure, FMUError) and result.failure.time == 0.0
        del result
    else:
        with pytest.raises(FMUError) as info:
            block.initialize(RunInfo(0.0, 1.0, 0.1))
        start = f"FMU {str(path.resolve())!r}: block 'plant': " if case == "token" else f"FMU block 'plant' ({fmu}.fmu): "
        assert str(info.value) == start + text
        del info
    del block
    assert _clean(private_tmp) == []


STUDY = """\
name: t0
blocks:
  plant:
    fmu: {fmu}.fmu
    parameters: {{mode: {mode}, at: 0.0}}
    isolation: {isolation}
simulation: {{stop_time: 1.0, step: 0.1, fused: false}}
"""


@pytest.mark.parametrize("isolation", ["none", "process"])
@pytest.mark.parametrize("case", list(MODES))
def test_a_study_exits_2_with_one_line_naming_the_fmu(fmus, tmp_path, private_tmp, capsys, case, isolation):
    fmu = "hazard"
    path = tmp_path / "hazard.fmu"
    if case == "token":
        mismatched(fmus[fmu], path)
    else:
        path.write_bytes(fmus[fmu].read_bytes())
    study = tmp_path / "t0.yaml"
    study.write_text(STUDY.format(fmu=fmu, mode=MODES[case], isolation=isolation))
    assert main(["run", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    text = problem(fmu, case)
    start = (f"error: {study}:3: blocks.plant: FMU {str(path.resolve())!r}: block 'plant': " if case == "token"
             else f"error: {study}:3: blocks.plant: FMU block 'plant' (hazard.fmu): ")
    assert err == start + text + "\n"
    assert not (tmp_path / "out").exists()
    assert _clean(private_tmp) == []
