"""Modes of what we write through temporary files (usdgarment/_files.py)."""

import os
import stat
import tempfile

import pytest

from usdgarment._files import make_shareable, replacing


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002])
def test_temporary_files_and_folders_get_the_mode_of_mkdir_and_open(tmp_path, mask):
    previous = os.umask(mask)
    try:
        folder = tempfile.mkdtemp(dir=tmp_path)
        fd, file = tempfile.mkstemp(dir=tmp_path)
        os.close(fd)
        assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700  # what tempfile gives
        make_shareable(folder)
        make_shareable(file)
        os.mkdir(tmp_path / "plain")
        (tmp_path / "plain.txt").write_text("")
        assert stat.S_IMODE(os.stat(folder).st_mode) == 0o777 & ~mask
        assert stat.S_IMODE(os.stat(file).st_mode) == 0o666 & ~mask
        assert stat.S_IMODE(os.stat(folder).st_mode) == stat.S_IMODE(
            os.stat(tmp_path / "plain").st_mode
        )
        assert stat.S_IMODE(os.stat(file).st_mode) == stat.S_IMODE(
            os.stat(tmp_path / "plain.txt").st_mode
        )
    finally:
        os.umask(previous)


def test_replacing_swaps_the_file_in_whole_or_not_at_all(tmp_path):
    """What a baked frame and a cache entry are written through: the finished file
    replaces the old one with the ordinary mode; a failure leaves the old one and no
    temporary file."""
    target = tmp_path / "frame.usdc"
    target.write_text("old")
    with pytest.raises(RuntimeError), replacing(target, ".frame.", ".usdc") as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old" and sorted(tmp_path.iterdir()) == [target]
    with replacing(target, ".frame.", ".usdc") as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("new")
    assert target.read_text() == "new" and sorted(tmp_path.iterdir()) == [target]
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~mask
