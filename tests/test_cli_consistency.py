"""One command line: the same flags spelt and explained the same way on every subcommand, help
texts that name the folder a command really writes, folders named after their run, and paths
printed the same way everywhere."""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import pytest

from avsc.cli import main
from avsc.cli.main import build_parser

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DOCS = Path(__file__).resolve().parents[1] / "docs"

SIMULATE = {"run", "soak", "compare", "sweep", "stability", "envelope", "tune", "robot", "drive"}
"""The commands that simulate: they take --duration."""
MANY_RUNS = {"compare", "sweep", "stability", "envelope", "tune"}
"""The commands that run many runs: they take --workers."""
FIGURES = SIMULATE
"""The commands that write figures: they take --no-figures."""
REPORT = {"run", "soak", "compare", "tune", "robot", "drive"}
"""The commands that write report.html: they take --no-report."""
QUICK = ["--no-figures", "-q"]


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _option(p: argparse.ArgumentParser, flag: str):
    return next((a for a in p._actions if flag in a.option_strings), None)


def _help(p: argparse.ArgumentParser, flag: str) -> str:
    a = _option(p, flag)
    assert a is not None, f"no {flag}"
    return a.help


# --- the same flags everywhere ----------------------------------------------------------


@pytest.mark.parametrize("flag, commands", [("--duration", SIMULATE), ("--workers", MANY_RUNS),
                                            ("--no-figures", FIGURES), ("--no-report", REPORT)])
def test_every_command_that_needs_a_flag_has_it(flag, commands):
    subs = _subparsers()
    missing = sorted(c for c in commands if _option(subs[c], flag) is None)
    assert missing == [], f"{flag} missing on {missing}"


@pytest.mark.parametrize("flag", ["--workers", "--no-report", "--quiet", "--cluster"])
def test_a_flag_reads_the_same_on_every_command(flag):
    helps = {c: a.help for c, p in _subparsers().items() if (a := _option(p, flag)) is not None}
    assert len(helps) >= 2
    assert len(set(helps.values())) == 1, helps


def test_set_duration_and_no_figures_differ_only_in_what_they_apply_to():
    subs = _subparsers()
    sets = {c: re.sub(r"; applies to .*$", "", _help(p, "--set")) for c, p in subs.items() if _option(p, "--set")}
    assert len(set(sets.values())) == 1, sets
    durations = {c: re.sub(r" per \w+|\(default: [^)]*\)", "", _help(subs[c], "--duration")) for c in SIMULATE}
    assert len(set(durations.values())) == 1, durations
    # with a report, --no-figures says what becomes of it; without, the same words end there
    plain = {_help(subs[c], "--no-figures") for c in FIGURES - REPORT}
    with_report = {_help(subs[c], "--no-figures") for c in REPORT}
    assert len(plain) == 1 and len(with_report) == 1
    assert next(iter(with_report)).startswith(next(iter(plain))) and "report.html" in next(iter(with_report))


OWN_MEANING = {("--range", "sweep"), ("--range", "tune"), ("--seed", "sweep"), ("--seed", "tune"),
               ("--token-file", "robot"), ("--token-file", "drive"), ("--out", "animate"),
               ("--connect-timeout", "robot"), ("--connect-timeout", "drive")}
"""Flags whose meaning is the command's own: sweep samples a range, tune searches one; the robot
writes the token, the controller reads it; the robot waits for a controller, the controller for
the robot; animate's --out is a file."""


def test_no_shared_flag_drifts():
    # what may differ: what the flag applies to ("per cell", "; applies to every run"), the default,
    # and, with a report, what becomes of it
    own = re.compile(r"; applies to .*$| per \w+|\(default: .*\)|; report\.html is then written without them")
    seen: dict[str, dict[str, str]] = {}
    for c, p in _subparsers().items():
        for a in p._actions:
            for flag in a.option_strings:
                if a.help != argparse.SUPPRESS and (flag, c) not in OWN_MEANING:
                    seen.setdefault(flag, {})[c] = own.sub("", a.help)
    drift = {flag: helps for flag, helps in seen.items() if len(set(helps.values())) > 1}
    assert drift == {}


def test_the_old_spelling_of_workers_still_works_hidden():
    subs = _subparsers()
    for c in ("stability", "envelope"):
        assert subs[c].parse_args(["paper", "--jobs", "3"]).workers == 3
        assert "--jobs" not in subs[c].format_help()


def test_no_report_skips_only_the_report_on_robot_and_drive(monkeypatch, tmp_path):
    import avsc.deploy.drive
    import avsc.deploy.robot

    seen = {}

    def fake(name):
        def run(sc, host, port, **kw):
            seen[name] = kw
            return {"status": "ok"}
        return run

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(avsc.deploy.robot, "run_robot", fake("robot"))
    monkeypatch.setattr(avsc.deploy.drive, "run_drive", fake("drive"))
    token = ["--token-file", str(tmp_path / "token")]
    assert main(["robot", "paper", *token, "--no-report", "-q"]) == 0
    assert main(["drive", "paper", "--robot", "udp://127.0.0.1:47017", *token, "--no-report", "-q"]) == 0
    for name in ("robot", "drive"):
        assert seen[name]["figures"] is True and seen[name]["report"] is False
    assert main(["robot", "paper", *token, "--no-figures", "-q", "--duration", "0.5"]) == 0
    assert seen["robot"]["figures"] is False and seen["robot"]["report"] is True


