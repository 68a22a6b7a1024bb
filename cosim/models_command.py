"""``cosim models``: list the registered models with their paper equations."""

from __future__ import annotations

import argparse

import cosim.models


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", nargs="?", help="show one model's variables")


def run(args: argparse.Namespace) -> int:
    if args.name is None:
        rows = cosim.models.table()
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['kind']:<10}  eq {r['equations']:<14}  {r['description']}")
        return 0
    m = cosim.models.get(args.name)
    print(f"{m.name}: {m.description} Paper eq {', '.join(m.equations)}.")
    for v in m.variables.values():
        out = " (output)" if v.causality == "state" and v.name in m.outputs else ""
        print(f"  {v.causality:<9} {v.name:<14} start={v.start:<8g} [{v.unit}] {v.description}{out}")
    for note in m.notes:
        print(f"  note: {note}")
    return 0
