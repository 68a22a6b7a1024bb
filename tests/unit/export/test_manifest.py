"""The committed fmus/manifest.json is what ``cosim build-fmus`` builds on this checkout: every entry
(models, the centerline field, every study loop, in every flavour) is rebuilt and its hashes compared.

Only modelDescription.xml and sources/ enter the hashes, so the binaries are not compiled here (compiling
is 86 % of a full build's CPU time: 46 s of 54 s measured); the CasADi and fmpy versions that write those
files are pinned in pyproject.toml.  Grid fields embed a sparse-LU solution, whose last bits depend on the
BLAS kernels OpenBLAS picks for the CPU (measured: the 7.4 and 7.10 fields differ between its Haswell,
SkylakeX and Sandybridge kernels; Zen gives Haswell's), so the build runs in a fresh process with the
reference kernel, ``OPENBLAS_CORETYPE=Haswell`` (AVX2), as ``cosim build-fmus`` does."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

from cosim.export.build_command import REFERENCE_BLAS

ROOT = Path(__file__).parents[3]

BUILD = """
import json, sys
from pathlib import Path
import cosim.export.c_fmu as c_fmu
from cosim.export.build_command import build_all
c_fmu.compile_shared = lambda workdir, sources, output: b""  # not hashed
manifest, failures = build_all(Path(sys.argv[1]), Path(sys.argv[2]), lambda line: None)
print(json.dumps({"manifest": manifest, "failures": [str(f) for f in failures]}))
"""


def test_the_committed_manifest_is_what_a_full_build_writes(tmp_path):
    env = {**os.environ, **REFERENCE_BLAS}
    out = subprocess.run([sys.executable, "-c", BUILD, str(tmp_path / "fmus"), str(ROOT / "studies")], env=env,
                         capture_output=True, text=True, timeout=600, check=True)
    built = json.loads(out.stdout.strip().splitlines()[-1])
    manifest = built["manifest"]
    committed = json.loads((ROOT / "fmus" / "manifest.json").read_text())
    assert built["failures"] == []
    differ = sorted(k for k in set(manifest) | set(committed) if manifest.get(k) != committed.get(k))
    assert differ == [], (f"{len(differ)} of {len(committed)} entries differ from fmus/manifest.json: {differ}; "
                          f"rebuild with `make fmus` (casadi {version('casadi')}, fmpy {version('fmpy')})")
    assert len(manifest) == 67 and "fmi2_cs/tour.fmu" in manifest and "fmi3_me/prop5_uniform_field.fmu" in manifest


def test_the_blas_kernel_is_what_moves_a_grid_field(tmp_path):
    """Why the build pins the kernel: the 7.10 field's V is not the same bits under two OpenBLAS kernels."""
    probe = ("import hashlib, numpy as np; from cosim.fields import load_field; "
             f"print(hashlib.sha256(load_field({str(ROOT / 'studies/fields/cluttered_7_10.yaml')!r}).solution.V.tobytes()).hexdigest())")
    digests = {core: subprocess.run([sys.executable, "-c", probe], env={**os.environ, "OPENBLAS_CORETYPE": core},
                                    capture_output=True, text=True, timeout=300, check=True).stdout.split()[-1]
               for core in ("Haswell", "Sandybridge")}
    assert digests["Haswell"] != digests["Sandybridge"]  # measured: they differ in the last bits
