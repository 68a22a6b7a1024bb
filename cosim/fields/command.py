"""``cosim field FIELD.yaml --out DIR``: solve a field file, write V.npy, path.csv and
field.png, and print the solve time and residual."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import tempfile


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("field", type=pathlib.Path, help="field YAML file (or a study file with a field: section)")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="output directory")
    parser.add_argument("--no-plot", action="store_true", help="skip field.png")


def _atomic(path: pathlib.Path, write) -> None:
    """Write through a temporary file in the same directory, then rename."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(pathlib.Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import pandas as pd

    from .block import load_field
    from .errors import FieldError
    from .path import gradient_path

    try:
        field = load_field(args.field)
    except FieldError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    sol = field.solution
    if sol is not None:
        info = sol.info
        extra = f", {sol.outer_iterations} fixed-point iterations, switch residual {sol.switch_residual:.2e}" \
            if sol.spec.method == "directional" else ""
        print(f"{field.name}: {sol.spec.method} on {sol.workspace.nx}x{sol.workspace.ny} cells, "
              f"solve time {info.seconds:.4f} s ({info.method}, {info.iterations} iterations), "
              f"relative residual {info.residual:.2e}{extra}")
        if info.note:
            print(f"note: {info.note}")
        _atomic(args.out / "V.npy", lambda p: np.save(p, sol.V))
    else:
        print(f"{field.name}: analytic field ({field.spec.type}); nothing to solve")
    path = None
    if field.start is not None:
        path = gradient_path(field)
        reached = field.target is not None and np.linalg.norm(path[-1] - field.target) < 1e-12
        print(f"gradient path (eq 2): {len(path)} points, length {np.linalg.norm(np.diff(path, axis=0), axis=1).sum():.3f}, "
              f"{'reaches the target' if reached else 'does not reach the target'}")
        _atomic(args.out / "path.csv", lambda p: pd.DataFrame(path, columns=["x", "y"]).to_csv(p, index=False))
    if not args.no_plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from .plot import plot_field

        ax = plot_field(field, path=path)
        _atomic(args.out / "field.png", lambda p: ax.figure.savefig(p, dpi=130, bbox_inches="tight", format="png"))
        plt.close(ax.figure)
    print(f"wrote {', '.join(sorted(f.name for f in args.out.iterdir() if f.name in ('V.npy', 'path.csv', 'field.png')))} to {args.out}")
    return 0
