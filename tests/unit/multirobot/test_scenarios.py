"""Two robots head on, crossing at right angles, overtaking, a late joiner, dynamic robots and the
antipodal swap of 8 robots: the distance stays above 2R and every target or behaviour is reached."""

from __future__ import annotations

import numpy as np
import pytest

from multirobot_cases import DDR, DYNAMIC, PI, distance, pose, run, study_text

R = 0.5
CONFLICT = {"R": R, "margin": 0.25, "sensing": 6.0, "circulation": 1.0, "source": 0.3}


def _final(frame, robot):
    return frame[[f"{robot}.x", f"{robot}.y"]].to_numpy()[-1]


def test_exactly_head_on_does_not_stall():
    """Same line, equal robots, opposite targets: the symmetric case. The circulation makes both
    swerve to their right; both arrive."""
    members = {"a": {"target": [6.0, 0.0], "start": pose(-6, 0, 0)}, "b": {"target": [-6.0, 0.0], "start": pose(6, 0, PI)}}
    outcome, f = run(study_text({**DDR, "conflict": CONFLICT, "members": members, "arrive": {"tolerance": 0.05, "by": 30.0}}, 30.0))
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    d = distance(f, "a", "b")
    assert 2 * R < d.min() < 2.5  # it did meet (not a trivial pass) and stayed apart: measured 1.54
    mid = f["time"].to_numpy()[np.argmin(d)]
    at = f[f["time"] == mid]
    assert float(at["a.y"].iloc[0]) < -0.1 and float(at["b.y"].iloc[0]) > 0.1  # each on its own right


def test_right_angle_crossing():
    members = {"east": {"target": [7.0, 0.0], "start": pose(-7, 0, 0)},
               "north": {"target": [0.0, 7.0], "start": pose(0, -7, PI / 2)}}
    outcome, f = run(study_text({**DDR, "conflict": CONFLICT, "members": members, "arrive": {"tolerance": 0.05, "by": 30.0}}, 30.0))
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    assert distance(f, "east", "north").min() < 3.0  # they would have met at the origin at the same time


def test_overtaking_at_different_speeds():
    """Two robots on the same +x centerline, the faster one behind: it overtakes and both end on
    the centerline, the faster one ahead."""
    fields = {"fast": {"type": "centerline", "speed": 1.0, "gain": 1.0}, "slow": {"type": "centerline", "speed": 0.4, "gain": 1.0}}
    members = {"hare": {"field": "fast", "start": pose(-5, 0, 0)}, "tortoise": {"field": "slow", "start": pose(0, 0, 0)}}
    outcome, f = run(study_text({**DDR, "conflict": CONFLICT, "members": members}, 40.0, fields=fields))
    assert outcome.passed
    assert distance(f, "hare", "tortoise").min() > 2 * R
    hare, tortoise = _final(f, "hare"), _final(f, "tortoise")
    assert hare[0] > tortoise[0] + 6 and abs(hare[1]) < 0.02 and abs(tortoise[1]) < 0.02
    assert f["hare.v"].iloc[-1] == pytest.approx(1.0, abs=1e-3) and f["tortoise.v"].iloc[-1] == pytest.approx(0.4, abs=1e-3)


def test_robot_joining_late():
    """A robot parked at its target is out of a newcomer's sensing range at the start; the newcomer
    comes into range mid-run, passes it and arrives; the parked robot ends back on its target."""
    members = {"parked": {"target": [0.0, 0.0], "start": pose(0, 0, 0)},
               "newcomer": {"target": [8.0, 0.0], "start": pose(-16, 0.0, 0)}}
    outcome, f = run(study_text({**DDR, "conflict": CONFLICT, "members": members, "arrive": {"tolerance": 0.05, "by": 40.0}}, 40.0))
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    near = f["newcomer_conflict.nearest"].to_numpy()
    t = f["time"].to_numpy()
    assert near[0] > CONFLICT["sensing"] + 5 and near.min() < CONFLICT["sensing"]
    assert t[np.argmax(near < CONFLICT["sensing"])] > 5.0  # joined mid-run
    assert near.min() > 2 * R


