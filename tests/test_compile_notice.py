"""The first run says that it compiles, before it does (else the progress bar sits at 0)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

from avsc import load_scenario, simulate
from avsc.sim.simulate import compile_pending

KERNEL = textwrap.dedent(
    """
    from numba import njit

    @njit(cache=True)
    def twice(x):
        return 2.0 * x
    """
)

PROBE = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, sys.argv[1])
    from avsc.sim.jitcache import will_compile
    import kernel
    before = will_compile(kernel.twice)
    kernel.twice(1.0)
    print(before, will_compile(kernel.twice))
    """
)


def _probe(tmp_path) -> str:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path)], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_will_compile_follows_the_on_disk_cache(tmp_path):
    (tmp_path / "kernel.py").write_text(KERNEL)
    assert _probe(tmp_path) == "True False"  # cold: compiles, then loaded
    assert _probe(tmp_path) == "False False"  # a new process finds it in the cache
    (tmp_path / "kernel.py").write_text(KERNEL.replace("2.0 * x", "3.0 * x"))
    assert _probe(tmp_path) == "True False"  # an edit invalidates it


def test_no_compile_is_announced_once_the_loop_is_loaded():
    sc = load_scenario("paper", ["simulation.duration=0.01"])
    simulate(sc)
    assert compile_pending(sc) is False
