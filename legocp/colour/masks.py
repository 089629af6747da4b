"""Allowed colours per voxel as bit masks: what lets the search choose a brick's colour.

Each voxel carries a set of colours its brick may have, a ``uint64`` bit mask over a list
of at most 64 palette positions (``bits``, the colours the model can use; bit ``i`` is
palette position ``bits[i]``). A visible voxel allows its matched colour and, with a
colour tolerance, the palette colours near its own (:mod:`legocp.colour.tolerance`); a
hidden voxel allows every colour (all 64 bits set). A placement is colour-legal when the
AND of its cells' masks is not zero: some colour is allowed on every cell it covers.
The brick then takes, among those colours, the one with the least colour error over its
visible faces (:func:`brick_colours`; ties: the lowest bit, i.e. the lowest palette
position).

With tolerance 0 each visible voxel allows one colour, and the rule is the old one of the
label grid (:mod:`legocp.colour.labels`): a brick covers one colour at most. So a label
grid converts exactly (:func:`label_masks`), which is how the search takes both.

Examples
--------
>>> lab = np.array([0, 0, 7, -1], np.int32).reshape(4, 1, 1)
>>> m, bits = label_masks(lab)
>>> bits.tolist(), [hex(int(v)) for v in m.ravel()[:3]], bool(m.ravel()[3] == ALL)
([0, 7], ['0x1', '0x1', '0x2'], True)
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 1, 1), [[0, 0, 0, 2, 1], [2, 0, 0, 2, 1]])
>>> [hex(int(v)) for v in brick_masks(lay, m)]
['0x1', '0x2']
"""

from __future__ import annotations

import numpy as np

from ..layout import Layout, LayoutError, expand_cells

__all__ = ["ALL", "MAX_BITS", "ColourError", "label_masks", "as_masks", "is_masks",
           "tolerance_masks", "brick_masks", "cell_and", "brick_colours", "colour_count",
           "masks_hash"]


class ColourError(LayoutError):
    """A coloured layout that breaks the colour rule (a brick over two colours, or a brick
    whose colour is not the one of the visible voxels it covers). Defined here, below
    :mod:`legocp.colour.labels` (which re-exports it), so that neither imports the other."""


#: Every colour allowed: a hidden voxel, or no colour rule.
ALL = np.uint64(0xFFFFFFFFFFFFFFFF)

#: Colours one model's masks can name (one uint64 word).
MAX_BITS = 64


def is_masks(grid) -> bool:
    """Is ``grid`` a mask grid (``uint64``) rather than a label grid (signed ints)?"""
    return grid is not None and np.asarray(grid).dtype == np.uint64


