"""The benchmark scripts run (with tiny settings), so they cannot rot."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.parametrize(
    "script, extra",
    [
        pytest.param("bench_closed_loop.py", ["--b-duration", "0.02", "--c-duration", "0.002"], marks=pytest.mark.slow),
        pytest.param("bench_batch.py", ["--count", "2", "--workers", "2"], marks=pytest.mark.slow),
        pytest.param("bench_cluster.py", ["--count", "4"], marks=pytest.mark.slow),
        pytest.param("bench_scaling.py", [], marks=pytest.mark.slow),
        # its timing kernels are compiled in every process (no cache): slow even on a warm cache
        pytest.param("bench_step.py", ["--calls", "500"], marks=pytest.mark.slow),
    ],
)
def test_benchmark_script_runs(tmp_path, script, extra):
    out = tmp_path / "r.json"
    subprocess.run([sys.executable, str(BENCH / script), "--runs", "1", "--json", str(out), *extra], check=True,
                   capture_output=True, text=True, timeout=600)
    res = json.loads(out.read_text())
    assert res["machine"]["cores"] >= 1
    if script == "bench_closed_loop.py":
        assert res["max_xy_deviation_b_vs_a_m"] < 1e-9  # MuJoCo integrates the same arm
        assert res["max_rel_deviation_c_vs_a"] < 1e-9
    if script == "bench_step.py":
        assert res["step_along_trajectory"]["calls"] == 500 and res["law_us"] > 0
    if script == "bench_scaling.py":
        # bounded runs are all a timing needs: a link may touch its obstacle or a motor sit at its limit
        # ('collided', 'saturated': not judged)
        assert len(res["rows"]) == 4 and all(r["status"] in ("ok", "collided", "saturated") for r in res["rows"])


@pytest.mark.slow
def test_the_spatial_soak_benchmark_prints_its_bars(tmp_path):
    out = tmp_path / "soak.json"
    r = subprocess.run([sys.executable, str(BENCH / "soak_spatial.py"), "--scale", "0.1", "--only", "iiwa14 simulation",
                        "--json", str(out)], check=True, capture_output=True, text=True, timeout=600)
    (case,) = json.loads(out.read_text())
    assert case["case"] == "iiwa14 simulation.control_period=0.002" and case["duration_s"] == 30.0
    assert set(case["bars"]) == {"finished", "rms", "saturation", "kappa_growth"}
    assert case["bars"]["finished"]["met"] and "finished" in r.stdout and "required" in r.stdout


def test_the_shared_helpers_record_the_machine_and_summarise_times(tmp_path):
    sys.path.insert(0, str(BENCH))
    try:
        import common
    finally:
        sys.path.remove(str(BENCH))
    m = common.machine()
    assert m["cores"] >= 1 and len(common.load_average().split()) == 3
    assert common.summary([3.0, 1.0, 2.0]) == {"median": 2.0, "min": 1.0, "max": 3.0, "runs": 3}
    common.save(str(tmp_path / "r.json"), {"machine": m})
    assert json.loads((tmp_path / "r.json").read_text())["machine"] == json.loads(json.dumps(m))


def test_the_shared_command_line_and_record(monkeypatch, capsys):
    sys.path.insert(0, str(BENCH))
    try:
        import common
    finally:
        sys.path.remove(str(BENCH))
    monkeypatch.setattr(sys, "argv", ["bench", "--runs", "2", "--count", "7", "--b-duration", "0.5"])
    args = common.arguments("Title line.\n\nMore.", runs=5, count=dict(type=int, default=3), b_duration=dict(type=float))
    assert (args.runs, args.count, args.b_duration, args.json) == (2, 7, 0.5, None)
    monkeypatch.setattr(sys, "argv", ["bench"])
    assert common.arguments("T.", runs=9).runs == 9
    rec = common.measured("0.10 0.20 0.30", {"x": 1})
    assert rec["x"] == 1 and rec["load_average_before"] == "0.10 0.20 0.30" and rec["machine"]["cores"] >= 1
    assert "load average before/after: 0.10 0.20 0.30 / " in capsys.readouterr().out
