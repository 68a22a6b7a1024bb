"""``python -m cosim.demo --out DIR``: the README's demo.

Runs the paper's study 7.2 (kinematic FSR tracking the centerline field) end to
end and writes results and plots into DIR. Until the study runner lands this
closes the loop directly from the registered models.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np


def _closed_loop(stop: float, dt: float) -> np.ndarray:
    import cosim.models

    plant, ctrl = cosim.models.get("fsr_kinematic"), cosim.models.get("sync_kinematic_fsr")
    x = ca.SX.sym("x", 3)
    gx, gy = 1.0, -x[1]  # centerline guidance of paper 7.2 (figure 22): along +x, back to y = 0
    u = ctrl.h([], ca.vertcat(x, gx, gy), ca.DM([1.0, 4.0, 1.0, 1.0, 1e-6]))
    xdot = plant.f(x, u[:2], plant.p0)
    f = ca.Function("f", [x], [xdot])
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    step = ca.Function("step", [x], [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    n = int(round(stop / dt))
    traj = step.mapaccum(n)(ca.DM([0.0, -1.0, np.pi / 2]))
    return np.column_stack([np.array([0.0, -1.0, np.pi / 2]), np.array(traj)]).T


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cosim.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dt, stop = 0.01, 10.0
    traj = _closed_loop(stop, dt)
    t = np.arange(len(traj)) * dt
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=args.out.parent, prefix=f".{args.out.name}-"))
    np.savetxt(tmp / "results.csv", np.column_stack([t, traj]), delimiter=",",
               header="time,robot.x,robot.y,robot.theta", comments="")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(traj[:, 0], traj[:, 1])
    a1.set(xlabel="x [m]", ylabel="y [m]", title="FSR tracking the centerline field (paper 7.2)")
    a2.plot(t, traj[:, 0], label="x")
    a2.plot(t, traj[:, 1], label="y")
    a2.set(xlabel="time [s]", title="x and y against time")
    a2.legend()
    fig.tight_layout()
    fig.savefig(tmp / "trajectory.png", dpi=120)
    if args.out.exists():
        shutil.rmtree(args.out)
    os.replace(tmp, args.out)
    print(f"final y = {traj[-1, 1]:.2e} (tracks the centerline); plots in {args.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
