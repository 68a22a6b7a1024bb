"""The antipodal swap (N robots evenly on a circle, each to its antipode) with the HPF conflict
field (cosim.fields.conflict, studies' ``robots:`` section) beside ORCA (``pyrvo``, optimal
reciprocal collision avoidance, holonomic) on the same scenario: same safety radius R, same
maximum speed, same preferred velocity (the point field's normalized guidance), same time step.

    python benchmarks/multirobot.py            # N = 2..32 kinematic DDRs, 2..8 dynamic DDRs
    python benchmarks/multirobot.py --smoke    # N = 2, 4: checks that the script runs
    python benchmarks/multirobot.py --out DIR  # figures and table (default out/multirobot)

Per run: collisions (pairs ever closer than 2R), time until the last robot arrives (within
TOL of its target for good; inf if one never does), minimum separation, total path length,
largest turn rate (max |d heading/dt|: the HPF robots' omega, ORCA's velocity direction), and
wall time per simulated second. Cost per step: the marginal wall time of one fused step
(two run lengths, difference / extra steps, so compilation and set-up cancel).
Ends with one line per figure: ``<figure>: ours <x> vs <baseline> <y> = <ratio>x``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

R, MARGIN, SOURCE, SPEED, SLOW, TOL, STEP = 0.5, 0.25, 1.0, 1.0, 1.0, 0.1, 0.05
CONTACT = 1e-4  # a pair closer than 2R - CONTACT collides (RVO2 works in float32 and keeps contact at 2R)
ORCA_HORIZON = 10.0  # s, the time horizon of RVO2's own Circle example (antipodal swap of 250 agents)
KINEMATIC = {"model": "ddr_kinematic", "parameters": {"r": 1.0, "W": 1.0}, "controller": "sync_kinematic_ddr",
             "controller_parameters": {"K1": 1.0, "K2": 4.0, "r": 1.0, "W": 1.0}}
DYNAMIC = {"model": "ddr_dynamic", "controller": "sync_dynamic_ddr",
           "controller_parameters": {"K1": 4.0, "K2": 4.0, "KD1": 1.0, "KD2": 4.0}}


SMOKE = "--smoke" in sys.argv[1:]


def ring_radius(n: int) -> float:
    """Circle radius: at least 8 m (3 m for --smoke), and 1.5 disk diameters (2a) of arc between neighbours."""
    return max(3.0 if SMOKE else 8.0, 1.5 * n * 2 * (2 * R + MARGIN) / (2 * math.pi))


SENSING, BRAKE, BRAKE_RANGE = 6.0, 1.0, 1.5  # a fixed sensing radius; the yield factor (eq C5) on
ANTIPODAL_SLOTS = 2 if SMOKE else 8  # K, whatever N: the K nearest robots within the sensing radius (crowd: nearest)


def horizon(n: int) -> float:
    """Run length: the straight crossing at full speed plus time for the jam at the centre."""
    return round(2 * ring_radius(n) / SPEED + 20 + n, 0)


def ring(n: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    phi = 2 * np.pi * np.arange(n) / n
    start = radius * np.column_stack([np.cos(phi), np.sin(phi)])
    return start, -start


def hpf_study(n: int, robot: dict, stop: float, slots: bool = True) -> str:
    """The antipodal swap as a study; ``slots``: the neighbour search with K = ANTIPODAL_SLOTS slots
    (used where N - 1 > K; positions only, so not with the dynamic robots' sensed velocities),
    else every robot evaluated (the same field while nobody has more than K robots in range)."""
    conflict = {"R": R, "margin": MARGIN, "sensing": SENSING, "source": SOURCE, "brake": BRAKE,
                "brake_range": BRAKE_RANGE, "velocities": robot is DYNAMIC, "max_speed": SPEED}
    if slots and robot is not DYNAMIC:
        conflict.update(slots=ANTIPODAL_SLOTS, crowd="nearest")
    data = {"name": f"antipodal {n}", "robots": {**robot, "ring": {"count": n, "radius": ring_radius(n)},
                                                 "conflict": conflict,
                                                 "target_field": {"type": "point", "guidance": {
                                                     "mode": "normalized", "scale": SPEED, "radius": SLOW}}},
            "simulation": {"stop_time": stop, "step": STEP, "fused": True}, "outputs": {"plots": []}}
    return yaml.safe_dump(data, sort_keys=False)


FILES_SENSING, SLOTS = 4.0, 6  # the crossing files: local sensing, a neighbour search with 6 slots


def files_study(n: int, slots: int | None, stop: float) -> str:
    """Two files of n/2 kinematic DDRs crossing (one heading +y at x = 4 i, one -y at x = 4 i + 2,
    14 m apart): bounded density, so a robot has a few others within the sensing radius + skin
    whatever N (tests/unit/multirobot/test_neighbour_slots.py runs 12 of them)."""
    members = {}
    for i in range(n // 2):
        members[f"n{i}"] = {"target": [4.0 * i, 7.0], "start": {"x": 4.0 * i, "y": -7.0, "theta": math.pi / 2}}
        members[f"s{i}"] = {"target": [4.0 * i + 2.0, -7.0], "start": {"x": 4.0 * i + 2.0, "y": 7.0, "theta": -math.pi / 2}}
    conflict = {"R": R, "margin": MARGIN, "sensing": FILES_SENSING, "source": 1.0, "max_speed": SPEED,
                **({"slots": slots} if slots else {})}
    data = {"name": f"files {n}", "robots": {**KINEMATIC, "conflict": conflict, "members": members},
            "simulation": {"stop_time": stop, "step": STEP, "fused": True}, "outputs": {"plots": []}}
    return yaml.safe_dump(data, sort_keys=False)


def _system(text: str, name: str):
    from cosim.study.build import build_fields, build_system
    from cosim.study.schema import load_study

    loaded = load_study(text, name)
    return build_system(loaded, "base", build_fields(loaded)).system


def _run(text: str, name: str, stop: float, robots: list[str], warm: bool = False):
    """(frame, positions (T, N, 2), headings (T, N), wall seconds of simulate()); ``warm``: time a
    second run (the step function built, and compiled, by the first)."""
    from cosim.simulate import Settings, simulate

    system = _system(text, f"{name}.yaml")
    if warm:
        simulate(system, Settings(stop_time=stop, step=STEP, fused=True))
    t0 = time.perf_counter()
    result = simulate(system, Settings(stop_time=stop, step=STEP, fused=True))
    wall = time.perf_counter() - t0
    if result.stopped:
        raise RuntimeError(f"{name}: {result.stopped}")
    f = result.frame
    p = np.stack([f[[f"{r}.x", f"{r}.y"]].to_numpy() for r in robots], axis=1)
    return f, p, np.stack([f[f"{r}.theta"].to_numpy() for r in robots], axis=1), wall


def _simulate(n: int, robot: dict, stop: float, slots: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(time, positions (T, N, 2), headings (T, N), wall seconds of simulate(), set-up included)."""
    f, p, heading, wall = _run(hpf_study(n, robot, stop, slots), f"antipodal_{n}", stop,
                               [f"robot{k}" for k in range(1, n + 1)])
    return f["time"].to_numpy(), p, heading, wall


def orca(n: int, stop: float, jitter: float = 1e-4) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """ORCA (pyrvo) agents of radius R and max speed SPEED, sensing as ours (the K = ANTIPODAL_SLOTS
    nearest within SENSING: RVO2's neighborDist, maxNeighbors), preferred velocity = the point field's
    normalized guidance toward each target; ``jitter``: each preferred velocity perturbed by up to
    ``jitter`` m/s in a random direction every step (seeded); RVO2's own examples use 1e-4 "to avoid
    deadlocks due to perfect symmetry". Returns (time, positions, velocity headings, wall seconds)."""
    import pyrvo

    rng = np.random.default_rng(0)
    start, target = ring(n, ring_radius(n))
    t0 = time.perf_counter()
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(STEP)
    sim.set_agent_defaults(SENSING, ANTIPODAL_SLOTS, ORCA_HORIZON, ORCA_HORIZON, R, SPEED, (0.0, 0.0))
    for p in start:
        sim.add_agent(tuple(p))
    steps = int(round(stop / STEP))
    pos = np.empty((steps + 1, n, 2))
    head = np.empty((steps + 1, n))
    pos[0] = start
    head[0] = np.arctan2(-start[:, 1], -start[:, 0])
    for k in range(1, steps + 1):
        for i in range(n):
            q = sim.get_agent_position(i)
            d = target[i] - np.array([q.x, q.y])
            rho = float(np.hypot(*d))
            pref = SPEED * d / math.sqrt(rho ** 2 + 1e-24) * rho / math.sqrt(rho ** 2 + SLOW ** 2)
            if jitter:
                a, r = rng.uniform(0, 2 * math.pi), rng.uniform(0, jitter)
                pref = pref + r * np.array([math.cos(a), math.sin(a)])
            sim.set_agent_pref_velocity(i, (float(pref[0]), float(pref[1])))
        sim.do_step()
        for i in range(n):
            q, v = sim.get_agent_position(i), sim.get_agent_velocity(i)
            pos[k, i] = q.x, q.y
            head[k, i] = math.atan2(v.y, v.x) if math.hypot(v.x, v.y) > 1e-3 else head[k - 1, i]
    wall = time.perf_counter() - t0
    return np.arange(steps + 1) * STEP, pos, head, wall


def metrics(t: np.ndarray, p: np.ndarray, heading: np.ndarray, target: np.ndarray, wall: float) -> dict:
    n = p.shape[1]
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) + np.eye(n) * 1e9
    err = np.linalg.norm(p - target[None], axis=-1)
    arrive = []
    for i in range(n):
        out = np.flatnonzero(err[:, i] > TOL)
        arrive.append(math.inf if len(out) and out[-1] == len(t) - 1 else float(t[out[-1] + 1] if len(out) else 0.0))
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading, axis=0)))) / np.diff(t)[:, None]
    return {"collisions": int(np.triu(d.min(axis=0) < 2 * R - CONTACT, 1).sum()), "last_arrival": max(arrive),
            "arrived": int(np.isfinite(arrive).sum()), "min_separation": float(d.min()),
            "path_length": float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum()),
            "max_turn_rate": float(turn.max()), "wall_per_sim_s": wall / float(t[-1])}


