"""Loading scenarios: built-in names, TOML files, ``extends``, ``--set`` overrides and one-line errors."""
from __future__ import annotations

import copy
import difflib
import os
import re
import stat
import sys
from importlib import resources
from pathlib import Path
from typing import Any, Optional, Sequence

from pydantic import ValidationError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .notes import collecting, emit
from .base import _short
from .schema import Obstacle, Scenario, ScenarioError

# --- loading ----------------------------------------------------------------

_BUILTIN_PACKAGE = "avsc.scenario.scenes"


def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""
    files = resources.files(_BUILTIN_PACKAGE)
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


MAX_FILE_BYTES = 1 << 20
"""Largest scenario file read [bytes]; real ones are a few kB."""

MAX_NESTING = 6
"""Deepest nesting of tables and lists accepted (``obstacles[0].position`` is 4)."""


def _label(spec: str) -> str:
    return spec if len(spec) <= 200 else spec[:197] + "..."


def _kind(path: Path) -> str | None:
    """``"file"``, ``"dir"``, ``"other"`` (device, pipe, socket) or None (missing, or not a valid path)."""
    try:
        mode = path.stat().st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISDIR(mode):
        return "dir"
    return "file" if stat.S_ISREG(mode) else "other"


def _read_toml(path: Path, label: str) -> dict:
    """Parse a TOML file; every failure is a one-line :class:`ScenarioError`.

    Only regular files are read, at most :data:`MAX_FILE_BYTES` of them, so a
    device (``/dev/zero``) or a pipe can neither hang nor exhaust memory.
    """
    kind = _kind(path)
    if kind is None:
        raise ScenarioError(f"{label}: no such file")
    if kind == "dir":
        raise ScenarioError(f"{label}: is a directory, not a TOML scenario file")
    try:
        # O_NONBLOCK: opening a FIFO swapped in after the check must not block
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise ScenarioError(f"{label}: not a regular file (a device, pipe or socket)")
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"{label}: cannot read ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(f"{label}: larger than {MAX_FILE_BYTES} bytes; a scenario file is a few kB of TOML")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{label}: not UTF-8 text (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{label}: invalid TOML ({exc})") from None
    except RecursionError:
        raise ScenarioError(f"{label}: invalid TOML (nested too deeply)") from None


def _check_nesting(node: Any, where: str, label: str, depth: int = 0) -> None:
    if depth > MAX_NESTING:
        raise ScenarioError(f"{label}: {where}: nested more than {MAX_NESTING} tables/lists deep")
    if isinstance(node, dict):
        for k, v in node.items():
            _check_nesting(v, f"{where}.{k}" if where else str(k), label, depth + 1)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _check_nesting(v, f"{where}.{i}", label, depth + 1)


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


_MODEL_SUFFIXES = (".xml", ".mjcf", ".urdf")
"""How a ``robot.model`` that names a file ends (the built-in names have no suffix)."""


def _paths_beside(data: dict, base_dir: Path) -> None:
    """Make the relative file paths of a scenario file (``robot.model``, ``robot.package_paths``)
    relative to the file's folder ``base_dir``, in place; ``~`` and absolute paths are left as they are."""
    robot = data.get("robot")
    if not isinstance(robot, dict):
        return

    def beside(v):
        if not isinstance(v, str) or not v or v.startswith("~") or Path(v).is_absolute():
            return v
        return str(base_dir / v)

    model = robot.get("model")
    if isinstance(model, str) and Path(model).suffix.lower() in _MODEL_SUFFIXES:
        robot["model"] = beside(model)
    paths = robot.get("package_paths")
    if isinstance(paths, list):
        robot["package_paths"] = [beside(v) for v in paths]


