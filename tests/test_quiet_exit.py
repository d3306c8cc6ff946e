"""A study that succeeds prints no traceback, however its worker pool is torn down.

The CLI turns SIGTERM into ``KeyboardInterrupt`` so that a killed run leaves no temporary
folder.  Forked pool workers used to inherit that handler: when the pool closed it sent them
SIGTERM, and a worker caught in the middle of its loop printed
``Process ForkPoolWorker-2: Traceback ... KeyboardInterrupt`` after the table, with exit 0.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from avsc.studies.batch import _ignore_sigint

REPEATS = 6


def test_pool_initializer_restores_the_default_sigterm():
    def handler(signum, frame):  # the CLI's kind of handler
        raise KeyboardInterrupt

    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    previous_term = signal.signal(signal.SIGTERM, handler)
    try:
        _ignore_sigint()
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, previous_term)
        signal.signal(signal.SIGINT, previous_int)


def _avsc(args, cwd):
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(
        [sys.executable, "-c", "import sys; from avsc.cli import main; sys.exit(main())", *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=300,
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "paper", "--grid", "controller.Lambda1=5,10,20", "--grid", "controller.name=avs,avs-53",
         "--set", "simulation.duration=0.05", "--workers", "2", "-q"],
        ["stability", "paper", "--periods-ms", "0.1,0.2", "--values", "1,auto", "--duration", "0.05",
         "--workers", "2", "--no-figures", "-q"],
    ],
    ids=["sweep", "stability"],
)
def test_study_commands_print_no_traceback_after_success(tmp_path, args):
    for k in range(REPEATS):
        out = tmp_path / f"out{k}"
        proc = _avsc([*args, "--out", str(out)], tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert "Traceback" not in proc.stderr and "KeyboardInterrupt" not in proc.stderr, proc.stderr
        assert out.is_dir()