# --- help and behaviour agree on the folder ------------------------------------------------


def _default_folder(command: str) -> str:
    m = re.search(r"default: (runs/NAME[\w-]*)", _help(_subparsers()[command], "--out"))
    assert m, f"avsc {command} --help names no default folder"
    return m.group(1).replace("NAME", "paper")


SHORT_STUDIES = {
    "run": ["--duration", "0.05", "--no-report"],
    "soak": ["--duration", "0.05", "--window", "0.05", "--no-report"],
    "compare": ["--controllers", "avs", "--duration", "0.05", "--workers", "1", "--no-report"],
    "sweep": ["--grid", "controller.Lambda1=5", "--duration", "0.05", "--workers", "1"],
    "stability": ["--periods-ms", "1", "--values", "0.2", "--duration", "0.05", "--workers", "1"],
    "envelope": ["--speeds", "1", "--offsets", "0.5", "--duration", "0.05", "--workers", "1"],
}


@pytest.mark.parametrize("command", sorted(SHORT_STUDIES))
def test_help_names_the_folder_the_command_writes(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([command, "paper", *SHORT_STUDIES[command], *QUICK]) == 0
    written = [str(p.relative_to(tmp_path)) for p in (tmp_path / "runs").iterdir()]
    assert written == [_default_folder(command)]


def test_help_names_the_folder_of_tune_robot_and_drive(tmp_path, monkeypatch):
    import avsc.cli.tune
    import avsc.deploy.drive
    import avsc.deploy.robot
    import avsc.studies.tune

    outs = {}

    def tune_run(args, base, out, *rest):  # the folder is chosen; no study is run
        outs["tune"] = out
        return 0

    def deploy_run(name):
        def run(sc, host, port, **kw):
            outs[name] = kw["out"]
            return {"status": "ok"}
        return run

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(avsc.studies.tune, "_optuna", lambda: None)
    monkeypatch.setattr(avsc.cli.tune, "_run", tune_run)
    monkeypatch.setattr(avsc.deploy.robot, "run_robot", deploy_run("robot"))
    monkeypatch.setattr(avsc.deploy.drive, "run_drive", deploy_run("drive"))
    token = ["--token-file", str(tmp_path / "token")]
    assert main(["tune", "paper", "-q"]) == 0
    assert main(["robot", "paper", *token, "-q"]) == 0
    assert main(["drive", "paper", "--robot", "udp://127.0.0.1:47017", *token, "-q"]) == 0
    assert {k: str(v) for k, v in outs.items()} == {c: _default_folder(c) for c in ("tune", "robot", "drive")}


# --- a run's folder is named after the run ---------------------------------------------------


def test_a_scenario_file_runs_into_the_folder_of_its_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tuned = tmp_path / "runs/x-tune/tuned.toml"  # what `avsc tune x.toml` writes: name = "x-tuned"
    tuned.parent.mkdir(parents=True)
    tuned.write_text('extends = "paper"\nname = "x-tuned"\n', encoding="utf-8")
    assert main(["run", "runs/x-tune/tuned.toml", "--duration", "0.05", "--no-report", *QUICK]) == 0
    run = tmp_path / "runs/x-tuned"
    assert tomllib.loads((run / "scenario.toml").read_text())["name"] == "x-tuned"
    assert not (tmp_path / "runs/tuned").exists()
    # and a name set on the command line names the folder too
    assert main(["run", "paper", "--set", "name=mine", "--duration", "0.05", "--no-report", *QUICK]) == 0
    assert tomllib.loads((tmp_path / "runs/mine/scenario.toml").read_text())["name"] == "mine"


def test_duration_is_the_simulated_time(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "paper", "--duration", "0.07", "--no-report", "--out", str(out), *QUICK]) == 0
    assert tomllib.loads((out / "scenario.toml").read_text())["simulation"]["duration"] == 0.07
    assert json.loads((out / "metrics.json").read_text())["t_end"] == pytest.approx(0.07)
    capsys.readouterr()
    assert main(["run", "paper", "--duration", "-1", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "--duration" in err and err.count("\n") == 1 and not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_sweep_writes_its_figure_unless_no_figures(tmp_path):
    argv = ["sweep", "paper", "--grid", "controller.Lambda1=5,10", "--duration", "0.05", "--workers", "1", "-q"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert (tmp_path / "a/robustness.png").is_file()
    assert main([*argv, "--no-figures", "--out", str(tmp_path / "b")]) == 0
    assert not list((tmp_path / "b").glob("*.png")) and (tmp_path / "b/sweep.csv").is_file()


STUDY_MAPS = {"sweep": "robustness", "stability": "stability_map", "envelope": "envelope_map"}
"""The study commands and the stem of the map each draws."""


@pytest.mark.parametrize("command", sorted(STUDY_MAPS))
def test_a_study_writes_its_map_as_svg_only_with_svg(command, tmp_path):
    argv = [command, "paper", *SHORT_STUDIES[command], "-q"]
    if command == "envelope":
        argv += ["--baseline", "none"]
    assert main([*argv, "--out", str(tmp_path / "png")]) == 0
    assert main([*argv, "--svg", "--out", str(tmp_path / "svg")]) == 0
    stem = STUDY_MAPS[command]
    assert [p.name for p in (tmp_path / "png").glob("*.png")] == [f"{stem}.png"]
    assert list((tmp_path / "png").glob("*.svg")) == []
    assert [p.name for p in (tmp_path / "svg").glob("*.svg")] == [f"{stem}.svg"]
    assert (tmp_path / "svg" / f"{stem}.png").is_file()


# --- one run, one exit status: run, soak, robot and drive -------------------------------------

ONE_RUN = ("run", "soak", "robot", "drive")
"""The commands that end with one run, and exit with its status."""
ENDINGS = {
    "collided": (3, ["obstacles=[{motion='linear', position=[0.3, -0.25], velocity=[0.0, 5.0], radius=0.02, links=[1]}]",
                     "criterion.k_obstacle=0"]),       # a small obstacle crosses link 1 at t = 0.05 s (test_contact)
    "saturated": (4, ["robot.torque_limits=[4.0, 4.0, 4.0]"]),  # far below what the paper's law asks for
}


@pytest.mark.parametrize("command", ["run", "soak"])
@pytest.mark.parametrize("ending", sorted(ENDINGS))
def test_run_and_soak_exit_with_the_run_s_status(command, ending, tmp_path, capsys):
    code, sets = ENDINGS[ending]
    argv = [command, "paper", "--duration", "0.4", "--out", str(tmp_path / "r"), "--no-figures", "--no-report"]
    argv += ["--window", "0.2"] if command == "soak" else []
    assert main([*argv, *sum((["--set", s] for s in sets), [])]) == code
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["status"] == ending
    assert f"avsc: {ending}: " in capsys.readouterr().err


def test_exit_codes_are_one_mapping_and_every_one_run_command_lists_them():
    from avsc.cli.main import exit_code

    assert [exit_code(s) for s in ("ok", "diverged", "safe-stop", "link-lost", "collided", "saturated", "interrupted")] == \
        [0, 1, 1, 1, 3, 4, 130]
    subs = _subparsers()
    for c in ONE_RUN:
        text = " ".join(subs[c].format_help().split())
        for words in ("0 ok", "1 diverged", "2 bad input", "3 collided", "4 saturated", "130 interrupted"):
            assert words in text, (c, words)


# --- paths are printed the same way everywhere -------------------------------------------------


def test_rerunning_a_scenario_toml_prints_relative_paths(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper", "--duration", "0.05", "--no-figures", "--no-report", "--out", "runs/p"]) == 0
    capsys.readouterr()
    assert main(["run", "runs/p/scenario.toml", "--no-figures", "--no-report"]) == 0
    out = capsys.readouterr()
    assert "wrote runs/p-2/" in out.out
    # an absolute path below the working folder is shown relative to it, too
    assert main(["run", str(tmp_path / "runs/p/scenario.toml"), "--no-figures", "--no-report"]) == 0
    assert main(["run", "paper", "--duration", "0.05", "--no-figures", "--no-report", "--out", str(tmp_path / "q")]) == 0
    out2 = capsys.readouterr()
    assert "wrote runs/p-3/" in out2.out and "wrote q/" in out2.out
    assert str(tmp_path) not in out.out + out.err + out2.out + out2.err


# --- small things a new user meets -------------------------------------------------------------


def test_a_scene_name_typo_gets_a_suggestion(tmp_path, capsys):
    assert main(["run", "papr", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean paper?" in err
    assert main(["run", "qqqqqqq", "--out", str(tmp_path / "x")]) == 2
    assert "did you mean" not in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _headings() -> set[str]:
    """Section titles of the docs pages (reST underlined titles, Markdown # titles)."""
    out = set()
    for page in DOCS.rglob("*"):
        if page.suffix not in (".rst", ".md") or "_build" in page.parts:
            continue
        lines = page.read_text(encoding="utf-8").splitlines()
        for a, b in zip(lines, lines[1:]):
            if b and len(set(b)) == 1 and b[0] in "=-~^" and len(b) >= len(a.strip()) > 0:
                out.add(a.strip())
        out.update(line.lstrip("#").strip() for line in lines if line.startswith("#"))
    return out


def test_tune_points_to_a_docs_section_that_exists():
    from avsc import load_scenario
    from avsc.studies.tune_space import TuneError, build_space

    with pytest.raises(TuneError) as exc:
        build_space(load_scenario("paper").model_dump(), ["controller.name=1:2"])
    named = re.findall(r"'([^']+)'", str(exc.value))
    helps = _help(_subparsers()["tune"], "--range")
    named += re.findall(r"'([^']+)'", helps)
    page = (DOCS / "studies/tune.md").read_text(encoding="utf-8")
    named += re.findall(r'\(see "([^"]+)"\)', page)
    assert named and set(named) <= _headings(), set(named) - _headings()
