"""The one compilation policy for every kernel, so all compiled code shares the same flags.

``nogil=True`` lets batches of runs share the cores from threads; ``error_model="numpy"`` drops
the per-division zero checks of Python semantics (a division by
zero gives inf/nan, which the kernels guard against explicitly); ``cache=True`` keeps compiled
code across processes.

``_nrt=False`` (numba's switch for its reference-counting runtime): a kernel never allocates;
the arrays it is handed, and the views it takes of them, live in the caller's arrays, so
counting references to them is pure cost. With the runtime on, every call to a kernel taking
an array paid an atomic increment and decrement (a quarter of a 600 s paper-sim run went to
them). Even the closed loop is handed its work arrays; the one compiled function that
allocates (a field's values on a grid, for figures) uses ``alloc_kernel``.

Calls between kernels are plain calls: LLVM inlines a small callee into its caller all the
same (the run times are those of inlining by hand), and a kernel used in many places is
compiled once, not into each of them. ``inline_kernel`` (numba inlines its IR at each call
site, which costs compile time at every one) is kept for the functions that take other
kernels as arguments (the closed loop, the HPF skeleton's law), since only bound at compile
time can such a function be cached, and for small helpers used in one place.

numba invalidates a cached function only when *its own* file changes, yet each design's cached
closed loop has the shared loop and the kernels of other modules compiled into it. So the cache
lives in a folder named after a hash of every source file of the package: any change to any of
them starts a fresh cache (and another version's folder is removed once unused for a day).
``NUMBA_CACHE_DIR``, if set, wins; a folder that cannot be written gives way to a temporary one,
with a warning.

Inside that folder a kernel is filed by its module's path within the package and stamped with
the same hash, not (numba's default) by the absolute path of its file: every copy of the same
sources (a checkout, the wheel installed from it, a CI clone) shares one compiled cache.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numba as nb
from numba.core.caching import CacheImpl, UserProvidedCacheLocator

STALE_AFTER = 86400.0  # s: another version's cache folder unused this long is removed


def _source_hash() -> str:
    h = hashlib.sha256(nb.__version__.encode())
    here = Path(__file__).parent
    for path in sorted(here.rglob("*.py")):
        h.update(path.relative_to(here).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _use_versioned_cache() -> None:
    """The cache folder: ``NUMBA_CACHE_DIR`` if set, else one named after the sources' hash
    (stale ones removed). One that cannot be written (a read-only home, another user's folder)
    would make numba refuse to import the kernels: a temporary folder is used instead, for
    this process only, with one warning.
    """
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen:
        here = Path(chosen)
    else:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "sourceseek"
        here = root / f"numba-{_STAMP}"
    if not _writable(here):
        temporary = tempfile.mkdtemp(prefix="sourceseek-numba-")
        warnings.warn(
            f"the numba cache folder {str(here)!r} cannot be written: compiling into "
            f"{temporary} for this process only (set NUMBA_CACHE_DIR to a writable folder "
            "to keep the compiled code)",
            RuntimeWarning,
            stacklevel=2,
        )
        here = Path(temporary)
    elif not chosen:
        # another version's folder goes once unused for a day, not at once: two checkouts in
        # use side by side (a CI clone, a worktree) would delete each other's cache mid-write
        now = time.time()
        for old in here.parent.glob("numba-*"):
            try:
                idle = now - old.stat().st_mtime
            except OSError:
                continue
            if old != here and idle > STALE_AFTER:
                shutil.rmtree(old, ignore_errors=True)
    nb.config.CACHE_DIR = str(here)  # type: ignore[attr-defined]  # set at run time


_PACKAGE = Path(__file__).resolve().parent
_STAMP = _source_hash()


class _PackageCacheLocator(UserProvidedCacheLocator):  # type: ignore[misc]  # untyped numba
    """numba's locator for ``CACHE_DIR``, for the package's own files: a kernel's cache
    folder is its module's folder relative to the package, and its freshness the sources' hash.
    """

    def __init__(self, py_func: Any, py_file: str) -> None:
        super().__init__(py_func, py_file)
        inside = Path(py_file).resolve().parent.relative_to(_PACKAGE)
        root = nb.config.CACHE_DIR  # type: ignore[attr-defined]  # (set at run time)
        self._cache_path = os.path.join(root, "sourceseek", *inside.parts)

    def get_source_stamp(self) -> str:
        return _STAMP

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        if not Path(py_file).resolve().is_relative_to(_PACKAGE):
            return None  # (someone else's kernel: numba's own locators file it)
        return super().from_function(py_func, py_file)


_use_versioned_cache()
# (numba tries its locators in turn; ours first, for the package's files only)
if _PackageCacheLocator not in CacheImpl._locator_classes:
    CacheImpl._locator_classes.insert(0, _PackageCacheLocator)

# (a numba option its type stubs do not declare)
_NO_REFCOUNTS: dict[str, Any] = {"_nrt": False}
kernel = nb.njit(cache=True, error_model="numpy", nogil=True, **_NO_REFCOUNTS)
inline_kernel = nb.njit(
    cache=True, error_model="numpy", nogil=True, inline="always", **_NO_REFCOUNTS
)
alloc_kernel = nb.njit(cache=True, error_model="numpy", nogil=True)
