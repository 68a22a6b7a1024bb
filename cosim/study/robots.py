"""The ``robots:`` section of a study: N robots, each with its controller, its own field and a
conflict-resolving field (:mod:`cosim.fields.conflict`), without N copies of every block.

    robots:
      model: fsr_kinematic
      parameters: {r: 1.0, L: 1.0}
      controller: sync_kinematic_fsr
      controller_parameters: {K1: 1.0, K2: 4.0}
      conflict: {R: 0.5, sensing: 6.0}
      members:
        robot1: {field: east, start: {x: -8, y: -1, theta: 1.5708}}
        robot2: {target: [0, 5], start: {x: 0, y: -5}, model: ddr_kinematic, controller: sync_kinematic_ddr}
      ring: {count: 8, radius: 8}          # or: N robots on a circle, each targeting its antipode

:func:`expand` turns the section into plain blocks, fields and connections (block names
``<robot>``, ``<robot>_controller``, ``<robot>_guidance``, ``<robot>_conflict``), so
everything downstream (build, fused path, linearization, checks, plots) sees an ordinary
study. Robot and controller are wired by port name (x, y, theta, v, omega up, the control
inputs down), so every robot and controller of the model library composes.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from cosim.study import schema as S
from cosim.study.loader import StudyError, line_of

GUIDED = ("gx", "gy")


class ConflictSpec(S._Strict):
    """Parameters of the conflict field (eq C1-C5): safety radius R, margin, sensing radius,
    circulation gamma, source mu, speed cap, the yield factor (brake, brake_range); ``velocities``:
    also sense the others' velocities; ``slots``/``crowd``: the neighbour search."""

    R: float = Field(0.5, gt=0)
    margin: float = Field(0.25, ge=0)
    sensing: float = Field(6.0, gt=0)
    circulation: float = 1.0
    source: float = Field(0.3, ge=0)
    velocities: bool = False
    max_speed: float | None = Field(None, gt=0, description="cap on the guidance speed |g| (eq C4)")
    brake: float = Field(0.0, ge=0, le=1, description="yield factor strength beta (eq C5; 0: off)")
    brake_range: float = Field(1.5, gt=0, description="gap ahead [m] below which the stream is braked (eq C5)")
    slots: int | None = Field(None, ge=1, description="evaluate at most this many robots in range per robot, "
                              "found by a neighbour search (cost per step O(N slots)); null: every robot")
    crowd: Literal["stop", "nearest"] = Field("stop", description="more robots in range than slots: stop the run, "
                                              "or evaluate the nearest")

    @model_validator(mode="after")
    def _radii(self) -> "ConflictSpec":
        if self.sensing <= 2 * self.R + self.margin:
            raise ValueError(f"sensing ({self.sensing:g}) must exceed the disk radius 2R + margin "
                             f"({2 * self.R + self.margin:g})")
        return self


class MemberSpec(S._Strict):
    """One robot: its own ``field`` (a study field) or a point ``target``, start, and overrides."""

    field: str | None = None
    target: tuple[float, float] | None = None
    start: dict[str, S.Number] = {}
    model: str | None = None
    parameters: dict[str, S.Number | bool | str] = {}
    controller: str | None = None
    controller_parameters: dict[str, S.Number | bool | str] = {}
    arrive: bool = Field(True, description="the section's 'arrive' check applies to this robot")

    @model_validator(mode="after")
    def _guided(self) -> "MemberSpec":
        if (self.field is None) == (self.target is None):
            raise ValueError("give exactly one of 'field' (a field of the study) or 'target' ([x, y])")
        return self


class RingSpec(S._Strict):
    """The antipodal swap: ``count`` robots evenly on a circle, heading to the centre, each
    with a point target at its antipode."""

    count: int = Field(ge=2)
    radius: float = Field(gt=0)
    center: tuple[float, float] = (0.0, 0.0)
    phase: float = Field(0.0, description="angle of the first robot [rad]")
    prefix: str = "robot"


class ArriveSpec(S._Strict):
    """One check per target robot: within ``tolerance`` of its target from ``by`` on."""

    tolerance: float = Field(gt=0)
    by: float = Field(ge=0)


class FleetPlots(S._Strict):
    """File names of the multi-robot figures (null: not written)."""

    trajectories: str | None = "robots_trajectories.png"
    distance: str | None = "robots_distance.png"
    controls: str | None = "robots_controls.png"
    animation: str | None = "robots.gif"
    frames: int = Field(60, ge=2, description="frames of the animation")


