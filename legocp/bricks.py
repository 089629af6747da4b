"""The brick dictionary: the 11 standard one-high bricks, both orientations.

A brick is identified by its footprint ``(sx, sy)``: it covers ``sx`` cells along x and
``sy`` along y in one layer. ``(1, 2)`` and ``(2, 1)`` are the same part (3004) turned by
90 degrees.

Examples
--------
>>> is_legal(2, 4), is_legal(4, 2), is_legal(3, 3), is_legal(1, 5)
(True, True, False, False)
>>> len(FOOTPRINTS)
20
>>> LDRAW_PART[(2, 4)]
'3001'
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SIZES",
    "FOOTPRINTS",
    "LDRAW_PART",
    "PART_NAME",
    "MAX_SIDE",
    "LEGAL",
    "is_legal",
    "canonical",
    "MASS_G",
]

#: The 11 sizes as (short side, long side), in the order of the paper's Algorithm 1:
#: 1xN of increasing length, then 2xN.
SIZES: tuple[tuple[int, int], ...] = (
    (1, 1), (1, 2), (1, 3), (1, 4), (1, 6), (1, 8),
    (2, 2), (2, 3), (2, 4), (2, 6), (2, 8),
)

#: Every legal footprint (sx, sy), both orientations, each once (1x1 and 2x2 are square).
FOOTPRINTS: tuple[tuple[int, int], ...] = tuple(
    dict.fromkeys(fp for a, b in SIZES for fp in ((a, b), (b, a)))
)

#: The longest side of any brick.
MAX_SIDE = 8

#: LDraw part numbers, keyed by (short side, long side).
LDRAW_PART: dict[tuple[int, int], str] = {
    (1, 1): "3005", (1, 2): "3004", (1, 3): "3622", (1, 4): "3010", (1, 6): "3009",
    (1, 8): "3008", (2, 2): "3003", (2, 3): "3002", (2, 4): "3001", (2, 6): "2456",
    (2, 8): "3007",
}

PART_NAME: dict[tuple[int, int], str] = {s: f"Brick {s[0]} x {s[1]}" for s in SIZES}

#: ``LEGAL[sx, sy]`` is True when an sx-by-sy footprint is a legal brick (index up to 8).
LEGAL = np.zeros((MAX_SIDE + 1, MAX_SIDE + 1), dtype=np.bool_)
for _sx, _sy in FOOTPRINTS:
    LEGAL[_sx, _sy] = True
LEGAL.setflags(write=False)


def is_legal(sx: int, sy: int) -> bool:
    """True when an ``sx`` by ``sy`` footprint is one of the 11 bricks (either orientation)."""
    return 0 < sx <= MAX_SIDE and 0 < sy <= MAX_SIDE and bool(LEGAL[sx, sy])


def canonical(sx: int, sy: int) -> tuple[int, int]:
    """The (short, long) size of a footprint, the key of :data:`LDRAW_PART`."""
    return (sx, sy) if sx <= sy else (sy, sx)


#: Part masses in grams (BrickLink), keyed by (short side, long side).
MASS_G: dict[tuple[int, int], float] = {
    (1, 1): 0.43, (1, 2): 0.81, (1, 3): 1.19, (1, 4): 1.57, (1, 6): 2.28, (1, 8): 3.03,
    (2, 2): 1.15, (2, 3): 1.66, (2, 4): 2.16, (2, 6): 3.23, (2, 8): 4.30,
}
