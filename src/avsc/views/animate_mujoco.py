"""A 3-D view of a saved run, rendered off-screen by MuJoCo (``avsc animate --engine mujoco``).

The run folder is enough: the scenario's MJCF is generated again
(:func:`avsc.robot.mjcf.arm_mjcf`) and posed at every frame from the logged
joint angles and obstacle centres; nothing is simulated.  Rendering uses
EGL (``MUJOCO_GL=egl``, set here unless the environment already chooses a
backend), so it needs no display.  Where MuJoCo or EGL is missing,
:class:`RenderUnavailable` says why in one line, and the command line falls
back to the 2-D animation.

Drawn on top of the model: the desired path (grey), the end effector's trace
over the last second (blue) and the time.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ..results.result import Result, load_run
from ..robot.mjcf import arm_mjcf
from .._glossary import VIEWS

ProgressCallback = Callable[[int, int], None]


class RenderUnavailable(RuntimeError):
    """MuJoCo or its EGL backend is missing; the message is one line saying which."""


def _first_line(exc: BaseException, limit: int = 100) -> str:
    text = str(exc).strip()
    line = text.splitlines()[0] if text else type(exc).__name__
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _mujoco_with_egl():
    """Import MuJoCo with the EGL backend, or raise :class:`RenderUnavailable`."""
    if "mujoco" not in sys.modules:
        os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        raise RenderUnavailable("MuJoCo is not installed (pip install 'avsc[mujoco]')") from None
    from mujoco.rendering.classic import gl_context

    backend = getattr(gl_context, "_MUJOCO_GL", "")
    if backend != "egl":
        raise RenderUnavailable(f"MuJoCo was loaded with MUJOCO_GL={backend!r}, not 'egl'")
    return mujoco


def _frame_rows(t: np.ndarray, duration: float, fps: float) -> np.ndarray:
    """Index of the logged sample shown in each frame (the last sample at or before the frame time)."""
    times = np.arange(0.0, duration + 1e-12, 1.0 / fps)
    return np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)


def _add_line(mujoco, scene, a, b, rgba, width: float) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    za, zb = (a[2], b[2]) if len(a) == 3 else (0.0, 0.0)  # a spatial arm's path is 3-D
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, width, np.array([a[0], a[1], za]), np.array([b[0], b[1], zb]))
    scene.ngeom += 1


def _writer(out: Path, fps: float, size: tuple[int, int]):
    """A frame sink ``(write(frame), close())`` for ``.mp4`` (imageio-ffmpeg) or ``.gif`` (Pillow)."""
    if out.suffix.lower() == ".mp4":
        import imageio_ffmpeg

        gen = imageio_ffmpeg.write_frames(str(out), size, fps=fps, macro_block_size=1, output_params=["-f", "mp4"])
        gen.send(None)
        return (lambda frame: gen.send(np.ascontiguousarray(frame))), gen.close
    from PIL import Image

    frames: list = []

    def close() -> None:
        frames[0].save(out, format="GIF", save_all=True, append_images=frames[1:], duration=1000.0 / fps, loop=0)

    return (lambda frame: frames.append(Image.fromarray(frame))), close


def default_output(run_dir: Path) -> Path:
    """``RUN_DIR/animation_mujoco.mp4`` when imageio-ffmpeg is installed, else ``.gif``.

    Parameters
    ----------
    run_dir : Path
        The run folder.
    """
    try:
        import imageio_ffmpeg  # noqa: F401

        return Path(run_dir) / "animation_mujoco.mp4"
    except ImportError:
        return Path(run_dir) / "animation_mujoco.gif"


def _spatial_scene(mujoco, sc):
    """A spatial arm's model (its capsules) with a light, a floor and the scenario's spheres as mocap bodies."""
    from ..robot.load import load_arm

    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    sp = arm.spec.copy()
    sp.worldbody.add_light(pos=[0.5, -0.5, 2.5], dir=[-0.2, 0.2, -1.0], diffuse=[0.8, 0.8, 0.8])
    sp.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.5, 1.5, 0.01], rgba=[0.85, 0.85, 0.85, 1],
                          contype=0, conaffinity=0)
    for j, ob in enumerate(sc.obstacles):
        body = sp.worldbody.add_body(name=f"avsc_obstacle{j}", mocap=True, pos=list(ob.position))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[ob.radius, 0, 0], contype=0, conaffinity=0,
                      rgba=[0.8, 0.2, 0.2, 0.6])
    return sp.compile()


@VIEWS
def render_frames(
    res: Result,
    *,
    fps: float = 25.0,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    progress: Optional[ProgressCallback] = None,
):
    """Yield the RGB frames ``(height, width, 3) uint8`` of a run's 3-D view.

    Shadows make software (CPU) EGL rendering about four times slower, so they are off by default.

    Parameters
    ----------
    width : int, optional
        Frame width [px].
    height : int, optional
        Frame height [px].
    shadows : bool, optional
        Render shadows (about four times slower on a software renderer).
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.

    Raises
    ------
    RenderUnavailable
        If MuJoCo or EGL is missing.
    """
    mujoco = _mujoco_with_egl()
    sc = res.scenario
    spatial = sc.robot.spatial
    model = _spatial_scene(mujoco, sc) if spatial else mujoco.MjModel.from_xml_string(arm_mjcf(sc))
    data = mujoco.MjData(model)
    camera = "front"
    if spatial:  # a free camera on the arm, from the front left and a little above
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = [0.25, 0.0, 0.45]
        camera.distance, camera.azimuth, camera.elevation = 2.0, 60.0, -15.0
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # EGL missing or broken: any backend error means no 3-D view
        raise RenderUnavailable(f"EGL off-screen rendering failed: {_first_line(exc)}") from None
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=max(12, height // 28))

    t = res.t
    q = res.q
    m = len(sc.obstacles)
    obs = [res.obstacle(j) for j in range(m)]
    x, xd = res.x, res.x_d
    rows = _frame_rows(t, float(t[-1]), fps)
    path_idx = np.linspace(0, len(t) - 1, min(len(t), 400)).astype(int)
    trail = max(1, int(round(1.0 / max(t[1] - t[0], 1e-12)))) if len(t) > 1 else 1
    grey = np.array([0.3, 0.3, 0.3, 1.0], np.float32)
    blue = np.array([0.1, 0.3, 0.95, 1.0], np.float32)
    try:
        for f, r in enumerate(rows):
            data.qpos[:] = q[r]
            for j in range(m):
                data.mocap_pos[j, : obs[j].shape[1]] = obs[j][r]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera=camera)
            scene = renderer.scene
            scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
            for a, b in zip(path_idx[:-1], path_idx[1:]):
                _add_line(mujoco, scene, xd[a], xd[b], grey, 1.5)
            lo = max(0, r - trail)
            for a in range(lo, r, max(1, (r - lo) // 100)):
                _add_line(mujoco, scene, x[a], x[min(r, a + max(1, (r - lo) // 100))], blue, 2.5)
            img = Image.fromarray(renderer.render())
            ImageDraw.Draw(img).text((12, 10), f"t = {t[r]:5.2f} s   {sc.name}", fill=(20, 20, 20), font=font)
            yield np.asarray(img)
            if progress is not None:
                progress(f + 1, len(rows))
    finally:
        renderer.close()


@VIEWS
def render_mujoco_animation(
    run_dir: str | Path,
    out_path: Optional[str | Path] = None,
    *,
    fps: float = 25.0,
    width: int = 640,
    height: int = 480,
    shadows: bool = False,
    progress: Optional[ProgressCallback] = None,
) -> Path:
    """Render a saved run's 3-D view to a video (``.mp4``) or an animated ``.gif``.

    Parameters
    ----------
    run_dir : path
        A run folder written by ``avsc run`` (read with :func:`avsc.load_run`).
    out_path : path, optional
        Output file; default :func:`default_output`.  Written to a temporary
        file and renamed into place, so it exists only when complete.
    fps : float
        Frames per second of simulated time (one frame every ``1/fps`` s).
    width, height : int
        Frame size [pixels], at most 1280 x 960.
    shadows : bool
        Cast shadows on the backdrop (slower).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    RenderUnavailable
        If MuJoCo or EGL is missing (nothing is written).
    FileNotFoundError
        If ``run_dir`` is not a run folder.
    """
    if not 0 < fps <= 1000:
        raise ValueError(f"fps: must be in (0, 1000]; got {fps}")
    if not (16 <= width <= 1280 and 16 <= height <= 960):
        raise ValueError(f"width, height: must be within 16..1280 and 16..960; got {width} x {height}")
    out = Path(out_path) if out_path is not None else default_output(Path(run_dir))
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"{out}: the output must end in .mp4 or .gif")
    if out.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ValueError(f"{out}: writing .mp4 needs imageio-ffmpeg (pip install 'avsc[video]'); use .gif") from None
    _mujoco_with_egl()  # before the run is loaded: a spatial arm's scenario imports MuJoCo itself
    res = load_run(run_dir)
    if len(res.t) == 0:
        raise ValueError(f"{run_dir}: the run has no logged samples")
    frames = render_frames(res, fps=fps, width=width, height=height, shadows=shadows, progress=progress)
    first = next(frames)  # fails here, before any file exists, if EGL is missing
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.partial{out.suffix}")
    try:
        write, close = _writer(tmp, fps, (width, height))
        write(first)
        for frame in frames:
            write(frame)
        close()
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out