class RobotsSpec(S._Strict):
    model: str
    parameters: dict[str, S.Number | bool | str] = {}
    controller: str
    controller_parameters: dict[str, S.Number | bool | str] = {}
    target_field: dict[str, Any] = Field(
        default={"type": "point", "guidance": {"mode": "normalized", "scale": 1.0, "radius": 1.0}},
        description="the point field of members with a 'target' (its 'target' is filled in)")
    conflict: ConflictSpec = ConflictSpec()
    members: dict[str, MemberSpec] = {}
    ring: RingSpec | None = None
    arrive: ArriveSpec | None = None
    separation_check: bool = Field(True, description="one check per robot: nearest other robot >= 2R")
    plots: FleetPlots = FleetPlots()

    @model_validator(mode="after")
    def _some(self) -> "RobotsSpec":
        if len(self.all_members()) < 2:
            raise ValueError("a robots section needs at least two robots ('members' and/or 'ring')")
        return self

    def all_members(self) -> dict[str, MemberSpec]:
        """The listed members, then the ring's (prefix1..prefixN)."""
        out = dict(self.members)
        if self.ring is not None:
            g = self.ring
            for k in range(g.count):
                phi = g.phase + 2 * math.pi * k / g.count
                cx, cy = g.center
                x, y = cx + g.radius * math.cos(phi), cy + g.radius * math.sin(phi)
                out[f"{g.prefix}{k + 1}"] = MemberSpec(
                    target=(cx - g.radius * math.cos(phi), cy - g.radius * math.sin(phi)),
                    start={"x": x, "y": y, "theta": math.atan2(cy - y, cx - x)})
        return out


def parse(raw: Any, source: str = "study", marks: dict | None = None) -> RobotsSpec:
    """Validate the raw ``robots:`` mapping (errors name the line and key)."""
    try:
        return RobotsSpec.model_validate(raw)
    except ValidationError as exc:
        inner = S._all_errors(exc, raw, {}, source)  # the first mistake (its .more: the others)
        path = ("robots", *inner.path)
        raise StudyError(source, line_of(marks or {}, path), path, inner.message) from None


def _model(name: str, path: tuple, source: str, marks: dict) -> Any:
    import cosim.models

    try:
        return cosim.models.get(name)
    except KeyError as exc:
        raise StudyError(source, line_of(marks, path), path, str(exc)) from None


