"""Atomic file writes: write a temporary file in the target folder, then ``os.replace`` it."""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
import tempfile
from typing import Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()


def temporary_sibling(path: str | Path) -> Path:
    """Create an empty hidden temporary file next to ``path`` and return its path.

    The file is created in the folder of ``path`` (so a later ``os.replace`` onto ``path`` is
    atomic) with the permissions a plain ``open(path, 'w')`` would give it.

    Raises
    ------
    OSError
        When the folder does not exist or is not writable.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', suffix='.tmp', dir=path.parent)
    os.close(fd)
    os.chmod(tmp, _FILE_MODE)
    return Path(tmp)


def remove_quietly(path: str | Path) -> None:
    """Delete ``path`` if it exists; never raises for a missing file."""
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    Examples
    --------
    >>> with atomic_path('out.npy') as tmp:        # doctest: +SKIP
    ...     np.save(open(tmp, 'wb'), array)
    """
    tmp = temporary_sibling(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        remove_quietly(tmp)
        raise
