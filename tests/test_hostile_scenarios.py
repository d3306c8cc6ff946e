"""Hostile scenario files: every one either loads or fails with one line naming the field.

The property tests build malformed and extreme scenarios by mutating the
``paper`` defaults (unknown keys, wrong types, missing or replaced tables, NaN,
infinities, huge and tiny numbers, empty and wrong-length lists, obstacles
placed on the arm, paths beyond its reach) and load each one through a real
TOML file, as ``avsc run FILE`` does.  A case passes if it loads into a
scenario that is sound (finite, obstacles clear of the links at t = 0, the
path within reach), or raises :class:`ScenarioError` with a single line that
names one of the mutated fields.  No other exception, no hang, no file written.
"""
from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import avsc
from avsc import ScenarioError, load_scenario
from avsc.robot import kinematics as kin
from avsc.control.obstacles import obstacle_path, pack_obstacle
from avsc.control.reference import desired, pack_path
from avsc.scenario import (
    MAX_FILE_BYTES,
    Controller,
    Criterion,
    Estimate,
    Faults,
    Obstacle,
    Reference,
    Robot,
    Simulation,
    desired_path_points,
    initial_clearances,
    validate,
)

SECTIONS = {
    "robot": Robot,
    "simulation": Simulation,
    "reference": Reference,
    "criterion": Criterion,
    "controller": Controller,
    "estimate": Estimate,
    "faults": Faults,
}
FIELDS = [(sec, key) for sec, cls in SECTIONS.items() for key in cls.model_fields]
OBSTACLE_FIELDS = list(Obstacle.model_fields)

# --- strategies -----------------------------------------------------------------------------------

EXTREMES = [
    0, -1, 1, 0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e300, 1e308, -1e308, 1.7976931348623157e308,
    2**53 + 1, 2**63, 2**64, 10**400, -(10**400), math.nan, math.inf, -math.inf, 1e6, 1e6 + 1, 1e9 + 1,
]
numbers = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(min_value=-3.0, max_value=3.0),
)
texts = st.one_of(
    st.sampled_from(["", "nan", "inf", "-inf", "1e999", "0x10", "1_000", "0.5", "true", "../../etc", "paper", "avs",
                     "static", "linear", "eight", "circle", "mujoco", "a\nb", "\x00", "é", "\ud800"]),
    st.text(max_size=8),
)
values = st.one_of(
    numbers,
    st.booleans(),
    texts,
    st.lists(numbers, max_size=25),
    st.lists(st.floats(min_value=-2.0, max_value=2.0), min_size=0, max_size=9),
    st.lists(st.lists(numbers, max_size=3), max_size=3),
    st.lists(st.booleans() | texts, max_size=4),
    st.dictionaries(st.text(max_size=5), numbers, max_size=3),
    st.datetimes(),
    st.dates(),
    st.times(),
    st.none(),
)
positive_list = st.lists(st.floats(min_value=0.05, max_value=2.0), min_size=1, max_size=6)


