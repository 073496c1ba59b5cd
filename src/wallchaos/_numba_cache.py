"""The package's own ``njit``: numba's, with a cache keyed by every kernel source of the package.

numba invalidates a cached function only when *its own* file changes, and a cached
caller carries a copy of the callees it was compiled with: after an edit to sensor.py
the cached integrators in rk4.py would go on running the old sensor. So every kernel of
the package is cached in a folder named after a hash of all the package's kernel
sources (every file with a kernel, and the modules whose constants kernels freeze:
config.py and model/rows.py): any change to any of them starts a fresh cache, and a
cache is never mixed with code it was not built from. A second process with the same
sources loads everything from that folder and compiles nothing.

No process-wide state is touched: numba's ``config.CACHE_DIR`` and its list of cache
locators stay as they are, so the user's own ``@njit(cache=True)`` functions are cached
exactly as without wallchaos. Only the dispatchers made by :func:`njit` here get the
package's cache, by replacing the cache object numba's ``enable_caching`` would have
given them. That uses two numba internals (``Dispatcher._cache`` and the
``numba.core.caching`` classes); :func:`njit` checks the first when it decorates and
tests/test_numba_cache.py checks the whole (folder, hits in a second process, nothing
global changed), so a numba release that changes them fails loudly rather than silently
compiling every time.

The cache lives under ``$NUMBA_CACHE_DIR`` when the user set it, else under
``~/.cache/wallchaos/numba`` (``$XDG_CACHE_HOME`` respected), else the temporary folder.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import tempfile
from pathlib import Path

import numba
from numba.core import caching

__all__ = ["njit", "cache_root", "source_hash", "KERNEL_CONSTANT_FILES"]

_ROOT = Path(__file__).resolve().parent

#: Files without a kernel whose module-level constants kernels compile in.
KERNEL_CONSTANT_FILES = ("config.py", "model/rows.py")


@functools.lru_cache(maxsize=None)
def source_hash() -> str:
    """Hash of numba's and Python's versions and of every source file kernels are built from."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(_ROOT.rglob("*.py")):
        rel = path.relative_to(_ROOT).as_posix()
        text = path.read_bytes()
        if b"@njit" in text or rel in KERNEL_CONSTANT_FILES:
            h.update(rel.encode())
            h.update(text)
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=None)
def cache_root() -> Path:
    """The folder of this build's cache (created on first use)."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        bases = [Path(user) / "wallchaos"]
    else:
        bases = [Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wallchaos" / "numba"]
    bases.append(Path(tempfile.gettempdir()) / "wallchaos-numba")
    for base in bases:
        path = base / source_hash()
        try:
            path.mkdir(parents=True, exist_ok=True)
            if os.access(path, os.W_OK):
                return path
        except OSError:
            continue
    return bases[-1] / source_hash()


class _PackageLocator(caching._CacheLocator):
    """Where numba keeps one package kernel: under :func:`cache_root`, stamped by :func:`source_hash`."""

    def __init__(self, py_func, py_file):
        self._lineno = py_func.__code__.co_firstlineno
        self._path = str(cache_root() / self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self):
        return self._path

    def get_source_stamp(self):
        return source_hash()

    def get_disambiguator(self):
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file):
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None  # numba then tries no other locator: the kernel is compiled, not cached
        return self


class _PackageCacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_PackageLocator]


class _PackageCache(caching.FunctionCache):
    _impl_class = _PackageCacheImpl


def njit(*args, **options):
    """``numba.njit`` for the package's kernels, cached in the package's folder.

    Used as ``@njit`` or ``@njit(parallel=True, ...)``; ``cache`` is always on and may
    not be given.
    """
    if "cache" in options:
        raise TypeError("wallchaos kernels are always cached in the package's folder: do not pass cache")

    def decorate(fn):
        disp = numba.njit(**options)(fn)
        if numba.config.DISABLE_JIT:
            return disp  # plain Python (NUMBA_DISABLE_JIT=1): nothing to cache
        if not isinstance(getattr(disp, "_cache", None), caching.NullCache):
            raise RuntimeError(
                f"numba {numba.__version__} changed its Dispatcher: no '_cache' to replace for {fn.__qualname__} "
                "(update wallchaos/_numba_cache.py)")
        disp._cache = _PackageCache(fn)
        return disp

    if args:
        if len(args) == 1 and callable(args[0]) and not options:
            return decorate(args[0])
        raise TypeError("use @njit or @njit(option=value, ...)")
    return decorate
