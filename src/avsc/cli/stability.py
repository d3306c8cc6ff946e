"""``avsc stability``: stable/diverged over the control period against a scenario key."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Callable

from ..scenario import load_scenario
from .folders import announce_folder, output_folder
from .exits import EXIT_OK, CliError
from .options import executor_for
from .options import check_duration, check_workers
from .._glossary import COMMAND


def _split(text: str, what: str) -> list[str]:
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise CliError(f"{what}: needs a comma-separated list")
    return items


def _periods_ms(text: str) -> list[float]:
    out = []
    for x in _split(text, "--periods-ms"):
        try:
            v = float(x)
        except ValueError:
            raise CliError(f"--periods-ms: {x!r} is not a number (control periods in ms)") from None
        if not (math.isfinite(v) and v > 0.0):
            raise CliError(f"--periods-ms: periods must be > 0 ms; got {x}")
        out.append(v * 1e-3)
    return out


def _cell_progress(quiet: bool, total: int, describe: Callable[[int], str]):
    """Progress over map cells: a bar on a terminal, else one line per cell on stderr."""
    from contextlib import contextmanager

    @contextmanager
    def ctx():
        if quiet:
            yield lambda done, tot, i, met: None
            return
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            with Progress(TextColumn("[bold]stability[/bold]"), BarColumn(), MofNCompleteColumn(),
                          TimeRemainingColumn(), transient=True, console=Console(stderr=True)) as bar:
                task = bar.add_task("cells", total=total)
                yield lambda done, tot, i, met: bar.update(task, completed=done)
            return

        def line(done: int, tot: int, i: int, met: dict) -> None:
            print(f"[{done}/{tot}] {describe(i)}: {met['status']}", file=sys.stderr, flush=True)

        yield line

    return ctx()


@COMMAND
def cmd_stability(args: argparse.Namespace) -> int:
    """``avsc stability``."""
    from ..studies import stability as st

    periods = _periods_ms(args.periods_ms) if args.periods_ms else list(st.DEFAULT_PERIODS)
    values = _split(args.values, "--values") if args.values else list(st.DEFAULT_VALUES)
    if args.values is None and args.key != st.DEFAULT_KEY:
        raise CliError(f"--values: needed with --key {args.key} (the defaults are for {st.DEFAULT_KEY})")
    check_workers(args.workers)
    check_duration(args.duration)
    base = load_scenario(args.scenario, args.set)
    cells = st.build_cells(args.scenario, args.set, periods, args.key, values, args.duration)
    out = output_folder(args.out, args.scenario, "-stability", name=base.name, quiet=True)  # said once the cluster answers
    from ..results.result import check_replaceable

    check_replaceable(out)  # before the map is computed
    from ..studies.batch import default_workers

    jobs = args.workers or default_workers()

    def describe(i: int) -> str:
        return f"T = {cells[i].period * 1e3:g} ms, {args.key} = {cells[i].requested}"

    with executor_for(args.cluster) as ex:
        announce_folder(args.out, out, args.scenario, "-stability", name=base.name, quiet=args.quiet)
        with _cell_progress(args.quiet, len(cells), describe) as prog:
            metrics = st.simulate_cells([c.scenario for c in cells], jobs=jobs, progress=prog, executor=ex)
    rows = st.stability_rows(cells, metrics, args.key)

    def write(folder: Path) -> None:
        (folder / "scenario.toml").write_text(base.to_toml(), encoding="utf-8")
        st.write_csv(folder / "stability.csv", rows)
        if not args.no_figures:
            _save_stability_figure(st.grid_arrays(rows), folder, args.key, args.svg)

    from ..results.result import atomic_folder

    with atomic_folder(out) as folder:
        write(folder)
    if not args.quiet:
        g = st.grid_arrays(rows)
        for i, v in enumerate(g["values"]):
            ok = g["periods"][g["stable"][i]]
            lim = f"stable up to {ok.max() * 1e3:.3g} ms" if ok.size else "never stable"
            gaps = " (with gaps)" if ok.size and not g["stable"][i][g["periods"] <= ok.max()].all() else ""
            print(f"{args.key} = {v:.4g}{' (auto)' if g['requested'][i] == 'auto' else ''}: {lim}{gaps}")
        print(f"wrote {out}/")
    return EXIT_OK


def _save_stability_figure(g: dict, folder: Path, key: str, svg: bool) -> None:
    from ..views.stability_plot import save_stability_figure

    save_stability_figure(g, folder, key, svg=svg)