@st.composite
def mutation(draw):
    """One change to a raw scenario dict: ``(apply(data), tokens)``; an error must name a token."""
    kind = draw(st.sampled_from(
        ["field", "field", "field", "unknown", "top_unknown", "table", "obstacle", "obstacles", "links",
         "obstacle_on_arm", "reach", "deep"]
    ))
    if kind == "field":
        sec, key = draw(st.sampled_from(FIELDS))
        v = draw(values)
        return lambda d: d.setdefault(sec, {}).__setitem__(key, v), {key}
    if kind == "unknown":
        sec = draw(st.sampled_from(sorted(SECTIONS) + ["plant"]))
        key = draw(st.from_regex(r"[a-z][a-z_]{0,10}", fullmatch=True).filter(
            lambda k: k not in SECTIONS.get(sec, Robot).model_fields and k not in ("engine",)))
        v = draw(values)
        return lambda d: d.setdefault(sec, {}).__setitem__(key, v), {key}
    if kind == "top_unknown":
        key = draw(st.from_regex(r"[a-z][a-z_]{0,10}", fullmatch=True).filter(
            lambda k: k not in avsc.Scenario.model_fields and k != "extends"))
        v = draw(values)
        return lambda d: d.__setitem__(key, v), {key}
    if kind == "table":  # a section replaced by something that is not a table, or removed
        sec = draw(st.sampled_from(sorted(SECTIONS) + ["obstacles", "name", "description", "plant"]))
        if draw(st.booleans()):
            return lambda d: d.pop(sec, None), {sec}
        v = draw(values)
        return lambda d: d.__setitem__(sec, v), {sec}
    if kind == "obstacle":
        j = draw(st.integers(0, 2))
        key = draw(st.sampled_from(OBSTACLE_FIELDS))
        v = draw(values)

        def apply(d):
            obs = d.setdefault("obstacles", [{}])
            if isinstance(obs, list):
                while len(obs) <= j:
                    obs.append({"motion": "static", "position": [0.0, 1.4], "radius": 0.01})
                if isinstance(obs[j], dict):
                    obs[j][key] = v

        return apply, {key}
    if kind == "obstacles":
        v = draw(st.one_of(st.just([]), st.lists(values, max_size=3), st.lists(st.just({}), min_size=101, max_size=102)))
        return lambda d: d.__setitem__("obstacles", v), {"obstacles"}
    if kind == "links":  # link lists of different lengths
        keys = draw(st.lists(st.sampled_from(["link_lengths", "link_masses", "link_com", "link_inertias", "q0", "dq0",
                                              "viscous_friction", "coulomb_friction", "torque_limits"]),
                             min_size=1, max_size=3, unique=True))
        vals = [draw(positive_list) for _ in keys]

        def apply(d):
            rb = d.setdefault("robot", {})
            if isinstance(rb, dict):
                rb.update(dict(zip(keys, vals)))

        return apply, set(keys) | {"link_lengths"}
    if kind == "obstacle_on_arm":
        pos = [draw(st.floats(-1.6, 1.6)), draw(st.floats(-1.6, 1.6))]
        rad = draw(st.floats(0.001, 0.6))
        motion = draw(st.sampled_from(["static", "linear", "paper", "circular"]))
        q0 = draw(st.one_of(st.just([0.0, 0.0, 0.0]), st.lists(st.floats(-3.2, 3.2), min_size=3, max_size=3)))
        ob = {"motion": motion, "position": pos, "radius": rad, "amplitude": draw(st.floats(0.0, 0.5))}
        return (lambda d: (d.__setitem__("obstacles", [ob]), d.setdefault("robot", {}).__setitem__("q0", q0)),
                {"obstacles", "q0"})
    if kind == "reach":
        c = [draw(st.floats(-3.0, 3.0)), draw(st.floats(-3.0, 3.0))]
        a = [draw(st.floats(-1.5, 1.5)), draw(st.floats(-1.5, 1.5))]
        path = draw(st.sampled_from(["eight", "circle"]))
        L = draw(st.one_of(st.just([0.5, 0.5, 0.5]), st.just([1.0, 0.2, 0.2])))

        def apply(d):
            d.setdefault("reference", {}).update(center=c, amplitude=a, path=path)
            d.setdefault("robot", {})["link_lengths"] = L
            d["obstacles"] = []

        return apply, {"center", "amplitude", "link_lengths"}
    # deep nesting
    depth = draw(st.integers(5, 40))
    sec, key = draw(st.sampled_from(FIELDS))
    v: object = 1.0
    for _ in range(depth):
        v = [v]
    return lambda d: d.setdefault(sec, {}).__setitem__(key, v), {key}


# --- checks ---------------------------------------------------------------------------------------


