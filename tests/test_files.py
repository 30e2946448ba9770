"""One file written as one step: replication.files.write_atomic and write_json."""

import json
import os

import pytest

from replication.files import json_text, write_atomic, write_json


def test_write_atomic_replaces_the_file_with_plain_permissions(tmp_path):
    path = tmp_path / "result.json"
    path.write_text("old\n")
    assert write_json(path, {"b": 1, "a": [1.5, "x"]}) == path
    assert path.read_text() == '{\n "a": [\n  1.5,\n  "x"\n ],\n "b": 1\n}\n' == json_text({"a": [1.5, "x"], "b": 1})
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    write_atomic(path, b"\x00bytes")
    assert path.read_bytes() == b"\x00bytes"
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]  # no temporary file left


def test_a_failed_write_leaves_the_old_file_and_no_temporary_one(tmp_path, monkeypatch):
    path = tmp_path / "result.json"
    path.write_text("old\n")
    with pytest.raises(ValueError):
        write_json(path, {"x": float("nan")})  # the package's results refuse NaN

    def interrupted(src, dst):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(os, "replace", interrupted)
        with pytest.raises(KeyboardInterrupt):
            write_atomic(path, "new\n")
    assert path.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["result.json"]
    write_json(path, {"x": float("nan")}, allow_nan=True)  # a benchmark table may hold one
    assert json.loads(path.read_text())["x"] != json.loads(path.read_text())["x"]
