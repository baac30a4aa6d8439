"""Write a number in the style of the token it replaces.

A changed value keeps its token's look: the same number of decimals (more only when asked),
no leading zero if the token had none (``.5``), an explicit ``+`` if the token had one, and
exponent notation (same ``e``/``E``) if the token used it.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import cast

_STYLE = re.compile(rb"([+-]?)(\d*)(\.?)(\d*)(?:([eE])[+-]?\d+)?\Z")
_PLAIN = re.compile(rb"-?[0-9]+(?:\.[0-9]+)?\Z")

#: Past this many extra decimals a value is written with Python's shortest round-trip repr.
MAX_EXTRA_DECIMALS = 12


def token_decimals(token: bytes) -> int:
    """Digits after the dot (of the mantissa, for exponent notation).

    Examples
    --------
    >>> token_decimals(b"-12.3400"), token_decimals(b".0083333"), token_decimals(b"5.1e-06")
    (4, 7, 1)
    """
    match = _STYLE.match(token)
    return len(match.group(4)) if match else 0


def format_like(value: float, token: bytes, extra: int = 0) -> bytes:
    """Write ``value`` in the style of ``token`` with ``extra`` more decimals.

    Parameters
    ----------
    value : float
        The number to write (finite).
    token : bytes
        The number it replaces, e.g. ``b"-179.9400"``, ``b".5"`` or ``b"5.1072e-06"``.
    extra : int, optional
        Decimals to add beyond the token's own; above ``MAX_EXTRA_DECIMALS`` the shortest
        representation that reads back as exactly ``value`` is used instead.

    Returns
    -------
    bytes

    Examples
    --------
    >>> format_like(180.06, b"-179.9400"), format_like(-0.5, b".5"), format_like(360.0, b"0")
    (b'180.0600', b'-.5', b'360')
    >>> format_like(1.5, b"5.1072e-06"), format_like(12.345678, b"12.34", extra=2)
    (b'1.5000e+00', b'12.3457')
    """
    match = _STYLE.match(token)
    if match is None or extra > MAX_EXTRA_DECIMALS:
        return repr(float(value)).encode()
    sign, whole, dot, fraction, exponent = match.groups()
    decimals = len(fraction) + extra
    if exponent:
        text = f"{value:.{decimals}{exponent.decode()}}"
    else:
        text = f"{value:.{decimals}f}"
        if not whole and text.lstrip("-").startswith("0."):
            text = text.replace("0.", ".", 1)
        if dot and decimals == 0:
            text += "."
    if sign == b"+" and not text.startswith("-"):
        text = "+" + text
    return text.encode()


def format_tokens(values: Sequence[float], tokens: Sequence[bytes],
                  extra: Sequence[int]) -> list[bytes]:
    """:func:`format_like` for many values at once, with a fast path for plain decimals.

    Parameters
    ----------
    values : sequence of float
    tokens : sequence of bytes
        The tokens being replaced, one per value.
    extra : sequence of int
        Extra decimals per value.

    Examples
    --------
    >>> format_tokens([180.5, 360.0, -0.5], [b"-179.50", b"0", b"-.5"], [0, 0, 0])
    [b'180.50', b'360', b'-.5']
    """
    out: list[bytes | None] = [None] * len(tokens)
    plain: list[int] = []
    arguments: list = []
    for index, (value, token, more) in enumerate(zip(values, tokens, extra, strict=True)):
        # Plain: optional '-', digits, optionally '.' and at least one decimal; no exponent.
        if more <= MAX_EXTRA_DECIMALS and _PLAIN.match(token):
            dot = token.find(b".")
            plain.append(index)
            arguments += ((len(token) - dot - 1 if dot >= 0 else 0) + more, value)
        else:
            out[index] = format_like(value, token, more)
    if plain:
        # One formatting call for all plain tokens (C speed), then split.
        texts = ((b"%.*f\n" * len(plain)) % tuple(arguments)).split(b"\n")
        for index, text in zip(plain, texts, strict=False):
            out[index] = text
    return cast("list[bytes]", out)  # every token has its text by now
