"""One description per parameter meaning, filled into the numpydoc docstrings that use it.

Many functions of the package take the same arguments with the same meaning (``q`` the
joint angles [rad], ``dyn`` the link table, ``ax`` the axes to draw on...). Their
descriptions are written once, in a :class:`Glossary`, and a function decorated with it
gets a ``Parameters`` section with every argument of its signature in order: the entry
its own docstring writes where it has one (an argument whose meaning is particular to
the function), the glossary's otherwise. ``help()``, the API reference and numpydoc see
the complete docstring; nothing else changes (the decorator returns the function
itself, so it goes under ``@njit``).

A glossary is written as a numpydoc ``Parameters`` body::

    JOINTS = Glossary('''
    q : (n,) float array
        Joint angles [rad].
    ''')

and :meth:`Glossary.but` derives one that differs in a few entries (a spatial arm's
obstacles are ``(m, 3)``, a planar arm's ``(m, 2)``) or that also gives the ``Returns``
section of a family of functions that all return the same thing (the figures' axes).
"""
from __future__ import annotations

import inspect
import re
from typing import Callable, Dict, List, Optional, Tuple, TypeVar

F = TypeVar("F", bound=Callable)

_SECTIONS = ("Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Raises",
             "Warns", "Warnings", "See Also", "Notes", "References", "Examples", "Attributes",
             "Methods")


def _entries(body: List[str]) -> List[Tuple[List[str], List[str]]]:
    """``(names, lines)`` per entry of a dedented section body (an entry starts at column 0)."""
    out: List[Tuple[List[str], List[str]]] = []
    for line in body:
        if line and not line[0].isspace():
            head = line.split(" : ")[0]
            out.append(([n.strip().lstrip("*") for n in head.split(",")], [line]))
        elif out:
            out[-1][1].append(line)
    for _, lines in out:
        while lines and not lines[-1].strip():
            lines.pop()
    return out


def _parse(text: str) -> Dict[str, List[str]]:
    return {names[0]: lines for names, lines in _entries(inspect.cleandoc(text).splitlines())}


def _split_sections(doc: str) -> Tuple[List[str], Dict[str, List[str]], List[str]]:
    """Lines before the first section, the sections' bodies by title, the titles in order."""
    lines = doc.splitlines()
    head: List[str] = []
    bodies: Dict[str, List[str]] = {}
    order: List[str] = []
    cur = None
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() in _SECTIONS and re.fullmatch(r"-{3,}", nxt.strip()):
            cur = line.strip()
            bodies[cur] = []
            order.append(cur)
            i += 2
            continue
        (head if cur is None else bodies[cur]).append(line)
        i += 1
    return head, bodies, order


class Glossary:
    """Descriptions of parameters by name, and a decorator that fills them into docstrings.

    Parameters
    ----------
    text : str
        A numpydoc ``Parameters`` body: ``name : type`` lines, each followed by its
        indented description.
    returns : str, optional
        A numpydoc ``Returns`` body, given to the functions that write none.
    """

    def __init__(self, text: str = "", returns: Optional[str] = None) -> None:
        self.entries: Dict[str, List[str]] = _parse(text)
        self.returns = None if returns is None else inspect.cleandoc(returns).splitlines()

    def but(self, text: str = "", returns: Optional[str] = None) -> "Glossary":
        """A copy with the entries of ``text`` added or replacing the ones of the same name.

        Parameters
        ----------
        text : str
            A numpydoc ``Parameters`` body, as for :class:`Glossary`.
        returns : str, optional
            A numpydoc ``Returns`` body; default: this glossary's.
        """
        new = Glossary()
        new.entries = {**self.entries, **_parse(text)}
        new.returns = self.returns if returns is None else inspect.cleandoc(returns).splitlines()
        return new

    def __call__(self, f: F) -> F:
        """Give ``f`` a ``Parameters`` section with every argument of its signature.

        Parameters
        ----------
        f : callable
            A function (or a class, whose ``__init__`` signature is used) with a docstring.

        Returns
        -------
        callable
            ``f`` itself, its ``__doc__`` completed.

        Raises
        ------
        KeyError
            An argument documented neither by ``f`` nor by the glossary: at import, so
            that a docstring cannot lose a parameter silently.
        """
        names = [p.name for p in inspect.signature(f).parameters.values()
                 if p.name not in ("self", "cls")]
        head, bodies, order = _split_sections(inspect.cleandoc(f.__doc__ or ""))
        own = _entries(bodies.get("Parameters", []))
        documented = {n for ns, _ in own for n in ns}
        for sec in ("Other Parameters", "Attributes"):
            documented |= {n for ns, _ in _entries(bodies.get(sec, [])) for n in ns}
        missing = [n for n in names if n not in documented and n not in self.entries]
        if missing:
            raise KeyError(f"{f.__qualname__}: no description of {', '.join(missing)}")
        body: List[str] = []
        used = set()
        for n in names:
            mine = next((lines for ns, lines in own if n in ns), None)
            if mine is not None:
                if id(mine) not in used:
                    used.add(id(mine))
                    body.extend(mine)
            elif n not in documented:
                body.extend(self.entries[n])
        body.extend(line for ns, lines in own if id(lines) not in used for line in lines)
        if "Parameters" not in order:
            order.insert(0, "Parameters")
        bodies["Parameters"] = body + [""]
        if self.returns is not None and "Returns" not in order:
            order.insert(order.index("Parameters") + 1, "Returns")
            bodies["Returns"] = list(self.returns)
        while head and not head[-1].strip():
            head.pop()
        out = head + [""]
        for sec in order:
            sec_body = bodies[sec]
            while sec_body and not sec_body[-1].strip():
                sec_body.pop()
            out += [sec, "-" * len(sec)] + sec_body + [""]
        f.__doc__ = "\n".join(out).rstrip() + "\n"
        return f
