"""Archives are byte-for-byte reproducible and never left half-written."""

from __future__ import annotations

import zipfile

import pytest

from cosim.export.archive import content_token, guid, write_archive


def test_same_entries_give_the_same_bytes_in_any_order(tmp_path):
    a = write_archive(tmp_path / "a.fmu", {"b.txt": b"2", "a/x.txt": b"1"})
    b = write_archive(tmp_path / "b.fmu", {"a/x.txt": b"1", "b.txt": b"2"})
    assert a.read_bytes() == b.read_bytes()
    with zipfile.ZipFile(a) as zf:
        assert zf.namelist() == ["a/x.txt", "b.txt"] and zf.read("b.txt") == b"2"


def test_failed_write_leaves_neither_file_nor_temporary(tmp_path):
    target = tmp_path / "m.fmu"
    target.write_bytes(b"old")
    with pytest.raises(TypeError):
        write_archive(target, {"a.txt": b"1", "b.txt": object()})
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["m.fmu"]


def test_token_depends_on_content_only():
    token = content_token({"a": b"1", "b": b"2"})
    assert token == content_token({"b": b"2", "a": b"1"}) != content_token({"a": b"1", "b": b"3"})
    assert len(guid(token)) == 38 and guid(token).startswith("{")
