"""The contacts of a layout: which bricks touch, where, and through how many knobs.

Two bricks in adjacent layers touch where their footprints overlap. Both footprints are
rectangles, so the overlap is a rectangle too: its cells are the *knobs* of the joint
(the studs of the lower brick inside the upper one). The lowest layer rests on the
support; on a baseplate its cells are knobs too.

Everything is found from the owner grid by comparing layer z with layer z + 1, as
:func:`legocp.graphs.attachment_pairs` does, in time linear in the voxels.

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((3, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 2, 1]])
>>> c = contacts(lay, "plate")
>>> c.lower.tolist(), c.upper.tolist(), c.knobs.tolist()
([-1, 0], [0, 1], [2, 1])
>>> c.rect[1].tolist()      # the joint's rectangle x0, x1, y0, y1 in stud cells
[1.0, 2.0, 0.0, 1.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bricks import MASS_G
from ..layout import Layout

__all__ = ["MASS_G", "KNOB_CAPACITY_N", "G", "CELL_MM", "SUPPORTS", "Contacts", "contacts",
           "brick_weights"]

#: The pull one knob holds before it lets go, in newtons (StableLego's T).
KNOB_CAPACITY_N = 0.98

#: Standard gravity, m/s^2.
G = 9.81

#: One stud cell: 8 x 8 mm, one brick 9.6 mm high.
CELL_MM = (8.0, 8.0, 9.6)

#: ``table``: the bottom layer can only be pushed up; ``plate``: it is pressed onto a
#: baseplate whose studs also hold it down.
SUPPORTS = ("table", "plate")

_MASS_TABLE = np.zeros((9, 9))
for (_a, _b), _m in MASS_G.items():
    _MASS_TABLE[_a, _b] = _MASS_TABLE[_b, _a] = _m


def brick_weights(bricks: np.ndarray) -> np.ndarray:
    """``(n,) float``: each brick's weight in newtons (its BrickLink mass times g).

    >>> brick_weights(np.array([[0, 0, 0, 2, 4]])).round(5).tolist()
    [0.02119]
    """
    b = np.asarray(bricks).reshape(-1, 5)
    return _MASS_TABLE[b[:, 3], b[:, 4]] * 1e-3 * G


@dataclass(frozen=True)
class Contacts:
    """The joints of a layout, plain arrays.

    Joint ``j`` joins brick ``lower[j]`` (``-1``: the support) under brick ``upper[j]``;
    ``rect[j]`` is its rectangle ``(x0, x1, y0, y1)`` in stud cells, ``knobs[j]`` the
    number of knobs that can pull (0 for the table). ``knob_joint``, ``knob_x`` and
    ``knob_y`` list every knob: its joint and its centre. ``centre`` is ``(n, 2)``, each
    brick's centre in stud cells; ``weight`` is ``(n,)`` in newtons; ``layer`` ``(n,)``
    each brick's layer above the lowest one (None when a caller built the contacts of a
    sub-structure without it).
    """

    n_bricks: int
    support: str
    lower: np.ndarray
    upper: np.ndarray
    rect: np.ndarray
    knobs: np.ndarray
    knob_joint: np.ndarray
    knob_x: np.ndarray
    knob_y: np.ndarray
    centre: np.ndarray
    weight: np.ndarray
    layer: np.ndarray | None = None

    @property
    def n_joints(self) -> int:
        return int(len(self.lower))


def contacts(layout: Layout, support: str = "table") -> Contacts:
    """The joints of ``layout`` on ``support`` (``"table"`` or ``"plate"``).

    The support is under the layout's lowest layer. Joints are ordered: the support's
    first (by brick), then brick pairs by (lower, upper); knobs by joint, then x, then y.

    Notes
    -----
    O(voxels): one comparison of the owner grid with itself shifted by a layer, and
    ``np.unique`` over the knob cells.
    """
    if support not in SUPPORTS:
        raise ValueError(f"unknown support {support!r}; choose from {list(SUPPORTS)}")
    b = layout.bricks.astype(np.int64)
    n = len(b)
    owner = layout.owner
    lo, up = owner[:, :, :-1], owner[:, :, 1:]
    x, y, _ = np.nonzero((lo >= 0) & (up >= 0))
    a = lo[x, y, _].astype(np.int64)
    c = up[x, y, _].astype(np.int64)
    key, inv = np.unique(a * max(n, 1) + c, return_inverse=True)
    pair_lower, pair_upper = key // max(n, 1), key % max(n, 1)
    # knobs sorted by joint then cell, so a joint's knobs are contiguous
    order = np.lexsort((y, x, inv))
    kx, ky, kj = x[order], y[order], inv[order]

    ground = np.flatnonzero(b[:, 2] == b[:, 2].min()) if n else np.zeros(0, np.int64)
    g = len(ground)
    lower = np.concatenate([np.full(g, -1, np.int64), pair_lower])
    upper = np.concatenate([ground, pair_upper])
    # the overlap of two rectangles is a rectangle; a ground joint's is the footprint
    la = np.where(lower >= 0, lower, upper)
    x0 = np.maximum(b[la, 0], b[upper, 0])
    x1 = np.minimum(b[la, 0] + b[la, 3], b[upper, 0] + b[upper, 3])
    y0 = np.maximum(b[la, 1], b[upper, 1])
    y1 = np.minimum(b[la, 1] + b[la, 4], b[upper, 1] + b[upper, 4])
    rect = np.column_stack([x0, x1, y0, y1]).astype(np.float64)
    pair_knobs = np.bincount(kj, minlength=len(key))
    if support == "plate" and g:
        area = b[ground, 3] * b[ground, 4]
        gj = np.repeat(np.arange(g), area)
        start = np.cumsum(area) - area
        rank = np.arange(int(area.sum())) - start[gj]
        gx = b[ground, 0][gj] + rank // b[ground, 4][gj]
        gy = b[ground, 1][gj] + rank % b[ground, 4][gj]
        knobs = np.concatenate([area, pair_knobs])
        knob_joint = np.concatenate([gj, kj + g])
        knob_x = np.concatenate([gx, kx])
        knob_y = np.concatenate([gy, ky])
    else:
        knobs = np.concatenate([np.zeros(g, np.int64), pair_knobs])
        knob_joint, knob_x, knob_y = kj + g, kx, ky
    centre = np.column_stack([b[:, 0] + b[:, 3] / 2.0, b[:, 1] + b[:, 4] / 2.0])
    return Contacts(n_bricks=n, support=support, lower=lower, upper=upper, rect=rect,
                    knobs=knobs.astype(np.int64), knob_joint=knob_joint.astype(np.int64),
                    knob_x=knob_x + 0.5, knob_y=knob_y + 0.5, centre=centre,
                    weight=brick_weights(b),
                    layer=b[:, 2] - (b[:, 2].min() if n else 0))
