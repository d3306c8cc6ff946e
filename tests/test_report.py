"""``report.html`` of run folders and compare folders: self-contained, every figure embedded."""
from __future__ import annotations

import base64
import csv
import json
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from avsc.cli import main  # noqa: E402
from avsc.views.plots import RUN_FIGURES, STYLE, save_figure  # noqa: E402
from avsc.views.report import COMPARE_FIGURES, write_report  # noqa: E402
from avsc.results.result import load_run  # noqa: E402
from output_runs import SHORT, cli_run, copy_run  # noqa: E402

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DATA_URI = re.compile(r"data:[a-z/+]+;base64,[A-Za-z0-9+/=]+")


def embedded(text: str, path) -> bool:
    """Whether the file's exact bytes are embedded in the page as a data URI."""
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}" in text


def assert_self_contained(text: str) -> None:
    """No network reference: nothing but data URIs and relative links outside the embedded data."""
    rest = DATA_URI.sub("", text)
    assert "http" not in rest.lower()
    assert "//" not in re.sub(r"<style>.*?</style>", "", rest, flags=re.S)
    for attr in re.findall(r'(?:src|href)="([^"]*)"', text):
        assert attr.startswith("data:") or not re.match(r"^[a-z]+:", attr), attr
    assert "<script" not in text and "<link" not in text and "@import" not in text


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    return cli_run(tmp_path_factory, "paper", "--set", SHORT)


def test_run_report_embeds_every_figure(paper_run):
    text = (paper_run / "report.html").read_text(encoding="utf-8")
    assert_self_contained(text)
    for stem in RUN_FIGURES:
        assert embedded(text, paper_run / f"{stem}.png"), f"{stem}.png is not embedded"
    assert text.count("data:image/png;base64,") == len(RUN_FIGURES)


def test_run_report_holds_metrics_and_every_scenario_parameter(paper_run):
    text = (paper_run / "report.html").read_text(encoding="utf-8")
    met = json.loads((paper_run / "metrics.json").read_text())
    # lengths are shown in mm, so their names lose the "_m"
    assert f"<td>rms_error_second_half</td><td class=\"num\">{met['rms_error_second_half_m'] * 1e3:.4g} mm</td>" in text
    assert "rms_error_second_half_m" not in text.split("<h2>Metrics</h2>")[1].split("<h2>")[0]
    # the headline comes before the full table, with Fig. 7
    head = text.split("<h2>Metrics</h2>")[0]
    assert "<td>min_clearance</td>" in head and "fig07_path.png" in head
    assert f"{met['control_energy']:.4g} N² m² s" in text
    sc = tomllib.loads((paper_run / "scenario.toml").read_text())
    for section, table in sc.items():
        if isinstance(table, dict):
            assert f"<h3>[{section}]</h3>" in text
            for key in table:
                assert f"<td>{key}</td>" in text, f"{section}.{key} missing"
    assert "<td>duration</td><td class=\"num\">2</td><td>s</td>" in text  # the schema's unit
    assert "<td>link_lengths</td><td>[0.5, 0.5, 0.5]</td><td>m</td>" in text


def test_report_of_a_copied_run_folder(paper_run, tmp_path):
    copy = copy_run(paper_run, tmp_path / "elsewhere")
    (copy / "report.html").unlink()
    assert main(["report", str(copy), "-q"]) == 0
    text = (copy / "report.html").read_text(encoding="utf-8")
    assert_self_contained(text)
    assert all(embedded(text, copy / f"{s}.png") for s in RUN_FIGURES)
    assert not [p.name for p in copy.iterdir() if p.name.startswith(".")]


def test_report_of_a_run_without_figures(tmp_path):
    out = tmp_path / "bare"
    assert main(["run", "paper", "--out", str(out), "-q", "--set", "simulation.duration=0.2", "--no-figures"]) == 0
    text = (out / "report.html").read_text(encoding="utf-8")
    assert "--no-figures" in text and "data:image/png" not in text
    assert not list(out.glob("*.png"))


def test_report_of_a_folder_of_nothing(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "neither a run folder" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2


# --- compare folders -------------------------------------------------------------------
# The layout of `avsc compare`: DIR/comparison.csv, DIR/comparison.md, one run folder per
# controller DIR/<controller>/, and the overlay figures at the top level.


@pytest.fixture(scope="module")
def compare_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("cmp") / "paper"
    root.mkdir()
    names = ["avs", "avs-frozen"]
    runs = {}
    for name in names:
        out = root / name
        rc = main(["run", "paper", "--out", str(out), "-q", "--set", "simulation.duration=1",
                   "--set", f"controller.name={name}"])
        assert rc == 0
        (out / "report.html").unlink()  # the compare report must write the runs' own reports if missing
        runs[name] = load_run(out)
    metrics = {n: json.loads((root / n / "metrics.json").read_text()) for n in names}
    keys = ["rms_error_second_half_m", "min_clearance_m", "collision"]
    with open(root / "comparison.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["controller", *keys])
        for n in names:
            w.writerow([n, *(metrics[n][k] for k in keys)])
    (root / "comparison.md").write_text("| controller |\n|---|\n" + "".join(f"| {n} |\n" for n in names))
    with plt.rc_context(STYLE):
        for stem, col in (("fig11_x_time", "x"), ("fig12_y_time", "y"), ("fig13_clearance_link1", "clearance1_1")):
            fig, ax = plt.subplots()
            for n in names:
                ax.plot(runs[n].t, runs[n][col], label=n)
            ax.legend()
            save_figure(fig, root, stem)
    return root, names, metrics


@pytest.mark.slow
def test_compare_report(compare_dir):
    root, names, metrics = compare_dir
    path = write_report(root)
    text = path.read_text(encoding="utf-8")
    assert_self_contained(text)
    for stem in ("fig11_x_time", "fig12_y_time", "fig13_clearance_link1"):
        assert embedded(text, root / f"{stem}.png"), stem
        assert COMPARE_FIGURES[stem] in text
    # The comparison table, one row per controller, with the values of its metrics.json, in mm.
    assert "<th>rms_error_second_half [mm]</th>" in text
    for n in names:
        row = f"<tr><td>{n}</td><td class=\"num\">{metrics[n]['rms_error_second_half_m'] * 1e3:.4g}</td>"
        assert row in text
    # One section per run, linking to its own report, which now exists.
    for n in names:
        assert f'<a href="{n}/report.html">' in text
        assert f'id="run-{n}"' in text
        assert embedded(text, root / n / "fig07_path.png")
        sub = (root / n / "report.html").read_text(encoding="utf-8")
        assert_self_contained(sub)
    # The runs differ in the controller only (and in the name of their folder).
    diff = text.split("Parameters that differ between the runs")[1].split("<h2>")[0]
    assert "<td>controller.name</td><td>avs</td><td>avs-frozen</td>" in diff
    assert diff.count("<tr><td>") == 1
    assert len(text) < 2_000_000, "the compare page should stay small"


@pytest.mark.slow
def test_compare_report_via_cli(compare_dir, capsys):
    root, _, _ = compare_dir
    assert main(["report", str(root)]) == 0
    assert "report.html" in capsys.readouterr().out
