"""Strict JSON: the one writer of every JSON legocp prints or writes.

JSON has no NaN or Infinity; Python's :mod:`json` writes them as the bare words ``NaN``
and ``Infinity`` unless told otherwise, which JavaScript's ``JSON.parse``, ``jq`` and
most other readers reject. :func:`dumps` writes a value that is not a finite number as
``null`` (a figure that was not measured, or has no finite value), turns numpy scalars and
arrays into plain numbers and lists, and then serialises with ``allow_nan=False``, so a
missed case raises instead of writing a file that is not JSON. Standard library only.

Examples
--------
>>> dumps({"u": float("nan"), "v": [1.5, float("inf")], "w": (1, 2)})
'{"u":null,"v":[1.5,null],"w":[1,2]}'
>>> loads_strict('{"u": NaN}')
Traceback (most recent call last):
...
ValueError: not strict JSON: NaN
"""

from __future__ import annotations

import json
import math

__all__ = ["finite", "dumps", "loads_strict"]


#: Types :func:`finite` returns unchanged (exactly these: not numpy's or other subclasses).
_KEPT = frozenset((int, str, bool, type(None)))


def finite(value):
    """``value`` with every non-finite float replaced by None, tuples as lists and numpy
    scalars and arrays as Python numbers and lists (recursively through dicts, lists and
    tuples; dict keys are kept)."""
    if isinstance(value, float):  # also numpy.float64, a float subclass
        return float(value) if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        # plain ints and strings (a layout's brick rows: thousands of them) are kept
        # as they are, without a call each
        return [v if type(v) in _KEPT else finite(v) for v in value]
    if isinstance(value, (str, int, bool)) or value is None:
        return value
    tolist = getattr(value, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return finite(tolist())
    return value


def dumps(value, *, indent: int | None = None, compact: bool = True) -> str:
    """Strict JSON text of ``value`` (:func:`finite` first, then ``allow_nan=False``).

    ``compact`` (default) writes no spaces after separators; ``indent`` as in
    :func:`json.dumps`.
    """
    separators = (",", ":") if compact and indent is None else None
    return json.dumps(finite(value), indent=indent, separators=separators, allow_nan=False)


def _refuse(word: str):
    raise ValueError(f"not strict JSON: {word}")


def loads_strict(text: str):
    """:func:`json.loads` that refuses ``NaN``, ``Infinity`` and ``-Infinity``."""
    return json.loads(text, parse_constant=_refuse)
