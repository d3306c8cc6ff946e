"""The first run says that it compiles, before it does (else the progress bar sits at 0)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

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


@pytest.mark.slow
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


HELPERS = textwrap.dedent(
    """
    from numba import njit

    @njit(cache=True)
    def half(x):
        return 0.5 * x

    @njit(cache=True)
    def third(x):
        return x / 3.0
    """
)

ENTRY = textwrap.dedent(
    """
    from numba import njit
    import helpers
    from helpers import third

    @njit(cache=True)
    def entry(x):
        return helpers.half(x) + third(x)
    """
)

PROGRESS_PROBE = textwrap.dedent(
    """
    import json, sys
    sys.path.insert(0, sys.argv[1])
    from avsc.sim.compile_progress import compile_progress, kernels_reached
    import entry
    lines = []
    with compile_progress(entry.entry, write=lines.append):
        entry.entry(1.0)
    print(json.dumps({"reached": sorted(d.py_func.__name__ for d in kernels_reached(entry.entry)),
                      "lines": lines}))
    """
)


def _progress_probe(tmp_path) -> dict:
    import json

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", PROGRESS_PROBE, str(tmp_path)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.slow
def test_compile_progress_names_each_group_with_a_counter_only_when_compiling(tmp_path):
    (tmp_path / "helpers.py").write_text(HELPERS)
    (tmp_path / "entry.py").write_text(ENTRY)
    cold = _progress_probe(tmp_path)
    assert cold["reached"] == ["entry", "half", "third"]  # through a module attribute and a global name
    *groups, last = cold["lines"]
    assert groups == ["compiling entry (0 of 3 kernels done)", "compiling helpers (0 of 3 kernels done)"]
    assert last.startswith("compiled 3 kernels in ") and last.endswith(" s of CPU; later runs load them from the cache")
    assert _progress_probe(tmp_path)["lines"] == []  # warm cache: nothing compiled, nothing said


def test_the_loops_kernels_are_found_in_every_module_they_span():
    from avsc.sim.compile_progress import kernels_reached
    from avsc.sim.loop import run_chunk
    from avsc.sim.spatial_loop import run_spatial_chunk

    planar = {d.py_func.__module__ for d in kernels_reached(run_chunk)}
    assert {"avsc.sim.loop", "avsc.control.criterion", "avsc.control.reference", "avsc.robot.kinematics",
            "avsc.robot.plant"} <= planar
    spatial = {d.py_func.__module__ for d in kernels_reached(run_spatial_chunk)}
    assert {"avsc.sim.spatial_loop", "avsc.robot.spatial", "avsc.control.spatial_criterion"} <= spatial
    assert "avsc.robot.plant" not in spatial  # the spatial loop steps MuJoCo, not the planar plant
