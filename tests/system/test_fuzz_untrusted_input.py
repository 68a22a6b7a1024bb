"""Property-based fuzzing of untrusted input (issue 10, hypothesis): every paper study with a key
deleted, a value of another type or a junk key inserted; malformed field files; malformed FMU
archives (truncated, model description mutated). Each outcome is a clean user error (the
exceptions the CLI reports as one `error:` line, exit 2) or a clean success: no other exception
(a traceback), no hang (a per-example alarm), nothing written outside the temporary folder.

Examples are derandomized (the same in every CI run); ``COSIM_FUZZ_EXAMPLES=200`` explores more."""

from __future__ import annotations

import copy
import os
import shutil
import signal
import subprocess
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from cosim.cli import user_errors

ROOT = Path(__file__).resolve().parents[2]
STUDIES = sorted(p for p in (ROOT / "studies" / "paper").glob("*.yaml") if "sweep" not in p.name)
FIELDS = sorted((ROOT / "studies" / "fields").glob("*.yaml"))
EXAMPLES = int(os.environ.get("COSIM_FUZZ_EXAMPLES", "3"))
LIMIT_S = 60  # per example: a hang fails the test
FUZZ = settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
JUNK = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20),
                 st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                 st.sampled_from(["20", "yes", "1e400", "../../etc/passwd", "x" * 2000, "-" * 500 + "1"]),
                 st.lists(st.integers(-3, 3), max_size=3), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


OUTCOMES: list[str] = []  # per example: "ok" or the user error's type (to see what a run explored)


class Hang(Exception):
    pass


def _alarm(*_):
    raise Hang(f"an example took more than {LIMIT_S} s")


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """cwd, temporary files and caches in ``tmp_path``; the repository must be unchanged after."""
    before = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True,
                            text=True).stdout
    for name in ("TMPDIR", "COSIM_CACHE", "XDG_CACHE_HOME", "MPLCONFIGDIR"):
        (tmp_path / name).mkdir()
        monkeypatch.setenv(name, str(tmp_path / name))
    monkeypatch.setattr("tempfile.tempdir", None)
    monkeypatch.chdir(tmp_path)
    shutil.copytree(ROOT / "studies" / "fields", tmp_path / "fields")
    (tmp_path / "paper").mkdir()
    old = signal.signal(signal.SIGALRM, _alarm)
    yield tmp_path
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)
    after = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True,
                           text=True).stdout
    assert after == before, "the fuzzed runs wrote into the repository"