def _raw_scenario(spec: str | Path, _depth: int = 0) -> dict:
    """The raw (merged, unvalidated) dictionary of a scenario name or path."""
    if _depth > 8:
        raise ScenarioError("extends: chain of more than 8 scenarios (a cycle?)")
    spec_s = str(spec)
    label = _label(spec_s)
    path = Path(spec_s)
    kind = _kind(path)
    # a folder never shadows a built-in name: `avsc run paper --out paper` leaves a folder `paper`
    if spec_s in builtin_names() and kind in (None, "dir"):
        text = resources.files(_BUILTIN_PACKAGE).joinpath(spec_s + ".toml").read_text("utf-8")
        data = tomllib.loads(text)
        base_dir = None
    elif kind is not None or spec_s.endswith(".toml") or "/" in spec_s or "\\" in spec_s:
        data = _read_toml(path, label)
        base_dir = path.parent
        _paths_beside(data, base_dir)
    else:
        close = difflib.get_close_matches(spec_s, builtin_names(), n=1, cutoff=0.6)
        raise ScenarioError(
            f"scenario {_short(spec_s)}: not a built-in name ({', '.join(builtin_names())}) nor a file"
            + (f"; did you mean {close[0]}?" if close else "")
        )
    ext = data.pop("extends", None)
    if ext is not None:
        if not isinstance(ext, str):
            raise ScenarioError(f"{label}: extends: must be a scenario name or path; got {_short(ext)}")
        target = ext
        beside = None if base_dir is None else _kind(base_dir / ext)
        if beside is not None and not (beside == "dir" and ext in builtin_names()):
            target = str(base_dir / ext)
        try:
            base = _raw_scenario(target, _depth + 1)
        except ScenarioError as exc:  # name the key and the file that asked for it
            inner = str(exc)
            raise ScenarioError(inner if inner.startswith(f"{label}: extends") else f"{label}: extends = {_short(ext)}: {inner}") from None
        base.pop("name", None)
        base.pop("description", None)
        data = _deep_merge(base, data)
    return data


