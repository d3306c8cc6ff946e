"""Comparing control laws on one scenario: fair by construction, tabulated.

:func:`controller_variants` derives one scenario per law from a single
scenario by changing ``controller.name`` and nothing else, so the plant, the
control rate, the initial state, the reference, the obstacles, the faults and
every gain come from the same table for every law.  The model-based laws take
their model from the scenario's ``[estimate]`` (never the plant).

:func:`comparison_rows` flattens each run's metrics (:func:`avsc.results.metrics.compute_metrics`)
into one row per law; :func:`comparison_csv` and :func:`comparison_markdown`
format them.  Running the laws and writing the folder is the CLI's job
(``avsc compare``).
"""
from __future__ import annotations

import csv
import io
import math
from typing import Sequence

from ..control.controllers import CONTROLLERS
from ..results.outcomes import FINISHED
from ..scenario import Scenario, ScenarioError, validate
from .._glossary import ARM


def check_controller_names(names: Sequence[str]) -> list[str]:
    """Validate a list of law names; return it without blanks.

    Parameters
    ----------
    names : sequence of str
        Law names, as given to ``--controllers``.

    Raises
    ------
    ScenarioError
        One line naming the bad entry and listing the valid names.
    """
    valid = list(CONTROLLERS)
    out: list[str] = []
    for nm in (x.strip() for x in names):
        if not nm:
            continue
        if nm not in CONTROLLERS:
            raise ScenarioError(f"--controllers: unknown controller {nm!r}; valid names: {', '.join(valid)}")
        if nm in out:
            raise ScenarioError(f"--controllers: {nm!r} is listed twice")
        out.append(nm)
    if not out:
        raise ScenarioError(f"--controllers: no controller given; valid names: {', '.join(valid)}")
    return out


def controller_variants(sc: Scenario, names: Sequence[str]) -> list[Scenario]:
    """One validated scenario per law: ``sc`` with only ``controller.name`` replaced.

    Parameters
    ----------
    sc : Scenario
        The scenario every law runs on.
    names : sequence of str
        Names from :data:`avsc.control.controllers.CONTROLLERS`.
    """
    base = sc.model_dump(mode="python")
    out = []
    for nm in check_controller_names(names):
        data = dict(base)
        data["controller"] = {**base["controller"], "name": nm}
        out.append(validate(data, label=f"{sc.name} with controller {nm}"))
    return out


SCALAR_KEYS = (
    "status",
    "rms_error_m",
    "max_error_m",
    "rms_error_second_half_m",
    "max_error_second_half_m",
    "rms_model_error_second_half_m",
    "min_clearance_m",
    "collision",
    "control_energy",
    "torque_variation_per_s",
    "peak_torque",
    "all_finite",
    "t_end",
)
"""Scalar metrics, in the column order of ``comparison.csv``."""

ORIENTATION_KEYS = ("rms_orientation_error_second_half_rad", "max_orientation_error_second_half_rad")
"""Spatial arms only: the orientation error, after :data:`SCALAR_KEYS`."""


def comparison_rows(metrics: dict[str, dict]) -> list[dict]:
    """One flat row per law: ``controller``, the scalar metrics, then the lists by index, then ``message``.

    On a spatial arm (any law's metrics with an orientation error) the orientation keys
    (:data:`ORIENTATION_KEYS`) follow the scalar metrics.

    Parameters
    ----------
    metrics : dict
        ``{law name: compute_metrics(result)}`` in the order wanted.
    """
    spatial = any(ORIENTATION_KEYS[0] in met for met in metrics.values())
    rows = []
    for name, met in metrics.items():
        row: dict = {"controller": name}
        for key in SCALAR_KEYS + (ORIENTATION_KEYS if spatial else ()):
            row[key] = met.get(key)
        for i, v in enumerate(met.get("min_clearance_per_link_m", [])):
            row[f"min_clearance_link{i + 1}_m"] = v
        for i, v in enumerate(met.get("final_kappa_hat", [])):
            row[f"final_kappa_hat{i + 1}"] = v
        row["message"] = met.get("message", "")
        rows.append(row)
    return rows


def _csv_value(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def comparison_csv(rows: list[dict]) -> str:
    """``comparison.csv``: a header and one row per law (floats in shortest round-trip form).

    Parameters
    ----------
    rows : list of dict
        One dict per law (:func:`comparison_rows`).
    """
    if not rows:
        return ""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = list(rows[0])
    w.writerow(cols)
    for r in rows:
        w.writerow([_csv_value(r.get(c)) for c in cols])
    return buf.getvalue()


def _mm(v) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v * 1e3:.3g}"


def _g(v) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{v:.3g}"


@ARM
def comparison_markdown(rows: list[dict], sc: Scenario, command: str = "") -> str:
    """``comparison.md``: the main metrics of every law as a Markdown table.

    Parameters
    ----------
    rows : list of dict
        One dict per law (:func:`comparison_rows`).
    command : str, optional
        The command line that produced the table, shown above it.
    """
    lines = [f"# Comparison on `{sc.name}`", ""]
    if sc.description:
        lines += [sc.description, ""]
    if command:
        lines += [f"Produced by `{command}`.", ""]
    spatial = bool(rows) and ORIENTATION_KEYS[0] in rows[0]
    ori_head, ori_rule = ("| RMS orientation, 2nd half [mrad] ", "---|") if spatial else ("", "")
    lines += [
        f"Duration {sc.simulation.duration:g} s, control period {sc.simulation.control_period * 1e3:g} ms; "
        "errors are `|x - x_d|` against the desired path, the 2nd half is t >= duration/2; "
        "'vs Xm' is against the reference model.",
        "",
        "| controller | status | RMS error [mm] | RMS, 2nd half [mm] | max, 2nd half [mm] | RMS vs Xm, 2nd half [mm] "
        f"{ori_head}| min clearance [mm] | collision | control energy [N²m²s] | torque variation [N·m/s] "
        "| peak torque [N·m] |",
        "|---|---|---|---|---|---|" + ori_rule + "---|---|---|---|---|",
    ]
    for r in rows:
        status = r["status"] if r["status"] in FINISHED else f"{r['status']} at t = {r['t_end']:.3g} s"
        ori = f"| {_mm(r[ORIENTATION_KEYS[0]])} " if spatial else ""
        lines.append(
            f"| `{r['controller']}` | {status} | {_mm(r['rms_error_m'])} | {_mm(r['rms_error_second_half_m'])} "
            f"| {_mm(r['max_error_second_half_m'])} | {_mm(r['rms_model_error_second_half_m'])} "
            f"{ori}| {_mm(r['min_clearance_m'])} | {'yes' if r['collision'] else 'no'} | {_g(r['control_energy'])} "
            f"| {_g(r['torque_variation_per_s'])} | {_g(r['peak_torque'])} |"
        )
    return "\n".join(lines) + "\n"
