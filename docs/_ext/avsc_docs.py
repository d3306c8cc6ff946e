"""Sphinx helpers of the avsc documentation.

* ``.. avsc-scenario-keys::`` inserts the scenario reference generated from the schema
  (:func:`avsc.scenario.keydoc.keys_rst`), so the page cannot drift from the code.
* numba kernels (``CPUDispatcher`` objects) are documented as functions, with the signature of
  the Python function they wrap; documenting them never compiles them.
"""
from __future__ import annotations

import inspect

from docutils.statemachine import StringList
from sphinx.ext.autodoc import FunctionDocumenter
from sphinx.util.docutils import SphinxDirective


class ScenarioKeys(SphinxDirective):
    """Insert the generated scenario reference."""

    has_content = False

    def run(self):
        from avsc.scenario.keydoc import keys_rst

        source = self.get_source_info()[0]
        lines = keys_rst().splitlines()
        self.state_machine.insert_input(StringList(lines, source=source), source)
        return []


def _is_dispatcher(obj) -> bool:
    try:
        from numba.core.registry import CPUDispatcher
    except ImportError:  # pragma: no cover
        return False
    return isinstance(obj, CPUDispatcher)


class NumbaFunctionDocumenter(FunctionDocumenter):
    """A numba kernel, documented as the Python function it compiles."""

    objtype = "numbafunction"
    directivetype = "function"
    priority = FunctionDocumenter.priority + 1

    @classmethod
    def can_document_member(cls, member, membername, isattr, parent):
        return _is_dispatcher(member)

    def import_object(self, raiseerror: bool = False) -> bool:
        ok = super().import_object(raiseerror)
        if ok and _is_dispatcher(self.object):
            self.object = self.object.py_func
        return ok

    def format_args(self, **kwargs) -> str:
        return str(inspect.signature(self.object)).replace("\\", "\\\\")


def setup(app):
    app.add_directive("avsc-scenario-keys", ScenarioKeys)
    app.setup_extension("sphinx.ext.autodoc")
    app.add_autodocumenter(NumbaFunctionDocumenter)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
