"""``avsc animate``: the animation of a saved run (2-D, or MuJoCo's 3-D view)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .exits import EXIT_OK, CliError
from .main import _progress, _run_dir
from .._glossary import COMMAND


def _animate_2d(args: argparse.Namespace) -> int:
    """The 2-D animation (``--engine 2d``, and the fallback of the 3-D view)."""
    from ..results.result import load_run

    folder = _run_dir(args.run_dir)
    if not 1 <= args.fps <= 100:
        raise CliError(f"--fps: must be within [1, 100] frames per second; got {args.fps:g}")
    res = load_run(folder)
    if res.scenario.robot.spatial:
        raise CliError(f"RUN_DIR {args.run_dir}: the 2-D animation draws planar arms only; "
                       "a spatial arm's run needs --engine mujoco (EGL)")
    if len(res.t) < 2:
        raise CliError(f"RUN_DIR {args.run_dir}: the run has fewer than 2 logged samples")
    if args.still is not None:
        from ..views.animate import save_still

        if not res.t[0] <= args.still <= res.t[-1]:
            raise CliError(f"--still: t must be within [{res.t[0]:g}, {res.t[-1]:g}] s; got {args.still:g}")
        path = save_still(res, args.still, folder / "animation_frame.png")
        if not args.quiet:
            print(f"wrote {path}")
        return EXIT_OK
    from ..views.animate import ffmpeg_available, frame_times, write_animation

    mp4 = False if args.no_mp4 else ffmpeg_available()
    total = len(frame_times(res, args.fps))
    with _progress(args.quiet, "animate", "{task.completed:.0f}/{task.total:.0f} frames") as bar:
        task = bar.add_task("frames", total=total) if bar else None

        def progress(done: int, n: int) -> None:
            if bar is not None:
                bar.update(task, completed=done)

        paths = write_animation(res, folder, fps=args.fps, mp4=mp4, progress=progress)
    if (folder / "report.html").is_file():
        from ..views.report import write_report

        paths.append(write_report(folder, render_missing=False))
    if not args.quiet:
        for p in paths:
            print(f"wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
        if not mp4 and not args.no_mp4:
            print("no ffmpeg: animation.mp4 skipped (pip install 'avsc[video]')")
    return EXIT_OK


@COMMAND
def cmd_animate(args: argparse.Namespace) -> int:
    """``avsc animate``."""
    engine = args.engine
    if engine == "auto":
        from ..scenario import load_scenario

        engine = "mujoco" if load_scenario(_run_dir(args.run_dir) / "scenario.toml").robot.spatial else "2d"
    if engine == "mujoco":
        from ..views.animate_mujoco import RenderUnavailable, render_mujoco_animation

        run_dir = _run_dir(args.run_dir)
        out = Path(args.out) if args.out else None
        try:
            with _frames_progress(args.quiet) as progress:
                path = render_mujoco_animation(run_dir, out, fps=args.fps, progress=progress)
        except RenderUnavailable as exc:
            print(f"avsc: no 3-D view: {exc}; falling back to the 2-D animation", file=sys.stderr)
            return _animate_2d(args)
        except ValueError as exc:
            raise CliError(str(exc)) from None
        paths = [path]
        if (run_dir / "report.html").is_file():
            from ..views.report import write_report

            paths.append(write_report(run_dir, render_missing=False))
        if not args.quiet:
            for p in paths:
                print(f"wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
            if path.suffix.lower() == ".gif" and out is None:
                print("a GIF, not an MP4: imageio-ffmpeg is not installed (pip install 'avsc[video]')")
        return EXIT_OK
    return _animate_2d(args)


def _frames_progress(quiet: bool):
    """A context giving ``progress(done, total)`` for rendered frames (a no-op when quiet or not a terminal)."""
    from contextlib import contextmanager

    @contextmanager
    def bar():
        if quiet or not sys.stderr.isatty():
            yield None
            return
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        with Progress(
            TextColumn("[bold]frames[/bold]"), BarColumn(), MofNCompleteColumn(), transient=True, console=Console(stderr=True)
        ) as prog:
            task = prog.add_task("frames", total=None)
            yield lambda done, total: prog.update(task, completed=done, total=total)

    return bar()
