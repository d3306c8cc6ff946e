"""Every key a scenario file accepts, read from the schema itself.

The documentation's scenario reference is generated from :func:`scenario_keys` when the docs
are built, so it cannot drift from :mod:`avsc.scenario.schema`: the type, default and allowed
range come from the pydantic fields, the description and unit from the attribute docstring
under each field (the unit is the bracketed part, e.g. ``[m/s]``).
"""
from __future__ import annotations

import re
import typing
from dataclasses import dataclass
from typing import Any, Callable, Literal, Union

import annotated_types as at
from pydantic import BaseModel

from .schema import Scenario

# the first bracketed group that starts with one of these is the unit
_UNIT_HEADS = ("m", "m/s", "m/s^2", "kg", "s", "rad", "rad/s", "N", "N/m", "J", "Hz", "1/s", "1/s^2")
_UNIT = re.compile(r"\[([^\[\],]+)\]")
# a key the loader accepts before validation (load.py), not a schema field
EXTENDS = (
    "A built-in scenario name, or a path relative to this file, to start from; "
    "this file's keys override it (at most 8 levels)."
)


@dataclass(frozen=True)
class KeyDoc:
    """One key of a scenario file.

    Parameters
    ----------
    table : str
        The TOML table holding the key: ``""`` for the top level, ``"robot"``, ``"obstacles"``
        (an array of tables) and so on.
    key : str
        The key's name inside its table.
    type : str
        The TOML type accepted, in words.
    default : str
        The default, as TOML text.
    unit : str
        The unit (``""`` for a dimensionless key).
    range : str
        The allowed range declared on the field (``""`` when only the description states it).
    description : str
        The field's docstring.
    """

    table: str
    key: str
    type: str
    default: str
    unit: str
    range: str
    description: str

    @property
    def dotted(self) -> str:
        """The key as ``--set`` writes it (``obstacles.0.radius`` for the array of tables)."""
        if not self.table:
            return self.key
        return f"{self.table}.0.{self.key}" if self.table == "obstacles" else f"{self.table}.{self.key}"


def tables() -> list[tuple[str, type[BaseModel], bool]]:
    """The tables of a scenario file in file order.

    Returns
    -------
    list of (str, type, bool)
        ``(name, model, is_array)``: the table's name, its pydantic model and whether it is an
        array of tables (``[[obstacles]]``).
    """
    out = []
    for name, field in Scenario.model_fields.items():
        model, array = _table_model(field.annotation)
        if model is not None:
            out.append((name, model, array))
    return out


def _table_model(annotation: Any) -> tuple[type[BaseModel] | None, bool]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation, False
    if typing.get_origin(annotation) is list:
        (arg,) = typing.get_args(annotation)
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg, True
    return None, False


def scenario_keys() -> list[KeyDoc]:
    """Every key of a scenario file, the top-level ones first, then table by table.

    Returns
    -------
    list of KeyDoc
        One entry per key, in the order of the schema.
    """
    keys = [KeyDoc("", "extends", "string", "(none)", "", "", EXTENDS)]
    for name, field in Scenario.model_fields.items():
        if _table_model(field.annotation)[0] is None:
            keys.append(_keydoc("", name, field))
    for table, model, _ in tables():
        for name, field in model.model_fields.items():
            keys.append(_keydoc(table, name, field))
    return keys


def _keydoc(table: str, name: str, field: Any) -> KeyDoc:
    desc = " ".join((field.description or "").split())
    return KeyDoc(
        table=table,
        key=name,
        type=_type_words(field.annotation),
        default=toml_literal(field.get_default(call_default_factory=True)),
        unit=_unit(desc),
        range=_range(field.metadata, "characters" if field.annotation is str else "entries"),
        description=desc,
    )


def _unit(desc: str) -> str:
    for m in _UNIT.finditer(desc):
        text = m.group(1).strip()
        if text.split(" ")[0] in _UNIT_HEADS:
            return text
    return ""


def _type_words(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    if origin is Union:
        return " or ".join(_type_words(a) for a in typing.get_args(annotation))
    if origin is Literal:
        words = [f'"{a}"' for a in typing.get_args(annotation)]
        return words[0] if len(words) == 1 else "one of " + ", ".join(words)
    if origin is list:
        (arg,) = typing.get_args(annotation)
        return f"list of {_type_words(arg)}"
    return {float: "float", int: "integer", str: "string", bool: "boolean"}.get(annotation, str(annotation))


def toml_literal(value: Any, floats: Callable[[float], str] = repr, quote: bool = True) -> str:
    """A scenario value as TOML spells it: ``true``, ``"text"``, ``[1.0, 2]``...

    Parameters
    ----------
    value : bool, int, float, str or list of them
        The value.
    floats : callable
        How a float is written (default ``repr``: exact).
    quote : bool
        Write strings in double quotes.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"' if quote else value
    if isinstance(value, list):
        return "[" + ", ".join(toml_literal(v, floats, quote) for v in value) + "]"
    if isinstance(value, float):
        return floats(value)
    return str(value)


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) and abs(x) < 1e6 else f"{x:g}"


def _range(metadata: list[Any], items: str) -> str:
    parts = []
    lo = next((m.min_length for m in metadata if isinstance(m, at.MinLen)), None)
    hi = next((m.max_length for m in metadata if isinstance(m, at.MaxLen)), None)
    if lo is not None and lo == hi:
        parts.append(f"exactly {lo} {items}")
    elif lo is not None and hi is not None:
        parts.append(f"{lo} to {hi} {items}")
    elif hi is not None:
        parts.append(f"at most {hi} {items}")
    elif lo is not None:
        parts.append(f"at least {lo} {items}")
    for m in metadata:
        if isinstance(m, at.Gt):
            parts.append(f"> {_num(m.gt)}")
        elif isinstance(m, at.Ge):
            parts.append(f">= {_num(m.ge)}")
        elif isinstance(m, at.Lt):
            parts.append(f"< {_num(m.lt)}")
        elif isinstance(m, at.Le):
            parts.append(f"<= {_num(m.le)}")
    return ", ".join(parts)


def keys_rst() -> str:
    """The scenario reference as reStructuredText: one table per TOML table.

    Returns
    -------
    str
        The text the documentation's ``avsc-scenario-keys`` directive inserts.
    """
    out: list[str] = []
    docs = {t: (m.__doc__ or "").strip() for t, m, _ in tables()}
    arrays = {t for t, _, a in tables() if a}
    by_table: dict[str, list[KeyDoc]] = {}
    for k in scenario_keys():
        by_table.setdefault(k.table, []).append(k)
    for table, keys in by_table.items():
        title = "Top level" if not table else (f"[[{table}]]" if table in arrays else f"[{table}]")
        out += [title, "~" * len(title), ""]
        if table:
            out += [_rst_text(docs[table]), ""]
        out += [".. list-table::", "   :header-rows: 1", "   :widths: 14 12 12 8 14 40", ""]
        out += ["   * - key", "     - type", "     - default", "     - unit", "     - range", "     - description"]
        for k in keys:
            cells = [f"``{k.dotted}``", k.type, f"``{k.default}``", k.unit, k.range, _rst_text(k.description)]
            out.append("   * - " + cells[0])
            out += ["     - " + (c or "") for c in cells[1:]]
        out.append("")
    return "\n".join(line.rstrip() for line in out) + "\n"


def _rst_text(text: str) -> str:
    """Docstring text for a table cell: one line, keeping its rst markup."""
    parts = re.split(r"(``.*?``)", " ".join(text.split()))
    return "".join(p if p.startswith("``") else p.replace("|", "\\|") for p in parts)