def test_dynamic_robots_head_on_with_sensed_velocities():
    members = {"a": {"target": [6.0, 0.0], "start": pose(-6, 0, 0)}, "b": {"target": [-6.0, 0.0], "start": pose(6, 0, PI)}}
    outcome, f = run(study_text({**DYNAMIC, "conflict": {**CONFLICT, "velocities": True}, "members": members,
                                 "arrive": {"tolerance": 0.1, "by": 40.0}}, 40.0))
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    assert 2 * R < distance(f, "a", "b").min() < 2.5


def test_antipodal_swap_of_eight():
    """8 kinematic DDRs on a circle, each to its antipode: no two closer than 2R, all arrive."""
    outcome, f = run(study_text({**DDR, "conflict": CONFLICT, "ring": {"count": 8, "radius": 8.0},
                                 "arrive": {"tolerance": 0.05, "by": 40.0}}, 40.0, step=0.05))
    assert len(outcome.checks) == 16 and outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    robots = [f"robot{k}" for k in range(1, 9)]
    p = np.stack([f[[f"{r}.x", f"{r}.y"]].to_numpy() for r in robots], axis=1)
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) + np.eye(8) * 1e9
    assert 2 * R < d.min() < 2.5  # they met in the middle (measured 1.54)


def test_without_circulation_the_symmetric_meeting_stalls_and_the_arrive_check_says_so():
    """gamma = 0: exactly head on, the robots stop where stream, doublet and source cancel (an
    unstable equilibrium held for 20 s by the exact symmetry); the arrive checks fail."""
    members = {"a": {"target": [6.0, 0.0], "start": pose(-6, 0, 0)}, "b": {"target": [-6.0, 0.0], "start": pose(6, 0, PI)}}
    outcome, f = run(study_text({**DDR, "conflict": {**CONFLICT, "circulation": 0.0}, "members": members,
                                 "arrive": {"tolerance": 0.05, "by": 20.0}}, 20.0))
    verdicts = {c.name: c.passed for c in outcome.checks}
    assert verdicts == {"a keeps 2R": True, "a arrives": False, "b keeps 2R": True, "b arrives": False}
    end = f.iloc[-1]
    assert end["b.x"] - end["a.x"] == pytest.approx(1.4515, abs=1e-3) and abs(end["a.v"]) < 1e-5


def test_every_robot_and_controller_of_the_library_in_one_fleet():
    """studies/multirobot/mixed_fleet.yaml: one robot of each model with its controller, kinematic and
    dynamic, swap places conflict-free; the one-motor DDR stalls (alone too), and is exempt from arriving."""
    from pathlib import Path

    import cosim.models
    from cosim.study.run import run_study
    from cosim.study.schema import load_study

    study = Path(__file__).resolve().parents[3] / "studies" / "multirobot" / "mixed_fleet.yaml"
    library = {e["name"] for e in cosim.models.table() if e["kind"] in ("robot", "controller")}
    assert library <= {b.model for b in load_study(study).config.blocks.values()}  # all of them in the fleet
    outcome = run_study(study, None)
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    f = outcome.runs["base"].frame
    robots = ["ddr", "fsr", "skid", "onemotor", "dynamic"]
    d = min(distance(f, a, b).min() for i, a in enumerate(robots) for b in robots[i + 1:])
    assert d == pytest.approx(1.5951, abs=1e-3)
    gap = np.hypot(f["onemotor.x"].iloc[-1] - 5.663119, f["onemotor.y"].iloc[-1] - 4.114497)
    assert gap > 13.0  # stalled 0.06 m after its start


def test_every_robot_of_the_library_with_the_yield_factor():
    """studies/multirobot/mixed_fleet.yaml with the yield factor on (eq C5, beta = 1, L = 1.5 m) and
    source 1 (as the 32-robot swap): still conflict-free, the same four arrive. Measured closest
    approach 2.410 m (1.595 m without it)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[3] / "studies" / "multirobot" / "mixed_fleet.yaml").read_text()
    braked = text.replace("source: 0.3, max_speed: 1.0}", "source: 1.0, max_speed: 1.0, brake: 1.0, brake_range: 1.5}")
    assert braked != text
    outcome, f = run(braked)
    assert outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    robots = ["ddr", "fsr", "skid", "onemotor", "dynamic"]
    d = min(distance(f, a, b).min() for i, a in enumerate(robots) for b in robots[i + 1:])
    assert d == pytest.approx(2.4096, abs=1e-3)