def parse_value(text: str, key: str = "value") -> Any:
    """Parse a `--set` value as a TOML value; anything that is not TOML stays a string.

    Parameters
    ----------
    text : str
        The text after ``=`` in ``--set KEY=VALUE``.
    key : str, optional
        The key, for the error message.
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ScenarioError(f"--set {key}: value nested too deeply") from None


def apply_overrides(data: dict, overrides: list[str] | None) -> dict:
    """Apply ``section.key=value`` overrides (``obstacles.0.radius=0.06`` indexes lists).

    Values are parsed as TOML values (``1e-3``, ``[0.5, 0.5]``, ``true``); anything else is a string.

    Parameters
    ----------
    data : dict
        The raw scenario (parsed TOML), not modified.
    overrides : list of str or None
        ``section.key=value`` items, applied in order.
    """
    data = copy.deepcopy(data)
    for item in overrides or []:
        if "=" not in item:
            raise ScenarioError(f"--set {item!r}: expected section.key=value")
        key, _, value = item.partition("=")
        parts = [p for p in key.strip().split(".") if p]
        if not parts:
            raise ScenarioError(f"--set {item!r}: empty key")
        node: Any = data
        for depth, p in enumerate(parts[:-1]):
            nxt_is_list = p == "obstacles"
            if isinstance(node, list):
                node = node[_list_index(key, p, node)]
                continue
            if not isinstance(node, dict):
                raise ScenarioError(f"--set {key}: {'.'.join(parts[:depth])} is not a table")
            if p not in node:
                if nxt_is_list:
                    node[p] = [dict(o) for o in _default_obstacles()]
                else:
                    node[p] = {}
            node = node[p]
        last = parts[-1]
        val = parse_value(value.strip(), key)
        if isinstance(node, dict) and not node and last.isdigit() and len(parts) >= 2:
            # `robot.q0.1=0.2` where the file leaves robot.q0 at its default: index the resolved list
            node = _resolved_list(data, parts[:-1], key)
            node[_list_index(key, last, node)] = val
        elif isinstance(node, dict):
            node[last] = val
        else:
            raise ScenarioError(f"--set {key}: parent is not a table")
    return data


def _list_index(key: str, part: str, node: list) -> int:
    """``part`` of the ``--set`` key ``key`` as an index into ``node``, or a one-line error."""
    try:
        idx = int(part)
    except ValueError:
        raise ScenarioError(f"--set {key}: {part!r} is not a list index") from None
    if not 0 <= idx < len(node):
        raise ScenarioError(f"--set {key}: index {idx} out of range (0..{len(node) - 1})")
    return idx


def _resolved_list(data: dict, path: list[str], key: str) -> list:
    """The list at ``path`` once ``data`` is resolved (defaults filled), put into ``data``."""
    parent: Any = data
    for p in path[:-1]:
        parent = parent[int(p)] if isinstance(parent, list) else parent[p]
    if isinstance(parent, dict):
        parent.pop(path[-1], None)  # the empty table the walk above made
    hint = f"--set {key}: set the whole list instead, e.g. --set {'.'.join(path)}=[...]"
    try:
        resolved: Any = Scenario.model_validate(data).model_dump()
        for p in path:
            resolved = resolved[int(p)] if isinstance(resolved, list) else resolved[p]
    except (ValidationError, KeyError, IndexError, ValueError, TypeError):
        raise ScenarioError(hint) from None
    if not isinstance(resolved, list) or not isinstance(parent, dict):
        raise ScenarioError(f"--set {key}: {'.'.join(path)} is not a list")
    parent[path[-1]] = list(resolved)
    return parent[path[-1]]


def _default_obstacles() -> list[dict]:
    return [Obstacle().model_dump()]


_UNION_TAG = re.compile(r"^(float|int|str|bool|list\[.*\])$")


MAX_LISTED_ERRORS = 6
"""Problems named in the one line of an invalid scenario at most; the rest are counted."""
MAX_LINE = 400
"""Characters of problems in that line at most (a longer first problem is shown whole)."""


def _model_at(loc: tuple) -> Any:
    """The schema class at ``loc`` (list indices skipped), or None."""
    model: Any = Scenario
    for part in loc:
        if isinstance(part, int):
            continue
        field = getattr(model, "model_fields", {}).get(part)
        if field is None:
            return None
        ann = field.annotation
        args = [a for a in getattr(ann, "__args__", ()) if hasattr(a, "model_fields")]
        model = args[0] if args else ann
    return model if hasattr(model, "model_fields") else None


def _did_you_mean(loc: tuple) -> str:
    """`` ; did you mean section.key?`` for an unknown key close to a valid one (else ``""``)."""
    if not loc or not isinstance(loc[-1], str):
        return ""
    model = _model_at(loc[:-1])
    if model is None:
        return ""
    close = difflib.get_close_matches(loc[-1], list(model.model_fields), n=1, cutoff=0.6)
    if not close:
        return ""
    where = ".".join(str(x) for x in (*loc[:-1], close[0]))
    return f"; did you mean {where}?"


def _format_error(exc: ValidationError, label: str) -> str:
    """One line from pydantic's errors: ``LABEL: section.key: what is wrong (got VALUE); ...``.

    Every field with a problem is named (up to :data:`MAX_LISTED_ERRORS`, then counted), so
    that a file can be fixed in one pass.  Union members (``Lambda1`` is a number or a list)
    show up in pydantic's locations as type tags; they are dropped, and for a list input the
    error of the list branch (which names the bad entry) is reported.  An unknown key close
    to a valid one gets a suggestion.
    """
    errors = exc.errors()

    def is_tag(x: Any) -> bool:
        return isinstance(x, str) and bool(_UNION_TAG.match(x))

    def field_of(e: dict) -> tuple:
        """The location up to the first union tag (the field itself)."""
        out = []
        for x in e["loc"]:
            if is_tag(x):
                break
            out.append(x)
        return tuple(out)

    def where(e: dict) -> tuple:
        return tuple(x for x in e["loc"] if not is_tag(x))

    def one(group: list[dict]) -> str:
        err = group[0]
        union = any(is_tag(x) for x in err["loc"])
        union_scalar = False
        if union:
            value = err.get("input")  # the first branch sees the whole field value
            listy = [e for e in group if any(isinstance(x, str) and x.startswith("list[") for x in e["loc"])]
            if isinstance(value, list) and listy:
                err = listy[0]
            else:
                union_scalar = True
        loc = ".".join(str(x) for x in where(err))
        msg = err["msg"].replace(" after validation", "")
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if err["type"] == "extra_forbidden":
            msg = "unknown key" + _did_you_mean(where(err))
        elif err["type"] == "missing":
            msg = "missing"
        elif union_scalar:
            msg = "must be a number or a list of numbers"
        got = ""
        if err["type"] not in ("extra_forbidden", "missing") and "got" not in msg and not isinstance(err.get("input"), dict):
            got = f" (got {_short(err.get('input'))})"
        mfield = re.match(r"^([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?): ", msg)
        if loc and mfield:
            loc = f"{loc}.{mfield.group(1)}"
            msg = msg[mfield.end() :]
        return (f"{loc}: " if loc else "") + msg + got

    groups: dict[tuple, list[dict]] = {}
    for e in errors:
        groups.setdefault(field_of(e), []).append(e)
    parts: list[str] = []
    for g in list(groups.values())[:MAX_LISTED_ERRORS]:
        text = one(g)
        if parts and sum(len(p) + 2 for p in parts) + len(text) > MAX_LINE:
            break  # the line stays readable; the rest is counted
        parts.append(text)
    extra = len(groups) - len(parts)
    more = f" [+{extra} more]" if extra > 0 else ""
    return f"{label}: " + "; ".join(parts) + more


def validate(data: dict, label: str = "scenario") -> Scenario:
    """Validate a raw dictionary into a :class:`Scenario`, or raise :class:`ScenarioError`.

    Parameters
    ----------
    data : dict
        The raw scenario (parsed TOML, ``extends`` resolved).
    label : str, optional
        What to call the input in an error message (a file name, say).
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{label}: must be a table of sections")
    _check_nesting(data, "", label)
    try:
        with collecting() as pending:
            sc = Scenario.model_validate(data)
        emit(pending)       # notes of a valid scenario only (avsc.scenario.notes)
        return sc
    except ValidationError as exc:
        raise ScenarioError(_format_error(exc, label)) from None
    except (TypeError, ValueError, ArithmeticError, RecursionError) as exc:
        # defence in depth: a validator that fails in an unforeseen way still gives one line
        raise ScenarioError(f"{label}: {type(exc).__name__}: {exc}") from None


