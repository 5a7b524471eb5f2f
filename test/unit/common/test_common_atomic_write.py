"""Atomic writes: the target holds the old content or the new, and no temporary file stays."""

import os

import pytest

from online_behavior_selection.common.atomic_write import (
    atomic_output,
    atomic_write_bytes,
    atomic_write_text,
)


class InjectedError(RuntimeError):
    pass


def test_write_creates_the_directory_and_an_ordinary_file(tmp_path):
    path = tmp_path / "a" / "b" / "r.txt"
    atomic_write_text(path, "one\n")
    assert path.read_text() == "one\n"
    assert path.stat().st_mode & 0o777 == 0o644  # not mkstemp's 0600
    assert os.listdir(path.parent) == ["r.txt"]


def test_a_failed_rename_keeps_the_old_content_and_leaves_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "r.bin"
    atomic_write_bytes(path, b"old")

    def failing_replace(a, b):
        raise InjectedError()

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(InjectedError):
        atomic_write_bytes(path, b"new")
    monkeypatch.undo()
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["r.bin"]


def test_atomic_output_keeps_the_suffix_and_discards_a_failed_write(tmp_path):
    path = tmp_path / "patch.png"
    with atomic_output(path, suffix=".png") as tmp:
        assert tmp.endswith(".png") and os.path.dirname(tmp) == str(tmp_path)
        assert not path.exists()  # nothing under the target's name until complete
        with open(tmp, "w") as f:
            f.write("first")
    assert path.read_text() == "first"
    with pytest.raises(InjectedError), atomic_output(path, suffix=".png") as tmp:
        with open(tmp, "w") as f:
            f.write("half")
        raise InjectedError()
    assert path.read_text() == "first"
    assert os.listdir(tmp_path) == ["patch.png"]


def test_atomic_output_copes_with_a_writer_that_removed_its_file(tmp_path):
    # a writer that fails after deleting its own output must not hide its error behind ours
    with pytest.raises(InjectedError), atomic_output(tmp_path / "x") as tmp:
        os.unlink(tmp)
        raise InjectedError()
    assert os.listdir(tmp_path) == []


def test_a_missing_directory_is_an_error_unless_asked_for(tmp_path):
    with pytest.raises(FileNotFoundError), atomic_output(tmp_path / "no" / "x"):
        pass
    with atomic_output(tmp_path / "yes" / "x", make_parents=True) as tmp:
        open(tmp, "w").close()
    assert (tmp_path / "yes" / "x").exists()
