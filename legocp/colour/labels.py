"""Colour classes of voxels, one colour per brick, and the check that a layout keeps them.

A coloured shape is a solid voxel grid plus a *label* grid (``int32``, same shape): ``-1``
where the colour does not matter (empty or interior voxels), ``k >= 0`` where the voxel
must be built in palette colour ``k``. A voxel is *visible* when one of its faces is open
to the outside: a 6-neighbour is empty and connected to the space around the model
(enclosed cavities do not count). Visible voxels keep their matched colour; the others take
whatever colour their brick has.

A coloured layout gives each brick one palette colour. It is legal when it is a legal
layout (:func:`legocp.layout.validate_layout`) and every brick covers at most one label
``>= 0`` and has that colour (:func:`validate_colors`). With a colour tolerance a voxel
allows a set of colours instead (:mod:`legocp.colour.masks`), and the rule is that the
brick's colour is allowed on every cell it covers (``validate_layout(colour_masks=...)``).

What one sees (:func:`seen_faces`): a voxel face towards the air around the model; not a
face towards an enclosed cavity, and not the bottom of the lowest layer, which stands on
the table (:data:`TABLE_SEEN`). A voxel is visible when one of its faces is seen; the
colour error is measured on the seen faces.

Examples
--------
>>> from legocp.layout import Layout
>>> solid = np.ones((4, 1, 1), bool)
>>> labels = np.array([0, 0, 1, 1], np.int32).reshape(4, 1, 1)
>>> lay = Layout.from_bricks((4, 1, 1), [[0, 0, 0, 2, 1], [2, 0, 0, 2, 1]])
>>> colors = assign_brick_colors(lay, labels)
>>> colors.tolist()
[0, 1]
>>> validate_colors(lay, labels, colors)
>>> split_mixed_bricks(Layout.from_bricks((4, 1, 1), [[0, 0, 0, 4, 1]]), labels).bricks.tolist()
[[0, 0, 0, 2, 1], [2, 0, 0, 2, 1]]
"""

from __future__ import annotations

import numpy as np

from ..bricks import SIZES
from ..layout import Layout, expand_cells
from .masks import ColourError, as_masks, cell_and

__all__ = [
    "ColourError",
    "visible_voxels",
    "seen_faces",
    "TABLE_SEEN",
    "colour_labels",
    "brick_label_range",
    "assign_brick_colors",
    "validate_colors",
    "split_mixed_bricks",
]


#: Does the bottom face of the lowest layer count as seen? No by default: the model
#: stands on it (``--colour-tolerance`` measurements on bob, README "Colour").
TABLE_SEEN = False

# the six face directions of legocp.render.visible_faces: +x, -x, +y, -y, +z, -z
_STEPS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


