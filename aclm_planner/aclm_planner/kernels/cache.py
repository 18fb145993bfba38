"""Keep numba's on-disk cache honest for kernels that inline helpers from other modules.

Numba keys a ``cache=True`` function's cache on the **source file of that function only**
(its path and modification time): a kernel in ``search_expand.py`` that calls
``grid_lookup.grid_value`` keeps its stale compiled copy after ``grid_lookup.py``
changes. :func:`invalidate_if_changed` fixes that: it hashes the sources of a kernel
module and of every module it inlines, keeps the digest in a stamp file next to numba's
cache (``__pycache__/<kernel>.deps``), and deletes the kernel module's cache files
(``<kernel>.*.nbi`` / ``.nbc``) when the digest changed. Call it at the top of the kernel
module, before any of its functions is compiled or loaded (numba loads lazily, at the
first call). Only the default cache location (``__pycache__`` beside the source) is
handled; with ``NUMBA_CACHE_DIR`` set the caveat stays and the cache must be cleared by hand.
"""
from __future__ import annotations

import glob
import hashlib
import os

__all__ = ["invalidate_if_changed"]


def _digest(paths: list[str]) -> str:
    h = hashlib.sha256()
    for p in paths:
        try:
            with open(p, "rb") as fh:
                h.update(fh.read())
        except OSError:
            h.update(b"missing:" + p.encode())
    return h.hexdigest()


def invalidate_if_changed(kernel_file: str, dependency_files: list[str]) -> bool:
    """Delete ``kernel_file``'s numba cache if it or a dependency changed; True if deleted.

    ``kernel_file`` and ``dependency_files`` are source paths (``__file__`` of the modules).
    Never raises: a read-only install simply keeps numba's own behaviour.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    src = os.path.abspath(kernel_file)
    cache_dir = os.path.join(os.path.dirname(src), "__pycache__")
    stem = os.path.splitext(os.path.basename(src))[0]
    stamp = os.path.join(cache_dir, f"{stem}.deps")
    digest = _digest([src, *sorted(os.path.abspath(p) for p in dependency_files)])
    try:
        with open(stamp, encoding="ascii") as fh:
            if fh.read().strip() == digest:
                return False
    except OSError:
        pass
    removed = False
    try:
        for f in glob.glob(os.path.join(cache_dir, f"{stem}.*.nb[ic]")):
            try:
                os.remove(f)
                removed = True
            except OSError:
                pass
        os.makedirs(cache_dir, exist_ok=True)
        tmp = f"{stamp}.{os.getpid()}"
        with open(tmp, "w", encoding="ascii") as fh:
            fh.write(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        pass
    return removed