def assert_sound(sc: avsc.Scenario) -> None:
    """A loaded scenario is finite, starts clear of its obstacles and has a reachable path.

    Checked with the compiled kernels (kinematics, obstacle motion, desired path),
    independently of the numpy checks in :mod:`avsc.scenario`.
    """
    dumped = sc.model_dump()

    def finite(v):
        if isinstance(v, float):
            assert math.isfinite(v)
        elif isinstance(v, dict):
            for x in v.values():
                finite(x)
        elif isinstance(v, list):
            for x in v:
                finite(x)

    finite(dumped)
    L = np.asarray(sc.robot.link_lengths)
    q0 = np.asarray(sc.robot.q0)
    for ob in sc.obstacles:
        o = obstacle_path(pack_obstacle(ob), [0.0])[0][0]
        for link in range(sc.robot.n):
            assert kin.clearance(L, q0, link, o, ob.radius)[0] >= -1e-9
    ref = sc.reference
    path = pack_path(ref)
    t = np.linspace(0.0, 1.0 / ref.frequency, 1001)
    Xd = desired(path, t, sc.robot.n)[0]
    assert np.max(np.hypot(Xd[:, 0], Xd[:, 1])) <= L.sum() * (1 + 1e-9)


def assert_one_line_naming(msg: str, tokens: set[str]) -> None:
    assert msg and "\n" not in msg and "\r" not in msg, repr(msg)
    assert "Traceback" not in msg
    assert len(msg) < 600, msg
    # escaped forms count: a key with a newline is printed as \\n
    assert any(tok in msg or tok.encode("unicode_escape").decode() in msg for tok in tokens), (msg, tokens)


def _load_via_file(data: dict, folder: Path, tokens: set[str]):
    """Write ``data`` as a TOML file and load it (``validate`` for what TOML cannot hold, such as None).

    A lone surrogate in a string makes the file invalid UTF-8: then the error names the byte.
    """
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError):
        return validate(data, label="scenario")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        tokens.add("not UTF-8 text")
    f = folder / "s.toml"
    f.write_text(text, encoding="utf-8", errors="surrogatepass")
    return load_scenario(f)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(st.lists(mutation(), min_size=1, max_size=3))
def test_hostile_scenarios_load_or_fail_in_one_line(tmp_path, muts):
    data: dict = {}
    tokens: set[str] = set()
    for apply, toks in muts:
        try:
            apply(data)
        except (AttributeError, TypeError):
            pass  # an earlier mutation replaced the table this one edits
        tokens |= toks
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would be stray output
        try:
            sc = _load_via_file(data, tmp_path, tokens)
        except ScenarioError as exc:
            assert_one_line_naming(str(exc), tokens)
            event("refused")
        else:
            assert_sound(sc)
            assert validate(sc.model_dump()) == sc
            event("loaded")
    assert time.perf_counter() - t0 < 5.0  # never a hang
    assert {p.name for p in tmp_path.iterdir()} <= {"s.toml"}  # never a stray file or folder


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_corrupted_bytes_load_or_fail_in_one_line(tmp_path, data):
    """Byte-level damage to a valid file: truncation, insertion, flipped bytes, invalid UTF-8."""
    good = load_scenario("paper").to_toml().encode()
    raw = bytearray(good)
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["cut", "insert", "flip"]))
        i = data.draw(st.integers(0, len(raw)))
        if op == "cut":
            del raw[i:]
        elif op == "insert":
            raw[i:i] = data.draw(st.binary(min_size=1, max_size=8) | st.sampled_from([b"\xff\xfe", b"\xc3", b"[[", b"="]))
        elif i < len(raw):
            raw[i] ^= data.draw(st.integers(1, 255))
    f = tmp_path / "s.toml"
    f.write_bytes(bytes(raw))
    try:
        sc = load_scenario(f)
    except ScenarioError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(str(f)), msg
    else:
        assert_sound(sc)


# --- files that are not scenario files ------------------------------------------------------------