def _paths(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


def _at(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutations(draw, doc):
    """``doc`` with one key deleted, one value replaced by junk of another type, or a junk key added."""
    doc = copy.deepcopy(doc)
    path = draw(st.sampled_from(list(_paths(doc))))
    kind = draw(st.sampled_from(["delete", "retype", "insert"]))
    parent = _at(doc, path[:-1])
    if kind == "delete":
        del parent[path[-1]]
    elif kind == "retype":
        parent[path[-1]] = draw(JUNK)
    else:
        target = _at(doc, path) if isinstance(_at(doc, path), dict) else parent
        if isinstance(target, dict):
            target[draw(st.text(min_size=1, max_size=10))] = draw(JUNK)
        else:
            target.append(draw(JUNK))
    return doc, path, kind


def _clean(call):
    """Run ``call``: a user error or success is clean; anything else fails the test (a traceback)."""
    signal.alarm(LIMIT_S)
    try:
        call()
        OUTCOMES.append("ok")
    except user_errors() as exc:
        OUTCOMES.append(type(exc).__name__)
    finally:
        signal.alarm(0)


def _run_study(path: Path) -> None:
    from cosim.study.run import run_study
    from cosim.study.schema import load_study

    run_study(load_study(path), None)


@pytest.mark.parametrize("study", STUDIES, ids=lambda p: p.stem)
def test_mutated_paper_studies_fail_cleanly_or_run(study, sandbox):
    original = yaml.safe_load(study.read_text())

    @FUZZ
    @given(mutations(original))
    def check(mutated):
        doc, path, kind = mutated
        sim = doc.get("simulation") if isinstance(doc, dict) else None
        if isinstance(sim, dict) and path[:2] != ("simulation", "stop_time"):
            sim["stop_time"] = 2 * sim["step"] if isinstance(sim.get("step"), float) else 0.05  # a tiny run
            sim.pop("quick", None)
        target = sandbox / "paper" / study.name
        target.write_text(yaml.safe_dump(doc, allow_unicode=True))
        _clean(lambda: _run_study(target))

    check()


@pytest.mark.parametrize("field", FIELDS, ids=lambda p: p.stem)
def test_mutated_field_files_fail_cleanly_or_validate(field, sandbox):
    """Field files are validated (dry: grids are not solved); the analytic ones are built too."""
    from cosim.fields.block import load_field, parse_field_spec
    from cosim.study.loader import load_yaml, read_source

    original = yaml.safe_load(field.read_text())

    @FUZZ
    @given(mutations(original))
    def check(mutated):
        doc, _, _ = mutated
        target = sandbox / "fields" / field.name
        target.write_text(yaml.safe_dump(doc, allow_unicode=True))

        def validate():
            data, marks = load_yaml(read_source(target, "field file"), str(target))
            spec = parse_field_spec(data, str(target), marks)
            if getattr(spec, "type", "grid") != "grid":
                load_field(target)

        _clean(validate)

    check()


@pytest.fixture(scope="module")
def hazard_fmu(tmp_path_factory) -> Path:
    import importlib.util

    spec = importlib.util.spec_from_file_location("fmus_src_build", ROOT / "tests" / "fmus_src" / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_fmu("hazard", tmp_path_factory.mktemp("fuzz_fmu"))


@st.composite
def archive_mutations(draw, description: bytes):
    """("truncate", n) or ("xml", new modelDescription.xml bytes) with one element or attribute
    deleted or set to junk."""
    if draw(st.booleans()):
        return "truncate", draw(st.integers(0, 4000))
    root = ET.fromstring(description)
    elements = list(root.iter())
    element = draw(st.sampled_from(elements))
    if element.attrib and draw(st.booleans()):
        key = draw(st.sampled_from(sorted(element.attrib)))
        if draw(st.booleans()):
            del element.attrib[key]
        else:
            element.attrib[key] = draw(st.sampled_from(["", "-1", "1e400", "nan", "99999999999", "true", "x" * 300]))
    else:
        parent = next((p for p in elements if element in list(p)), None)
        if parent is not None:
            parent.remove(element)
    return "xml", ET.tostring(root)


def test_malformed_fmu_archives_fail_cleanly_or_run(hazard_fmu, sandbox):
    from cosim.blocks.base import RunInfo
    from cosim.blocks.fmu_block import FMUBlock

    with zipfile.ZipFile(hazard_fmu) as zf:
        description = zf.read("modelDescription.xml")
    raw = hazard_fmu.read_bytes()

    @settings(FUZZ, max_examples=4 * EXAMPLES)
    @given(archive_mutations(description))
    def check(mutation):
        kind, value = mutation
        target = sandbox / "bad.fmu"
        if kind == "truncate":
            target.write_bytes(raw[:value])
        else:
            with zipfile.ZipFile(hazard_fmu) as zin, zipfile.ZipFile(target, "w") as zout:
                for info in zin.infolist():
                    zout.writestr(info, value if info.filename == "modelDescription.xml" else zin.read(info))

        def run():
            block = FMUBlock("plant", target, isolation="process", call_timeout=10)
            state = block.initialize(RunInfo(0.0, 0.2, 0.1))
            try:
                for k in range(2):
                    block.advance(0.1 * k, 0.1, state, block.input_defaults())
                    block.outputs_at(0.1 * (k + 1), state, block.input_defaults())
            finally:
                block.terminate(state)

        _clean(run)

    check()
