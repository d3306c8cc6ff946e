"""The README's "Using it" commands run in order, as printed, and lose no result.

Every command is run as the README prints it, in a fresh folder, with one addition so that the
suite stays fast: ``--set simulation.duration=0.3`` (the commands' own options still apply).
After each command, every earlier run's ``trajectory.csv`` must be unchanged: a command may
add to a folder (``animate``, ``report``) but never replace an earlier result silently.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from avsc.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
SHORT = ["--set", "simulation.duration=0.3"]
TAKES_SET = {"run", "compare", "soak", "sweep", "stability"}


def using_it_commands() -> list[str]:
    """The command lines of the section, without ``avsc`` and without their comments."""
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## Using it\n", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    cmds = []
    for line in block.splitlines():
        line = line.split("  #")[0].strip()
        if line.startswith("avsc "):
            cmds.append(line[len("avsc "):])
    return cmds


def _digests(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in root.rglob("trajectory.csv")
    }


def test_the_readme_lists_the_commands():
    cmds = using_it_commands()
    assert len(cmds) >= 10 and cmds[0] == "scenarios"


@pytest.mark.slow
@pytest.mark.skipif(__import__("importlib").util.find_spec("mujoco") is None, reason="needs the mujoco extra")
def test_using_it_runs_in_order_and_loses_nothing(tmp_path):
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    seen: dict[str, str] = {}
    avsc = f"{shlex.quote(sys.executable)} -m avsc.cli"
    for line in using_it_commands():
        # run as printed, through the shell (a line may redirect its output)
        command, redirect = (line.split(" > ", 1) + [""])[:2]
        words = command.split()
        extra = (SHORT if words[0] in TAKES_SET else []) + (["--window", "0.1"] if words[0] == "soak" else [])
        full = " ".join([command, *map(shlex.quote, extra)] + ([">", redirect] if redirect else []))
        proc = subprocess.run(
            f"{avsc} {full}", shell=True, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
        )
        # a collided run (exit 3) is a result; a diverged run (1), usage errors (2) and crashes are not
        assert proc.returncode in (0, 3), f"avsc {full}: {proc.stderr}"
        assert "Traceback" not in proc.stderr, proc.stderr
        now = _digests(tmp_path)
        for path, digest in seen.items():
            assert now.get(path) == digest, f"avsc {line} replaced or removed {path}"
        seen = now
    assert (tmp_path / "runs/p/trajectory.csv").is_file()
    if (tmp_path / "my_scene.toml").exists():  # `avsc show` wrote a template that loads as it is
        from avsc import load_scenario

        assert load_scenario(str(tmp_path / "my_scene.toml")).name == "paper"


def using_it_runs() -> list[tuple[list[str], str]]:
    """The section's ``avsc run`` lines of a built-in scene, as ``(arguments, comment)``."""
    text = README.read_text(encoding="utf-8")
    block = re.search(r"```bash\n(.*?)```", text.split("\n## Using it\n", 1)[1], re.S).group(1)
    out = []
    for line in block.splitlines():
        command, _, comment = line.partition("  #")
        words = shlex.split(command)
        if words[:2] == ["avsc", "run"] and "/" not in words[2]:
            out.append((words[2:], comment.strip()))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("args,comment", using_it_runs(), ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_every_run_line_does_what_its_comment_says_at_full_length(tmp_path, args, comment):
    # at the scene's own duration (the short runs above cannot see a late divergence): a run
    # line finishes, and collides only where its comment announces a collision
    if "plant.engine=mujoco" in " ".join(args):
        pytest.importorskip("mujoco")
    words = list(args)
    if "--out" in words:  # written here instead
        i = words.index("--out")
        del words[i:i + 2]
    rc = main(["run", *words, "--out", str(tmp_path / "r"), "-q", "--no-figures", "--no-report"])
    met = json.loads((tmp_path / "r" / "metrics.json").read_text())
    want = "collided" if "collision" in comment else "ok"
    assert (met["status"], rc) == (want, {"ok": 0, "collided": 3}[want]), f"avsc run {' '.join(args)}: {met['message']}"