def _error(spec, overrides=None) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(spec, overrides)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_not_utf8_names_the_byte(tmp_path):
    f = tmp_path / "latin1.toml"
    f.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    assert _error(f) == f"{f}: not UTF-8 text (byte 11)"


def test_a_directory_is_not_a_scenario(tmp_path):
    d = tmp_path / "dir.toml"
    d.mkdir()
    assert _error(d) == f"{d}: is a directory, not a TOML scenario file"
    assert "is a directory" in _error(tmp_path)


def test_a_run_folder_named_like_a_built_in_does_not_shadow_it(tmp_path, monkeypatch):
    # `avsc run paper --out paper` leaves a folder `paper` in the working directory; the
    # built-in names (and an `extends` of one) must still mean the built-in scenario
    expected = load_scenario("paper")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper").mkdir()
    (tmp_path / "panda").mkdir()
    assert load_scenario("paper") == expected
    assert load_scenario("paper-1khz").simulation.control_period == 1e-3
    assert load_scenario("iiwa14").robot.model == "iiwa14"
    mine = tmp_path / "mine.toml"
    mine.write_text('name = "mine"\nextends = "paper"\n', "utf-8")
    assert load_scenario(mine).controller == load_scenario("paper").controller
    assert "is a directory" in _error("./paper")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_devices_and_pipes_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)  # opening it for reading would block forever without a writer
    t0 = time.perf_counter()
    assert "not a regular file" in _error(fifo)
    assert time.perf_counter() - t0 < 2.0
    if Path("/dev/zero").exists():  # reading it would never end
        assert "not a regular file" in _error("/dev/zero")


def test_huge_file_is_refused_unread(tmp_path):
    f = tmp_path / "big.toml"
    f.write_bytes(b"# " + b"x" * MAX_FILE_BYTES + b"\n")
    assert f"larger than {MAX_FILE_BYTES} bytes" in _error(f)


def test_odd_paths(tmp_path):
    assert "no such file" in _error(str(tmp_path / "x\0y.toml"))  # a NUL byte
    assert "not a built-in name" in _error("a" * 5000)  # a name too long for the file system
    msg = _error(str(tmp_path / "line\nbreak.toml"))
    assert "line\\nbreak.toml: no such file" in msg


def test_extends_chains(tmp_path):
    a = tmp_path / "a.toml"
    a.write_text('extends = "a.toml"\n')
    assert "chain of more than 8" in _error(a)
    a.write_text("extends = 5\n")
    assert "extends: must be a scenario name or path" in _error(a)
    a.write_text('extends = "missing.toml"\n')
    assert "missing.toml: no such file" in _error(a)
    (tmp_path / "sub").mkdir()
    a.write_text('extends = "sub"\n')
    assert "is a directory" in _error(a)


# --- the values themselves ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "override, expected",
    [
        ("robot.q0=['nan', 0, 0]", "robot.q0.0: Input should be a valid number (got 'nan')"),
        ("obstacles.0.position=['inf', 0]", "obstacles.0.position.0: Input should be a valid number"),
        ("simulation.duration='20'", "simulation.duration: Input should be a valid number (got '20')"),
        ("obstacles.0.radius=true", "obstacles.0.radius: Input should be a valid number (got True)"),
        ("simulation.duration=1" + "0" * 400, "simulation.duration: Input should be a valid number"),
        ("faults.seed=9007199254740993", "faults.seed: Input should be less than or equal to 9007199254740992"),
        ("simulation.log_every=2.0", "simulation.log_every: Input should be a valid integer (got 2.0)"),
        ("controller.Lambda1='x'", "controller.Lambda1: must be a number or a list of numbers (got 'x')"),
        ("controller.Lambda1=[1, 'x', 3]", "controller.Lambda1.1: Input should be a valid number (got 'x')"),
        ("robot.link_lengths=[1e-300, 0.5, 0.5]", "robot.link_lengths[0]: must be > 0 (at least 1e-6)"),
        ("obstacles.0.position=[1e300, 0]", "obstacles.0.position: entry 0 must be within [-1e+06, 1e+06]"),
        ("simulation.duration=1e-5", "simulation.duration: must be at least one control_period"),
        ("robot.link_lengths=[[[[[[[1]]]]]]]", "robot.link_lengths.0.0.0.0.0: nested more than 6"),
        ("name=''", "name: must be 1-100 letters"),
        ("name='../../etc'", "name: must be 1-100 letters"),
        ("name='.hidden'", "name: must be 1-100 letters"),
        ('description="two\\nlines"', "description: must be one line of printable text"),
    ],
)
def test_hostile_values(override, expected):
    assert expected in _error("paper", [override])


