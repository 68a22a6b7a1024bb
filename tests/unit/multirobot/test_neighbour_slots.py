"""The conflict field's slots and the neighbour search (cosim.fields.neighbours): the same field as
every robot evaluated, at a cost per step O(N K) instead of O(N^2)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from cosim.fields.conflict import FAR, conflict_model, conflict_slots_model
from multirobot_cases import DDR, PI, distance, pose, run, study_text
from cosim.study.loader import StudyError
from cosim.study.schema import load_study

CONFLICT = {"R": 0.5, "margin": 0.25, "sensing": 4.0, "circulation": 1.0, "source": 1.0, "max_speed": 1.0}


def _h(model, u, p):
    return np.asarray(model.h([], u, p)).ravel()


def test_slots_holding_every_neighbour_in_range_give_the_all_pairs_field_to_the_last_bit():
    rng = np.random.default_rng(7)
    full, slotted = conflict_model(9), conflict_slots_model(9, 4)
    p = full.param_vector({"sensing": 4.0})
    for _ in range(40):
        me, U = rng.uniform(-2, 2, 2), rng.normal(size=2)
        others = rng.uniform(-12, 12, (9, 2))
        near = [k for k in range(9) if np.hypot(*(others[k] - me)) < 4.0][:4]
        others[[k for k in range(9) if np.hypot(*(others[k] - me)) < 4.0][4:]] += 30.0  # at most 4 in range
        near = [k for k in range(9) if np.hypot(*(others[k] - me)) < 4.0]
        u = np.r_[me, U, others.ravel()]
        want = _h(full, u, p)
        got = _h(slotted, u, np.r_[p, near + [9] * (4 - len(near)), 0])
        assert np.array_equal(got[:2], want[:2])  # gx, gy
        if near:
            assert got[2] == want[2]  # nearest, exact below the sensing radius
    empty = _h(slotted, u, np.r_[p, [9] * 4, 0])
    assert np.array_equal(empty[:2], u[2:4]) and empty[2] == pytest.approx(np.hypot(FAR - u[0], FAR - u[1]))


def test_slot_field_jacobian_against_finite_differences():
    """Differentiable through the gather: d(gx, gy)/d(inputs) by CasADi (MX) against central
    differences, a neighbour in the blend zone and one close; the gathered ones only."""
    m = conflict_slots_model(4, 2)
    p = np.r_[m.param_vector()[:-3], [1, 3, 0]]  # slots: neighbours 2 and 4
    u = np.array([0.0, 0.0, 0.6, 0.3, 9.0, 9.0, 4.2, 0.5, -8.0, 5.0, 1.1, -1.3])
    uu = ca.MX.sym("u", len(u))
    J = np.asarray(ca.Function("J", [uu], [ca.jacobian(m.h(ca.MX(0, 1), uu, p)[:2], uu)])(u))
    fd = np.column_stack([(_h(m, u + e, p)[:2] - _h(m, u - e, p)[:2]) / 2e-6 for e in np.eye(len(u)) * 1e-6])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8)
    assert np.all(J[:, [4, 5, 8, 9]] == 0) and np.all(J[:, [6, 7, 10, 11]] != 0)  # only the slots count


def _files(n: int, slots: int | None, stop: float = 24.0) -> str:
    """Two files of n robots crossing: one heading north at x = 4 i, one south at x = 4 i + 2."""
    members = {}
    for i in range(n):
        members[f"n{i}"] = {"target": [4.0 * i, 7.0], "start": pose(4.0 * i, -7.0, PI / 2)}
        members[f"s{i}"] = {"target": [4.0 * i + 2.0, -7.0], "start": pose(4.0 * i + 2.0, 7.0, -PI / 2)}
    return study_text({**DDR, "conflict": {**CONFLICT, "slots": slots}, "members": members,
                       "arrive": {"tolerance": 0.1, "by": stop}}, stop, step=0.05)


def test_two_files_crossing_with_slots_equal_every_robot_evaluated():
    """12 robots, 6 slots each (11 others): the neighbour search fills them, the lists change as
    the files pass, and the run equals the all-pairs run; nobody collides, everybody arrives."""
    import cosim.fields.neighbours as nb

    made = []
    original = nb.NeighbourSchedule.parameters
    nb.NeighbourSchedule.parameters = lambda self, p, states, t: made.append(original(self, p, states, t)) or made[-1]
    try:
        slotted, fs = run(_files(6, 6))
    finally:
        nb.NeighbourSchedule.parameters = original
    full, ff = run(_files(6, None))
    assert slotted.passed and full.passed, [c.as_dict() for c in slotted.checks if not c.passed]
    cols = [c for c in ff.columns if not c.endswith(".nearest")]
    assert np.array_equal(fs[cols].to_numpy(), ff[cols].to_numpy())  # the same field, to the last bit
    near = [c for c in ff.columns if c.endswith(".nearest")]
    inside = ff[near].to_numpy() < 4.0
    assert np.array_equal(fs[near].to_numpy()[inside], ff[near].to_numpy()[inside])
    assert len(made) >= 24 / 0.5  # a list update every 0.5 s
    slots = np.array(made)
    assert len({tuple(r) for r in slots}) > 3  # the lists changed as the files passed
    d = min(distance(ff, a, b).min() for a in ("n0", "n2", "s1") for b in ("s0", "s1", "n1") if a != b)
    assert d > 2 * 0.5


def test_too_many_robots_in_range_stop_the_run_naming_the_robot():
    from cosim.study.run import run_study

    text = _files(6, 2)  # at the crossing 4 or more robots within the sensing radius + skin
    outcome = run_study(load_study(text, "files.yaml"), None)
    why = outcome.runs["base"].stopped
    assert why is not None and "variable 'slots'" in why and "more than its 2 slots" in why
    assert not outcome.passed


def test_slots_need_a_fused_run_and_positions_only():
    text = _files(3, 2).replace("fused: true", "fused: false")
    with pytest.raises(StudyError, match="fused"):
        load_study(text, "files.yaml")
    with pytest.raises(StudyError, match="velocities"):
        load_study(_files(3, 2).replace("slots: 2", "slots: 2\n    velocities: true"), "files.yaml")


def test_antipodal_swap_of_32_with_a_fixed_sensing_radius_and_8_slots():
    """studies/multirobot/antipodal_32.yaml: 32 kinematic DDRs on a circle of radius 19.1 m, each
    to its antipode; every robot senses the others within 6 m and evaluates at most the 8
    nearest (crowd: nearest), the yield factor (eq C5) on: no two closer than 2R, all arrive.
    The crowd at the centre puts more than 8 robots within the sensing radius + skin of some
    robots, so the nearest are kept. Pinned from measurement: closest approach 1.490 m, last
    arrival (within 0.1 m for good) 59.65 s (as benchmarks/multirobot.py), 357 lists that
    left out a robot within the sensing radius."""
    from pathlib import Path

    import cosim.fields.neighbours as nb
    from cosim.study.run import run_study

    n = 32
    schedules = []
    original = nb.NeighbourSchedule.parameters
    nb.NeighbourSchedule.parameters = lambda self, p, states, t: schedules.append(self) or original(self, p, states, t)
    try:
        outcome = run_study(Path(__file__).resolve().parents[3] / "studies" / "multirobot" / "antipodal_32.yaml", None)
    finally:
        nb.NeighbourSchedule.parameters = original
    assert len(outcome.checks) == 2 * n and outcome.passed, [c.as_dict() for c in outcome.checks if not c.passed]
    f = outcome.runs["base"].frame
    p = np.stack([f[[f"robot{k}.x", f"robot{k}.y"]].to_numpy() for k in range(1, n + 1)], axis=1)
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) + np.eye(n) * 1e9
    assert d.min() == pytest.approx(1.490, abs=1e-3)
    err = np.linalg.norm(p - (-p[0])[None], axis=-1)  # each target is the antipode of the start
    t = f["time"].to_numpy()
    assert t[np.flatnonzero((err > 0.1).any(axis=1))[-1] + 1] == pytest.approx(59.65, abs=1e-9)
    assert schedules[-1].dropped == 357  # the crowd overflowed the slots: the nearest were kept


def test_crowd_nearest_keeps_the_nearest_robots_in_input_order_instead_of_stopping():
    """The crossing files with 2 slots stop the run (above); with crowd: nearest they run to the
    end, and every list holds the 2 nearest of the robots within the sensing radius + skin, in
    input order (checked against distances computed here from the recorded states)."""
    import cosim.fields.neighbours as nb

    made = []
    original = nb.NeighbourSchedule.parameters
    nb.NeighbourSchedule.parameters = lambda self, p, states, t: made.append((self, self.skin, np.array(states),
                                                                              original(self, p, states, t))) or made[-1][3]
    try:
        outcome, _ = run(_files(6, 2).replace("slots: 2", "slots: 2\n    crowd: nearest"))
    finally:
        nb.NeighbourSchedule.parameters = original
    assert not outcome.runs["base"].stopped
    crowded = 0
    for schedule, skin, states, p in made:
        pos = schedule.positions(states)
        for b in schedule.blocks:
            d = np.hypot(*(pos[list(b.others)] - pos[b.own]).T)
            near = [k for k in range(len(b.others)) if d[k] <= b.sensing + skin]
            want = sorted(sorted(near, key=lambda k: d[k])[:2])
            want += [len(b.others)] * (2 - len(want))
            assert p[list(b.params)].tolist() == want
            crowded += len(near) > 2
    assert crowded > 0 and made[-1][0].dropped > 0  # some lists were cut to the nearest, some inside the sensing radius
