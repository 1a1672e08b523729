"""The sweep's files are written as rl-io writes them: synced, renamed, folder synced."""

import os

import pytest

from rl_driving import sweep


def test_the_file_and_then_its_folder_are_synced_and_no_temporary_file_stays(tmp_path, monkeypatch):
    target = tmp_path / "results.json"
    target.write_text("old")
    synced = []
    real_fsync = os.fsync

    def recording_fsync(fd):
        # What was synced, by inode: the temporary file keeps its inode through the rename.
        synced.append(os.fstat(fd).st_ino)
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", recording_fsync)
    sweep._write_atomic(target, "new\n")
    assert target.read_text() == "new\n"
    assert synced[0] == target.stat().st_ino
    if os.name == "posix":
        assert synced[1:] == [tmp_path.stat().st_ino]
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_a_failed_write_keeps_the_old_file_and_removes_the_temporary_one(tmp_path, monkeypatch):
    target = tmp_path / "table.md"
    target.write_text("old")

    def failing_fsync(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="No space left"):
        sweep._write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]
