"""Modes of what we write through temporary files (usdgarment/_files.py)."""

import os
import stat
import tempfile

import pytest

from usdgarment._files import make_shareable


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
