"""Short real runs written by the ``avsc`` command, shared by the figure, animation and report tests.

Each run is made once per test session (cached by its arguments) under pytest's base
temporary folder; tests that modify a folder work on a copy (:func:`copy_run`).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from avsc.cli import main

SHORT = "simulation.duration=2"

_CACHE: dict[tuple, Path] = {}


def cli_run(factory: pytest.TempPathFactory, scenario: str, *args: str, name: str | None = None) -> Path:
    """``avsc run SCENARIO --out DIR -q ARGS...`` once per session; returns DIR."""
    key = (scenario, args)
    if key not in _CACHE:
        out = factory.mktemp("runs") / (name or scenario)
        rc = main(["run", scenario, "--out", str(out), "-q", *args])
        assert rc == 0, f"avsc run {scenario} {' '.join(args)} exited with {rc}"
        _CACHE[key] = out
    return _CACHE[key]


def copy_run(src: Path, dst: Path) -> Path:
    """A copy of a run folder (so that a test may change it)."""
    shutil.copytree(src, dst)
    return dst
