"""The Python API: cosim.load_study, Study.run -> Result, Result.plot, checks as a DataFrame,
short reprs, and help() showing every Settings option."""

from __future__ import annotations

import pydoc

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import cosim  # noqa: E402
from cosim.results import Result  # noqa: E402
from cosim.simulate import Settings, simulate  # noqa: E402
from cosim.study.loader import StudyError  # noqa: E402
from cosim.study.run import run_study  # noqa: E402
from cosim.system import System  # noqa: E402


def test_load_study_gives_system_field_run_and_checks(study_file, study_text):
    study_file.write_text(study_text + "outputs: {plots: []}\n")
    study = cosim.load_study(study_file)
    assert repr(study) == (f"Study('tiny', blocks=['robot', 'controller', 'guidance'], variants=['base'], "
                           f"source={str(study_file)!r})")
    assert isinstance(study.system, System) and set(study.system.blocks) == {"robot", "controller", "guidance"}
    V, gx, gy = study.field.evaluate([[1.0, 0.5]])
    np.testing.assert_allclose([V[0], gx[0], gy[0]], [-1.0 + 0.125, 1.0, -0.5])  # centerline V = -x + y^2/2
    result = study.run(variant="base")
    reference = run_study(study_file, None).runs["base"].frame
    pd.testing.assert_frame_equal(result.frame, reference)
    assert repr(result) == f"Result(201 rows, t = 0 .. 2 s, {len(reference.columns) - 1} columns, 0 messages)"
    checks = study.checks()
    assert list(checks.columns) == ["name", "variant", "measured", "bound", "passed", "claim"]
    band = np.abs(reference["robot.y"][reference["time"] >= 1.5]).max()
    assert checks.loc[0, "name"] == "y shrinks" and checks.loc[0, "measured"] == pytest.approx(band, rel=1e-12)
    with pytest.raises(StudyError, match="unknown variant 'nope'"):
        study.run(variant="nope")


def test_result_plot_returns_axes_with_the_data(study_file):
    result = cosim.load_study(study_file).run()
    ax = result.plot(["robot.y", "robot.theta"])
    assert [line.get_label() for line in ax.get_lines()] == ["robot.y", "robot.theta"]
    np.testing.assert_array_equal(ax.get_lines()[0].get_ydata(), result.frame["robot.y"])
    path = result.plot("robot.y", x="robot.x")
    np.testing.assert_array_equal(path.get_lines()[0].get_xdata(), result.frame["robot.x"])
    assert path.get_xlabel() == "robot.x" and path.get_ylabel() == "robot.y"
    with pytest.raises(KeyError, match="did you mean 'robot.y'"):
        result.plot("robot.yy")


def test_help_shows_every_option():
    for thing in (Settings, simulate):
        text = pydoc.render_doc(thing, renderer=pydoc.plaintext)
        for name, f in Settings.model_fields.items():
            assert f"{name} (" in text and (f.description or "") in text, (thing, name)


def test_result_repr_is_short():
    frame = pd.DataFrame({"time": np.arange(1000) * 0.1, **{f"b.v{i}": np.zeros(1000) for i in range(30)}})
    assert repr(Result(frame, stopped="b.v1 left its bounds at t = 3")) == (
        "Result(1000 rows, t = 0 .. 99.9 s, 30 columns, 0 messages, stopped: b.v1 left its bounds at t = 3)")


def test_load_study_finds_a_shipped_study_from_any_folder(tmp_path, monkeypatch):
    """As ``cosim run`` does: a relative path that does not exist names a shipped study."""
    monkeypatch.chdir(tmp_path)
    for name in ("studies/paper/7_2_guidance_tracking.yaml", "paper/7_2_guidance_tracking", "7_2_guidance_tracking"):
        study = cosim.load_study(name)
        assert study.name == cosim.load_study(cosim.examples.root() / "paper" / "7_2_guidance_tracking.yaml").name
        assert study.loaded.source.endswith("paper/7_2_guidance_tracking.yaml")
    with pytest.raises(StudyError, match="nosuch.yaml: cannot read the study file"):
        cosim.load_study("nosuch.yaml")
