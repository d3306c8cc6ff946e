"""An animation of a saved run: ``animation.gif`` (and ``animation.mp4`` where ffmpeg exists).

Each frame shows the links, every obstacle as a disc of its true radius, the desired path,
the path traced by the end effector so far and the simulated time.  Frames are taken every
``1/fps`` seconds of simulated time from t = 0 to the last logged sample, each from the
logged sample nearest to it: ``floor(t_last fps + 1e-9) + 1`` frames, i.e.
``duration x fps`` for a complete run whose duration is a whole number of frames
(500 frames for the 20 s ``paper`` run at 25 fps).

The GIF uses one global palette of at most :data:`GIF_COLORS` colours and no dithering,
which keeps the flat drawing compressible.  The MP4 (H.264, yuv420p) is written through the
ffmpeg binary of the optional ``imageio-ffmpeg`` package (``pip install 'avsc[video]'``).

Like :mod:`avsc.views.plots`, this module reads only a saved run (:func:`avsc.results.result.load_run`).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Iterator, Optional

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from .drawing import ARM_COLOR, DESIRED_COLOR, OBSTACLE_COLOR, draw_base  # noqa: E402
from .plots import STYLE  # noqa: E402
from ..results.result import Result  # noqa: E402
from ..robot.kinematics import link_points  # noqa: E402
from .._glossary import VIEWS

FPS = 25
"""Default frame rate [frames per second of simulated time]."""
FRAME_SIZE = (512, 384)
"""Frame size (width, height) [px]; multiples of 16, as H.264 encoders want."""
GIF_COLORS = 64
"""Colours of the GIF's global palette."""

ProgressCallback = Callable[[int, int], None]


@VIEWS
def frame_times(res: Result, fps: float = FPS) -> np.ndarray:
    """Frame instants ``k / fps`` [s] from 0 to the last logged sample, shape (frames,)."""
    if fps <= 0:
        raise ValueError(f"fps: must be > 0; got {fps}")
    if len(res.t) == 0:
        return np.zeros(0)
    count = int(np.floor(float(res.t[-1]) * fps + 1e-9)) + 1
    return np.arange(count) / fps


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(t, times), 1, max(1, len(t) - 1))
    left = np.clip(i - 1, 0, len(t) - 1)
    right = np.clip(i, 0, len(t) - 1)
    return np.where(np.abs(t[left] - times) <= np.abs(t[right] - times), left, right)


