"""A small valid study (7.2's loop, 2 s) used by the study unit tests."""

from __future__ import annotations

import pytest

STUDY = """\
name: tiny
description: kinematic FSR on the centerline field, 2 s
field:
  type: centerline
  speed: 1.0
  gain: 1.0
blocks:
  robot:
    model: fsr_kinematic
    start: {x: 0.0, y: -1.0, theta: 1.5707963267948966}
  controller:
    model: sync_kinematic_fsr
    parameters: {K1: 1.0, K2: 4.0}
  guidance:
    field: field
connections:
  - robot.x -> guidance.x
  - robot.y -> guidance.y
  - robot.x -> controller.x
  - robot.y -> controller.y
  - robot.theta -> controller.theta
  - guidance.gx -> controller.gx
  - guidance.gy -> controller.gy
  - controller.omega_h -> robot.omega_h
  - controller.phi -> robot.phi
simulation:
  stop_time: 2.0
  step: 0.01
  fused: true
  quick: {stop_time: 1.6}
checks:
  - name: y shrinks
    measure: {type: band, signal: robot.y, after: 1.5}
    max: 0.5
"""


@pytest.fixture
def study_text() -> str:
    return STUDY


@pytest.fixture
def study_file(tmp_path, study_text):
    path = tmp_path / "tiny.yaml"
    path.write_text(study_text)
    return path
