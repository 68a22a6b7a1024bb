"""``cosim field FIELD.yaml --out DIR``: solve a field file, write V.npy, path.csv and
field.png, and print the solve time and residual. DIR is written as a whole through
:func:`cosim.outdir.output_folder` (replaced only if an earlier run wrote it, or with --force)."""

from __future__ import annotations

import argparse
import pathlib
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("field", type=pathlib.Path, help="field YAML file (or a study file with a field: section)")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="output folder (default: out/<file name>)")
    parser.add_argument("--no-plot", action="store_true", help="skip field.png")
    parser.add_argument("--force", action="store_true",
                        help="replace the --out folder even if it was not written by hpf-cosim (never a file)")


def run(args: argparse.Namespace) -> int:
    from cosim.outdir import OutputError, check_folder, output_folder

    from .block import load_field
    from .errors import FieldError
    from cosim.examples import find

    args.field = find(args.field)  # grid fields compile the solver kernels in solve(), announced there
    if args.out is None:
        args.out = pathlib.Path("out") / args.field.stem
    try:
        check_folder(args.out, getattr(args, "force", False))
        field = load_field(args.field)
        with output_folder(args.out, getattr(args, "force", False)) as tmp:
            written = _solve_and_write(field, tmp, args.no_plot)
    except (FieldError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if written:
        print(f"wrote {', '.join(sorted(written))} to {args.out}")
    else:
        print(f"wrote no files to {args.out}: an analytic field without a start has no V.npy or path.csv, "
              "and --no-plot skips field.png")
    return 0


def _solve_and_write(field, out: pathlib.Path, no_plot: bool) -> list[str]:
    """Write V.npy, path.csv and field.png (as they apply) into ``out``; return their names."""
    import numpy as np
    import pandas as pd

    from .path import gradient_path

    written = []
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
        np.save(out / "V.npy", sol.V)
        written.append("V.npy")
    else:
        print(f"{field.name}: analytic field ({field.spec.type}); nothing to solve")
    path = None
    if field.start is not None:
        path = gradient_path(field)
        reached = field.target is not None and np.linalg.norm(path[-1] - field.target) < 1e-12
        print(f"gradient path (eq 2): {len(path)} points, length {np.linalg.norm(np.diff(path, axis=0), axis=1).sum():.3f}, "
              f"{'reaches the target' if reached else 'does not reach the target'}")
        pd.DataFrame(path, columns=["x", "y"]).to_csv(out / "path.csv", index=False)
        written.append("path.csv")
    if not no_plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from .plot import plot_field

        ax = plot_field(field, path=path)
        ax.figure.savefig(out / "field.png", dpi=130, bbox_inches="tight", format="png")
        plt.close(ax.figure)
        written.append("field.png")
    return written