class _Scene:
    """The figure, its static background and the artists that change per frame."""

    def __init__(self, res: Result, size: tuple[int, int] = FRAME_SIZE):
        self.res = res
        self.L = np.asarray(res.scenario.robot.link_lengths, dtype=float)
        self.obstacles = res.scenario.obstacles
        dpi = STYLE["figure.dpi"]
        with plt.rc_context(STYLE):
            self.fig, ax = plt.subplots(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
            self.ax = ax
            ax.plot(res["x_d"], res["y_d"], "-", color=DESIRED_COLOR, lw=0.8, label="desired path")
            draw_base(ax)
            (self.trace,) = ax.plot([], [], "--", color=ARM_COLOR, lw=0.8, alpha=0.8, label="traced path", animated=True)
            (self.arm,) = ax.plot([], [], "-o", color=ARM_COLOR, lw=2.5, ms=4, label="arm", animated=True)
            self.discs = []
            for j, ob in enumerate(self.obstacles):
                c = plt.Circle((0.0, 0.0), ob.radius, color=OBSTACLE_COLOR, alpha=0.6, animated=True,
                               label="obstacle" if j == 0 else None)
                ax.add_patch(c)
                self.discs.append(c)
            self.clock = ax.text(0.02, 0.96, "", transform=ax.transAxes, va="top", ha="left",
                                 family="monospace", animated=True)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.set_title(f"{res.scenario.name}: {res.scenario.controller.name}")
            ax.legend(loc="upper right", fontsize=8, framealpha=0.8, ncol=2)
            self._limits()
            self.fig.canvas.draw()
            self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def _limits(self) -> None:
        """Fixed limits holding the whole run (every joint, every obstacle, the desired path).

        The shorter range is widened so that the axes box is filled at equal scale in x and y.
        """
        res = self.res
        stride = max(1, len(res.t) // 2000)
        pts = [np.array([[0.0, 0.0]]), res.x_d]
        pts += [link_points(self.L, q) for q in res.q[::stride]]
        for j, ob in enumerate(self.obstacles):
            o = res.obstacle(j)
            pts += [o - ob.radius, o + ob.radius]
        allp = np.concatenate(pts)
        allp = allp[np.all(np.isfinite(allp), axis=1)]  # a diverged run may end in non-finite rows
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        span = np.maximum(hi - lo, 1e-3) * 1.1
        mid = (lo + hi) / 2.0
        self.ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
        self.ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
        self.fig.tight_layout()
        box = self.ax.get_window_extent()
        ratio = box.height / box.width
        if span[1] / span[0] < ratio:
            span[1] = span[0] * ratio
        else:
            span[0] = span[1] / ratio
        self.ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
        self.ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)

    def render(self, i: int, trace_idx: np.ndarray) -> np.ndarray:
        """The frame of logged sample ``i`` as an (H, W, 3) uint8 array."""
        res = self.res
        P = link_points(self.L, res.q[i])
        self.arm.set_data(P[:, 0], P[:, 1])
        self.trace.set_data(res["x"][trace_idx], res["y"][trace_idx])
        for j, disc in enumerate(self.discs):
            disc.center = tuple(res.obstacle(j)[i])
        self.clock.set_text(f"t = {res.t[i]:6.2f} s")
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in (self.trace, *self.discs, self.arm, self.clock):
            self.ax.draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def close(self) -> None:
        plt.close(self.fig)


@VIEWS
def render_frames(
    res: Result, fps: float = FPS, *, size: tuple[int, int] = FRAME_SIZE, progress: Optional[ProgressCallback] = None
) -> Iterator[np.ndarray]:
    """Yield the frames of :func:`frame_times` as (H, W, 3) uint8 arrays.

    Parameters
    ----------
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.
    """
    times = frame_times(res, fps)
    idx = _nearest(res.t, times)
    scene = _Scene(res, size)
    step = max(1, len(res.t) // 4000)  # the traced path at <= 4000 points over the run
    try:
        for k, i in enumerate(idx):
            trace = np.r_[np.arange(0, i, step), i]
            yield scene.render(int(i), trace)
            if progress is not None:
                progress(k + 1, len(idx))
    finally:
        scene.close()


@VIEWS
def save_still(res: Result, t: float, path: Path, *, size: tuple[int, int] = FRAME_SIZE) -> Path:
    """Write the animation frame nearest to time ``t`` [s] as a PNG (for documentation).

    Parameters
    ----------
    t : float
        Simulated time of the frame [s].
    path : Path
        The PNG file to write.
    """
    if len(res.t) == 0:
        raise ValueError("the run has no logged samples")
    if not res.t[0] <= t <= res.t[-1]:
        raise ValueError(f"--still: t must be within [{res.t[0]:g}, {res.t[-1]:g}] s; got {t:g}")
    i = int(_nearest(res.t, np.array([t]))[0])
    scene = _Scene(res, size)
    try:
        step = max(1, len(res.t) // 4000)
        frame = scene.render(i, np.r_[np.arange(0, i, step), i])
    finally:
        scene.close()
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        Image.fromarray(frame).save(tmp, format="PNG", optimize=True)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def ffmpeg_available() -> bool:
    """Whether an ffmpeg binary is reachable through ``imageio-ffmpeg``."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


class _Mp4Writer:
    def __init__(self, path: Path, size: tuple[int, int], fps: float):
        import imageio_ffmpeg

        self._gen = imageio_ffmpeg.write_frames(
            str(path), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p", quality=6,
            macro_block_size=16, ffmpeg_log_level="error",
        )
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        self._gen.send(np.ascontiguousarray(frame).tobytes())

    def close(self) -> None:
        self._gen.close()


def _palette(frames: list[np.ndarray]) -> Image.Image:
    """A global palette of :data:`GIF_COLORS` colours from a few frames side by side."""
    sample = Image.fromarray(np.concatenate(frames, axis=1))
    return sample.quantize(colors=GIF_COLORS, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


@VIEWS
def write_animation(
    res: Result,
    folder: Path,
    *,
    fps: float = FPS,
    mp4: Optional[bool] = None,
    size: tuple[int, int] = FRAME_SIZE,
    progress: Optional[ProgressCallback] = None,
) -> list[Path]:
    """Write ``folder/animation.gif`` and, where ffmpeg is available, ``folder/animation.mp4``.

    Parameters
    ----------
    res : Result
        A saved run (:func:`avsc.results.result.load_run`).
    folder : Path
        Where to write (usually the run folder itself).
    fps : float
        Frames per second of simulated time; the GIF plays in real time.
    mp4 : bool, optional
        True: require the MP4 (``RuntimeError`` without ffmpeg); False: skip it;
        None (default): write it if ffmpeg is available.

    Returns
    -------
    list of Path
        The files written.  Each is written to a temporary name and renamed into place.
    """
    folder = Path(folder)
    if len(res.t) == 0:
        raise ValueError("the run has no logged samples to animate")
    want_mp4 = ffmpeg_available() if mp4 is None else mp4
    if want_mp4 and not ffmpeg_available():
        raise RuntimeError("no ffmpeg: install the video extra (pip install 'avsc[video]') for animation.mp4")
    gif = folder / "animation.gif"
    mp4_path = folder / "animation.mp4"
    tmp_gif = folder / ".animation.tmp.gif"
    tmp_mp4 = folder / ".animation.tmp.mp4"
    writer = _Mp4Writer(tmp_mp4, size, fps) if want_mp4 else None
    try:
        frames = render_frames(res, fps, size=size, progress=progress)
        head: list[np.ndarray] = []
        images: list[Image.Image] = []
        pal = None
        for frame in frames:
            if writer is not None:
                writer.write(frame)
            if pal is None:
                head.append(frame)
                if len(head) < 3:
                    continue
                pal = _palette(head)
                images += [Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE) for f in head]
                continue
            images.append(Image.fromarray(frame).quantize(palette=pal, dither=Image.Dither.NONE))
        if pal is None:  # fewer than three frames
            pal = _palette(head)
            images = [Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE) for f in head]
        if writer is not None:
            writer.close()
            writer = None
        images[0].save(
            tmp_gif, format="GIF", save_all=True, append_images=images[1:],
            duration=1000.0 / fps, loop=0, optimize=False, disposal=1,
        )
        os.replace(tmp_gif, gif)
        out = [gif]
        if want_mp4:
            os.replace(tmp_mp4, mp4_path)
            out.append(mp4_path)
        return out
    finally:
        if writer is not None:
            writer.close()
        tmp_gif.unlink(missing_ok=True)
        tmp_mp4.unlink(missing_ok=True)
