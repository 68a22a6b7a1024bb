"""Study -> System building: named parameter choices."""

from pathlib import Path

import pytest

from cosim.study import load_study
from cosim.study.build import build_fields, build_system
from cosim.study.loader import StudyError


def test_named_parameter_choice_in_a_study():
    """eq 21's damping is chosen by name; a misspelt choice names the key and suggests."""
    path = Path(__file__).parents[3] / "studies" / "paper" / "7_7_directional_damping.yaml"
    text = path.read_text()
    assert "eta_mode: directional" in text
    loaded = load_study(path)
    built = build_system(loaded, "base", build_fields(loaded))
    ctrl = built.system.blocks["controller"]
    assert ctrl.p[list(ctrl.model.params).index("eta_mode")] == 1.0
    bad = load_study(text.replace("eta_mode: directional", "eta_mode: directonal"), source="bad.yaml")
    with pytest.raises(StudyError, match=r"bad.yaml:\d+: blocks.controller.parameters.eta_mode: .*did you mean 'directional'"):
        build_system(bad, "base", build_fields(bad))
