"""`cosim linearize`: matrices and the stability report for a study or a registered model."""

from cosim.cli import main

STUDY = "studies/paper/7_6_dynamic_omni_damping.yaml"


def test_study_at_an_operating_point_prints_matrices_and_report(capsys):
    rc = main(["linearize", STUDY, "--at", "robot.v=0.3333333333333333,robot.y=0", "--at", "robot.theta=0", "--inputs", "robot.T_R,robot.T_L",
               "--outputs", "robot.y"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "A =" in out and "B =" in out and "C =" in out and "D =" in out
    assert "Jacobians: robot: casadi, controller: casadi, guidance: casadi" in out
    assert "judged states: robot.y, robot.theta, robot.v, robot.omega" in out  # auto: x left out
    assert "Hurwitz (max real part -0.3963" in out
    assert "controllability rank 5/5" in out


def test_study_at_a_time_simulates_first(capsys):
    assert main(["linearize", STUDY, "--at", "t=0.5", "--states", "all"]) == 0
    out = capsys.readouterr().out
    assert "at t = 0.5:" in out and "NOT Hurwitz" in out  # all states: x's zero eigenvalue


def test_registered_model_and_errors(capsys):
    assert main(["linearize", "--model", "ddr_dynamic", "--at", "v=1"]) == 0
    out = capsys.readouterr().out
    assert "linearization of 'ddr_dynamic'" in out and "B =" in out
    assert main(["linearize", "--model", "ddr_dynamic", "--at", "vv=1"]) == 2
    assert "did you mean 'v'" in capsys.readouterr().err
    assert main(["linearize", STUDY, "--at", "t=1,robot.v=2"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main(["linearize"]) == 2