def step_runner(n: int, robot: dict | None, steps: int, text: str | None = None, compiled: bool = False,
                slots: bool = True):
    """(a callable running ``steps`` fused steps, CasADi instructions of one step): the fused step
    function (cosim.fused.fused_step, one RK4 step of the whole closed loop) under a mapaccum;
    set-up and compilation happen here, outside any timing. ``text``: a study instead of the
    antipodal swap (the slots as filled at its start); ``compiled``: the mapaccum as C (as a run
    with conflict slots uses it)."""
    from cosim.fused import compile_function, fused_step

    step = fused_step(_system(text or hpf_study(n, robot, 1.0, slots), f"step_{n}.yaml"), STEP)
    fun = step.function
    run = fun.mapaccum("run", steps)
    run = compile_function(run) if compiled else run
    args = [np.concatenate([step.sym.x0, step.sym.d0]), np.arange(steps)[None, :] * STEP,
            *[np.zeros((fun.size1_in(i), 1)) for i in (2, 3, 4)], step.sym.p0]
    return (lambda: run(*args)), int(fun.n_instructions())


def best_per_step(runners: list, steps: int, repeats: int = 3) -> list[float]:
    """Wall seconds per step of each runner, best of ``repeats``, the runners timed in turn (so a
    load change on the shared machine hits all of them alike)."""
    best = [math.inf] * len(runners)
    for _ in range(repeats):
        for k, run in enumerate(runners):
            t0 = time.perf_counter()
            run()
            best[k] = min(best[k], time.perf_counter() - t0)
    return [b / steps for b in best]


