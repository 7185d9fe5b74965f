"""Writing results safely: every file appears whole or not at all, and a command checks all its
output paths before it starts work, so that a refusal writes nothing.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import SourceseekError

# Every name that becomes part of a file name (scenario, family, suite, study, design label):
# letters, digits, '.', '_', '-', starting with a letter or digit, no '..', so no path.
SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
NAME_RULE = (
    "must be 1-100 letters, digits, '.', '_' or '-', starting with a letter or digit, "
    "without '..' (it names the files written under --out)"
)


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot name a file under ``--out``, or None when it can."""
    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name) or ".." in name:
        return NAME_RULE
    return None


def check_name(name: object, what: str) -> str:
    """``name`` itself, when it can be part of a file name under ``--out``; else an error."""
    problem = name_problem(name)
    if problem:
        raise SourceseekError(f"{what} {name!r} {problem}")
    return str(name)


def file_in(folder: str | Path, *parts: str, suffix: str) -> Path:
    """``folder/part1-part2...suffix``, each part checked by the name rule: a file that cannot
    land anywhere but directly in ``folder``.
    """
    for part in parts:
        check_name(part, "a name in the file name")
    path = Path(folder) / ("-".join(parts) + suffix)
    if path.resolve().parent != Path(folder).resolve():  # defence in depth
        raise SourceseekError(f"{path} would be written outside {folder}")
    return path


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
        os.chmod(tmp, 0o666 & ~_UMASK)  # as open() would make it (mkstemp's is 0600)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()  # read once, at import: reading it sets it, which threads would race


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
