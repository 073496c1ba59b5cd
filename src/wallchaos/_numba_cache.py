"""Where numba caches the compiled kernels, keyed by the package's own source.

numba invalidates a cached function only when *its own* file changes, and a cached
caller carries a copy of the callees it was compiled with: after an edit to sensor.py
the cached integrators in integrate.py would go on running the old sensor, and even
re-register it for fresh callers in the same process. So all kernels are cached in a
folder named after a hash of every source file of the package that defines kernels (and
of config.py, whose constants they freeze): any change to any of them starts a fresh
cache, and a cache is never mixed with code it was not built from.

A user who sets NUMBA_CACHE_DIR keeps full control; the folder is then theirs.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path


def _source_hash() -> str:
    import numba

    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if b"@njit" in text or path.name == "config.py":
            h.update(str(path.relative_to(root)).encode())
            h.update(text)
    return h.hexdigest()[:16]


def configure() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "wallchaos" / "numba"
    try:
        base.mkdir(parents=True, exist_ok=True)
        if not os.access(base, os.W_OK):
            raise OSError
    except OSError:
        base = Path(tempfile.gettempdir()) / "wallchaos-numba"
    numba.config.CACHE_DIR = str(base / _source_hash())