def step_cost(n: int, robot: dict | None, steps: int, text: str | None = None,
              compiled: bool = False, slots: bool = True) -> tuple[float, int]:
    """(wall seconds per fused step, instructions) of :func:`step_runner`, best of three."""
    run, instructions = step_runner(n, robot, steps, text, compiled, slots)
    return best_per_step([run], steps)[0], instructions


def files_run(n: int, slots: int | None, stop: float) -> dict:
    """The crossing files simulated: collisions, arrivals, min separation, wall per step (set-up
    excluded; the neighbour search's list updates included)."""
    names = [f"{a}{i}" for i in range(n // 2) for a in "ns"]
    f, p, heading, wall = _run(files_study(n, slots, stop), f"files_{n}", stop, names, warm=True)
    target = np.array([[float(r[1:]) * 4.0 + (2.0 if r[0] == "s" else 0.0), 7.0 if r[0] == "n" else -7.0] for r in names])
    m = metrics(f["time"].to_numpy(), p, heading, target, wall)
    return {**m, "wall_per_step": wall / (len(f) - 1), "frame": f}


def exponent(ns: list[int], costs: list[float], every_n: bool = False) -> float:
    """Slope of log(cost) against log(N), least squares over N >= 4 (N = 2 is mostly overhead;
    ``every_n``: over all the N given)."""
    keep = [k for k, n in enumerate(ns) if n >= 4] if len(ns) > 2 and not every_n else list(range(len(ns)))
    return float(np.polyfit(np.log(np.array(ns)[keep]), np.log(np.array(costs)[keep]), 1)[0])


def figures(out: Path, runs: dict, costs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    shown = [n for n in (8, 32) if ("kinematic", n) in runs] or [max(n for k, n in runs if k == "kinematic")]
    fig, axes = plt.subplots(len(shown), 2, figsize=(10, 5 * len(shown)), squeeze=False)
    for row, n in zip(axes, shown):
        for ax, (label, key) in zip(row, (("HPF conflict field, kinematic DDRs", "kinematic"), ("ORCA (pyrvo), jitter 0.1", "orca"))):
            t, p, _, m = runs[(key, n)]
            colors = plt.cm.hsv(np.linspace(0, 1, n, endpoint=False))
            k = int(np.argmin((np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) + np.eye(n) * 1e9).min(axis=(1, 2))))
            for i in range(n):
                ax.plot(p[:, i, 0], p[:, i, 1], lw=0.8, color=colors[i])
                ax.add_patch(Circle(tuple(p[k, i]), R, color=colors[i], alpha=0.35, lw=0))
            ax.set(aspect="equal", title=f"{label}, N = {n}\nmin separation {m['min_separation']:.2f} m (2R = {2 * R:g}), "
                   f"last arrival {m['last_arrival']:.1f} s", xlabel="x [m]", ylabel="y [m]")
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "antipodal_trajectories.png", dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, style in (("kinematic", "o-"), ("dynamic", "s-")):
        ns = sorted(n for k, n in costs if k == key)
        if ns:
            c = np.array([costs[(key, n)] for n in ns]) * 1e6
            ax.loglog(ns, c, style, label=f"antipodal swap, {key} DDRs, every robot evaluated")
    for key, style, label in (("antipodal_c", "D-", f"antipodal swap, {ANTIPODAL_SLOTS} slots (C)"),
                              ("antipodal_vm", "d--", f"antipodal swap, {ANTIPODAL_SLOTS} slots (VM)"),
                              ("every", "x:", "antipodal swap, every robot evaluated (VM, timed in turn)"),
                              ("files", "^-", "files crossing, every robot evaluated"),
                              ("files_slots", "v-", f"files crossing, {SLOTS} slots (neighbour search)")):
        ns = sorted(n for k, n in costs if k == key)
        if ns:
            ax.loglog(ns, np.array([costs[(key, n)] for n in ns]) * 1e6, style, label=label)
    ns = sorted(n for k, n in costs if k == "kinematic")
    c0 = costs[("kinematic", ns[0])] * 1e6
    ax.loglog(ns, [c0 * n / ns[0] for n in ns], "k:", label="linear in N")
    ax.loglog(ns, [c0 * (n / ns[0]) ** 2 for n in ns], "k--", lw=0.8, label="quadratic in N")
    ticks = sorted({n for _, n in costs})
    ax.set_xticks(ticks, [str(n) for n in ticks])
    ax.minorticks_off()
    ax.set(xlabel="robots N", ylabel="wall time per step [us]", title="cost per fused step (marginal)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "step_cost.png", dpi=100)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="N = 2, 4 only, short runs")
    ap.add_argument("--out", default="out/multirobot", help="folder for the figures and table")
    ap.add_argument("--force", action="store_true", help="replace --out even if this toolkit did not write it")
    args = ap.parse_args()
    from cosim.outdir import check_folder, output_folder

    check_folder(args.out, force=args.force)
    kin = [2, 4] if args.smoke else [2, 4, 8, 16, 32]  # --smoke: small ring, short runs
    extra = [] if args.smoke else [64]  # ours (slots) and ORCA only: every robot's step takes minutes to build
    dyn = [2] if args.smoke else [2, 4, 8]
    runs: dict = {}
    costs: dict = {}
    rows = []
    with threadpool_limits(1):
        steps = 50 if args.smoke else 500
        for key, robot, ns in (("kinematic", KINEMATIC, kin + extra), ("dynamic", DYNAMIC, dyn)):
            for n in ns:
                stop = 8.0 if args.smoke else horizon(n)
                t, p, h, wall = _simulate(n, robot, stop)
                m = metrics(t, p, h, ring(n, ring_radius(n))[1], wall)
                runs[(key, n)] = (t, p, h, m)
                slotted = key == "kinematic" and n - 1 > ANTIPODAL_SLOTS
                # the baseline: every robot evaluated (the all-SX step in CasADi's VM, as a run without slots uses it)
                if n not in extra:
                    costs[(key, n)], instructions = step_cost(n, robot, steps, slots=False)
                rows.append({"method": f"HPF {key}" + (" slots" if slotted else ""), "N": n, **m,
                             "step_cost_us": math.nan if slotted else costs[(key, n)] * 1e6,
                             "instructions": 0 if slotted else instructions})
                if slotted and n not in extra:  # the same field, every robot evaluated (same outcome while <= K in range)
                    t, p, h, wall = _simulate(n, robot, stop, slots=False)
                    runs[("every", n)] = (t, p, h, metrics(t, p, h, ring(n, ring_radius(n))[1], wall))
                    rows.append({"method": "HPF kin., every", "N": n, **runs[("every", n)][3],
                                 "step_cost_us": costs[(key, n)] * 1e6, "instructions": instructions})
                if key == "kinematic":
                    for label, jitter in (("ORCA jitter 1e-4", 1e-4), ("ORCA jitter 0.1", 0.1)):
                        t, p, h, wall = orca(n, stop, jitter=jitter)
                        m = metrics(t, p, h, ring(n, ring_radius(n))[1], wall)
                        runs[("orca", n)] = (t, p, h, m)  # the last one (jitter 0.1) is the baseline shown
                        rows.append({"method": label, "N": n, **m, "step_cost_us": wall / (len(t) - 1) * 1e6,
                                     "instructions": 0})
        # the cost per step where the slots are used (N - 1 > K): ours (C, as a run uses it, and the VM) and the
        # same field with every robot evaluated (VM; N <= 32: beyond, its step takes minutes to build), timed in turn
        for n in ([4, 12] if args.smoke else [16, 24, 32, 48, 64]):  # --smoke: far apart, so noise cannot flip the fit
            runners = [step_runner(n, KINEMATIC, steps, compiled=not args.smoke)[0], step_runner(n, KINEMATIC, steps)[0]]
            if n <= 32:
                every, costs[("every_instructions", n)] = step_runner(n, KINEMATIC, steps, slots=False)
                runners.append(every)
            timed = best_per_step(runners, steps, repeats=3 if args.smoke else 7)
            costs[("antipodal_c", n)], costs[("antipodal_vm", n)] = timed[:2]
            if n <= 32:
                costs[("every", n)] = timed[2]
        for r in rows:
            if r["method"] == "HPF kinematic slots":
                r["step_cost_us"] = costs[("antipodal_c", r["N"])] * 1e6
        files = {}
        for n in kin + extra:  # 64: the slots only
            stop, slots = (8.0 if args.smoke else 26.0), min(SLOTS, n - 1)
            steps = 50 if args.smoke else 500
            costs[("files_slots_c", n)], _ = step_cost(n, None, steps, files_study(n, slots, 1.0), compiled=not args.smoke)
            files[n] = {"slots": files_run(n, slots, stop)}
            if n in kin:
                costs[("files", n)], _ = step_cost(n, None, steps, files_study(n, None, 1.0))
                costs[("files_slots", n)], _ = step_cost(n, None, steps, files_study(n, slots, 1.0))
                files[n]["all"] = files_run(n, None, stop)
                files[n]["same"] = all(np.array_equal(files[n]["all"]["frame"][c].to_numpy(),
                                                      files[n]["slots"]["frame"][c].to_numpy())
                                       for c in files[n]["all"]["frame"].columns if not c.endswith(".nearest"))
    import pandas as pd

    out = Path(args.out)
    with output_folder(out, force=args.force) as tmp:
        pd.DataFrame(rows).to_csv(tmp / "antipodal.csv", index=False)
        figures(tmp, runs, costs)
    print(f"{'method':<17}{'N':>4}{'coll.':>6}{'arrived':>8}{'last arr. s':>12}{'min sep m':>10}{'path m':>9}"
          f"{'turn rad/s':>11}{'wall/sim s':>11}{'step us':>9}{'instr.':>8}")
    for r in rows:
        print(f"{r['method']:<17}{r['N']:>4}{r['collisions']:>6}{r['arrived']:>5}/{r['N']:<2}{r['last_arrival']:>12.1f}"
              f"{r['min_separation']:>10.3f}{r['path_length']:>9.1f}{r['max_turn_rate']:>11.1f}{r['wall_per_sim_s']:>11.4f}"
              f"{r['step_cost_us']:>9.1f}{r['instructions'] or '':>8}")
    print(f"figures and table: {out}/antipodal_trajectories.png, step_cost.png, antipodal.csv")
    big = max(kin)
    print(f"cost per fused step against N (us, marginal): antipodal swap and crossing files (sensing {FILES_SENSING:g} m) "
          f"with every robot evaluated (VM), files with {SLOTS} slots (VM, and C as a run uses it); the files runs:")
    print(f"{'N':>4}{'antip., all':>12}{'files, all':>11}{'slots VM':>10}{'slots C':>9}{'coll.':>6}{'arrived':>9}"
          f"{'min sep m':>10}{'wall/step us':>13}{'all: wall/step':>15}{'= all-pairs':>12}")
    for n in sorted(files):
        r, a = files[n]["slots"], files[n].get("all")
        cell = (lambda key: f"{costs[(key, n)] * 1e6:.1f}" if (key, n) in costs else "-")
        every = f"{a['wall_per_step'] * 1e6:.1f}" if a else "-"
        print(f"{n:>4}{cell('kinematic'):>12}{cell('files'):>11}{cell('files_slots'):>10}{cell('files_slots_c'):>9}"
              f"{r['collisions']:>6}{r['arrived']:>6}/{n:<2}{r['min_separation']:>10.3f}{r['wall_per_step'] * 1e6:>13.1f}"
              f"{every:>15}{str(files[n].get('same', '-')):>12}")
    anti = sorted(n for k, n in costs if k == "antipodal_c")  # where the slots are used (N - 1 > K)
    print(f"antipodal swap, cost per fused step [us] (sensing {SENSING:g} m, {ANTIPODAL_SLOTS} slots where N - 1 > "
          f"{ANTIPODAL_SLOTS}; every robot: the same field, all N - 1 others evaluated, VM):")
    print(f"{'N':>4}{'slots C':>10}{'slots VM':>10}{'every, VM':>11}{'every: instr.':>15}")
    instr = {r["N"]: r["instructions"] for r in rows if r["method"] in ("HPF kinematic", "HPF kin., every")}
    instr.update({n: v for (k, n), v in costs.items() if k == "every_instructions"})
    for n in anti:
        cell = (lambda key: f"{costs[(key, n)] * 1e6:.1f}" if (key, n) in costs else "-")
        print(f"{n:>4}{cell('antipodal_c'):>10}{cell('antipodal_vm'):>10}{cell('every'):>11}{instr.get(n, '-'):>15}")
    slot_ns = [n for n in sorted(files) if n - 1 > SLOTS]  # where the slots are used (N - 1 > K)
    every = sorted(n for k, n in costs if k == "every")
    fit = (lambda key, ns: exponent(ns, [costs[(key, n)] for n in ns], every_n=True))
    e_every = fit("every", every)
    for label, key in (("C" if not SMOKE else "VM (--smoke: not compiled)", "antipodal_c"), ("VM", "antipodal_vm")):
        for ns in sorted({tuple(n for n in anti if n in every), tuple(anti)}):
            print(f"cost per step exponent (antipodal swap, {ANTIPODAL_SLOTS} slots, {label}, N = {ns[0]}..{ns[-1]}): ours "
                  f"{fit(key, ns):.3g} vs every robot evaluated (VM, N = {every[0]}..{every[-1]}) {e_every:.3g} = "
                  f"{fit(key, ns) / e_every:.3g}x")
    fits = (("files crossing, slots, C", "files_slots_c", slot_ns), ("files crossing, every robot, VM", "files", kin),
            ("antipodal swap, every robot, VM", "kinematic", kin))
    for label, key, ns in fits:
        if len(ns) >= 2:
            e = exponent(ns, [costs[(key, n)] for n in ns])
            print(f"cost per step exponent ({label}, N = {ns[0]}..{ns[-1]}): ours {e:.3g} vs quadratic 2.0 = {e / 2.0:.3g}x")
    bf = files[big]
    print(f"files crossing N={big} wall time per step, run end to end [us]: ours (slots) "
          f"{bf['slots']['wall_per_step'] * 1e6:.4g} vs every robot {bf['all']['wall_per_step'] * 1e6:.4g} "
          f"= {bf['slots']['wall_per_step'] / bf['all']['wall_per_step']:.3g}x")
    ours, base = runs[("kinematic", big)][3], runs[("orca", big)][3]
    orca_step = next(r["step_cost_us"] for r in rows if r["method"] == "ORCA jitter 0.1" and r["N"] == big)
    for label, a, b in (("time until the last robot arrives [s]", ours["last_arrival"], base["last_arrival"]),
                        ("minimum separation [m]", ours["min_separation"], base["min_separation"]),
                        ("total path length [m]", ours["path_length"], base["path_length"]),
                        ("largest turn rate [rad/s]", ours["max_turn_rate"], base["max_turn_rate"]),
                        ("wall time per simulated second, set-up included [s]", ours["wall_per_sim_s"], base["wall_per_sim_s"]),
                        ("wall time per step [us]", costs[("antipodal_c" if ("antipodal_c", big) in costs else "kinematic", big)] * 1e6,
                         orca_step)):  # ours: as the run uses it (C with slots)
        print(f"antipodal N={big} {label}: ours {a:.4g} vs ORCA (jitter 0.1) {b:.4g} = {a / b if b else math.inf:.3g}x")
    if ("every", big) in runs:
        ev = runs[("every", big)][3]
        print(f"antipodal N={big} wall time per simulated second, set-up included [s]: ours ({ANTIPODAL_SLOTS} slots) "
              f"{ours['wall_per_sim_s']:.4g} vs every robot evaluated {ev['wall_per_sim_s']:.4g} = "
              f"{ours['wall_per_sim_s'] / ev['wall_per_sim_s']:.3g}x")
    if ("every", big) in costs:
        print(f"antipodal N={big} wall time per step [us]: ours ({ANTIPODAL_SLOTS} slots, {'VM' if SMOKE else 'C'}) {costs[('antipodal_c', big)] * 1e6:.4g} "
              f"vs every robot evaluated (VM) {costs[('every', big)] * 1e6:.4g} = "
              f"{costs[('antipodal_c', big)] / costs[('every', big)]:.3g}x")
    small, large = instr[kin[0]], instr[big]
    linear = big / kin[0]
    print(f"step instructions growth N={kin[0]}->{big} (kinematic, every robot evaluated): ours {large / small:.3g} vs "
          f"linear {linear:.3g} = {large / small / linear:.3g}x")
    growth = costs[("kinematic", big)] / costs[("kinematic", kin[0])]
    print(f"step time growth N={kin[0]}->{big} (kinematic, every robot evaluated): ours {growth:.3g} vs linear "
          f"{linear:.3g} = {growth / linear:.3g}x")


if __name__ == "__main__":
    main()
