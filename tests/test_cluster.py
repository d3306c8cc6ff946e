"""Runs on a Dask cluster (loopback only): same table as the process pool, faults, Ctrl-C, warm workers."""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

import avsc
from avsc.studies import batch
from avsc.studies import executors as ex
from avsc.studies.batch import simulate_many
from avsc.cli import main
from avsc.scenario import load_scenario
from avsc.studies.sweep import table_rows

WALL = "wall_time_s"
SWEEP = ["sweep", "paper", "--set", "simulation.duration=0.5", "--sample", "6", "--range", "controller.alpha=5:40",
         "--range", "robot.payload_mass=0:3", "--grid", "faults.q_noise_std=0,1e-4", "--seed", "3", "-q"]


def _env() -> dict:
    """The environment of a subprocess: this avsc first on the path (a worker imports the same code)."""
    env = dict(os.environ)
    src = str(Path(avsc.__file__).resolve().parents[1])
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _table(folder: Path) -> list[dict]:
    return list(csv.DictReader(open(folder / "sweep.csv", encoding="utf-8")))


def _without_wall_time(folder: Path) -> str:
    """sweep.csv with the wall-time column cut out (the only column that may differ)."""
    lines = (folder / "sweep.csv").read_text(encoding="utf-8").splitlines()
    col = lines[0].split(",").index(WALL)
    out = []
    for ln in lines:
        cells = next(csv.reader([ln]))
        del cells[col]
        out.append(cells)
    return json.dumps(out)


@pytest.fixture(autouse=True)
def deadline():
    """No test here waits forever on a cluster: after 300 s the main thread gets a KeyboardInterrupt."""
    import _thread
    import threading

    timer = threading.Timer(300.0, _thread.interrupt_main)
    timer.daemon = True
    timer.start()
    yield
    timer.cancel()


