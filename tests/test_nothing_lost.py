"""Nothing lost: atomic run folders, Ctrl-C at any moment, streamed metrics, bounded memory.

A run folder either does not exist, or is complete: a finished run, or a run
stopped by the first Ctrl-C whose ``metrics.json`` says ``"interrupted"`` and
whose ``trajectory.csv`` holds every sample up to that point in whole rows (a
second Ctrl-C while its figures are drawn skips them: ``tests/test_misleading.py``).
An interrupt at any other moment (a second Ctrl-C before the simulation stopped,
during the CSV, the metrics or the figures of a run not interrupted, SIGTERM)
leaves no folder and no temporary folder.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import avsc
from avsc import compute_metrics, load_scenario, simulate
from avsc.results import result as result_mod
from avsc.cli import run_scenario_to_folder
from avsc.results.metrics import MetricsAccumulator, window_metrics
from avsc.sim.models import column_names
from avsc.results.result import RowDecimator, load_run

NCOL = len(column_names(3, 1))


def _check_complete_csv(folder: Path, met: dict) -> np.ndarray:
    """Every line of the CSV is a whole row of finite numbers, and the rows are the ones the metrics count."""
    text = (folder / "trajectory.csv").read_text()
    assert text.endswith("\n")
    lines = text.splitlines()
    assert lines[0].split(",") == column_names(3, 1)
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]]).reshape(-1, NCOL)
    assert all(len(ln.split(",")) == NCOL for ln in lines[1:])
    assert rows.shape[0] == met["samples"]
    np.testing.assert_allclose(rows[:, 0], np.arange(rows.shape[0]) * 1e-3, rtol=0, atol=1e-9)  # no gap
    return rows


def _no_temporaries(parent: Path) -> None:
    assert [p.name for p in parent.iterdir() if p.name.startswith(".")] == []


# --- interrupts in-process ----------------------------------------------------------------------------


def _interrupt_after(monkeypatch, calls: int, times: int = 1):
    """Send SIGINT to ourselves from inside the ``calls``-th CSV write (``times`` signals)."""
    real = result_mod.RunWriter.write_rows
    count = [0]

    def write_rows(self, rows):
        real(self, rows)
        count[0] += 1
        if count[0] == calls:
            for _ in range(times):
                os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(result_mod.RunWriter, "write_rows", write_rows)


def test_first_ctrl_c_keeps_a_folder_marked_interrupted(tmp_path, monkeypatch):
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    _interrupt_after(monkeypatch, calls=3)
    sc = load_scenario("paper", ["simulation.duration=20"])
    res, met = run_scenario_to_folder(sc, tmp_path / "run", quiet=True, figures=False)
    assert res.status == "interrupted" and met["status"] == "interrupted"
    assert res.message == "interrupted at t = 3.0000 s (Ctrl-C)"
    run = tmp_path / "run"
    disk = json.loads((run / "metrics.json").read_text())
    assert disk["status"] == "interrupted" and disk["t_end"] == 3.0 and disk["samples"] == 3000
    rows = _check_complete_csv(run, disk)
    assert rows[-1, 0] == pytest.approx(2.999)
    # the folder reloads as an interrupted run; its metrics are those of the rows on disk
    back = load_run(run)
    assert back.status == "interrupted" and back.data.shape == (3000, NCOL)
    np.testing.assert_array_equal(back.data, rows)
    _no_temporaries(tmp_path)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


def test_second_ctrl_c_leaves_no_folder(tmp_path, monkeypatch):
    _interrupt_after(monkeypatch, calls=2, times=2)
    with pytest.raises(KeyboardInterrupt):
        run_scenario_to_folder(load_scenario("paper", ["simulation.duration=20"]), tmp_path / "run", quiet=True)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("where", ["write_rows", "write_json", "save_run_figures", "to_toml"])
def test_interrupt_anywhere_else_leaves_no_folder(tmp_path, monkeypatch, where):
    # an earlier complete run in the same place survives the interrupted one untouched
    old = tmp_path / "run"
    run_scenario_to_folder(load_scenario("paper", ["simulation.duration=0.01"]), old, figures=False, quiet=True)
    before = {p.name: p.read_bytes() for p in old.iterdir()}

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    import avsc.views.plots

    target = {
        "write_rows": (result_mod.RunWriter, "write_rows"),
        "write_json": (result_mod, "write_json"),
        "save_run_figures": (avsc.views.plots, "save_run_figures"),
        "to_toml": (avsc.Scenario, "to_toml"),
    }[where]
    monkeypatch.setattr(*target, boom)
    with pytest.raises(KeyboardInterrupt):
        run_scenario_to_folder(load_scenario("paper", ["simulation.duration=0.5"]), old, quiet=True)
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
    assert {p.name: p.read_bytes() for p in old.iterdir()} == before


def test_ctrl_c_during_the_commit_is_held_until_the_folder_is_in_place(tmp_path, monkeypatch):
    real = os.replace

    def replace(a, b):
        os.kill(os.getpid(), signal.SIGINT)  # arrives between the renames
        real(a, b)

    monkeypatch.setattr(result_mod.os, "replace", replace)  # (os.replace everywhere: no report below)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt, match="committed complete"):
        run_scenario_to_folder(load_scenario("paper", ["simulation.duration=0.2"]), run, figures=False, report=False,
                              quiet=True)
    met = json.loads((run / "metrics.json").read_text())
    assert met["status"] == "ok"
    _check_complete_csv(run, met)
    _no_temporaries(tmp_path)


# --- interrupts of the real command -----------------------------------------------------------------


def _start(tmp_path, duration=600):
    cmd = [sys.executable, "-m", "avsc.cli", "run", "paper", "--set", f"simulation.duration={duration}",
           "--out", str(tmp_path / "run")]
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:  # wait until rows stream into the temporary folder
        csv = [d / "trajectory.csv" for d in tmp_path.iterdir() if d.name.startswith(".run.")]
        if csv and csv[0].is_file() and csv[0].stat().st_size > 300_000:
            return p
        time.sleep(0.05)
    p.kill()
    pytest.fail("the run did not start streaming")


@pytest.mark.slow
def test_ctrl_c_on_the_command_line(tmp_path):
    p = _start(tmp_path)
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "Traceback" not in err and err.count("\n") == 2  # what it does now, then what it kept
    first, last = err.splitlines()
    assert first.startswith("avsc: interrupted at t = ") and "drawing its figures (Ctrl-C again skips them" in first
    assert last.startswith("avsc: interrupted at t = ") and "partial run kept in" in last
    run = tmp_path / "run"
    met = json.loads((run / "metrics.json").read_text())
    assert met["status"] == "interrupted" and 0.5 < met["t_end"] < 600
    rows = _check_complete_csv(run, met)
    assert rows[-1, 0] == pytest.approx(met["t_end"] - 1e-3)
    assert (run / "fig07_path.png").is_file()  # the partial run is drawn too
    _no_temporaries(tmp_path)


@pytest.mark.slow
def test_sigterm_leaves_nothing(tmp_path):
    p = _start(tmp_path)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130 and "nothing written" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# --- streamed metrics -------------------------------------------------------------------------------


def test_streamed_metrics_equal_the_whole_run_metrics():
    sc = load_scenario("fast-obstacle", ["simulation.duration=3", "faults.q_noise_std=1e-4",
                                         "faults.drop_probability=0.05", "faults.failed_joint=3",
                                         "faults.failure_time=2.0"])
    res = simulate(sc)
    whole = compute_metrics(res)
    assert whole["collision"] and whole["faults"]["dropped_samples"] > 0  # every branch is exercised
    rng = np.random.default_rng(1)
    acc = MetricsAccumulator(sc, res.columns, window=0.7)
    cuts = np.sort(rng.choice(np.arange(1, len(res.t)), 40, replace=False))
    for part in np.split(res.data, cuts):
        acc.update(part)
    streamed = acc.metrics(res.status, res.message, res.t_end, res.final_state.get("saturation"),
                           contact=res.final_state.get("contact"))  # as `avsc run`
    assert streamed.keys() == whole.keys()
    for key, v in whole.items():
        if isinstance(v, float) and "rms" in key:
            assert streamed[key] == pytest.approx(v, rel=1e-12), key
        elif key == "faults":
            for fk, fv in v.items():
                assert streamed[key][fk] == (pytest.approx(fv, rel=1e-12) if "rms" in fk else fv), fk
        else:
            assert streamed[key] == v, key
    # and the windows equal numpy over the whole run
    err = np.hypot(*(res.x - res.x_d).T)
    w = acc.windows()
    for a, b in zip(w, window_metrics(res, 0.7), strict=True):
        assert a == pytest.approx(b, rel=1e-12)
    assert res.status == "diverged"  # the failed actuator: the windows stop where the run stopped
    assert len(w) == math.floor(res.t[-1] / 0.7) + 1
    prev_last = None
    for i, rec in enumerate(w):
        sel = (res.t >= i * 0.7) & (res.t < (i + 1) * 0.7)
        assert rec["rms_error_m"] == pytest.approx(np.sqrt(np.mean(err[sel] ** 2)), rel=1e-12)
        assert rec["max_error_m"] == np.max(err[sel])
        assert rec["min_clearance_m"] == np.min(res.clearance(0)[sel])
        last = np.flatnonzero(sel)[-1]
        np.testing.assert_array_equal([rec[f"kappa_hat{g + 1}"] for g in range(8)], res.kappa_hat[last])
        tv, t = res["torque_variation"], res.t
        d_tv = tv[last] - (tv[prev_last] if prev_last is not None else 0.0)
        d_t = t[last] - (t[prev_last] if prev_last is not None else 0.0)
        assert rec["torque_variation_per_s"] == pytest.approx(d_tv / d_t, rel=1e-12)
        prev_last = last


def test_row_decimator():
    data = np.arange(103 * 2, dtype=float).reshape(103, 2)
    dec = RowDecimator(103, 10)
    assert dec.stride == 11
    for part in np.split(data, [5, 6, 40, 77]):
        dec.update(part)
    np.testing.assert_array_equal(dec.data(2), np.vstack([data[::11], data[-1:]]))
    full = RowDecimator(103, 1000)
    full.update(data)
    np.testing.assert_array_equal(full.data(2), data)


# --- memory and speed of a long streamed run ----------------------------------------------------------

_LONG_RUN = r"""
import json, resource, sys, time
from pathlib import Path
import avsc
from avsc.results import result
from avsc.cli import run_scenario_to_folder
stamps = []
real = result.RunWriter.write_rows
def write_rows(self, rows):
    real(self, rows)
    stamps.append(time.process_time())   # this process's CPU time: other processes add (almost) nothing