def test_deep_override_value_does_not_crash():
    assert "--set simulation.duration: value nested too deeply" in _error("paper", ["simulation.duration=" + "[" * 5000])


# --- geometry: obstacles on the arm, paths out of reach --------------------------------------------


def test_obstacle_starting_inside_a_link_is_refused():
    # the stretched arm lies on the x axis: a static obstacle at (0.75, 0.03), radius 0.05, covers link 2
    msg = _error("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.03]"])
    assert msg == (
        "paper: obstacles.0: starts inside link 2 (clearance -0.02 m at t = 0; must be > 0); "
        "change obstacles.0.position/radius or robot.q0/link_lengths"
    )
    # 1 cm above the link it loads, with the clearance the loop logs at t = 0
    sc = load_scenario("paper", ["obstacles.0.motion='static'", "obstacles.0.position=[0.75, 0.06]",
                                 "simulation.duration=0.01"])
    end = np.hypot(0.25, 0.06) - 0.05  # links 1 and 3: nearest points are the joints at x = 0.5 and 1
    np.testing.assert_allclose(initial_clearances(sc.robot, sc.obstacles[0]), [end, 0.01, end], atol=1e-12)
    res = avsc.simulate(sc)
    np.testing.assert_allclose(res.clearance(0)[0], initial_clearances(sc.robot, sc.obstacles[0]), rtol=0, atol=1e-14)


@pytest.mark.parametrize("motion", ["paper", "circular", "linear"])
def test_obstacle_start_uses_each_motion(motion):
    # amplitude 0.2, phase pi/2: paper starts at (0.1, 0.2), circular at (0.1, 0.2), linear at (0.1, 0)
    ov = [f"obstacles.0.motion='{motion}'", "obstacles.0.phase=1.5707963267948966", "simulation.duration=0.01"]
    if motion == "linear":
        assert "starts inside link 1" in _error("paper", ov)
        return
    sc = load_scenario("paper", ov)
    res = avsc.simulate(sc)
    np.testing.assert_allclose(res.obstacle(0)[0], [0.1, 0.2], atol=1e-15)
    np.testing.assert_allclose(res.clearance(0)[0], initial_clearances(sc.robot, sc.obstacles[0]), atol=1e-14)


def test_path_out_of_reach_is_refused():
    msg = _error("paper", ["reference.center=[1.45, 0]"])
    # farthest point of x = 1.45 + 0.1 sin 2u, y = 0.1 cos u, on a fine grid
    u = np.linspace(0.0, 2 * np.pi, 1_000_001)
    far = np.max(np.hypot(1.45 + 0.1 * np.sin(2 * u), 0.1 * np.cos(u)))
    assert f"{far:.6g}" == "1.55163"
    assert msg == (
        "paper: reference: the desired path reaches 1.55163 m from the base, beyond the arm's reach of 1.5 m "
        "(the sum of robot.link_lengths); change reference.center/amplitude or the links"
    )
    # a circle of radius 0.15 about (1.35, 0) touches the reach at (1.5, 0): it loads; 0.1 mm further it does not
    load_scenario("paper", ["reference.path='circle'", "reference.amplitude=[0.15, 0.15]", "reference.center=[1.35, 0]"])
    assert "reaches 1.5001 m" in _error(
        "paper", ["reference.path='circle'", "reference.amplitude=[0.15, 0.15]", "reference.center=[1.3501, 0]"]
    )
    # links of 1, 0.2, 0.2 m cannot reach within 0.6 m of the base
    msg = _error("paper", ["robot.link_lengths=[1.0, 0.2, 0.2]", "robot.link_com=[0.5, 0.1, 0.1]", "reference.center=[0.5, 0]"])
    assert "passes 0.40601 m from the base, inside the disc of radius 0.6 m" in msg


