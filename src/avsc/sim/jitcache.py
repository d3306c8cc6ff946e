"""Numba's on-disk cache, invalidated by a change in *any* compiled module of the package.

Every kernel is compiled with ``cache=True``: a second process loads the
machine code from ``__pycache__`` (or numba's user-wide cache directory when
the package folder is read-only) instead of compiling it again.  Numba checks
only the source of the file that defines a function, though, while the
compiled code of :func:`avsc.sim.loop.run_chunk` also contains everything it
calls (the controllers, the plant, the criterion...).  Left alone, editing
``control/controllers/dispatch.py`` would keep running the old dispatch from the
cache of ``sim/loop.py``.

:func:`install` closes that hole for one package: the cache stamp of every
function defined under the package folder becomes a hash of the contents of
all the package's modules that use numba, so any change there recompiles
everything once, and an unchanged package (a reinstall included) keeps its
cache.  It adds cache locators in front of numba's own, which handle every
function defined elsewhere exactly as before.
"""
from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path
from typing import Callable, Optional

from numba.core import caching


def _numba_class(name: str):
    # public names since numba 0.61, underscored before
    return getattr(caching, name, None) or getattr(caching, "_" + name)


@lru_cache(maxsize=None)
def package_stamp(root: str) -> str:
    """SHA-256 of the relative paths and contents of the modules under ``root`` that mention numba."""
    h = hashlib.sha256()
    for path in sorted(Path(root).rglob("*.py")):
        data = path.read_bytes()
        if b"numba" in data:
            h.update(path.relative_to(root).as_posix().encode())
            h.update(b"\0")
            h.update(hashlib.sha256(data).digest())
    return h.hexdigest()


def _locator_for(base: type, root: str) -> type:
    class PackageLocator(base):
        @classmethod
        def from_function(cls, py_func, py_file):
            path = os.path.realpath(py_file)
            if os.path.commonpath([path, root]) != root:
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return package_stamp(root)

    PackageLocator.__name__ = PackageLocator.__qualname__ = f"Package{base.__name__.lstrip('_')}"
    return PackageLocator


_installed: set[str] = set()


def install(package_dir: str | os.PathLike) -> None:
    """Key numba's cache of every function defined under ``package_dir`` on :func:`package_stamp`.

    Call it before the first ``@njit(cache=True)`` of the package runs (the
    locator is chosen when a function is decorated).  Idempotent.

    Parameters
    ----------
    package_dir : str or os.PathLike
        The folder of the package whose kernels are cached (``avsc/``).
    """
    root = os.path.realpath(package_dir)
    if root in _installed:
        return
    impl = _numba_class("CacheImpl")
    bases = [_numba_class(n) for n in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")]
    impl._locator_classes[:0] = [_locator_for(b, root) for b in bases]
    _installed.add(root)


def will_compile(dispatcher, accepts: Optional[Callable[[tuple], bool]] = None) -> bool:
    """Whether the next call of ``dispatcher`` in this process compiles it.

    True when no overload is loaded yet and numba's on-disk cache holds none that is valid
    for the current :func:`package_stamp` (a fresh install, or an edited package).  Used to
    say so before a long first call.  It reads numba's cache index through internals; if they
    change, it answers False (nothing is announced) rather than guess.

    Parameters
    ----------
    dispatcher : numba CPUDispatcher
        A compiled kernel declared with ``cache=True``.
    accepts : callable, optional
        ``accepts(signature) -> bool`` (a tuple of numba types): count only the compiled
        signatures it accepts, those of the call to come (e.g. one law's specialisation of
        the loop); default: any.

    Returns
    -------
    bool
    """
    if accepts is None:
        def accepts(sig: tuple) -> bool:
            return True
    try:
        if any(accepts(tuple(sig)) for sig in dispatcher.overloads):
            return False
        return not any(accepts(tuple(key[0])) for key in dispatcher._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba internals: never let the notice break a run
        return False