def label_masks(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(masks, bits)`` of a label grid (-1 any colour, ``k >= 0`` palette position):
    one bit per distinct label (``bits``, sorted), all ones for -1.

    Raises
    ------
    ValueError
        With more than :data:`MAX_BITS` distinct labels.
    """
    lab = np.asarray(labels).astype(np.int64)
    bits, inv = np.unique(lab, return_inverse=True)
    inv = inv.reshape(lab.shape)
    if len(bits) and bits[0] < 0:
        bits, inv = bits[1:], inv - 1
    if len(bits) > MAX_BITS:
        raise ValueError(f"{len(bits)} colours in one model; the search handles "
                         f"{MAX_BITS} at most (use a smaller palette)")
    one = np.left_shift(np.uint64(1), np.maximum(inv, 0).astype(np.uint64))
    return np.where(inv >= 0, one, ALL).astype(np.uint64), bits.astype(np.int64)


def as_masks(grid) -> np.ndarray | None:
    """A mask grid for the search: ``grid`` itself when it is one, else the masks of a
    label grid (:func:`label_masks`); None stays None."""
    if grid is None:
        return None
    if is_masks(grid):
        return np.ascontiguousarray(grid)
    return label_masks(grid)[0]


def tolerance_masks(labels: np.ndarray, allowed: np.ndarray,
                    visible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(masks, bits)`` from each visible voxel's allowed palette colours.

    ``labels`` is the label grid (its visible voxels' matched colours, always allowed);
    ``allowed`` is ``(n_visible, K) bool`` over the palette, rows in the order of
    ``np.argwhere(visible)``. When the allowed colours number more than
    :data:`MAX_BITS`, only the matched colours and the most often allowed others are
    kept (a voxel never loses its matched colour).
    """
    lab = np.asarray(labels).astype(np.int64)
    vis = np.asarray(visible, bool) & (lab >= 0)
    allowed = np.asarray(allowed, bool).copy()
    cells = np.argwhere(np.asarray(visible, bool))
    keep_rows = vis[tuple(cells.T)]
    allowed = allowed[keep_rows]
    own = lab[vis]
    allowed[np.arange(len(own)), own] = True
    matched = np.unique(own)
    if len(matched) > MAX_BITS:
        raise ValueError(f"{len(matched)} colours in one model; the search handles "
                         f"{MAX_BITS} at most (use a smaller palette)")
    used = np.flatnonzero(allowed.any(axis=0))
    if len(used) > MAX_BITS:
        count = allowed.sum(axis=0)
        others = np.setdiff1d(used, matched)
        others = others[np.argsort(-count[others], kind="stable")][:MAX_BITS - len(matched)]
        used = np.union1d(matched, others)
    bits = np.asarray(used, np.int64)
    weights = np.left_shift(np.uint64(1), np.arange(len(bits), dtype=np.uint64))
    sub = allowed[:, bits]
    per = np.bitwise_or.reduce(np.where(sub, weights[None, :], np.uint64(0)), axis=1) \
        if len(bits) else np.zeros(len(sub), np.uint64)
    masks = np.full(lab.shape, ALL, np.uint64)
    masks[vis] = per.astype(np.uint64)
    return masks, bits


def cell_and(rows: np.ndarray, masks: np.ndarray) -> np.ndarray:
    """``(m,) uint64``: the AND of the masks over each row's cells (``(x, y, z, sx, sy)``
    rows; a placement is colour-legal when it is not zero)."""
    rows = np.asarray(rows).reshape(-1, 5)
    if len(rows) == 0:
        return np.zeros(0, np.uint64)
    _, x, y, z = expand_cells(rows)
    v = np.asarray(masks)[x, y, z]
    start = np.concatenate([[0], np.cumsum(rows[:, 3].astype(np.int64) * rows[:, 4])[:-1]])
    return np.bitwise_and.reduceat(v, start)


def brick_masks(layout: Layout, masks: np.ndarray) -> np.ndarray:
    """``(n,) uint64``: the colours each brick of ``layout`` may have (0: none, the brick
    breaks the colour rule)."""
    masks = np.asarray(masks)
    if masks.shape != tuple(layout.shape):
        raise ValueError(f"colour mask grid {masks.shape} does not match the layout "
                         f"{tuple(layout.shape)}")
    return cell_and(layout.bricks, masks)


def brick_colours(layout: Layout, masks: np.ndarray, bits: np.ndarray,
                  cells: np.ndarray | None = None, cost: np.ndarray | None = None,
                  weight: np.ndarray | None = None, interior: int | None = None) -> np.ndarray:
    """Palette position per brick: the allowed colour with the least colour error.

    Parameters
    ----------
    layout : Layout
    masks : (X, Y, Z) uint64
    bits : (B,) int
        Palette position of each bit.
    cells : (k, 3) int, optional
        The cells whose colour error counts (the visible voxels).
    cost : (k, B) float, optional
        Colour error of each of ``cells`` in each bit's colour (default: none counts, so a
        brick takes its lowest allowed bit).
    weight : (k,) float, optional
        What each cell's error weighs (its visible faces); default 1.
    interior : int, optional
        Palette position for bricks that allow every colour (they show nothing): default
        the colour most other bricks have (ties: the lowest position).

    Raises
    ------
    ColourError
        When a brick allows no colour.
    """
    bits = np.asarray(bits, np.int64)
    bm = brick_masks(layout, masks)
    bad = bm == 0
    if bad.any():
        i = int(np.argmax(bad))
        raise ColourError(f"{int(bad.sum())} brick(s) cover voxels with no colour in "
                          f"common, first brick {i} {layout.bricks[i].tolist()}")
    B = len(bits)
    n = layout.n_bricks
    allow = ((bm[:, None] >> np.arange(B, dtype=np.uint64)[None, :]) & np.uint64(1)) \
        .astype(bool)
    score = np.zeros((n, B), np.float64)
    if cells is not None and cost is not None and len(cells) and n and B:
        cells = np.asarray(cells, np.int64).reshape(-1, 3)
        owner = layout.owner[cells[:, 0], cells[:, 1], cells[:, 2]]
        w = np.ones(len(cells)) if weight is None else np.asarray(weight, np.float64)
        np.add.at(score, owner, np.asarray(cost, np.float64) * w[:, None])
    score = np.where(allow, score, np.inf)
    free = bm == ALL
    colours = np.full(n, -1, np.int64)
    if B:
        colours[~free] = bits[np.argmin(score[~free], axis=1)]
    if free.any():
        if interior is None:
            done = colours[~free]
            interior = int(np.argmax(np.bincount(done))) if len(done) else \
                (int(bits[0]) if B else 0)
        colours[free] = int(interior)
    return colours


def colour_count(grid) -> int:
    """Distinct colours a label grid names, or bits a mask grid's constrained voxels use."""
    g = np.asarray(grid)
    if not is_masks(g):
        return int(len(np.unique(g[g >= 0])))
    m = g[g != ALL]
    union = int(np.bitwise_or.reduce(m)) if m.size else 0
    return bin(union).count("1")


def masks_hash(masks: np.ndarray) -> str:
    """sha256 of a mask grid (shape, then the little-endian uint64 masks in C order)."""
    import hashlib

    m = np.ascontiguousarray(np.asarray(masks), dtype="<u8")
    h = hashlib.sha256()
    h.update(np.asarray(m.shape, dtype="<i8").tobytes())
    h.update(m.tobytes())
    return h.hexdigest()