result.RunWriter.write_rows = write_rows
peak = []
for d in (5, 30):
    stamps.clear()
    sc = avsc.load_scenario("paper", [f"simulation.duration={d}"])
    run_scenario_to_folder(sc, Path(sys.argv[1]) / f"r{d}", figures=False, quiet=True, figure_rows=1000)
    peak.append(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
print(json.dumps({"peak_mb": peak, "chunk_s": list(__import__("numpy").diff(stamps))}))
"""


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="ru_maxrss in kB is Linux's")
def test_long_run_memory_is_bounded_and_chunks_do_not_slow_down(tmp_path):
    r = subprocess.run([sys.executable, "-c", _LONG_RUN, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    short, long = out["peak_mb"]
    # 25 s more of logging at 1 kHz is 25,000 rows of 35 floats (7 MB, twice that if they were also
    # concatenated): kept in memory it would raise the peak by well over 5 MB
    assert long - short < 5.0, out["peak_mb"]
    t = np.array(out["chunk_s"])  # 30 chunks of 1 s simulated
    assert len(t) == 29
    # CPU time of this process per chunk (not wall time: a busy machine slowed every later chunk of
    # one CI run by 1.6x); other processes can still add a little, so the fastest chunk of each end
    # is the robust measure
    assert np.min(t[-8:]) < 1.5 * np.min(t[:8]), t
