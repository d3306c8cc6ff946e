"""`avsc compare`: fair by construction, one folder per law, tables and overlay figures."""
from __future__ import annotations

import ast
import csv
import json
from pathlib import Path

import numpy as np
import pytest

import avsc
from avsc.cli import main
from avsc.studies.compare import check_controller_names, controller_variants
from avsc.control.controllers import CONTROLLERS
from avsc.sim.models import build_models, link_table
from avsc.results.result import load_run
from avsc.scenario import ScenarioError

SRC = Path(avsc.__file__).parent
OVERLAYS = ("fig11_x_time", "fig12_y_time", "fig13_clearance_link1", "tracking_error", "tracking_error_model", "torques")


def test_variants_differ_only_in_the_controller_name():
    sc = avsc.load_scenario("paper-payload", ["simulation.duration=0.3", "faults.q_noise_std=1e-4"])
    variants = controller_variants(sc, list(CONTROLLERS))
    base = sc.model_dump()
    for var in variants:
        d = var.model_dump()
        assert d["controller"].pop("name") == var.controller.name
        ref = {**base, "controller": {k: v for k, v in base["controller"].items() if k != "name"}}
        assert d == ref
    assert [v.controller.name for v in variants] == list(CONTROLLERS)


def test_every_law_gets_the_same_plant_rate_and_initial_state():
    """Packed plant, loop and estimate arrays are equal, and every run starts from the same logged state."""
    sc = avsc.load_scenario("paper-payload", ["simulation.duration=0.002", "simulation.log_every=1"])
    variants = controller_variants(sc, list(CONTROLLERS))
    mds = [build_models(v) for v in variants]
    first = [avsc.simulate(v).data[0] for v in variants]
    res0 = avsc.simulate(variants[0])
    i_q = [res0.columns.index(c) for c in ("q1", "q2", "q3", "dq1", "dq2", "dq3", "x_m", "y_m", "obs1_x", "obs1_y")]
    for md, row in zip(mds[1:], first[1:]):
        for key in ("plant_dyn", "plant_visc", "plant_coul", "torque_limit", "est_dyn", "est_aux", "q0", "dq0",
                    "obs_rows", "path", "ref_model", "crit", "faults"):
            np.testing.assert_array_equal(getattr(md, key), getattr(mds[0], key), err_msg=key)
        for key in ("plant_g", "T", "substeps", "n_steps", "log_every"):
            assert getattr(md, key) == getattr(mds[0], key), key
        np.testing.assert_array_equal(row[i_q], first[0][i_q])
    assert len({md.ctrl_code for md in mds}) == len({info.code for info in CONTROLLERS.values()})  # one kernel each


