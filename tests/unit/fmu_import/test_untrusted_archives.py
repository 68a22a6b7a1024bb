"""Untrusted FMU archives (issue 10): checked before extraction, every failure an FMUError naming
the file, a study exits 2 with one line, no temporary folder left."""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path

import fmpy
import pytest

from cosim.blocks.base import RunInfo
from cosim.blocks.fmu_api import FMUError
from cosim.blocks.fmu_block import FMUBlock
from cosim.blocks.untrusted_fmu import FMUArchiveError, check_archive, extract_archive
from cosim.cli import main


def rewrite(src: Path, dst: Path, change=None, extra: dict | None = None, drop=()) -> Path:
    """``src`` repacked at ``dst`` with ``change(name, data) -> data`` applied, entries added, dropped."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if any(info.filename.startswith(d) for d in drop):
                continue
            data = zin.read(info)
            zout.writestr(info, change(info.filename, data) if change else data)
        for name, data in (extra or {}).items():
            if isinstance(data, zipfile.ZipInfo):
                zout.writestr(data, b"target")
            else:
                zout.writestr(name, data)
    return dst


def description(fn):
    return lambda name, data: fn(data) if name == "modelDescription.xml" else data


def symlink_entry(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info


CASES = {
    "not a zip": (None, "not a zip archive"),
    "malformed XML": (dict(change=description(lambda d: d[: len(d) // 2])), "is not well-formed XML"),
    "not a model description": (dict(change=description(lambda d: b"<html><body/></html>")),
                                "not an FMI model description (root element <html>"),
    "external entity": (dict(change=description(lambda d: b'<?xml version="1.0"?>\n<!DOCTYPE x [<!ENTITY e SYSTEM '
                                                b'"file:///etc/passwd">]>\n' + d.split(b"?>", 1)[1])),
                        "declares a DTD or entities"),
    "FMI 1.0": (dict(change=description(lambda d: d.replace(b'fmiVersion="2.0"', b'fmiVersion="1.0"'))),
                "FMI 1.0 is not supported (expected 2.0 or 3.0)"),
    "missing binary": (dict(drop=("binaries/",)), f"no binary for this platform ({fmpy.platform}"),
    "foreign binary": (dict(drop=("binaries/",), extra={"binaries/win64/dahlquist.dll": b"MZ"}),
                       "the FMU has win64"),
    "absolute path": (dict(extra={"/etc/evil": b"x"}), "entry '/etc/evil' has an absolute path"),
    "dot-dot": (dict(extra={"resources/../../evil": b"x"}), "has a '..' component"),
    "symlink": (dict(extra={"resources/link": symlink_entry("resources/link")}), "is a symbolic link"),
    "no description": (dict(drop=("modelDescription.xml",)), "no modelDescription.xml"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_each_bad_archive_is_an_fmu_error_naming_file_and_problem(fmus, tmp_path, private_tmp, case):
    how, words = CASES[case]
    bad = tmp_path / "bad.fmu"
    if how is None:
        bad.write_text("hello, not a zip")
    else:
        rewrite(fmus["dahlquist"], bad, **how)
    with pytest.raises(FMUArchiveError) as info:
        FMUBlock("plant", bad).initialize(RunInfo(t0=0.0, stop_time=1.0, step=0.1))
    assert isinstance(info.value, FMUError) and str(info.value).startswith(f"FMU {str(bad.resolve())!r}: ")
    assert words in str(info.value), str(info.value)
    import gc

    from cosim.blocks import fmu_block

    del info  # its traceback holds the block
    fmu_block._load.cache_clear()  # an archive that did extract (binary problems) is cached for reuse:
    gc.collect()  # its folder goes with its last reference (and at exit)
    assert list(private_tmp.iterdir()) == []  # nothing left
    assert not Path("/etc/evil").exists()


def test_size_and_count_limits_are_configurable(fmus, tmp_path, private_tmp, monkeypatch):
    bomb = rewrite(fmus["dahlquist"], tmp_path / "bomb.fmu", extra={"resources/zeros": b"\0" * (4 << 20)})
    assert bomb.stat().st_size < 100_000  # 4 MiB of zeros compress to a few kB
    monkeypatch.setenv("COSIM_FMU_MAX_BYTES", str(1 << 20))
    with pytest.raises(FMUArchiveError, match=r"more than 1048576 bytes uncompressed \(\$COSIM_FMU_MAX_BYTES\)"):
        check_archive(bomb)
    monkeypatch.setenv("COSIM_FMU_MAX_BYTES", str(1 << 30))
    check_archive(bomb)
    with zipfile.ZipFile(fmus["dahlquist"]) as zf:
        n = len(zf.infolist())
    monkeypatch.setenv("COSIM_FMU_MAX_FILES", str(n - 1))
    with pytest.raises(FMUArchiveError, match=rf"{n} entries, more than {n - 1} \(\$COSIM_FMU_MAX_FILES\)"):
        check_archive(fmus["dahlquist"])
    assert list(private_tmp.iterdir()) == []


def test_a_lying_size_cannot_extract_more(fmus, tmp_path, private_tmp):
    """A member whose header declares fewer bytes than it holds is cut at (and fails its CRC at) the
    declared size: the size limit bounds what is written."""
    src = rewrite(fmus["dahlquist"], tmp_path / "big.fmu", extra={"resources/data": b"a" * 100_000})
    raw = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as zf:
        info = zf.getinfo("resources/data")
    # patch the declared uncompressed size (central directory and local header) to 10 bytes
    for at in [i for i in range(len(raw) - 4) if raw[i:i + 4] in (b"PK\x01\x02", b"PK\x03\x04")]:
        kind = raw[at:at + 4]
        off = 24 if kind == b"PK\x01\x02" else 22
        name_at = 46 if kind == b"PK\x01\x02" else 30
        if raw[name_at + at:name_at + at + len(info.filename)] == info.filename.encode():
            raw[at + off:at + off + 4] = (10).to_bytes(4, "little")
    bad = tmp_path / "liar.fmu"
    bad.write_bytes(bytes(raw))
    with pytest.raises(FMUArchiveError, match="cannot extract"):
        extract_archive(bad)
    assert list(private_tmp.iterdir()) == []


def test_a_good_archive_extracts_and_its_folder_goes_with_it(fmus, private_tmp):
    folder = extract_archive(fmus["dahlquist"])
    assert Path(folder).parent == private_tmp and (Path(folder) / "modelDescription.xml").is_file()
    binary = Path(folder) / "binaries" / fmpy.platform / f"dahlquist{fmpy.sharedLibraryExtension}"
    assert binary.is_file() and stat.S_IMODE(binary.stat().st_mode) == 0o700


def test_a_bad_fmu_in_a_study_exits_2_with_one_line(fmus, tmp_path, capsys):
    bad = rewrite(fmus["dahlquist"], tmp_path / "plant.fmu", drop=("binaries/",))
    study = tmp_path / "s.yaml"
    study.write_text("name: s\nblocks:\n  plant:\n    fmu: plant.fmu\nsimulation: {stop_time: 1.0, step: 0.1, fused: false}\n")
    assert main(["run", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {study}:3: blocks.plant: FMU {str(bad.resolve())!r}: no binary"), err
    assert not (tmp_path / "out").exists()
