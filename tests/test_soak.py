"""A shortened soak of the paper's adaptive law (the README reports the 600 s run of `avsc soak paper`).

40 s simulated, streamed to a run folder with 20 s windows: the law keeps tracking
after its transient, the adaptive gains stay finite and bounded, the chattering
per window settles, and the windowed metrics agree with the samples on disk.
"""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from avsc import load_scenario
from avsc.cli import main
from avsc.results.metrics import WINDOW_COLUMNS


@pytest.fixture(scope="module")
def soak(tmp_path_factory):
    out = tmp_path_factory.mktemp("soak") / "paper-soak"
    assert main(["soak", "paper", "--duration", "40", "--window", "20", "--out", str(out), "-q"]) == 0
    return out


@pytest.mark.slow
def test_soak_tracks_and_stays_bounded(soak):
    met = json.loads((soak / "metrics.json").read_text())
    assert met["status"] == "ok" and met["t_end"] == 40.0 and met["samples"] == 40000
    with open(soak / "windows.csv") as fh:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    assert [r["t_start"] for r in rows] == [0.0, 20.0]
    # after the first window's transient (from the stretched pose) the error is that of the paper's run
    assert rows[1]["rms_error_m"] < 2e-3 and rows[1]["max_error_m"] < 5e-3
    assert met["collision"] is False and met["min_clearance_m"] > 0.01
    kap = np.array([[r[f"kappa_hat{g + 1}"] for g in range(8)] for r in rows])
    assert np.all(np.isfinite(kap)) and np.all(kap >= 0.0)
    assert max(met["max_kappa_hat"]) < 10.0  # sigma-modification keeps them O(1/beta ...) here
    # the chattering (sum |d tau| per s at 10 kHz) of the second window is of the order of the first's
    assert 0.5 < rows[1]["torque_variation_per_s"] / rows[0]["torque_variation_per_s"] < 5.0
    assert (soak / "soak.png").is_file() and not (soak / "soak.svg").exists()  # SVG only with --svg


@pytest.mark.slow
def test_soak_windows_agree_with_the_samples_on_disk(soak):
    data = np.loadtxt(soak / "trajectory.csv", delimiter=",", skiprows=1)
    with open(soak / "trajectory.csv") as fh:
        cols = fh.readline().strip().split(",")
    c = {name: i for i, name in enumerate(cols)}
    t = data[:, c["t"]]
    err = np.hypot(data[:, c["x"]] - data[:, c["x_d"]], data[:, c["y"]] - data[:, c["y_d"]])
    with open(soak / "windows.csv") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames[: len(WINDOW_COLUMNS)] == WINDOW_COLUMNS
        rows = [{k: float(v) for k, v in r.items()} for r in reader]
    for i, r in enumerate(rows):
        sel = (t >= 20.0 * i) & (t < 20.0 * (i + 1))
        assert r["rms_error_m"] == pytest.approx(np.sqrt(np.mean(err[sel] ** 2)), rel=1e-12)
        assert r["max_error_m"] == np.max(err[sel])
        last = np.flatnonzero(sel)[-1]
        assert r["kappa_hat1"] == data[last, c["kappa_hat1"]]
        assert r["wall_s"] > 0.0
    met = json.loads((soak / "metrics.json").read_text())
    assert met["rms_error_m"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-12)
    assert met["final_kappa_hat"] == list(data[-1, c["kappa_hat1"] : c["kappa_hat8"] + 1])


def test_soak_command_errors(capsys, tmp_path):
    assert main(["soak", "paper", "--window", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--window: must be > 0 s" in capsys.readouterr().err
    assert main(["soak", "paper", "--duration", "-1", "--out", str(tmp_path / "x")]) == 2
    assert "simulation.duration" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert load_scenario("paper").simulation.duration == 20.0  # the soak's duration is an override only