@pytest.fixture(scope="module")
def in_process_client():
    """A Dask client whose single worker is a thread of this process (so monkeypatches reach it)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0")
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.mark.slow
def test_sweep_csv_is_byte_identical_on_the_pool_local_1_and_local_2(tmp_path):
    tables = {}
    for name, extra in [("pool", ["--workers", "2"]), ("local1", ["--cluster", "local:1"]),
                        ("local2", ["--cluster", "local:2"])]:
        assert main([*SWEEP, "--out", str(tmp_path / name), *extra]) == 0
        tables[name] = _without_wall_time(tmp_path / name)
        spec = json.loads((tmp_path / name / "sweep.json").read_text())
        assert spec["runs_done"] == 12 and not spec["interrupted"]
    assert tables["pool"] == tables["local1"] == tables["local2"]
    rows = _table(tmp_path / "local2")
    assert [int(r["run"]) for r in rows] == list(range(12)) and {r["status"] for r in rows} == {"ok"}
    assert len({r["rms_error_m"] for r in rows}) == 12  # twelve different runs
    # and a row is the run itself, simulated here
    r = rows[7]
    sc = load_scenario("paper", ["simulation.duration=0.5", f"faults.q_noise_std={r['faults.q_noise_std']}",
                                 f"controller.alpha={r['controller.alpha']}", f"robot.payload_mass={r['robot.payload_mass']}"])
    met = avsc.compute_metrics(avsc.simulate(sc))
    assert float(r["rms_error_second_half_m"]) == met["rms_error_second_half_m"]
    assert float(r["min_clearance_m"]) == met["min_clearance_m"]


def _start_scheduler(tmp_path: Path) -> tuple[subprocess.Popen, str]:
    sched_file = tmp_path / "scheduler.json"
    p = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                          "--no-dashboard", "--scheduler-file", str(sched_file)],
                         env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if sched_file.is_file() and sched_file.stat().st_size:
            try:
                return p, json.loads(sched_file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        time.sleep(0.1)
    p.kill()
    pytest.fail("the scheduler did not start")


def _start_worker(address: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                             "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"],
                            env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_changes_nothing(tmp_path):
    distributed = pytest.importorskip("distributed")
    scs = [load_scenario("paper", ["simulation.duration=1", f"controller.alpha={a}", "faults.q_noise_std=1e-4"])
           for a in range(5, 45, 2)]
    expected = simulate_many(scs, workers=2)
    sched, address = _start_scheduler(tmp_path)
    procs = [sched]
    try:
        procs += [_start_worker(address), _start_worker(address)]
        with distributed.Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            pids = client.run(os.getpid)  # worker address -> pid
            killed: dict = {}

            def kill_one(i: int, out) -> None:
                if not killed:
                    victim = sorted(pids)[0]
                    killed["had"] = list(client.processing().get(victim, ()))
                    os.kill(pids[victim], signal.SIGKILL)
                    killed["pid"] = pids[victim]

            got = simulate_many(scs, executor=client, on_outcome=kill_one)
            assert killed["had"], "the killed worker held no run: the test did not test anything"
            assert len(client.nthreads()) == 1  # the scheduler lost it
        assert [o.metrics for o in got] == [o.metrics for o in expected]
        assert [o.status for o in got] == ["ok"] * len(scs)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


@pytest.mark.slow
def test_a_run_that_raises_is_an_error_row(tmp_path, monkeypatch, in_process_client):
    real = batch.simulate

    def simulate(sc, **kw):
        if sc.controller.alpha == 7.0:
            raise FloatingPointError("no good\nsecond line")
        return real(sc, **kw)

    monkeypatch.setattr(batch, "simulate", simulate)
    scs = [load_scenario("paper", ["simulation.duration=0.2", f"controller.alpha={a}"]) for a in (5.0, 7.0, 9.0)]
    for kw in ({"workers": 2}, {"executor": in_process_client}):  # forked workers inherit the patch
        outs = simulate_many(scs, **kw)
        assert [o.status for o in outs] == ["ok", "error", "ok"]
        assert outs[1].message == "FloatingPointError: no good"
    header, rows = table_rows(["controller.alpha"], [{"controller.alpha": "7.0"}], outs[1:2])
    assert rows[0][header.index("status")] == "error" and rows[0][-1] == "FloatingPointError: no good"


@pytest.mark.slow
def test_a_task_dask_cannot_run_is_an_error_row(monkeypatch, in_process_client):
    def broken(sc, keep):
        raise RuntimeError("worker-side failure")

    monkeypatch.setattr(batch, "_run_one", broken)
    scs = [load_scenario("paper", ["simulation.duration=0.1"])]
    (out,) = simulate_many(scs, executor=in_process_client)
    assert out.status == "error" and out.message == "RuntimeError: worker-side failure"


@pytest.mark.slow
def test_an_exception_in_the_client_cancels_the_pending_runs(in_process_client):
    scs = [load_scenario("paper", ["simulation.duration=0.5", f"controller.alpha={a}"]) for a in range(5, 35)]

    def stop(i: int, out) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate_many(scs, executor=in_process_client, on_outcome=stop)
    deadline = time.monotonic() + 20
    left = None
    while time.monotonic() < deadline:
        left = in_process_client.run_on_scheduler(
            lambda dask_scheduler: sum(k.startswith("avsc-run-") for k in map(str, dask_scheduler.tasks)))
        if left == 0:
            break
        time.sleep(0.1)
    assert left == 0


@pytest.mark.slow
def test_workers_are_warmed_once_by_a_plugin(in_process_client):
    scs = [load_scenario("paper", ["simulation.duration=0.1"])] * 2
    simulate_many(scs, executor=in_process_client)
    plugins = in_process_client.run(lambda dask_worker: sorted(dask_worker.plugins))
    assert all("avsc-warm-kernels" in names for names in plugins.values()), plugins
    assert ex._warmed.get(in_process_client)


def test_unreachable_scheduler_one_line_exit_2_nothing_written(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(ex, "CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "sw"
    rc = main([*SWEEP, "--out", str(out), "--cluster", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "tcp://127.0.0.1:9" in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("spec", ["local:0", "local:x"])
def test_bad_local_spec(tmp_path, capsys, spec):
    assert main([*SWEEP, "--out", str(tmp_path / "sw"), "--cluster", spec]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and spec in err and "local:N" in err
    assert list(tmp_path.iterdir()) == []


def test_without_dask_cluster_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if it were not installed
    assert main([*SWEEP, "--out", str(tmp_path / "sw"), "--cluster", "local:1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'avsc[cluster]'" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("where", [["--workers", "2"], ["--cluster", "local:1"]])
def test_ctrl_c_keeps_the_finished_rows(tmp_path, where):
    out = tmp_path / "sw"
    cmd = [sys.executable, "-m", "avsc.cli", "sweep", "paper", "--set", "simulation.duration=1", "--sample", "400",
           "--range", "controller.alpha=5:40", "--out", str(out), *where]
    p = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    streamed = 0
    while time.monotonic() < deadline and p.poll() is None:  # wait for rows in the temporary folder
        tables = [d / "sweep.csv" for d in tmp_path.iterdir() if d.name.startswith(".sw.")]
        if tables and tables[0].is_file():
            streamed = tables[0].read_text().count("\n") - 1
            if streamed >= 3:
                break
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert streamed >= 3, err
    assert p.returncode == 130, err
    assert "Traceback" not in err and "are kept in" in err, err
    spec = json.loads((out / "sweep.json").read_text())
    rows = _table(out)
    assert spec["interrupted"] and spec["runs_done"] == len(rows)
    assert streamed <= len(rows) < 400
    runs = [int(r["run"]) for r in rows]
    assert runs == sorted(runs) and runs[:streamed] == list(range(streamed))
    assert {r["status"] for r in rows} == {"ok"}
    assert not [d for d in tmp_path.iterdir() if d.name.startswith(".")]


@pytest.mark.slow
def test_compare_and_stability_on_a_cluster_match_the_pool(tmp_path):
    cmp = ["compare", "paper", "--controllers", "avs,pd-sliding", "--set", "simulation.duration=0.2", "--no-figures",
           "--no-report", "-q"]
    assert main([*cmp, "--out", str(tmp_path / "c0")]) == 0
    assert main([*cmp, "--out", str(tmp_path / "c1"), "--cluster", "local:1"]) == 0
    assert (tmp_path / "c0" / "comparison.csv").read_text() == (tmp_path / "c1" / "comparison.csv").read_text()
    for law in ("avs", "pd-sliding"):
        assert (tmp_path / "c0" / law / "trajectory.csv").read_bytes() == (tmp_path / "c1" / law / "trajectory.csv").read_bytes()
    # and the folder written from the batch's result is the one `avsc run` streams
    assert main(["run", "paper", "--set", "simulation.duration=0.2", "--no-report", "-q", "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "trajectory.csv").read_bytes() == (tmp_path / "c1" / "avs" / "trajectory.csv").read_bytes()
    assert (tmp_path / "r" / "metrics.json").read_text() == (tmp_path / "c1" / "avs" / "metrics.json").read_text()
    st = ["stability", "paper", "--periods-ms", "0.5,2", "--values", "1,auto", "--duration", "0.3", "--no-figures", "-q"]
    assert main([*st, "--out", str(tmp_path / "s0"), "--jobs", "1"]) == 0
    assert main([*st, "--out", str(tmp_path / "s1"), "--cluster", "local:1"]) == 0
    assert (tmp_path / "s0" / "stability.csv").read_text() == (tmp_path / "s1" / "stability.csv").read_text()


@pytest.mark.slow
def test_tune_and_envelope_on_a_cluster_match_the_pool(tmp_path):
    tn = ["tune", "paper", "--trials", "3", "--seed", "1", "--set", "simulation.duration=0.2", "--no-figures",
          "--no-report", "-q"]
    assert main([*tn, "--workers", "1", "--out", str(tmp_path / "t0")]) == 0
    assert main([*tn, "--workers", "1", "--out", str(tmp_path / "t1"), "--cluster", "local:1"]) == 0
    # the study ran in this process (its journal beside the folder), the runs on the worker
    assert (tmp_path / "t1.journal").is_file()
    for name in ("tuned.toml", "trials.csv"):
        a = (tmp_path / "t0" / name).read_text().splitlines()
        b = (tmp_path / "t1" / name).read_text().splitlines()
        if name == "trials.csv":  # apart from the wall-time columns
            wall = {i for i, h in enumerate(a[0].split(",")) if h in ("duration_s", "wall_time_s")}
            assert wall

            def strip(rows):
                return [",".join(c for i, c in enumerate(r.split(",")) if i not in wall) for r in rows]

            a, b = strip(a), strip(b)
        assert a == b, name
    env = ["envelope", "paper-intrude", "--speeds", "0.5", "--offsets", "0.3", "--no-figures", "-q"]
    assert main([*env, "--out", str(tmp_path / "e0"), "--workers", "1"]) == 0
    assert main([*env, "--out", str(tmp_path / "e1"), "--cluster", "local:1"]) == 0
    assert (tmp_path / "e0" / "envelope.csv").read_text() == (tmp_path / "e1" / "envelope.csv").read_text()
