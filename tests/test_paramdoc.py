"""The shared parameter descriptions: filled in signature order, own entries kept, none lost."""
from __future__ import annotations

import inspect

import pytest
from numpydoc.docscrape import NumpyDocString

from avsc._paramdoc import Glossary

G = Glossary("""
q : (n,) float array
    Joint angles [rad].
dq : (n,) float array
    Joint rates [rad/s].
""")


def test_fills_missing_entries_in_signature_order_and_keeps_its_own():
    @G
    def f(k, q, dq):
        """Summary.

        Parameters
        ----------
        k : int
            A count.

        Returns
        -------
        float
            Something.
        """

    doc = NumpyDocString(inspect.getdoc(f))
    assert [p.name for p in doc["Parameters"]] == ["k", "q", "dq"]
    assert doc["Parameters"][1].desc == ["Joint angles [rad]."]
    assert doc["Returns"][0].desc == ["Something."]


def test_an_own_entry_wins_over_the_glossary():
    @G
    def f(q):
        """Summary.

        Parameters
        ----------
        q : (n,) float array
            Joint angles [rad], advanced in place.
        """

    (p,) = NumpyDocString(inspect.getdoc(f))["Parameters"]
    assert p.desc == ["Joint angles [rad], advanced in place."]


def test_a_docstring_without_sections_gets_one():
    @G
    def f(q, dq):
        """Summary only."""

    doc = NumpyDocString(inspect.getdoc(f))
    assert doc["Summary"] == ["Summary only."]
    assert [p.name for p in doc["Parameters"]] == ["q", "dq"]


def test_an_argument_described_nowhere_fails_at_decoration():
    with pytest.raises(KeyError, match="tau"):
        @G
        def f(q, tau):
            """Summary."""


def test_but_replaces_one_entry_and_keeps_the_others():
    g3 = G.but("""
    q : (n,) float64 array
        Joint angles [rad] of a spatial chain.
    """)
    assert g3.entries["q"][0] == "q : (n,) float64 array"
    assert g3.entries["dq"] == G.entries["dq"]
    assert G.entries["q"][0] == "q : (n,) float array"


def test_a_shared_returns_section_goes_where_a_function_writes_none():
    plots = G.but(returns="""
    matplotlib.axes.Axes
        The axes drawn on.
    """)

    @plots
    def f(q):
        """Summary."""

    @plots
    def g(q):
        """Summary.

        Returns
        -------
        list
            Its own.
        """

    assert NumpyDocString(inspect.getdoc(f))["Returns"][0].desc == ["The axes drawn on."]
    assert NumpyDocString(inspect.getdoc(g))["Returns"][0].type == "list"
    assert G.returns is None
