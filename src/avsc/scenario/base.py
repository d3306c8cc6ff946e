"""What every table of a scenario file shares: the strict, frozen base model and its helpers."""
from __future__ import annotations

import re

from pydantic import BaseModel, ConfigDict


def _short(v) -> str:
    """``repr(v)``, cut to 60 characters: a value echoed in a one-line error stays short."""
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _one_line(text: str) -> str:
    """``text`` with control characters and unencodable surrogates escaped."""
    text = re.sub(r"[\x00-\x1f\x7f-\x9f]", lambda m: repr(m.group())[1:-1], str(text))
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


class _Section(BaseModel):
    # strict: TOML values are typed, so a string, a boolean or a float where an
    # integer is expected is an error, never a silent conversion ("nan" as text
    # would otherwise become a NaN); allow_inf_nan=False: every float is finite.
    # use_attribute_docstrings: each field's docstring (with its unit) is its description, which
    # the report's parameter tables and the documentation's scenario reference (keydoc.py) read
    model_config = ConfigDict(
        frozen=True, extra="forbid", strict=True, allow_inf_nan=False, use_attribute_docstrings=True
    )


def _within(v: list[float], bound: float) -> list[float]:
    for i, x in enumerate(v):
        if abs(x) > bound:
            raise ValueError(f"entry {i} must be within [-{bound:g}, {bound:g}]; got {x}")
    return v
