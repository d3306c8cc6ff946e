"""``avsc animate``: frame count, frame size, the obstacle's true radius, MP4, the 6 MB budget."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from avsc.views import animate  # noqa: E402
from avsc.cli import main  # noqa: E402
from avsc.results.result import load_run  # noqa: E402
from output_runs import SHORT, cli_run, copy_run  # noqa: E402


@pytest.fixture(scope="module")
def run_copy(tmp_path_factory):
    src = cli_run(tmp_path_factory, "paper", "--set", SHORT)
    return copy_run(src, tmp_path_factory.mktemp("anim") / "paper")


@pytest.fixture(scope="module")
def animated(run_copy):
    assert main(["animate", str(run_copy), "-q"]) == 0
    return run_copy


def test_frame_times():
    class R:  # the two attributes frame_times reads
        pass

    r = R()
    r.t = np.arange(2000) * 1e-3  # a 2 s run logged at 1 kHz: last sample 1.999 s
    assert len(animate.frame_times(r, 25)) == 50
    assert len(animate.frame_times(r, 10)) == 20
    r.t = np.arange(2001) * 1e-3  # last sample exactly at 2 s: one frame more
    assert len(animate.frame_times(r, 25)) == 51
    np.testing.assert_allclose(animate.frame_times(r, 25)[:3], [0.0, 0.04, 0.08])


def test_gif_has_duration_times_fps_frames(animated):
    with Image.open(animated / "animation.gif") as im:
        assert im.n_frames == 50  # 2 s x 25 fps
        assert im.size == (512, 384)
        assert im.info["duration"] == 40  # ms: plays in real time
        assert im.info["loop"] == 0


def test_mp4_has_the_same_frames(animated):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    mp4 = animated / "animation.mp4"
    assert mp4.stat().st_size > 1000
    nframes, secs = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert nframes == 50
    assert secs == pytest.approx(2.0, abs=0.05)


def test_animate_refreshes_the_report_with_the_gif(animated):
    import base64

    text = (animated / "report.html").read_text(encoding="utf-8")
    gif = base64.b64encode((animated / "animation.gif").read_bytes()).decode("ascii")
    assert f"data:image/gif;base64,{gif}" in text


def test_obstacle_is_a_disc_of_its_true_radius(run_copy):
    # At t = 0 the obstacle of eq. (49) is at (0.1, 0.2) m; measure the red run of pixels
    # through its centre and convert it to metres with the axes' own transform.
    res = load_run(run_copy)
    scene = animate._Scene(res)
    try:
        frame = scene.render(0, np.array([0]))
        cx, cy = scene.ax.transData.transform((0.1, 0.2))
        x_per_px = 1.0 / (scene.ax.transData.transform((1.0, 0.0))[0] - scene.ax.transData.transform((0.0, 0.0))[0])
    finally:
        scene.close()
    h = frame.shape[0]
    row = frame[int(round(h - cy))].astype(int)
    red = (row[:, 0] - row[:, 2] > 60) & (row[:, 0] > 150)
    cols = np.flatnonzero(red)
    width_m = (cols[-1] - cols[0] + 1) * x_per_px
    assert width_m == pytest.approx(0.10, abs=2 * x_per_px)  # diameter 2 R = 0.1 m within 2 px
    assert abs((cols[0] + cols[-1]) / 2 - cx) <= 1.5


def test_still_frame(run_copy):
    assert main(["animate", str(run_copy), "--still", "1.0", "-q"]) == 0
    with Image.open(run_copy / "animation_frame.png") as im:
        assert im.size == (512, 384)


@pytest.mark.parametrize(
    "args, needle",
    [(["--fps", "0"], "--fps"), (["--still", "9"], "--still"), (["--fps", "500"], "--fps")],
)
def test_bad_options_fail_in_one_line(run_copy, capsys, args, needle):
    assert main(["animate", str(run_copy), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("avsc: error: " + needle) and "\n" not in err


def test_not_a_run_folder(tmp_path, capsys):
    assert main(["animate", str(tmp_path)]) == 2
    assert "not a run folder" in capsys.readouterr().err


@pytest.mark.slow
def test_paper_gif_is_at_most_6_mb(tmp_path):
    # The acceptance number: the full 20 s paper run at 25 fps.
    from avsc.scenario import load_scenario
    from avsc.sim.simulate import simulate

    res = simulate(load_scenario("paper"))
    (gif,) = animate.write_animation(res, tmp_path, mp4=False)
    size = gif.stat().st_size
    with Image.open(gif) as im:
        assert im.n_frames == 500
    assert size <= 6_000_000, f"animation.gif is {size / 1e6:.2f} MB"
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
