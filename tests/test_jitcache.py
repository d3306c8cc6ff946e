"""Numba's on-disk cache follows changes in *called* modules (:mod:`avsc.sim.jitcache`).

Plain numba keys a cached function on its own file only, so a caller keeps
running the old code of an edited callee from another module.  The test
builds a two-module package, runs it, edits the callee and runs it again,
each time in a fresh process.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import avsc
from avsc.control.controllers import CONTROLLERS
from avsc.control.controllers import dispatch
from avsc.sim.loop import run_chunk


def _run(pkg_parent: Path, code: str) -> str:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(pkg_parent), *sys.path]))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.slow
def test_editing_a_callee_module_invalidates_the_callers_cache(tmp_path):
    pkg = tmp_path / "demo"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from avsc.sim.jitcache import install\ninstall(__path__[0])\n")
    callee = pkg / "callee.py"
    callee.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    (pkg / "caller.py").write_text(
        textwrap.dedent(
            """
            from numba import njit
            from demo.callee import f

            @njit(cache=True)
            def g(x):
                return 10 * f(x)
            """
        )
    )
    probe = "from demo.caller import g; print(g(1), g.stats.cache_hits.get((g.signatures or [None])[0], 0))"
    assert _run(tmp_path, probe).split()[0] == "20"
    assert _run(tmp_path, probe).split() == ["20", "1"]  # second process: loaded from disk
    callee.write_text(callee.read_text().replace("x + 1", "x + 2"))
    assert _run(tmp_path, probe).split()[0] == "30"  # the caller was recompiled


def test_package_kernels_use_the_package_wide_locator():
    loc = run_chunk._cache._impl.locator
    assert type(loc).__name__.startswith("Package")
    from avsc.sim.jitcache import package_stamp

    assert loc.get_source_stamp() == package_stamp(os.path.realpath(Path(avsc.__file__).parent))


def test_fixed_law_classes_are_distinct_and_pickle_by_their_module_level_names():
    # the cache index of a loop pickles its signature, and with it the bundle's class
    import pickle

    codes = sorted({info.code for info in CONTROLLERS.values()})
    classes = [dispatch.fixed_law_class(code) for code in codes]
    assert len(set(classes)) == len(codes)
    for cls in classes:
        assert getattr(dispatch, cls.__qualname__) is cls
        assert cls.__module__ == dispatch.__name__
        assert pickle.loads(pickle.dumps(cls)) is cls
        assert cls.__slots__ == () and cls._fields == dispatch.Law._fields