def load_scenario(spec: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load a built-in scenario name or a TOML file, apply ``--set`` overrides and validate.

    Parameters
    ----------
    spec : str or Path
        A name from :func:`builtin_names` or a path to a TOML file.
    overrides : list of str, optional
        ``section.key=value`` items.

    Raises
    ------
    ScenarioError
        With a one-line message naming the offending field.
    """
    data = _raw_scenario(spec)
    if "name" not in data and _kind(Path(str(spec))) == "file":
        # a file that names no scenario is named after itself, not after the default (paper)
        stem = Path(str(spec)).stem
        if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", stem):
            data["name"] = stem
    data = apply_overrides(data, overrides)
    return validate(data, label=_label(str(spec)))


def as_scenario(scenario, overrides: Optional[Sequence[str]] = None) -> Scenario:
    """A validated scenario from a :class:`~avsc.scenario.Scenario`, a built-in name or a TOML path.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario (returned as it is), a built-in scene name (``"paper"``, ``"panda"``, ...)
        or the path of a scenario TOML file.
    overrides : sequence of str, optional
        ``section.key=value`` items, as ``--set`` (only with a name or a path).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        One line: an unknown name, a file that does not load, a bad override, or an
        argument of another type.
    """
    if isinstance(scenario, Scenario):
        if overrides:
            raise ScenarioError("overrides: give them with a scenario name or path, not with a Scenario "
                                "(use avsc.load_scenario(name, overrides))")
        return scenario
    if isinstance(scenario, (str, Path)):
        return load_scenario(scenario, list(overrides or []))
    raise ScenarioError(f"scenario: expected a Scenario, a built-in scene name or the path of a .toml file; "
                        f"got {type(scenario).__name__}")
