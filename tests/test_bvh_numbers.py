"""Number tokens written in the style of the token they replace."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from eulerfilter.bvh.numbers import MAX_EXTRA_DECIMALS, format_like, format_tokens, token_decimals
from eulerfilter.bvh.parse import NUMBER

TOKENS = st.from_regex(r"\A[+-]?(?:[0-9]{1,4}\.[0-9]{0,7}|\.[0-9]{1,7}|[0-9]{1,4})"
                       r"(?:[eE][+-]?[0-9]{1,2})?\Z")
VALUES = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)


@given(VALUES, TOKENS, st.integers(0, MAX_EXTRA_DECIMALS + 2))
def test_fast_path_agrees_with_format_like(value, token, extra):
    token = token.encode()
    [fast] = format_tokens([value], [token], [extra])
    assert fast == format_like(value, token, extra)


@given(VALUES, TOKENS, st.integers(0, 3))
def test_written_numbers_parse_and_keep_the_decimals(value, token, extra):
    token = token.encode()
    text = format_like(value, token, extra)
    assert NUMBER.match(text), text
    assert token_decimals(text) == token_decimals(token) + extra
    places = token_decimals(token) + extra
    if b"e" not in token.lower():
        assert abs(float(text) - value) <= 0.5 * 10.0 ** -places * (1 + 1e-9) + 1e-9


@given(VALUES, TOKENS)
def test_past_the_extra_limit_the_value_round_trips_exactly(value, token):
    assert float(format_like(value, token.encode(), MAX_EXTRA_DECIMALS + 1)) == value


@pytest.mark.parametrize(
    ("value", "token", "expected"),
    [(-0.5, b"-.25", b"-.50"), (0.25, b".5", b".2"), (2.0, b"+1", b"+2"), (-2.0, b"+1", b"-2")],
)
def test_examples(value, token, expected):
    assert format_like(value, token) == expected
