"""A run's values applied to the base study's data, which is then validated as a study.

``controller.K1`` is ``blocks.controller.parameters.K1``. A value is set where the study
defines it and also in every variant that redefines it (a variant's ``parameters``/``start``
entry, or its own copy of a signal), so that a swept value reaches every simulated variant.
"""

from __future__ import annotations

import copy
from typing import Any, Iterable

from cosim.study.loader import format_path
from cosim.study.schema import LoadedStudy, StudyConfig, _all_errors
from pydantic import ValidationError

from cosim.sweep.spec import SEED_STRIDE, RunPoint, Sweep

NOISE_TYPES = ("uniform_noise", "gaussian_noise")


def full_path(key: str, data: dict) -> tuple[str, ...]:
    """The study path a sweep key names (``block.parameter`` -> blocks.block.parameters.parameter)."""
    parts = tuple(key.split("."))
    blocks = data.get("blocks") or {}
    if len(parts) == 2 and parts[0] in blocks:
        return ("blocks", parts[0], "parameters", parts[1])
    return parts


def _set(node: Any, path: tuple[str, ...], value: Any) -> bool:
    """Set ``node[path] = value`` if every parent exists (the last key may be new)."""
    for p in path[:-1]:
        if not isinstance(node, dict) or not isinstance(node.get(p), dict):
            return False
        node = node[p]
    if not isinstance(node, dict):
        return False
    node[path[-1]] = value
    return True


def apply_value(data: dict, key: str, value: Any) -> None:
    """Set one swept value in the study data (and in the variants that redefine it)."""
    path = full_path(key, data)
    found = False
    if path[0] == "blocks" and len(path) == 4 and path[2] in ("parameters", "start"):
        if path[1] in (data.get("blocks") or {}):
            blk = data["blocks"][path[1]]
            blk.setdefault(path[2], {})
            found = _set(data, path, value)
        for v in (data.get("variants") or {}).values():
            ref = f"{path[1]}.{path[3]}"
            if isinstance(v, dict) and ref in (v.get(path[2]) or {}):
                v[path[2]][ref] = value
                found = True
    elif path[0] == "signals" and len(path) >= 3:
        if path[1] in (data.get("signals") or {}):
            found = _set(data, path, value)
        for v in (data.get("variants") or {}).values():
            sig = ((v or {}).get("signals") or {}).get(path[1]) if isinstance(v, dict) else None
            if isinstance(sig, dict):
                found = _set(sig, path[2:], value) or found
    elif path[0] in ("simulation",) or path[0] == "variants":
        found = _set(data, path, value)
    if not found:
        raise KeyError(f"sweep key {key!r} ({format_path(path)}) is not in the study")


def noise_signals(data: dict, variants: Iterable[str] | None) -> list[str]:
    """Names of the noise signals of the study and of the given variants, in order."""
    names = [n for n, s in (data.get("signals") or {}).items() if isinstance(s, dict) and s.get("type") in NOISE_TYPES]
    for vname, v in (data.get("variants") or {}).items():
        if variants is not None and vname not in variants:
            continue
        for n, s in ((v or {}).get("signals") or {}).items():
            if isinstance(s, dict) and s.get("type") in NOISE_TYPES and n not in names:
                names.append(n)
    return names


def run_values(sweep: Sweep, point: RunPoint) -> list[tuple[str, Any]]:
    """The run's values as sweep keys, with the seed given to each swept noise signal."""
    values = list(point.values)
    if point.seed is not None:
        names = sweep.noise_signals()
        if names is None:
            names = noise_signals(sweep.study_data, sweep.variants)
        values += [(f"signals.{n}.seed", point.seed + k * SEED_STRIDE) for k, n in enumerate(names)]
    return values


def run_study_data(sweep: Sweep, point: RunPoint) -> dict:
    """The base study's data with the run's values set (a deep copy)."""
    data = copy.deepcopy(sweep.study_data)
    for key, value in run_values(sweep, point):
        apply_value(data, key, value)
    if sweep.variants is not None:  # only the chosen variants, and the checks on them
        keep = set(sweep.variants)
        data["variants"] = {k: v for k, v in (data.get("variants") or {}).items() if k in keep}
        data["checks"] = [c for c in data.get("checks") or [] if set(check_variants(c)) <= keep]
        figures = (data.get("outputs") or {}).get("figures")
        if isinstance(figures, dict):  # paper figures of the dropped variants (a sweep draws its own plots)
            shown = keep | {"base"}
            data["outputs"]["figures"] = {k: f for k, f in figures.items()
                                          if not isinstance(f, dict) or (f.get("variant", "base") in shown
                                                                         and set(f.get("variants") or []) <= shown)}
    return data


def check_variants(check: dict) -> list[str]:
    m = check.get("measure") or {}
    if m.get("type") == "ratio":
        return [m.get("numerator", "base"), m.get("denominator", "base")]
    return [m.get("variant", "base")]


def loaded_study(sweep: Sweep, data: dict) -> LoadedStudy:
    """Validate ``data`` as a study (errors name the base study's file and line)."""
    try:
        config = StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise _all_errors(exc, data, sweep.study_marks, sweep.source) from None
    return LoadedStudy(config=config, source=sweep.source, base=sweep.base, marks=sweep.study_marks)


def check_keys(sweep: Sweep) -> None:
    """Every swept key and noise signal exists in the study (a StudyError naming the sweep key)."""
    data = copy.deepcopy(sweep.study_data)
    for key in sweep.swept_keys():
        try:
            apply_value(data, key, 0.0)
        except KeyError as exc:
            raise sweep.error(("sweep", "grid" if key in sweep.file.sweep.grid else "random", key), exc.args[0]) from None
    known = noise_signals(sweep.study_data, None)
    for name in sweep.noise_signals() or []:
        if name not in known:
            raise sweep.error(("sweep", "seeds", "signals"), f"no noise signal {name!r} in the study; noise signals: {', '.join(known) or 'none'}")
    for v in sweep.variants or []:
        if v != "base" and v not in (sweep.study_data.get("variants") or {}):
            raise sweep.error(("variants",), f"unknown variant {v!r}; the study has: base, {', '.join(sweep.study_data.get('variants') or {})}")
