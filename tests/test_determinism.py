"""Determinism: the same scenario gives a byte-identical trajectory.csv, run to run, process to
process and (with ``avsc.simulate_many``) on one core or two; scenario.toml round-trips."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import avsc
from avsc import ScenarioError, load_scenario, simulate
from avsc.cli import run_scenario_to_folder
from avsc.results.result import format_rows
from avsc.scenario import validate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

# faults on, so that the seeded noise and drop-outs are part of what must repeat
OVERRIDES = [
    "simulation.duration=1.5",
    "faults.q_noise_std=1e-4",
    "faults.dq_noise_std=1e-3",
    "faults.drop_probability=0.02",
    "faults.seed=42",
    "robot.torque_limits=[60, 40, 20]",
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("det") / "a"
    run_scenario_to_folder(load_scenario("paper", OVERRIDES), out, figures=False, quiet=True)
    return out


def test_run_to_run_byte_identical(folder, tmp_path):
    b = tmp_path / "b"
    run_scenario_to_folder(load_scenario("paper", OVERRIDES), b, figures=False, quiet=True)
    for name in ("trajectory.csv", "metrics.json", "scenario.toml"):
        assert (folder / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.slow
def test_process_to_process_byte_identical(folder, tmp_path):
    """Another interpreter (another hash seed), through the command line."""
    args = [sys.executable, "-m", "avsc.cli", "run", "paper", "--out", str(tmp_path / "c"), "--no-figures", "-q"]
    for ov in OVERRIDES:
        args += ["--set", ov]
    env = dict(os.environ, PYTHONHASHSEED="12345")
    r = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "c" / "trajectory.csv").read_bytes() == (folder / "trajectory.csv").read_bytes()
    assert (tmp_path / "c" / "metrics.json").read_bytes() == (folder / "metrics.json").read_bytes()


def test_resolved_scenario_reruns_bit_identically(folder, tmp_path):
    sc = load_scenario(folder / "scenario.toml")
    assert sc == load_scenario("paper", OVERRIDES)
    run_scenario_to_folder(sc, tmp_path / "d", figures=False, quiet=True)
    assert (tmp_path / "d" / "trajectory.csv").read_bytes() == (folder / "trajectory.csv").read_bytes()


def test_csv_round_trips_the_floats_exactly(folder):
    res = simulate(load_scenario("paper", OVERRIDES))
    text = (folder / "trajectory.csv").read_text()
    assert text.split("\n", 1)[1] == format_rows(res.data)
    back = np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.array_equal(back, res.data)


def test_chunking_does_not_change_a_bit():
    sc = load_scenario("paper", OVERRIDES)
    a = simulate(sc)
    for rows in (1, 7, 333):
        assert np.array_equal(simulate(sc, chunk_rows=rows).data, a.data)


# --- scenario.toml round trip ------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def valid_raw(draw):
    n = draw(st.integers(2, 6))
    L = draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n))
    d: dict = {
        "name": draw(st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,20}", fullmatch=True)),
        "description": draw(st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp", "Cn", "Co", "Cf")),
                                     max_size=40)),
        "robot": {
            "link_lengths": L,
            "link_masses": draw(st.lists(st.floats(0.1, 10.0), min_size=n, max_size=n)),
            "link_com": [x * draw(st.floats(0.0, 1.0)) for x in L],
            "link_inertias": draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)),
            "q0": draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n)),
            "dq0": draw(st.one_of(st.floats(-10, 10), st.lists(st.floats(-10, 10), min_size=n, max_size=n))),
            "torque_limits": draw(st.one_of(st.just([]), st.floats(0.1, 1e3))),
            "gravity": draw(st.floats(0.0, 100.0)),
        },
        "simulation": {
            "duration": draw(st.floats(1e-3, 1e4)),
            "control_period": draw(st.sampled_from([1e-4, 2.5e-4, 1e-3])),
            "log_every": draw(st.integers(1, 100)),
        },
        "reference": {
            "path": draw(st.sampled_from(["eight", "circle"])),
            "center": [draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3))],
            "amplitude": [draw(st.floats(-0.1, 0.1)), draw(st.floats(-0.1, 0.1))],
            "phase": draw(st.floats(-1e3, 1e3)),
            "model": [draw(st.floats(-1e3, -1e-3)), draw(st.floats(-1e3, -1e-3)), draw(st.floats(1e-3, 10))],
        },
        "controller": {
            "name": draw(st.sampled_from(["avs", "avs-53", "avs-frozen"])),
            "Lambda1": draw(st.one_of(st.floats(1e-3, 1e6), st.lists(st.floats(1e-3, 1e6), min_size=n, max_size=n))),
            "alpha": draw(st.one_of(st.floats(0, 1e9), st.lists(st.floats(0, 1e9), min_size=8, max_size=8))),
            "K2_bar": draw(st.floats(-1e6, 1e6)),
            "boundary_layer": draw(st.floats(0.0, 1e3)),
        },
        "faults": {"seed": draw(st.integers(0, 2**53)), "q_noise_std": draw(st.floats(0, 10))},
        "obstacles": [
            {"motion": "static", "position": [draw(st.floats(-1e6, 1e6)), draw(st.sampled_from([-1e5, 1e5]))],
             "radius": draw(st.floats(1e-3, 100.0)), "links": [draw(st.integers(1, n))]}
            for _ in range(draw(st.integers(0, 3)))
        ],
    }
    # a centre near the middle of the reach keeps the path reachable for any link lengths drawn
    r = 0.5 * sum(L) if max(L) <= sum(L) / 2 else max(L)
    d["reference"]["center"][0] += r
    return d


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(valid_raw())
def test_scenario_toml_round_trip(raw):
    """load -> resolve -> write -> load gives the same object (and the same text)."""
    try:
        sc = validate(raw)
    except ScenarioError:
        # the draw put the path out of reach; hypothesis fails the test if that happens too often
        assume(False)
    text = sc.to_toml()
    back = validate(tomllib.loads(text))
    assert back == sc
    assert back.to_toml() == text
    assert back.model_dump() == sc.model_dump()


# --- a sweep on one core or two ------------------------------------------------------------------


@pytest.mark.slow
def test_sweep_on_one_core_or_two_is_byte_identical():
    scs = [load_scenario("paper", ["simulation.duration=0.3", f"faults.seed={s}", "faults.q_noise_std=1e-3"])
           for s in range(4)]
    one = avsc.simulate_many(scs, workers=1, keep=True)
    two = avsc.simulate_many(scs, workers=2, keep=True)
    for sc, a, b in zip(scs, one, two, strict=True):
        assert a.scenario == sc and b.scenario == sc  # in input order
        assert format_rows(a.result.data) == format_rows(b.result.data)
        assert format_rows(a.result.data) == format_rows(simulate(sc).data)
        assert a.metrics == b.metrics
