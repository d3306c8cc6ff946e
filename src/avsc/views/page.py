"""The building blocks of the package's HTML pages: the style, escaping, embedded figures,
number formatting, tables, the page itself and its atomic write.

``report.html`` of a run or a compare folder (:mod:`avsc.views.report`) and of a tuning
study (:mod:`avsc.views.tune_report`) are made of these, so that every page looks alike.
"""
from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path
from typing import Any, Iterable

from ..scenario.keydoc import toml_literal

_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0 1em}td,th{border:1px solid #ccc;padding:.25em .6em;
text-align:left;vertical-align:top;font-size:.92em}th{background:#f3f3f3}
td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{display:inline-block;margin:.5em 1em .8em 0;vertical-align:top}
figcaption{font-size:.9em;color:#444;max-width:640px}img{max-width:100%;height:auto}
.ok{color:#176117}.bad{color:#a61b1b}code,pre{font-size:.88em;background:#f7f7f7}
pre{padding:.6em;overflow-x:auto}.params{display:flex;flex-wrap:wrap;gap:0 1.5em}
.wide{max-width:100%;overflow-x:auto}.headline td{font-size:1.05em}
"""


# --- small helpers ----------------------------------------------------------------


def _esc(v: Any) -> str:
    return html.escape(str(v), quote=True)


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _figure(path: Path, caption: str, *, width: int | None = None) -> str:
    w = f' width="{width}"' if width else ""
    return (
        f'<figure><img src="{_data_uri(path, "image/png")}" alt="{_esc(caption)}"{w}>'
        f"<figcaption>{_esc(caption)} <code>{_esc(path.name)}</code></figcaption></figure>"
    )


def _fmt(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _exact(v: Any) -> str:
    """A scenario value as TOML would spell it (floats to 12 significant digits, strings bare)."""
    return toml_literal(v, floats=lambda x: f"{x:.12g}", quote=False)


def _table(rows: Iterable[Iterable[Any]], header: Iterable[str] | None = None) -> str:
    out = ['<div class="wide"><table>']
    if header is not None:
        out.append("<tr>" + "".join(f"<th>{_esc(h)}</th>" for h in header) + "</tr>")
    for r in rows:
        cells = []
        for c in r:
            cls = ' class="num"' if _looks_numeric(c) else ""
            cells.append(f"<td{cls}>{_esc(c)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table></div>")
    return "\n".join(out)


def _looks_numeric(c: Any) -> bool:
    try:
        float(str(c).split(" ")[0])
    except ValueError:
        return False
    return True


def _page(title: str, body: list[str]) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )


def _write_atomic(path: Path, text: str) -> Path:
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
