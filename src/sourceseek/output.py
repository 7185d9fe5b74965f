"""Writing results safely: every file appears whole or not at all, and a command checks all its
output paths before it starts work, so that a refusal writes nothing.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import SourceseekError


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed onto ``path`` when the block ends
    without an error (an interrupted write leaves no truncated file behind, only nothing).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_with(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` on a temporary path and rename it onto ``path`` when it succeeds."""
    with atomic_path(path) as tmp:
        write(tmp)
    return Path(path)


def check_folder(path: str | Path, what: str) -> None:
    """``path`` is, or can become, a folder (checked before any work)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise SourceseekError(f"{what} {str(p)!r} is a file; give a folder")
    q = p
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise SourceseekError(f"{what} {str(p)!r} cannot be created: {str(q)!r} is a file")
    if not os.access(q, os.W_OK):
        raise SourceseekError(f"{what} {str(p)!r} cannot be created: {str(q)!r} is not writable")


def check_file(path: str | Path, what: str) -> None:
    """``path`` can be written as a file (checked before any work)."""
    p = Path(path)
    if p.is_dir():
        raise SourceseekError(f"{what} {str(p)!r} is a folder; give a file name")
    check_folder(p.parent, f"the folder of {what}")


def check_new_folder(path: str | Path, what: str) -> None:
    """``path`` does not exist yet and can be created (a bag folder)."""
    if Path(path).exists():
        raise SourceseekError(f"{what} {str(path)!r} already exists; give a new folder name")
    check_folder(Path(path).parent, f"the folder of {what}")
