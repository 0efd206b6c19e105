"""File modes of what we write through temporary files.

``tempfile.mkdtemp`` and ``mkstemp`` create owner-only folders and files (0700, 0600), and
renaming them into place keeps that mode: an OUTDIR, a baked frame or a cache entry would
be unreadable by the rest of a studio (the farm's user, the next artist). They get the mode
an ordinary ``mkdir`` or ``open`` would have given instead: 0777 or 0666 less the umask.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    try:  # Linux: read it without changing it
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def make_shareable(path: str | Path) -> None:
    """Give ``path`` (a folder from ``mkdtemp`` or a file from ``mkstemp``) the mode
    ``mkdir`` / ``open`` would have: 0777 / 0666 less the process's umask."""
    path = Path(path)
    base = 0o777 if path.is_dir() else 0o666
    os.chmod(path, base & ~_umask())


@contextmanager
def replacing(path: Path, prefix: str, suffix: str) -> Iterator[Path]:
    """A temporary file beside ``path`` to write to; when the block ends it gets the
    ordinary mode (:func:`make_shareable`) and atomically replaces ``path``, and on any
    error it is removed, so readers never see a partial file."""
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        make_shareable(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
