"""The one atomic writer: complete files or none, a unique temporary name per writer."""

import os

import pytest

from xauv_mj.experiments import files


def test_write_is_complete_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "log.npz"
    files.atomic_write_bytes(target, b"abc")
    assert target.read_bytes() == b"abc"
    assert os.stat(target).st_mode & 0o777 == 0o644  # readable by everyone, unlike mkstemp's 0o600
    assert [p.name for p in tmp_path.iterdir()] == ["log.npz"]


def test_two_writers_of_one_target_get_different_temporaries(tmp_path):
    target = tmp_path / "figure.png"
    with files.atomic_path(target) as first, files.atomic_path(target) as second:
        assert first != second and first.parent == second.parent == tmp_path
        assert first.suffix == ".png"  # savefig and the video writer pick the format from it
        first.write_bytes(b"1")
        second.write_bytes(b"2")
    assert target.read_bytes() == b"1"  # the last to finish wins, whole
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]


def test_a_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "REPORT.md"
    files.atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), files.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["REPORT.md"]


def test_unwritable_folder_is_named(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="cannot be created|not a writable folder"):
        files.ensure_writable_dir(blocker / "sub")
