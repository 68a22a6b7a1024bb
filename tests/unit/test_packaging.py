"""Packaging: the model library imports as hpf_models, never as a collidable top-level `models`."""

import pathlib
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_every_cosim_subpackage_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "cosim").rglob("__init__.py")}
    assert found - listed == set(), f"add these to [tool.setuptools] packages: {sorted(found - listed)}"
    assert "hpf_models" in listed


def test_a_models_py_in_the_working_folder_changes_nothing(tmp_path):
    (tmp_path / "models.py").write_text("raise RuntimeError('the user models.py was imported')\n")
    code = "import cosim.models as m; print(len(m.names())); print(m.get('ddr_kinematic').name)"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    count, name = out.stdout.split()
    assert name == "ddr_kinematic"
    assert int(count) >= 8


def _lock() -> dict[str, str]:
    from packaging.utils import canonicalize_name

    pins = {}
    for line in (ROOT / ".ci" / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, sep, version = line.partition("==")
            assert sep and version, f".ci/constraints.txt: {line!r} is not name==version"
            pins[canonicalize_name(name)] = version
    return pins


def test_the_lock_pins_every_declared_dependency_within_its_range():
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = project["dependencies"] + [r for extra in project["optional-dependencies"].values() for r in extra]
    pins = _lock()
    for text in declared:
        req = Requirement(text)
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} is declared in pyproject.toml but not locked: run `make lock`"
        assert req.specifier.contains(pins[name], prereleases=True), \
            f"the lock's {req.name}=={pins[name]} is outside pyproject's {req.specifier}"


def test_this_environment_was_installed_from_the_lock():
    """`make test` / CI install with the lock; a stale environment says how to refresh it."""
    from importlib.metadata import distributions

    from packaging.utils import canonicalize_name

    installed = {canonicalize_name(d.metadata["Name"]): d.version for d in distributions()}
    differ = {n: (installed[n], v) for n, v in _lock().items() if n in installed and installed[n] != v}
    assert not differ, f"installed != .ci/constraints.txt for {differ}: run `make install` (it re-installs with the lock)"
