"""Every Python code block of README.md and studies/examples/README.md runs as written.

Each block runs in a fresh namespace in a temporary working folder that holds what the README's
shell lines before it produce: ``studies/`` (the repository's), ``fmus/`` (this session's
``cosim build-fmus``) and ``robot.fmu`` (``cosim export ddr_kinematic --fmi 2 --kind cs --out
robot.fmu``). Shown outputs are checked where they are deterministic: an expression statement
whose trailing comment is a Python literal (``inside.any()   # False``) must evaluate to it, and a
```` ```text ```` block right after a Python block is that block's expected stdout. A block that
defines ``test_*`` functions (the pytest example) has each of them called.
"""

from __future__ import annotations

import ast
import contextlib
import io
import os
import re
import shutil
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[2]
DOCS = ("README.md", "studies/examples/README.md")
FENCE = re.compile(r"^```(\w*)\s*\n(.*?)^```\s*$", re.S | re.M)


def _blocks() -> list[tuple[str, int, str, str | None]]:
    """(document, line, code, expected stdout or None) of every Python block."""
    found = []
    for doc in DOCS:
        text = (ROOT / doc).read_text(encoding="utf-8")
        fences = list(FENCE.finditer(text))
        for i, m in enumerate(fences):
            if m.group(1) != "python":
                continue
            after = fences[i + 1] if i + 1 < len(fences) else None
            shown = (after.group(2) if after is not None and after.group(1) == "text"
                     and not text[m.end():after.start()].strip() else None)
            found.append((doc, text.count("\n", 0, m.start()) + 1, m.group(2), shown))
    return found


BLOCKS = _blocks()


def test_the_readmes_have_python_blocks():
    assert len(BLOCKS) >= 8  # README.md has 8 today; a broken fence pattern would find none


def _literal_claims(code: str) -> list[tuple[int, str, object]]:
    """(line, expression, value) for each expression statement followed by ``# <literal>``."""
    lines = code.splitlines()
    claims = []
    for node in ast.parse(code).body:
        if not isinstance(node, ast.Expr) or node.lineno != node.end_lineno:
            continue
        line = lines[node.lineno - 1]
        comment = line[node.end_col_offset:].strip()
        if not comment.startswith("#"):
            continue
        try:
            value = ast.literal_eval(comment[1:].strip())
        except (ValueError, SyntaxError):
            continue  # prose, not a shown value
        claims.append((node.lineno, ast.get_source_segment(code, node), value))
    return claims


def test_literal_comments_are_recognised():
    code = "x = 1\nx + 1   # 2\nx   # the value of x\nprint(x)\n"
    assert _literal_claims(code) == [(2, "x + 1", 2)]


@pytest.fixture
def workdir(tmp_path, built, build, monkeypatch):
    (tmp_path / "studies").symlink_to(ROOT / "studies")
    (tmp_path / "fmus").symlink_to(build[0])
    shutil.copy(built("ddr_kinematic", "fmi2_cs"), tmp_path / "robot.fmu")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("doc,line,code,shown", BLOCKS, ids=[f"{d}:{n}" for d, n, _, _ in BLOCKS])
def test_block_runs_as_written(doc, line, code, shown, workdir):
    namespace: dict[str, object] = {"__name__": f"readme_block_{line}"}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"{doc}:{line}", "exec"), namespace)
        for name, fn in list(namespace.items()):
            if name.startswith("test_") and callable(fn):
                fn()
    for lineno, expr, value in _literal_claims(code):
        got = eval(compile(expr, f"{doc}:{line + lineno}", "eval"), namespace)
        assert got == value, f"{doc}:{line + lineno}: {expr} is {got!r}, the README shows {value!r}"
    if shown is not None:
        assert out.getvalue().split() == shown.split(), f"{doc}:{line}: printed {out.getvalue()!r}"
    assert not any(Path(workdir).glob("*.cosim-tmp-*")), "a block left a temporary folder behind"
    os.chdir(ROOT)
