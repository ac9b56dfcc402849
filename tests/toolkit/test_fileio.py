"""Atomic writes: the old file survives a failed write, no temporary file is left behind."""

import json

import numpy as np
import pytest

from toolkit.errors import ToolkitError
from toolkit.fileio import atomic_write, atomic_write_text, json_default, write_json


def test_a_write_creates_parent_folders_and_replaces_the_file(tmp_path):
    path = tmp_path / "a" / "b" / "out.txt"
    atomic_write_text(path, "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two"
    assert [p.name for p in path.parent.iterdir()] == ["out.txt"]


def test_a_failing_writer_leaves_the_old_file_and_no_temporary_file(tmp_path):
    path = tmp_path / "keep.txt"
    atomic_write_text(path, "old")

    def half_then_fail(f):
        f.write(b"new but not fin")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(path, half_then_fail)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_a_directory_is_not_overwritten(tmp_path):
    with pytest.raises(ToolkitError, match="directory"):
        atomic_write_text(tmp_path, "x")


def test_numpy_values_are_written_as_json_numbers_and_lists(tmp_path):
    data = {"a": np.float64(1.5), "b": np.arange(3), "c": np.int32(4), "d": [np.bool_(True)]}
    path = write_json(tmp_path / "r.json", data)
    assert json.loads(path.read_text()) == {"a": 1.5, "b": [0, 1, 2], "c": 4, "d": [True]}
    with pytest.raises(TypeError, match="not JSON serialisable"):
        json_default(object())
