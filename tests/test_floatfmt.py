"""The compiled CSV formatter writes exactly what ``repr`` writes."""
from __future__ import annotations

import numpy as np

from avsc.results.floatfmt import format_rows


def _repr_rows(rows: np.ndarray) -> str:
    return "".join(",".join(map(repr, r)) + "\n" for r in rows.tolist())


def test_edge_cases_match_repr():
    vals = [
        0.0, -0.0, np.inf, -np.inf, np.nan, 1.0, -1.0, 0.1, 0.3, 2.0 / 3.0, 1e16, 1e15, 9999999999999998.0,
        1e-4, 1e-5, 0.00012345, 5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308,
        2.0**-30, 2.0**60, 2.0**-1074 * 3, 9007199254740991.0, 9007199254740992.0, 123456789012345678.0,
        1e22, 1e23, 1.5e-7, 100.0, 1e100, 1e-100, 12345.678, 4.35, 0.30000000000000004, 5e-5, 123e300,
    ]
    rows = np.array(vals).reshape(1, -1)
    assert format_rows(rows) == _repr_rows(rows)


def test_random_bit_patterns_match_repr():
    rng = np.random.default_rng(20130555)
    bits = rng.integers(0, 2**64 - 1, size=(40_000, 5), dtype=np.uint64, endpoint=True)
    rows = bits.view(np.float64)
    assert format_rows(rows) == _repr_rows(rows)


def test_decimal_like_and_integer_values_match_repr():
    rng = np.random.default_rng(7)
    scaled = rng.standard_normal((20_000, 4)) * 10.0 ** rng.integers(-20, 20, size=(20_000, 4))
    rounded = np.round(scaled, rng.integers(0, 8))  # short decimals, where the shortest digits matter most
    ints = np.round(rng.standard_normal((5_000, 4)) * 10.0 ** rng.integers(0, 19, size=(5_000, 4)))
    for rows in (scaled, rounded, ints):
        assert format_rows(rows) == _repr_rows(rows)


def test_shape_and_empty():
    assert format_rows(np.zeros((0, 3))) == ""
    assert format_rows(np.array([[1.5, -2.0], [3.0, 0.25]])) == "1.5,-2.0\n3.0,0.25\n"