def expand(config: S.StudyConfig, source: str = "study", marks: dict | None = None) -> S.StudyConfig:
    """``config`` with its ``robots:`` section turned into blocks, fields, connections and checks."""
    from cosim.fields.conflict import neighbour_inputs, register_conflict

    marks = marks or {}
    spec = parse(config.robots, source, marks)
    members = spec.all_members()
    fields = dict(config.field_specs())
    blocks = dict(config.blocks)
    connections = list(config.connections)
    checks = list(config.checks)
    c = spec.conflict

    def err(path: tuple, message: str) -> StudyError:
        return StudyError(source, line_of(marks, ("robots", *path)), ("robots", *path), message)

    names = list(members)
    if c.slots is not None and c.slots < len(names) - 1:
        if c.velocities:
            raise err(("conflict", "slots"), "slots with sensed velocities are not supported: leave slots out "
                      "(every robot is evaluated) or sense positions only")
        if not config.simulation.fused:
            raise err(("conflict", "slots"), "the neighbour search fills the slots between chunks of a fused run: "
                      "set simulation.fused: true, or leave slots out")
    for name, m in members.items():
        where = ("members", name) if name in spec.members else ("ring",)
        for suffix in ("", "_controller", "_guidance", "_conflict", "_target"):
            if f"{name}{suffix}" in blocks or (suffix == "_target" and f"{name}_target" in fields):
                raise err(where, f"robot {name!r}: the name {name + suffix!r} is already used")
        robot_name, ctrl_name = m.model or spec.model, m.controller or spec.controller
        robot = _model(robot_name, ("robots", *where, "model"), source, marks)
        ctrl = _model(ctrl_name, ("robots", *where, "controller"), source, marks)
        if not set(GUIDED) <= set(ctrl.inputs):
            raise err((*where, "controller"), f"controller {ctrl_name!r} has no guidance inputs gx, gy")
        if m.field is not None and m.field not in fields:
            raise err((*where, "field"), f"unknown field {m.field!r}; known: {', '.join(fields) or 'none'}")
        field = m.field
        if m.target is not None:
            field = f"{name}_target"
            fields[field] = {**spec.target_field, "target": list(m.target), "name": field}
        blocks[name] = S.BlockSpec(model=robot_name, parameters={**spec.parameters, **m.parameters}, start=m.start)
        blocks[f"{name}_controller"] = S.BlockSpec(
            model=ctrl_name, parameters={**spec.controller_parameters, **m.controller_parameters})
        blocks[f"{name}_guidance"] = S.BlockSpec(field=field)
        others = [o for o in names if o != name]
        slots = c.slots if c.slots is not None and c.slots < len(others) else None
        model = register_conflict(len(others), c.velocities, slots)
        blocks[f"{name}_conflict"] = S.BlockSpec(model=model, parameters={
            "R": c.R, "margin": c.margin, "sensing": c.sensing, "circulation": c.circulation, "source": c.source,
            "brake": c.brake, "brake_range": c.brake_range,
            **({"max_speed": c.max_speed} if c.max_speed is not None else {}),
            **(_initial_slots(name, others, members, c, slots, err) if slots else {})})
        wire = [f"{name}.x -> {name}_guidance.x", f"{name}.y -> {name}_guidance.y",
                f"{name}_guidance.gx -> {name}_conflict.gx0", f"{name}_guidance.gy -> {name}_conflict.gy0",
                f"{name}.x -> {name}_conflict.x", f"{name}.y -> {name}_conflict.y",
                f"{name}_conflict.gx -> {name}_controller.gx", f"{name}_conflict.gy -> {name}_controller.gy"]
        wire += [f"{name}.{p} -> {name}_controller.{p}" for p in ctrl.inputs if p not in GUIDED and p in robot.outputs]
        missing = [p for p in ctrl.inputs if p not in GUIDED and p not in robot.outputs]
        drives = [p for p in robot.inputs if p in ctrl.outputs]
        if missing or len(drives) != len(robot.inputs):
            raise err(where, f"controller {ctrl_name!r} does not fit robot {robot_name!r}: "
                      f"{'it needs ' + ', '.join(missing) if missing else ''}"
                      f"{'; ' if missing and len(drives) != len(robot.inputs) else ''}"
                      f"{'the robot needs ' + ', '.join(p for p in robot.inputs if p not in drives) if len(drives) != len(robot.inputs) else ''}")
        wire += [f"{name}_controller.{p} -> {name}.{p}" for p in drives]
        for k, o in enumerate(others, 1):
            ports = neighbour_inputs(k, c.velocities)
            if c.velocities:
                other = _model(members[o].model or spec.model, ("robots", "model"), source, marks)
                if "v" not in other.states:
                    raise err(("conflict", "velocities"), f"sensing velocities needs robots whose v is a state "
                              f"(dynamic robots); {o!r} is {other.name!r}, whose v feeds through its inputs "
                              "(an algebraic loop)")
            wire += [f"{o}.{p.split('_')[0]} -> {name}_conflict.{p}" for p in ports]
        connections += wire
        if spec.separation_check:
            checks.append(S.CheckSpec(name=f"{name} keeps 2R", claim="the robots share the space conflict-free (7.11)",
                                      measure={"type": "extreme", "signal": f"{name}_conflict.nearest", "kind": "min"},
                                      min=2 * c.R))
        if spec.arrive is not None and m.target is not None and m.arrive:
            checks.append(S.CheckSpec(name=f"{name} arrives", claim="every robot arrives (no stall)",
                                      measure={"type": "final_distance", "position": name, "point": m.target,
                                               "by": spec.arrive.by}, max=spec.arrive.tolerance))
    return config.model_copy(update={"blocks": blocks, "connections": connections, "checks": checks,
                                     "field": None, "fields": fields})


def _initial_slots(name: str, others: list[str], members: dict[str, MemberSpec], c: ConflictSpec, slots: int,
                   err) -> dict[str, float]:
    """The slots at the start (the neighbour search refills them during a run; linearization and
    the first chunk use these): the others within the sensing radius plus the lists' skin."""
    from cosim.fields.conflict import CROWD, slot_parameter
    from cosim.fields.neighbours import SKIN

    def at(m: MemberSpec) -> tuple[float, float]:
        return float(m.start.get("x", 0.0)), float(m.start.get("y", 0.0))

    x, y = at(members[name])
    near = [k for k, o in enumerate(others) if math.hypot(at(members[o])[0] - x, at(members[o])[1] - y) <= c.sensing + SKIN]
    if len(near) > slots and c.crowd == "stop":
        raise err(("conflict", "slots"), f"robot {name!r} starts with {len(near)} robots within the sensing radius "
                  f"+ {SKIN:g} m, more than {slots} slots")
    if c.crowd == "nearest":
        near = sorted(sorted(near, key=lambda k: math.hypot(at(members[others[k]])[0] - x,
                                                           at(members[others[k]])[1] - y))[:slots])
    index = near + [len(others)] * (slots - len(near))
    return {CROWD: float(c.crowd == "nearest"), **{slot_parameter(k + 1): float(i) for k, i in enumerate(index)}}


def robots_of(config: S.StudyConfig) -> RobotsSpec | None:
    """The validated ``robots:`` section of an (expanded) study, or None."""
    return None if config.robots is None else RobotsSpec.model_validate(config.robots)
