"""Files that appear whole or not at all: written under a temporary name beside their
place, renamed onto it when complete (``os.replace``, atomic on one file system)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

TEMPORARY = ".*.tmp*"
"""A glob that matches the temporary names (left behind only by a killed process)."""


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A fresh temporary path beside ``path``, with the same suffix (so writers that go by
    the suffix, ffmpeg or np.savez, treat it alike), to write in the block.  It is renamed
    onto ``path`` when the block ends and removed when the block raises."""
    path = Path(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}",
                                dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
