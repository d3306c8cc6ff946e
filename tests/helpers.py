"""Shared helpers of the test suite."""
from __future__ import annotations

import numpy as np


def assert_rel(actual, expected, rel=1e-6, what=""):
    """``max|actual - expected| <= rel * max|expected|`` (a scale-aware relative check).

    Element-wise relative tolerances break on entries that are exactly zero, so the error
    is measured against the largest entry of the expected array.
    """
    a = np.asarray(actual, dtype=float)
    b = np.asarray(expected, dtype=float)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    scale = float(np.max(np.abs(b))) if b.size else 0.0
    err = float(np.max(np.abs(a - b))) if b.size else 0.0
    assert scale > 0.0 or err == 0.0, f"{what}: expected array is all zero but actual is not (err {err:.3e})"
    assert err <= rel * scale, f"{what}: max abs error {err:.3e} > {rel:g} * {scale:.3e}"


def central_diff(f, x, h=1e-6):
    """Central finite differences of ``f`` at ``x``: array of shape ``f(x).shape + x.shape``."""
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(f(x), dtype=float)
    out = np.empty(f0.shape + x.shape)
    for idx in np.ndindex(x.shape):
        xp = x.copy()
        xm = x.copy()
        xp[idx] += h
        xm[idx] -= h
        out[(Ellipsis,) + idx] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * h)
    return out


def assert_refused(argv, needle, capsys, folder):
    """``avsc ARGV`` refuses: exit code 2, one stderr line naming ``needle``, nothing written in ``folder``.

    ``folder`` is a fresh, empty directory (the test's ``tmp_path``) that holds the run's ``--out``.
    """
    from avsc.cli import main

    assert main(list(argv)) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err
    assert list(folder.iterdir()) == []


def panda_urdf():
    """example-robot-data's ``panda.urdf`` (a Path), or skip the test where the package is missing."""
    from importlib import metadata
    from pathlib import Path

    import pytest

    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install '.[test]')")
    hits = [f for f in files if str(f).endswith("panda_description/urdf/panda.urdf")]
    if not hits:
        pytest.skip("example-robot-data has no panda.urdf")
    return Path(hits[0].locate())
