"""Every public function and class documents every parameter in its numpydoc docstring.

Modelled on python-control's ``docstrings_test.py``. The names checked are the ones the API
reference lists (``docs/api.rst``): ``avsc.__all__``, and in every module of the package the
public names the module defines (its own functions, classes and numba kernels; names imported
from elsewhere are checked where they are defined). A parameter is documented when it appears in
the ``Parameters`` or ``Other Parameters`` section; for a dataclass or named tuple, whose
parameters are its fields, an ``Attributes`` section counts too. The pydantic tables of the
scenario schema are checked field by field in ``test_scenario_reference.py``.
"""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import warnings
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString
from pydantic import BaseModel

import avsc

SKIP_PARAMS = {"self", "cls"}


def _modules() -> list[str]:
    names = [m.name for m in pkgutil.walk_packages(avsc.__path__, "avsc.")]
    return ["avsc"] + sorted(n for n in names if not any(p.startswith("_") for p in n.split(".")))


def _unwrap(obj):
    return getattr(obj, "py_func", obj)  # a numba kernel: the Python function it compiles


def public_objects() -> dict[str, object]:
    """Qualified name -> object, for every function and class the API reference lists."""
    out = {f"avsc.{name}": getattr(avsc, name) for name in avsc.__all__}
    for modname in _modules():
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            f = _unwrap(obj)
            if name.startswith("_") or not (inspect.isfunction(f) or inspect.isclass(f)):
                continue
            if getattr(f, "__module__", None) == modname:
                out[f"{modname}.{name}"] = obj
    return out


def _params(obj) -> list[str]:
    f = _unwrap(obj)
    if inspect.isclass(f):
        if issubclass(f, BaseModel):
            return []
        if issubclass(f, BaseException) and f.__init__ is BaseException.__init__:
            return []
    try:
        sig = inspect.signature(f)
    except (TypeError, ValueError):
        return []
    return [
        p.name
        for p in sig.parameters.values()
        if p.name not in SKIP_PARAMS and not p.name.startswith("_")
    ]


def _documented(obj) -> set[str]:
    f = _unwrap(obj)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unknown section or a malformed one is a failure
        doc = NumpyDocString(inspect.getdoc(f) or "")
    sections = ["Parameters", "Other Parameters"]
    if inspect.isclass(f) and (dataclasses.is_dataclass(f) or hasattr(f, "_fields")):
        sections.append("Attributes")
    names = set()
    for sec in sections:
        for p in doc[sec]:
            for n in p.name.split(","):
                names.add(n.strip().lstrip("*"))
    return names


def undocumented(obj) -> list[str]:
    """The parameters of ``obj`` its docstring does not document."""
    params = _params(obj)
    if not params:
        return []
    have = _documented(obj)
    return [p for p in params if p not in have]


OBJECTS = public_objects()


def test_the_check_finds_an_undocumented_parameter():
    def f(a, b):
        """Something.

        Parameters
        ----------
        a : float
            Documented.
        """

    assert undocumented(f) == ["b"]
    assert undocumented(OBJECTS["avsc.simulate"]) == []


def test_the_api_reference_lists_every_subpackage():
    api = (Path(__file__).parents[1] / "docs" / "api.rst").read_text()
    for name in avsc.__all__:
        obj = getattr(avsc, name)
        assert f"~{obj.__module__}.{name}" in api, name
    subpackages = {m.split(".")[1] for m in _modules() if m.count(".") >= 1}
    for sub in subpackages:
        assert f"avsc.{sub}" in api, sub


@pytest.mark.parametrize("name", sorted(OBJECTS))
def test_every_parameter_is_documented(name):
    obj = OBJECTS[name]
    assert inspect.getdoc(_unwrap(obj)), f"{name} has no docstring"
    missing = undocumented(obj)
    assert not missing, f"{name}: parameters not in its numpydoc docstring: {', '.join(missing)}"


def test_importing_every_module_compiles_no_kernel():
    # the API reference imports every module; the kernels must compile on their first call only
    import subprocess
    import sys

    code = (
        "import importlib, pkgutil, avsc\n"
        "from numba.core.registry import CPUDispatcher\n"
        "names = [m.name for m in pkgutil.walk_packages(avsc.__path__, 'avsc.') if '__main__' not in m.name]\n"
        "mods = [importlib.import_module(n) for n in names]\n"
        "kernels = {id(o): o for m in mods for o in vars(m).values() if isinstance(o, CPUDispatcher)}\n"
        "compiled = sorted(k.__name__ for k in kernels.values() if k.signatures)\n"
        "print(len(kernels), compiled)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    count, compiled = out.split(" ", 1)
    assert int(count) > 50
    assert compiled.strip() == "[]"
