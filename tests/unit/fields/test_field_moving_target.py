"""A field block whose target is an input: the grid Dirichlet HPF re-solved (Replanner) when the
target enters a new cell gives the same outputs as a field solved from scratch for that target, and
the moving-target study runs end to end with its checks."""

from pathlib import Path

import numpy as np
import pytest

from cosim.blocks.field_block import FieldBlock, MovingTargetFieldBlock
from cosim.fields import FieldError, load_field
from cosim.study.loader import StudyError
from cosim.study.schema import load_study
from cosim.study.run import run_study

STUDY = Path(__file__).resolve().parents[3] / "studies" / "examples" / "moving_target.yaml"


def field_spec(target):
    spec = load_study(STUDY).config.field_specs()["field"]
    data = spec if isinstance(spec, dict) else spec.model_dump()
    return {**data, "workspace": {**data["workspace"], "target": list(target)}}


def test_moving_target_block_matches_a_field_solved_for_that_target():
    block = MovingTargetFieldBlock("guidance", load_field(field_spec((38.0, 25.0))))
    points = [(5.0, 5.0), (20.0, 35.0), (33.3, 21.7), (29.6, 24.4)]  # far, behind the bar, near and at 1.5 cells
    for target in [(38.0, 25.0), (30.2, 33.1), (22.4, 24.6)]:
        fixed = FieldBlock("ref", load_field(field_spec(target)))  # a fresh sparse-LU solve for this target
        for x, y in points:
            got = block.outputs_at(0.0, (), {"x": x, "y": y, "xt": target[0], "yt": target[1]})
            want = fixed.outputs_at(0.0, (), {"x": x, "y": y})
            for k in ("V", "gx", "gy"):
                assert got[k] == pytest.approx(want[k], abs=1e-12), (target, x, y, k)  # measured 2.5e-15
    assert block.moving.solves == 3
    block.outputs_at(0.0, (), {"x": 5.0, "y": 5.0, "xt": 22.1, "yt": 24.9})  # the same cell: no re-solve
    assert block.moving.solves == 3
    with pytest.raises(FieldError, match="not in free space"):
        block.outputs_at(0.0, (), {"x": 5.0, "y": 5.0, "xt": 16.0, "yt": 20.0})  # inside the bar


def test_moving_target_needs_a_dirichlet_grid_field(tmp_path):
    text = STUDY.read_text().replace("solver: {method: dirichlet}", "solver: {method: neumann}")
    with pytest.raises(StudyError, match="blocks.guidance.target.*'dirichlet'"):
        run_study(load_study(text, source="s.yaml"), None, quick=True)
    text = STUDY.read_text().replace("    target: input", "    target: moving")
    with pytest.raises(StudyError, match="target"):
        load_study(text, source="s.yaml")


def test_moving_target_study_follows_the_target():
    outcome = run_study(STUDY, None, quick=True)
    assert outcome.passed, [(c.name, c.measured) for c in outcome.checks]
    frame = outcome.runs["base"].frame
    dist = np.hypot(frame["robot.x"] - frame["target.x"], frame["robot.y"] - frame["target.y"])
    assert dist.iloc[0] == pytest.approx(38.59, abs=0.01)
    late = dist[frame["time"] >= 80.0]
    # behind the target at about the speed-matching distance of the slow-down: rho / sqrt(rho^2 + 2^2)
    # = 0.4 m/s / 1 m/s gives rho = 0.87 m (measured 0.84 .. 0.87)
    assert 0.6 < late.min() and late.max() < 1.2
    assert np.hypot(frame["target.x"] - 30.0, frame["target.y"] - 25.0).between(7.9, 8.1).all()  # it did move