def test_payload_and_friction_are_in_the_plant_only():
    sc = avsc.load_scenario("paper-payload")
    md = build_models(sc)
    assert sc.robot.payload_mass == 1.0 and sc.robot.viscous_friction == [0.5, 0.5, 0.5]
    np.testing.assert_array_equal(md.est_dyn, link_table(sc.robot))  # nominal links, no payload
    assert md.plant_dyn[-1, 1] == pytest.approx(2.0)  # last link 1 kg + 1 kg payload
    assert md.plant_dyn[-1, 2] == pytest.approx((0.25 + 0.5) / 2.0)  # centre of mass moves out
    np.testing.assert_array_equal(md.plant_visc, [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(md.est_aux, [9.81, 0.0, 0.0, 0.0])


def _imported(path: Path) -> set[str]:
    """Absolute names a module imports, lazy imports inside functions included.

    ``from P import x`` yields both ``P`` and ``P.x`` (``x`` may be a submodule).
    """
    rel = path.relative_to(SRC.parent).with_suffix("").parts
    pkg = list(rel[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = pkg[: len(pkg) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def _module_of(name: str) -> str | None:
    """The avsc module (file) a dotted name lives in, or None outside the package."""
    parts = name.split(".")
    while parts and parts[0] == "avsc":
        f = SRC.parent.joinpath(*parts)
        if f.with_suffix(".py").is_file() or (f / "__init__.py").is_file():
            return ".".join(parts)
        parts = parts[:-1]
    return None


def _file_of(mod: str) -> Path:
    f = SRC.parent.joinpath(*mod.split("."))
    return f.with_suffix(".py") if f.with_suffix(".py").is_file() else f / "__init__.py"


def _reach(start: str) -> set[str]:
    """Every avsc module that importing ``start`` can load, through any chain of (lazy) imports.

    Importing ``a.b.c`` also runs the ``__init__`` of ``a.b``; the top-level ``avsc/__init__``
    (the public facade, which re-exports across layers) is left out.
    """
    seen, todo = set(), [start]
    while todo:
        mod = todo.pop()
        if mod in seen or mod == "avsc":
            continue
        seen.add(mod)
        parents = [".".join(mod.split(".")[:k]) for k in range(2, len(mod.split(".")))]
        todo.extend(parents)
        todo.extend(m for m in map(_module_of, _imported(_file_of(mod))) if m)
    return seen


def _modules(*folders: str) -> list[str]:
    return sorted(
        ".".join(p.relative_to(SRC.parent).with_suffix("").parts).removesuffix(".__init__")
        for folder in folders
        for p in (SRC / folder).rglob("*.py")
    )


def test_no_controller_module_imports_the_plant():
    mods = _modules("control")
    assert "avsc.control.controllers.avs" in mods and "avsc.control.criterion" in mods
    for mod in mods:
        names = _imported(_file_of(mod))
        assert not any("plant" in n.split(".") for n in names), f"{mod} imports the plant"
        reached = _reach(mod)
        assert not {m for m in reached if m.startswith(("avsc.robot.plant", "avsc.sim."))}, f"{mod} reaches the plant"


def test_the_deployed_controller_never_reaches_the_plant():
    # avsc drive runs Controller in its own process: nothing it can import steps a plant
    # (sim.models packs the scenario, of which Controller.from_scenario keeps the controller's side;
    # the rigid-body dynamics are reached as the model-based baselines' *estimated* model)
    for mod in ("avsc.deploy.controller", "avsc.deploy.drive", "avsc.control.deployed", "avsc.control.step",
                "avsc.deploy.spatial_controller", "avsc.control.spatial_deployed"):
        reached = _reach(mod)
        assert "avsc.control.step" in reached or "avsc.control.spatial_step" in reached
        bad = {m for m in reached if m.startswith(("avsc.robot.plant", "avsc.sim.loop",
                                                   "avsc.sim.simulate", "avsc.sim.engines", "avsc.sim.spatial_loop"))}
        assert not bad, f"{mod} reaches {sorted(bad)}"
    assert "avsc.robot.plant" in _reach("avsc.deploy.robot")  # the guard can fail


def test_the_compiled_core_never_imports_studies_views_cli_or_report():
    mods = _modules("robot", "control", "sim")
    assert "avsc.sim.loop" in mods and "avsc.robot.kinematics" in mods
    for mod in mods:
        bad = {m for m in _reach(mod) if m.split(".")[1] in ("studies", "views", "cli") or "report" in m}
        assert not bad, f"{mod} imports {sorted(bad)}"


def test_the_views_never_import_the_simulator():
    mods = _modules("views")
    assert "avsc.views.plots" in mods and "avsc.views.report" in mods
    for mod in mods:
        direct = {m for m in map(_module_of, _imported(_file_of(mod))) if m and m.startswith("avsc.sim")}
        assert not direct, f"{mod} imports {sorted(direct)}"
        # results.metrics counts dropped samples with the faults' counter-based hash (sim.faults)
        # but nothing that steps a plant
        bad = {m for m in _reach(mod) if m.startswith("avsc.sim.") and m != "avsc.sim.faults"}
        assert not bad, f"{mod} reaches {sorted(bad)}"


def test_the_import_walk_sees_lazy_imports():
    # a guard on the helpers above: cli imports the views only inside functions
    assert "avsc.views.report" in _reach("avsc.cli.main")
    assert "avsc.control.hscale" in _reach("avsc.scenario.schema")


def test_unknown_or_repeated_names_are_one_line_errors():
    with pytest.raises(ScenarioError, match=r"unknown controller 'nope'; valid names: avs, avs-53"):
        check_controller_names(["avs", "nope"])
    with pytest.raises(ScenarioError, match="listed twice"):
        check_controller_names(["osc", "osc"])


def test_cli_unknown_controller_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "paper", "--controllers", "avs,bogus", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bogus" in err and "computed-torque" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_cli_compare_writes_runs_tables_and_overlays(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(
        ["compare", "paper", "--controllers", "avs,pd-sliding", "--set", "simulation.duration=0.2", "--out", str(out),
         "--svg"]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "[1/2] avs" in printed and "[2/2] pd-sliding" in printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cmp"]  # no temporary sibling left
    for name in ("avs", "pd-sliding"):
        run = out / name
        for f in ("scenario.toml", "trajectory.csv", "metrics.json", "fig07_path.png", "fig07_path.svg"):
            assert (run / f).is_file(), f"{name}/{f}"
        assert load_run(run).scenario.controller.name == name
    for stem in OVERLAYS:
        assert (out / f"{stem}.png").stat().st_size > 1000
        assert (out / f"{stem}.svg").is_file()
    rows = list(csv.DictReader((out / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["avs", "pd-sliding"]
    for r in rows:
        met = json.loads((out / r["controller"] / "metrics.json").read_text())
        assert float(r["rms_error_second_half_m"]) == met["rms_error_second_half_m"]
        assert float(r["torque_variation_per_s"]) == met["torque_variation_per_s"]
        assert r["min_clearance_link1_m"] == repr(met["min_clearance_per_link_m"][0])
    md = (out / "comparison.md").read_text()
    assert md.count("\n| `") == 2 and "| `pd-sliding` | ok |" in md
    # the study is written into a temporary sibling, but its report is titled by the final folder
    html = (out / "report.html").read_text()
    assert "<title>avsc compare: cmp</title>" in html and "<h1>avsc compare: cmp</h1>" in html


def test_a_diverging_law_is_a_row_not_a_crash(tmp_path):
    out = tmp_path / "cmp"
    code = main(
        [
            "compare", "paper", "--controllers", "avs,osc", "--no-figures", "-q", "--out", str(out),
            "--set", "simulation.duration=0.6", "--set", "simulation.control_period=2e-3", "--set", "simulation.log_every=1",
        ]
    )
    assert code == 0
    rows = {r["controller"]: r for r in csv.DictReader((out / "comparison.csv").open())}
    assert rows["avs"]["status"] == "diverged" and "diverged at t =" in rows["avs"]["message"]
    assert float(rows["avs"]["t_end"]) < 0.6
    assert rows["osc"]["status"] == "ok"
    assert "diverged at t = " in (out / "comparison.md").read_text()


def test_torque_variation_is_the_total_variation_of_the_applied_torque_per_second():
    """With a sample logged every period, sum |tau_k - tau_{k-1}| / t_last from the log."""
    sc = avsc.load_scenario("paper", ["simulation.duration=0.05", "simulation.log_every=1", "controller.name='pd-sign'"])
    res = avsc.simulate(sc)
    met = avsc.compute_metrics(res)
    tv = np.sum(np.abs(np.diff(res.tau, axis=0)))
    assert tv > 100.0
    assert met["torque_variation_per_s"] == pytest.approx(tv / res.t[-1], rel=1e-12)
    energy = np.sum(res.tau**2) * sc.simulation.control_period
    assert met["control_energy"] == pytest.approx(energy, rel=1e-12)