def seen_faces(solid: np.ndarray, table: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The voxel faces one sees: ``(cells (m, 3) int64, direction (m,) int8)``, faces of
    filled voxels towards the air around the model (the grid's outside counts as air; an
    empty cavity enclosed by the solid does not, ``scipy.ndimage.binary_fill_holes``).

    ``table`` (default :data:`TABLE_SEEN`): whether the bottom faces of layer 0, which
    stand on the table, count.

    >>> v = np.ones((2, 1, 1), bool)
    >>> len(seen_faces(v, table=True)[0]), len(seen_faces(v, table=False)[0])
    (10, 8)
    """
    from scipy import ndimage  # here: legocp.solve imports this module for label_kwargs

    solid = np.asarray(solid, dtype=bool)
    air = np.pad(~ndimage.binary_fill_holes(solid), 1, constant_values=True)
    if not (TABLE_SEEN if table is None else table):
        air[1:-1, 1:-1, 0] = False  # below layer 0: the table
    cells, dirs = [], []
    X, Y, Z = solid.shape
    for d, (dx, dy, dz) in enumerate(_STEPS):
        nb = air[1 + dx:1 + dx + X, 1 + dy:1 + dy + Y, 1 + dz:1 + dz + Z]
        c = np.argwhere(solid & nb)
        cells.append(c)
        dirs.append(np.full(len(c), d, np.int8))
    return np.concatenate(cells).astype(np.int64), np.concatenate(dirs)


def visible_voxels(solid: np.ndarray, table: bool | None = None) -> np.ndarray:
    """Filled voxels with a face one sees (:func:`seen_faces`), ``(X, Y, Z)`` bool.

    Outside the grid counts as outside; an empty cavity enclosed by the solid does not;
    the bottom of layer 0 counts only with ``table`` (default :data:`TABLE_SEEN`).

    >>> v = np.ones((3, 3, 3), bool); v[1, 1, 1] = False
    >>> int(visible_voxels(v, table=True).sum())  # the 26 shell voxels, not the cavity
    26
    >>> int(visible_voxels(v).sum())  # the bottom centre shows nothing: it stands on it
    25
    """
    solid = np.asarray(solid, dtype=bool)
    cells, _ = seen_faces(solid, table)
    out = np.zeros(solid.shape, bool)
    out[tuple(cells.T)] = True
    return out


def colour_labels(solid: np.ndarray, index: np.ndarray,
                  visible: np.ndarray | None = None) -> np.ndarray:
    """The label grid: ``index`` (palette positions, ``(X, Y, Z)`` int) on visible voxels,
    -1 elsewhere.

    Visible voxels with a negative ``index`` (no colour known) stay -1.
    """
    solid = np.asarray(solid, dtype=bool)
    vis = visible_voxels(solid) if visible is None else np.asarray(visible, bool) & solid
    index = np.asarray(index)
    if index.shape != solid.shape:
        raise ValueError(f"colour index grid {index.shape} does not match the voxels "
                         f"{solid.shape}")
    labels = np.full(solid.shape, -1, dtype=np.int32)
    labels[vis] = index[vis]
    labels[labels < 0] = -1
    return labels


def brick_label_range(layout: Layout, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per brick, the smallest and largest label ``>= 0`` it covers (-1, -1 for none).

    One pass over the bricks' cells (:func:`legocp.layout.expand_cells`) with
    ``np.minimum.at`` / ``np.maximum.at``: O(voxels).
    """
    labels = np.asarray(labels)
    if labels.shape != tuple(layout.shape):
        raise ValueError(f"label grid {labels.shape} does not match the layout "
                         f"{tuple(layout.shape)}")
    n = layout.n_bricks
    lo = np.full(n, np.iinfo(np.int32).max, dtype=np.int64)
    hi = np.full(n, -1, dtype=np.int64)
    if n:
        brick, x, y, z = expand_cells(layout.bricks)
        lab = labels[x, y, z].astype(np.int64)
        keep = lab >= 0
        np.minimum.at(lo, brick[keep], lab[keep])
        np.maximum.at(hi, brick[keep], lab[keep])
    lo[hi < 0] = -1
    return lo, hi


def assign_brick_colors(layout: Layout, labels: np.ndarray,
                        interior: int | None = None) -> np.ndarray:
    """One palette colour per brick: the label it covers, else ``interior``.

    Parameters
    ----------
    layout : Layout
    labels : (X, Y, Z) int
    interior : int, optional
        Palette position for bricks that cover no label. Default: the colour most bricks
        already have (ties: the lowest position), so the interior adds no new colour to
        the order; 0 when no brick has a label.

    Returns
    -------
    (n,) int64 array

    Raises
    ------
    ColourError
        When a brick covers two different labels (see :func:`split_mixed_bricks`).
    """
    lo, hi = brick_label_range(layout, labels)
    mixed = lo != hi
    if mixed.any():
        i = int(np.argmax(mixed))
        raise ColourError(f"{int(mixed.sum())} brick(s) cover voxels of two colours, first "
                          f"brick {i} {layout.bricks[i].tolist()} (colours {lo[i]} and "
                          f"{hi[i]})")
    colors = hi.copy()
    if interior is None:
        counts = np.bincount(hi[hi >= 0]) if (hi >= 0).any() else np.zeros(1, np.int64)
        interior = int(np.argmax(counts))
    colors[colors < 0] = int(interior)
    return colors


def validate_colors(layout: Layout, labels: np.ndarray, colors) -> None:
    """Check the colour rule: every brick covers at most one label ``>= 0``, and its colour
    is that label.

    Raises
    ------
    ColourError
    """
    colors = np.asarray(colors)
    if colors.shape != (layout.n_bricks,):
        raise ColourError(f"{len(colors)} brick colours for {layout.n_bricks} bricks")
    if layout.n_bricks and colors.min() < 0:
        raise ColourError("every brick needs a colour (got a negative one)")
    lo, hi = brick_label_range(layout, labels)
    mixed = lo != hi
    if mixed.any():
        i = int(np.argmax(mixed))
        raise ColourError(f"{int(mixed.sum())} brick(s) cover voxels of two colours, first "
                          f"brick {i} {layout.bricks[i].tolist()}")
    wrong = (hi >= 0) & (colors != hi)
    if wrong.any():
        i = int(np.argmax(wrong))
        raise ColourError(f"{int(wrong.sum())} brick(s) have another colour than their "
                          f"visible voxels, first brick {i} {layout.bricks[i].tolist()}: "
                          f"colour {int(colors[i])}, voxels {int(hi[i])}")


# Legal footprints, largest area first: what the greedy split tries at each cell.
_BY_AREA = sorted({fp for a, b in SIZES for fp in ((a, b), (b, a))},
                  key=lambda s: (-s[0] * s[1], -max(s), s))


def split_mixed_bricks(layout: Layout, labels: np.ndarray) -> Layout:
    """Replace each brick whose cells allow no common colour by bricks that each have one.

    ``labels`` is a label grid or a grid of allowed-colour masks
    (:mod:`legocp.colour.masks`). Inside a mixed brick's footprint, scanning it in order,
    each cell not yet covered gets the largest legal brick that fits in uncovered cells
    with a colour they all allow. Bricks with a common colour are kept as they are. The
    result is a legal layout of the same voxels (every cell is covered once, by legal
    sizes) in which every brick's cells allow a common colour.

    This is a repair for layouts made without colour classes: it adds bricks and may
    weaken the connection between the pieces; colour-aware searches avoid it.

    Notes
    -----
    A Python loop over the mixed bricks only (each at most 16 cells); the check for which
    bricks are mixed is vectorised.
    """
    masks = as_masks(labels)
    if masks.shape != tuple(layout.shape):
        raise ValueError(f"label grid {masks.shape} does not match the layout "
                         f"{tuple(layout.shape)}")
    mixed = np.flatnonzero(cell_and(layout.bricks, masks) == 0)
    if len(mixed) == 0:
        return layout
    keep = np.ones(layout.n_bricks, dtype=bool)
    keep[mixed] = False
    new_rows = [layout.bricks[keep]]
    for i in mixed.tolist():
        x0, y0, z, sx, sy = (int(v) for v in layout.bricks[i])
        block = masks[x0:x0 + sx, y0:y0 + sy, z]
        free = np.ones(block.shape, dtype=bool)
        for cx in range(sx):
            for cy in range(sy):
                if not free[cx, cy]:
                    continue
                for fx, fy in _BY_AREA:
                    if cx + fx > sx or cy + fy > sy:
                        continue
                    win = (slice(cx, cx + fx), slice(cy, cy + fy))
                    if free[win].all() and np.bitwise_and.reduce(block[win], axis=None):
                        free[win] = False
                        new_rows.append(np.array([[x0 + cx, y0 + cy, z, fx, fy]]))
                        break
    return Layout.from_bricks(layout.shape, np.concatenate(new_rows).astype(np.int64))


def label_kwargs(fn, labels) -> dict:
    """``{'labels': labels}`` when ``fn`` takes a ``labels`` argument (a colour-aware warm
    start or window solver) or ``**kwargs`` (a wrapper that passes them on), else ``{}``;
    also ``{}`` when ``labels`` is None.

    Lets :func:`legocp.solve.solve` pass colour classes to the searches that respect them
    while the others are made colour-legal afterwards by :func:`split_mixed_bricks`.
    """
    import inspect

    if labels is None:
        return {}
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return {}
    takes = "labels" in params or any(p.kind is p.VAR_KEYWORD for p in params.values())
    return {"labels": labels} if takes else {}
