"""The neighbour search behind the conflict field's slots (:func:`cosim.fields.conflict.conflict_slots_model`).

Each robot evaluates the conflict terms of the robots in its K slots only, so a fused step
costs O(N K) instead of O(N^2). The slots are filled between chunks of the fused run
(:class:`cosim.fused.Runner`) from Verlet lists: a k-d tree (``scipy.spatial.cKDTree``) of the
robots' positions at the chunk's start gives, per robot, every other robot within the sensing
radius plus a skin, in input order (the all-pairs field's summation order), the rest of the
slots empty. After the chunk, the lists are valid if no robot moved more than half the skin
from where it started the chunk: then no robot outside a list came within the sensing radius
of its owner (two robots close by at most the skin), so every term left out is exactly 0 and
the run equals the all-pairs field's to the last bit. Otherwise the chunk is computed again
with a skin set from the largest displacement seen (each chunk's skin: at least SKIN, and 2.2
times the previous chunk's largest displacement); a robot with more robots within the sensing
radius plus the skin than it has slots stops the run, naming it and the time, unless its block
says ``crowd`` = 1 (study: ``conflict: {crowd: nearest}``): then its slots hold the K nearest of
them, as a sensor that reports K robots would, and the field is no longer the every-robot one
(a robot left out within the sensing radius is counted in :attr:`NeighbourSchedule.dropped`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.fields.conflict import CROWD, slot_parameter

SKIN = 1.0  # m: the lists' margin beyond the sensing radius
CHUNK_TIME = 0.5  # s of simulated time between list updates


class SlotOverflow(RuntimeError):
    """More robots in range than a conflict block has slots (the message names it and the time)."""


@dataclass(frozen=True)
class _Slots:
    block: str
    own: int                 # robot index of the block's own position
    others: tuple[int, ...]  # robot index of each neighbour input x_1..x_n, in order
    params: tuple[int, ...]  # positions of slot_1..slot_K in the system's parameter vector
    sensing: float
    nearest: bool            # more robots in range than slots: keep the nearest (else stop the run)


class NeighbourSchedule:
    """The slot parameters of every slot conflict block of a fused system, chunk by chunk."""

    def __init__(self, blocks: list[_Slots], positions: list[tuple[int, int]], chunk: int) -> None:
        self.blocks, self.chunk = blocks, chunk
        self.ix = np.array([i for i, _ in positions])
        self.iy = np.array([j for _, j in positions])
        self.skin = SKIN
        self.updates = 0  # list updates made (chunks computed, retries included)
        self.dropped = 0  # lists (block, update) that left out a robot within the sensing radius (crowd: nearest)

    def positions(self, states: np.ndarray) -> np.ndarray:
        """(robots, 2) positions from a state vector (or (..., robots, 2) from rows of them)."""
        return np.stack([states[..., self.ix], states[..., self.iy]], axis=-1)

    def parameters(self, p: np.ndarray, states: np.ndarray, t: float) -> np.ndarray:
        """``p`` with every block's slots filled from the positions in ``states`` (at time ``t``)."""
        from scipy.spatial import cKDTree

        self.updates += 1
        pos = self.positions(states)
        owners = [b.own for b in self.blocks]
        found = cKDTree(pos).query_ball_point(pos[owners], np.array([b.sensing for b in self.blocks]) + self.skin)
        p = np.array(p, dtype=float)
        for b, near in zip(self.blocks, found):
            near = set(near)
            listed = [k for k, r in enumerate(b.others) if r in near]
            if len(listed) > len(b.params) and b.nearest:  # the K nearest, as a sensor seeing K robots would
                me = pos[b.own]
                ranked = sorted(listed, key=lambda k: float(np.hypot(*(pos[b.others[k]] - me))))
                listed = sorted(ranked[:len(b.params)])
                self.dropped += any(np.hypot(*(pos[b.others[k]] - me)) < b.sensing for k in ranked[len(b.params):])
            if len(listed) > len(b.params):
                raise SlotOverflow(f"block {b.block!r}, variable 'slots': {len(listed)} robots within the sensing "
                                   f"radius + {self.skin:g} m at t={t:.10g}, more than its {len(b.params)} slots "
                                   "(raise robots.conflict.slots)")
            index = listed + [len(b.others)] * (len(b.params) - len(listed))
            p[list(b.params)] = index
        return p

    def accept(self, states: np.ndarray) -> bool:
        """Whether the lists made at ``states[0]`` held over the chunk whose state vectors are
        ``states`` (its steps' starts, then its end): no robot moved more than half the skin,
        counting one more step's displacement for the RK4 stages between the samples. If not,
        the skin grows to cover what was seen (the chunk is then computed again)."""
        pos = self.positions(states)
        step = float(np.max(np.linalg.norm(np.diff(pos, axis=0), axis=-1), initial=0.0))
        moved = float(np.max(np.linalg.norm(pos - pos[0], axis=-1), initial=0.0)) + step
        held = moved <= self.skin / 2
        self.skin = max(SKIN, 2.2 * moved) if held else 2.2 * moved  # the next chunk's, or this one's again
        return held


def has_slots(system) -> bool:
    """Whether ``system`` has conflict blocks with slots (:func:`schedule_for` fills them)."""
    return any(slot_parameter(1) in getattr(getattr(b, "model", None), "params", ()) for b in system.blocks.values())


def schedule_for(system, sym, step: float) -> NeighbourSchedule | None:
    """The schedule of ``system``'s slot conflict blocks (None without any); ``sym`` is its
    :func:`cosim.fused.symbolic_system`. The positions the blocks sense must be states."""
    blocks, positions = [], []

    def robot(block: str, port_x: str, port_y: str) -> int:
        refs = []
        for port in (port_x, port_y):
            src = next((s for i, how, s, _ in system._plans[block] if i == port and how == "block"), None)
            if src is None or f"{src[0]}.{src[1]}" not in sym.states:
                raise ValueError(f"block {block!r}: input {port!r} must be wired to a robot's position state for the "
                                 "neighbour search (conflict slots)")
            refs.append(sym.states.index(f"{src[0]}.{src[1]}"))
        if tuple(refs) not in positions:
            positions.append(tuple(refs))
        return positions.index(tuple(refs))

    for name, blk in system.blocks.items():
        model = getattr(blk, "model", None)
        if model is None or slot_parameter(1) not in model.params:
            continue
        slots = [p for p in model.params if p.startswith("slot_")]
        n = (len(model.inputs) - 4) // 2
        own = robot(name, "x", "y")
        others = tuple(robot(name, f"x_{k}", f"y_{k}") for k in range(1, n + 1))
        params = tuple(sym.params.index(f"{name}.{s}") for s in slots)
        sensing = float(sym.p0[sym.params.index(f"{name}.sensing")])
        nearest = bool(sym.p0[sym.params.index(f"{name}.{CROWD}")])
        blocks.append(_Slots(name, own, others, params, sensing, nearest))
    if not blocks:
        return None
    return NeighbourSchedule(blocks, positions, max(1, int(round(CHUNK_TIME / step))))
