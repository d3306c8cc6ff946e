"""The scenario reference of the docs lists every key the schema accepts, each described.

The reference page (``docs/scenario.rst``) is generated from :func:`avsc.scenario.keydoc.keys_rst`
when the docs are built. These tests walk the schema independently of that generator, so a key
added without a docstring, or a table the generator misses, fails here.
"""
from __future__ import annotations

import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

import avsc
from avsc.scenario import Scenario, ScenarioError
from avsc.scenario.keydoc import KeyDoc, keys_rst, scenario_keys

DOCS = Path(__file__).parents[1] / "docs"


def _schema_keys(model: type[BaseModel], prefix: str = "") -> set[str]:
    """Every leaf key of the schema, as ``table.key``, found by walking the pydantic models."""
    out = set()
    for name, field in model.model_fields.items():
        ann = field.annotation
        args = typing.get_args(ann)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out |= _schema_keys(ann, f"{name}.")
        elif typing.get_origin(ann) is list and args and isinstance(args[0], type) and issubclass(args[0], BaseModel):
            out |= _schema_keys(args[0], f"{name}.")
        else:
            out.add(prefix + name)
    return out


def _listed() -> set[str]:
    return {f"{k.table}.{k.key}" if k.table else k.key for k in scenario_keys()}


def test_every_schema_key_is_listed():
    assert _schema_keys(Scenario) | {"extends"} == _listed()


@pytest.mark.parametrize("key", sorted(_schema_keys(Scenario)))
def test_every_key_has_a_description(key):
    (doc,) = [k for k in scenario_keys() if (f"{k.table}.{k.key}" if k.table else k.key) == key]
    assert len(doc.description.split()) >= 2, f"{key}: no docstring under the field in avsc/scenario/schema.py"


def test_the_generated_page_names_every_key_with_its_default():
    text = keys_rst()
    for k in scenario_keys():
        assert f"``{k.dotted}``" in text, k.dotted
        assert f"``{k.default}``" in text, k.dotted


def test_the_docs_page_uses_the_generator():
    assert ".. avsc-scenario-keys::" in (DOCS / "scenario.rst").read_text()


def test_every_listed_key_is_accepted_with_its_default():
    # what the page says is the default loads, through the same --set path a user would take, on
    # top of the paper scene: each key alone, and each table with all its keys at their defaults.
    # A table's validator may tie its keys together: h_normalize's default (0.1) needs
    # barrier_power >= 4 (its default, 4), but the paper scene keeps the printed cubic barrier
    # (barrier_power = 3, h_normalize = 0). Such a key, refused alone, must be refused in one
    # line that names its table, and must load with its table's documented defaults.
    keys = [k for k in scenario_keys() if k.key != "extends"]
    for table in dict.fromkeys(k.table for k in keys):
        items = [f"{k.dotted}={_value(k)}" for k in keys if k.table == table]
        assert isinstance(avsc.load_scenario("paper", items), Scenario), table
    tied = []
    for k in keys:
        try:
            sc = avsc.load_scenario("paper", [f"{k.dotted}={_value(k)}"])
        except ScenarioError as exc:
            msg = str(exc)
            assert "\n" not in msg and f": {k.table}: " in msg, (k.dotted, msg)
            tied.append(k.dotted)
            continue
        assert isinstance(sc, Scenario)
    assert tied in ([], ["criterion.h_normalize"]), tied  # the only key tied to another's paper value


def _value(k: KeyDoc) -> str:
    if k.key == "q0" or k.key == "dq0":
        return "[0.0, 0.0, 0.0]"
    if k.table == "robot" and k.default == "[]":
        return "[]"
    return k.default


def test_units_and_ranges_are_read_from_the_schema():
    keys = {k.dotted: k for k in scenario_keys()}
    assert keys["simulation.control_period"].unit == "s"
    assert keys["simulation.control_period"].range == "> 0, <= 0.1"
    assert keys["robot.link_inertias"].unit == "kg m^2"
    assert keys["obstacles.0.position"].range == "2 to 3 entries"  # planar, or spatial arms
    with pytest.raises(ScenarioError, match="control_period"):
        avsc.load_scenario("paper", ["simulation.control_period=0.2"])
