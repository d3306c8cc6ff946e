"""``avsc animate --engine mujoco``: the off-screen 3-D view and its one-line fallback."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco")

from avsc import cli  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim") / "run"
    code = cli.main(
        ["run", "paper", "--out", str(out), "-q", "--no-figures", "--set", "simulation.duration=0.6", "--set", "plant.engine=mujoco"]
    )
    assert code == 0
    return out


def _animate(args: list[str], **env_extra: str) -> subprocess.CompletedProcess:
    """Run the CLI in a fresh process: the GL backend is chosen when MuJoCo is first imported."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(env_extra)
    return subprocess.run(
        [sys.executable, "-m", "avsc.cli", "animate", *args], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.mark.slow
def test_renders_a_gif_of_the_run(run_dir, tmp_path):
    out = tmp_path / "view.gif"
    proc = _animate([str(run_dir), "--engine", "mujoco", "--out", str(out), "--fps", "10", "-q"])
    if proc.returncode != 0 and "no 3-D view" in proc.stderr:
        pytest.skip(f"no EGL here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    im = Image.open(out)
    assert im.size == (640, 480)
    assert im.n_frames == 6  # t = 0, 0.1, ..., 0.5 s (the last logged sample is at 0.599 s)
    frames = []
    for i in (0, im.n_frames - 1):
        im.seek(i)
        frames.append(np.asarray(im.convert("RGB"), dtype=float))
    assert frames[0].std() > 5.0  # not a blank image
    assert np.mean(np.abs(frames[0] - frames[1]) > 30) > 1e-3  # the arm has moved
    assert [p.name for p in tmp_path.iterdir()] == ["view.gif"]  # no partial file left


@pytest.mark.slow
def test_without_egl_falls_back_in_one_line(run_dir, tmp_path):
    # PyOpenGL set to another platform makes MuJoCo's EGL backend fail to load, as on a machine without EGL
    proc = _animate([str(run_dir), "--engine", "mujoco", "--out", str(tmp_path / "v.gif")], PYOPENGL_PLATFORM="glx")
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("avsc: no 3-D view: EGL") and lines[0].endswith("falling back to the 2-D animation")
    assert proc.returncode == 0, proc.stderr
    assert list(tmp_path.iterdir()) == []  # no partial 3-D file
    assert (run_dir / "animation.gif").stat().st_size > 0  # the 2-D animation was written instead


def test_bad_output_suffix_is_one_line(run_dir, tmp_path, capsys):
    assert cli.main(["animate", str(run_dir), "--engine", "mujoco", "--out", str(tmp_path / "v.png")]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ".mp4 or .gif" in err


def test_the_3d_view_is_embedded_in_the_report(run_dir):
    assert (run_dir / "report.html").is_file()
    proc = _animate([str(run_dir), "--engine", "mujoco", "--fps", "10"])
    if proc.returncode != 0 and "no 3-D view" in proc.stderr:
        pytest.skip(f"no EGL here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    written = [p for p in run_dir.iterdir() if p.name.startswith("animation_mujoco.")]
    assert len(written) == 1
    video = written[0]
    assert f"wrote {video}" in proc.stdout and "report.html" in proc.stdout
    if video.suffix == ".gif":  # the output says why it is not the MP4 the README mentions
        assert "imageio-ffmpeg is not installed" in proc.stdout
    import base64

    text = (run_dir / "report.html").read_text(encoding="utf-8")
    mime = "video/mp4" if video.suffix == ".mp4" else "image/gif"
    assert f"data:{mime};base64," + base64.b64encode(video.read_bytes()).decode("ascii") in text


@pytest.mark.slow
def test_a_spatial_run_gets_the_3d_view_by_default(tmp_path):
    run = tmp_path / "panda"
    assert cli.main(["run", "panda", "--out", str(run), "-q", "--no-figures", "--no-report",
                     "--set", "simulation.duration=0.3"]) == 0
    proc = _animate([str(run), "--fps", "10", "-q"])  # no --engine
    if proc.returncode != 0 and "no 3-D view" in proc.stderr:
        pytest.skip(f"no EGL here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in run.iterdir() if p.name.startswith("animation")] in (
        ["animation_mujoco.mp4"], ["animation_mujoco.gif"])