def test_path_sampling_matches_the_compiled_path():
    sc = load_scenario("paper", ["reference.phase=0.7", "reference.amplitude=[0.2, -0.15]"])
    pts = desired_path_points(sc.reference, 64)
    ref = sc.reference
    path = pack_path(ref)
    t = np.arange(64) / 64 / ref.frequency
    np.testing.assert_allclose(pts, desired(path, t, 3)[0][:, :2], atol=1e-14)


# --- loading executes no code ---------------------------------------------------------------------


def test_no_eval_exec_or_pickle_in_the_package():
    src = Path(avsc.__file__).parent
    for f in src.rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        code = re.sub(r'"""[\s\S]*?"""|#.*', "", text)  # docstrings and comments may mention them
        assert not re.search(r"\b(eval|exec)\s*\(|\bpickle\b|\bmarshal\b|yaml\.load\b", code), f
        for m in re.finditer(r"np\.load\(([^)]*)\)", code):
            assert "allow_pickle=False" in m.group(1), f


# --- the command line -----------------------------------------------------------------------------


def _cli(args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "avsc.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "content, expected",
    [
        (b"name = \"caf\xe9\"\n", "not UTF-8 text (byte 11)"),
        (b"[obstacles]\nradius = 0.05\n", "obstacles: Input should be a valid list"),
        (b"[[obstacles]]\nmotion = \"static\"\nposition = [0.25, 0.0]\n", "obstacles.0: starts inside link 1"),
        (None, "is a directory"),
    ],
)
def test_cli_bad_file_exit_2_one_line_nothing_written(tmp_path, content, expected):
    f = tmp_path / "bad.toml"
    if content is None:
        f.mkdir()
    else:
        f.write_bytes(content)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = _cli(["run", str(f), "--out", str(tmp_path / "out")], tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("avsc: error: ") and expected in lines[0], r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no out/, no runs/, no temporary folder


def test_cli_refuses_to_replace_a_folder_that_is_not_a_run(tmp_path, capsys):
    from avsc.cli import main

    precious = tmp_path / "src"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    assert main(["run", "paper", "--set", "simulation.duration=0.01", "--out", str(precious), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not an avsc output folder" in err and "refusing to replace it" in err
    for cmd in (["compare", "paper"], ["stability", "paper"]):  # checked before any simulation
        assert main([*cmd, "--set", "simulation.duration=0.01", "--out", str(precious), "-q"]) == 2
        assert "is not an avsc output folder" in capsys.readouterr().err
    assert (precious / "thesis.tex").read_text() == "years of work"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src"]
    (tmp_path / "file").write_text("x")
    assert main(["run", "paper", "--set", "simulation.duration=0.01", "--out", str(tmp_path / "file"), "-q"]) == 2
    assert "is not a folder" in capsys.readouterr().err
    # an earlier run folder is replaced
    run = tmp_path / "run"
    assert main(["run", "paper", "--set", "simulation.duration=0.01", "--out", str(run), "-q", "--no-figures"]) == 0
    assert main(["run", "paper", "--set", "simulation.duration=0.02", "--out", str(run), "-q", "--no-figures"]) == 0
    assert len((run / "trajectory.csv").read_text().splitlines()) == 1 + 20
