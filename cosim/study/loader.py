"""Safe YAML loading that remembers where every value came from.

    data, marks = load_yaml(text, "study.yaml")
    marks[("blocks", "robot", "model")]   # -> (line, column), 1-based

Only plain YAML types are built (``yaml.SafeLoader``); duplicate keys are an error.
"""

from __future__ import annotations

from typing import Any

import yaml

Path_ = tuple[Any, ...]
Marks = dict[Path_, tuple[int, int]]


class StudyError(ValueError):
    """Invalid study input: names the file, the line and the key path (``cosim run`` exits 2)."""

    def __init__(self, source: str, line: int | None, path: Path_, message: str) -> None:
        self.source, self.line, self.path, self.message = source, line, tuple(path), message
        where = f"{source}:{line}" if line else source
        key = format_path(path)
        super().__init__(f"{where}: {key + ': ' if key else ''}{message}")


def format_path(path: Path_) -> str:
    """``("blocks", "robot", 0)`` -> ``blocks.robot[0]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def load_yaml(text: str, source: str) -> tuple[Any, Marks]:
    """Parse ``text`` safely; return the data and the (line, column) of every key path."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        marks: Marks = {}
        data = _build(loader, node, (), marks, source) if node is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise StudyError(source, mark.line + 1 if mark else None, (), f"invalid YAML: {exc.problem}") from None
    finally:
        loader.dispose()
    return data, marks


def _build(loader: yaml.SafeLoader, node: yaml.Node, path: Path_, marks: Marks, source: str) -> Any:
    marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                raise StudyError(source, key_node.start_mark.line + 1, path + (str(key),),
                                 f"keys must be strings, got {key!r} (YAML reads yes/no/on/off as booleans: quote it)")
            if key in out:
                raise StudyError(source, key_node.start_mark.line + 1, path + (key,), "duplicate key")
            out[key] = _build(loader, value_node, path + (key,), marks, source)
            marks[path + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(loader, item, path + (i,), marks, source) for i, item in enumerate(node.value)]
    return loader.construct_object(node, deep=True)


def line_of(marks: Marks, path: Path_) -> int | None:
    """Line of the longest prefix of ``path`` that has a mark."""
    for n in range(len(path), -1, -1):
        if tuple(path[:n]) in marks:
            return marks[tuple(path[:n])][0]
    return None


def data_path(loc: tuple, data: Any) -> Path_:
    """pydantic's error location without its union tags and validator names: the keys and
    indices of ``loc`` that are present in ``data``."""
    path: list[Any] = []
    node = data
    for part in loc:
        if isinstance(node, dict) and part in node:
            path.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            path.append(part)
            node = node[part]
    return tuple(path)
