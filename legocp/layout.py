"""Brick layouts: plain brick rows, the owner grid, the validator and the JSON file format.

A layout is one row per brick, ``(x, y, z, sx, sy)``: the brick covers the cells
``[x, x+sx) x [y, y+sy)`` of layer ``z``. The *owner grid* has the voxel grid's shape and
holds, per cell, the row index of the brick covering it, or -1.

:func:`validate_layout` is the specification of a legal layout and knows nothing of any
solver: every filled voxel is covered by exactly one brick, bricks have legal sizes, lie in
the grid and cover filled voxels only.

Examples
--------
>>> import numpy as np
>>> vox = np.ones((2, 2, 1), dtype=bool)
>>> lay = Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 1], [0, 1, 0, 2, 1]])
>>> validate_layout(vox, lay)
>>> lay.owner[:, :, 0].tolist()
[[0, 1], [0, 1]]
>>> validate_layout(vox, Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 2], [0, 0, 0, 1, 1]]))
Traceback (most recent call last):
...
legocp.layout.LayoutError: 1 voxel covered more than once, first at (0, 0, 0)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _kernels
from .bricks import LEGAL, MAX_SIDE
from .text import plural
from .jsonio import dumps

__all__ = [
    "Layout",
    "LayoutError",
    "LayoutFormatError",
    "validate_layout",
    "expand_cells",
    "owner_grid",
    "write_layout",
    "read_layout",
    "layout_document",
    "atomic_write_text",
    "FORMAT",
    "VERSION",
]

FORMAT = "legocp-layout"
VERSION = 1


class LayoutError(ValueError):
    """A layout that breaks the rules of :func:`validate_layout`."""


class LayoutFormatError(ValueError):
    """A layout file that is not a legocp layout of a supported version."""


def _as_rows(bricks: Any) -> np.ndarray:
    rows = np.asarray(bricks)
    if rows.size == 0:
        return np.zeros((0, 5), dtype=np.int32)
    if rows.ndim != 2 or rows.shape[1] != 5:
        raise LayoutError(f"bricks must be rows of (x, y, z, sx, sy), got shape {rows.shape}")
    if not np.issubdtype(rows.dtype, np.integer):
        if not np.all(np.equal(np.mod(rows, 1), 0)):
            raise LayoutError("brick coordinates must be integers")
    # A value beyond int32 would wrap in the cast below, e.g. 2**32 to 0, into the grid.
    if rows.min() < np.iinfo(np.int32).min or rows.max() > np.iinfo(np.int32).max:
        raise LayoutError("brick coordinates must fit in 32-bit integers")
    return rows.astype(np.int32)


@dataclass(frozen=True, eq=False)
class Layout:
    """A brick layout on a voxel grid of ``shape`` (x, y, z).

    ``bricks`` is an ``(n, 5) int32`` array of rows ``(x, y, z, sx, sy)``. The owner grid
    is derived from it on first use and cached; treat both as read-only.
    """

    shape: tuple[int, int, int]
    bricks: np.ndarray
    _owner: list = field(default_factory=list, repr=False, compare=False)

    @classmethod
    def from_bricks(cls, shape, bricks) -> "Layout":
        shape = tuple(int(s) for s in shape)
        if len(shape) != 3:
            raise LayoutError(f"shape must have 3 axes, got {shape}")
        return cls(shape=shape, bricks=_as_rows(bricks))

    @classmethod
    def from_owner(cls, owner: np.ndarray) -> "Layout":
        """The layout whose owner grid is ``owner`` (ids need not be contiguous).

        Each brick's row is its bounding box; :func:`validate_layout` catches owners that
        are not rectangles.
        """
        owner = np.asarray(owner)
        cells = np.flatnonzero(owner >= 0)
        ids = owner.ravel()[cells]
        uniq, inv = np.unique(ids, return_inverse=True)
        x, y, z = np.unravel_index(cells, owner.shape)
        n = len(uniq)
        lo = np.full((n, 3), np.iinfo(np.int32).max, dtype=np.int64)
        hi = np.full((n, 3), -1, dtype=np.int64)
        for axis, c in enumerate((x, y, z)):
            np.minimum.at(lo[:, axis], inv, c)
            np.maximum.at(hi[:, axis], inv, c)
        rows = np.column_stack([lo[:, 0], lo[:, 1], lo[:, 2], hi[:, 0] - lo[:, 0] + 1,
                                hi[:, 1] - lo[:, 1] + 1]) if n else np.zeros((0, 5))
        return cls.from_bricks(owner.shape, rows)

    @property
    def n_bricks(self) -> int:
        return int(self.bricks.shape[0])

    @property
    def owner(self) -> np.ndarray:
        """``int32`` grid of ``shape``: brick row index per cell, -1 where no brick."""
        if not self._owner:
            self._owner.append(owner_grid(self.shape, self.bricks))
        return self._owner[0]

    def voxels(self) -> np.ndarray:
        """The boolean grid that this layout covers."""
        return self.owner >= 0


def expand_cells(bricks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every cell of every brick: ``(row, x, y, z)``, four ``(sum of areas,) int64`` arrays.

    Vectorised: each row is repeated by its area, and the offset of a cell within its brick
    is its rank among that brick's cells, split into (dx, dy) by the brick's ``sx``.
    """
    b = np.asarray(bricks, dtype=np.int64).reshape(-1, 5)
    area = b[:, 3] * b[:, 4]
    if np.any(area <= 0):
        raise LayoutError("brick sizes must be positive")
    row = np.repeat(np.arange(len(b)), area)
    start = np.cumsum(area) - area
    rank = np.arange(int(area.sum())) - start[row]
    sx = b[row, 3]
    return row, b[row, 0] + rank % sx, b[row, 1] + rank // sx, b[row, 2]


def owner_grid(shape, bricks: np.ndarray) -> np.ndarray:
    """The owner grid of ``bricks`` on ``shape``; later rows win where rows overlap.

    Raises :class:`LayoutError` for bricks that leave the grid.
    """
    owner = np.full(shape, -1, dtype=np.int32)
    if len(bricks) == 0:
        return owner
    rows = np.ascontiguousarray(np.asarray(bricks).reshape(-1, 5), dtype=np.int64)
    if owner.ndim == 3 and _kernels.paint_owner(owner, owner.shape, rows):
        return owner  # compiled: 30 times faster than the cells below, for a medium layout
    row, x, y, z = expand_cells(bricks)  # a size not positive or a cell outside: the error
    _check_bounds(shape, x, y, z)
    owner[x, y, z] = row
    return owner


def _check_bounds(shape, x, y, z) -> None:
    bad = (x < 0) | (y < 0) | (z < 0) | (x >= shape[0]) | (y >= shape[1]) | (z >= shape[2])
    if bad.any():
        i = int(np.argmax(bad))
        raise LayoutError(
            f"{plural(int(bad.sum()), 'brick cell')} outside the grid {tuple(shape)}, "
            f"first at ({x[i]}, {y[i]}, {z[i]})"
        )


def validate_layout(voxels: np.ndarray, layout: Layout,
                    optional: np.ndarray | None = None, *, colour_masks=None,
                    colour_bits=None, colours=None) -> None:
    """Raise :class:`LayoutError` unless ``layout`` is a legal layout of ``voxels``.

    Legal means: the grids have the same shape; every brick has one of the 11 sizes (either
    orientation) and lies inside the grid; every brick cell is a filled voxel; every filled
    voxel is covered by exactly one brick. Connectivity is a quality, not legality: it is
    measured by :mod:`legocp.metrics`.

    ``optional`` (a boolean grid of the same shape, e.g. the interior of a hollow model,
    :func:`legocp.shell.hollow`) marks filled voxels that may stay uncovered: they are
    covered at most once, the other filled voxels (the mandatory ones) exactly once.

    ``colour_masks`` (``(X, Y, Z) uint64``, the colours each voxel allows, bit ``i`` for
    palette position ``colour_bits[i]``; all ones for any colour, see
    :mod:`legocp.colour.masks`) with ``colours`` (a palette position per brick) also
    checks the colour rule: each brick's colour is allowed on every cell it covers.

    Notes
    -----
    O(voxels): one bincount over the expanded brick cells.
    """
    voxels = np.asarray(voxels, dtype=bool)
    if tuple(voxels.shape) != tuple(layout.shape):
        raise LayoutError(f"layout shape {tuple(layout.shape)} != voxel grid {voxels.shape}")
    b = _as_rows(layout.bricks)
    if len(b):
        sx, sy = b[:, 3], b[:, 4]
        inside = (sx >= 1) & (sy >= 1) & (sx <= MAX_SIDE) & (sy <= MAX_SIDE)
        legal = inside.copy()
        legal[inside] = LEGAL[sx[inside], sy[inside]]
        if not legal.all():
            i = int(np.argmin(legal))
            raise LayoutError(f"{plural(int((~legal).sum()), 'brick')} of illegal size, first "
                              f"row {i}: {b[i].tolist()}")
        _, x, y, z = expand_cells(b)
        _check_bounds(voxels.shape, x, y, z)
        flat = np.ravel_multi_index((x, y, z), voxels.shape)
    else:
        flat = np.zeros(0, dtype=np.int64)
    count = np.bincount(flat, minlength=voxels.size).reshape(voxels.shape)
    mandatory = voxels
    if optional is not None:
        optional = np.asarray(optional, dtype=bool)
        if optional.shape != voxels.shape:
            raise LayoutError(f"optional mask {optional.shape} != voxel grid {voxels.shape}")
        mandatory = voxels & ~optional
    for problem, where in (
        ("covered more than once", count > 1),
        ("covered but empty in the voxel grid", (count > 0) & ~voxels),
        ("filled but not covered", (count == 0) & mandatory),
    ):
        if where.any():
            first = tuple(int(c) for c in np.argwhere(where)[0])
            raise LayoutError(f"{plural(int(where.sum()), 'voxel')} {problem}, first at {first}")
    if colour_masks is not None:
        _check_colours(layout, b, colour_masks, colour_bits, colours)


def _check_colours(layout: Layout, b: np.ndarray, masks, bits, colours) -> None:
    """The colour rule of :func:`validate_layout` on allowed-colour masks."""
    masks = np.asarray(masks, dtype=np.uint64)
    if masks.shape != tuple(layout.shape):
        raise LayoutError(f"colour masks {masks.shape} != layout {tuple(layout.shape)}")
    colours = np.asarray(colours, dtype=np.int64).reshape(-1)
    if colours.shape != (len(b),):
        raise LayoutError(f"{len(colours)} brick colours for {len(b)} bricks")
    if not len(b):
        return
    bits = np.asarray(bits, dtype=np.int64).reshape(-1)  # sorted palette positions
    # each brick's colour as a bit; a colour outside the bits suits only free cells
    pos = np.clip(np.searchsorted(bits, colours), 0, max(len(bits) - 1, 0))
    known = bits[pos] == colours if len(bits) else np.zeros(len(colours), bool)
    want = np.where(known, np.left_shift(np.uint64(1), pos.astype(np.uint64)),
                    np.uint64(0))
    brick, x, y, z = expand_cells(b)
    cell = masks[x, y, z]
    free = cell == np.uint64(0xFFFFFFFFFFFFFFFF)
    bad = ~free & ((cell & want[brick]) == 0)
    if bad.any():
        i = int(brick[np.argmax(bad)])
        raise LayoutError(f"{plural(int(np.unique(brick[bad]).size), 'brick')} with a colour "
                          f"a covered voxel does not allow, first brick {i} {b[i].tolist()} "
                          f"(colour {int(colours[i])})")


# ---------------------------------------------------------------------------------------
# The layout file (JSON)


def layout_document(layout: Layout, metrics: dict | None = None,
                    solver: dict | None = None, source: dict | None = None,
                    colors=None, hollow: int | None = None) -> dict:
    """The JSON document of a layout (see README, "Layout file").

    ``hollow``, optional, is the K of a hollow layout (``solve --hollow K``): stored as
    ``{"hollow": {"k": K}}``. Its mandatory voxels are the shell of thickness K of the
    source's voxels (:func:`legocp.shell.hollow`), the rest optional; which optional
    voxels are used is which of them the bricks cover.

    ``colors``, optional, is an LDraw colour code per brick (a coloured layout, see
    :mod:`legocp.colour`); it is stored as the list ``colors``, parallel to ``bricks``.
    """
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "shape": [int(s) for s in layout.shape],
        "bricks": layout.bricks.astype(int).tolist(),
        "metrics": metrics or {},
        "solver": solver or {},
    }
    if source:
        doc["source"] = source
    if colors is not None:
        colors = np.asarray(colors).astype(int).tolist()
        if len(colors) != layout.n_bricks or any(c < 0 for c in colors):
            raise LayoutError(f"colors must be {layout.n_bricks} non-negative LDraw codes")
        doc["colors"] = colors
    if hollow is not None:
        doc["hollow"] = {"k": int(hollow)}
    return doc


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically, as :func:`legocp.outputs.write_text` does
    (temporary file in the same folder, fsync, rename; the mode of every legocp output).
    Kept here because the exports and the bench import it from this module."""
    from .outputs import write_text

    write_text(path, text)


def write_layout(path, layout: Layout, metrics: dict | None = None,
                 solver: dict | None = None, source: dict | None = None,
                 colors=None, hollow: int | None = None) -> None:
    """Write a layout file atomically (``colors``, ``hollow``: see
    :func:`layout_document`)."""
    doc = layout_document(layout, metrics, solver, source, colors, hollow)
    atomic_write_text(path, dumps(doc) + "\n")


def read_layout(path) -> tuple[Layout, dict]:
    """Read a layout file; returns the layout and the whole document.

    Raises :class:`LayoutFormatError` for files that are not JSON, not of format
    ``legocp-layout``, of another version, or with malformed fields.
    """
    from .limits import file_problem, grid_problem

    problem = file_problem(path)
    if problem:
        raise LayoutFormatError(problem)
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise LayoutFormatError(f"{path}: not a readable JSON layout file "
                                f"({type(exc).__name__ if isinstance(exc, RecursionError) else exc})"
                                ) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise LayoutFormatError(f"{path}: not a legocp layout (format must be '{FORMAT}')")
    if doc.get("version") != VERSION:
        raise LayoutFormatError(f"{path}: layout version {doc.get('version')!r} is not "
                                f"supported (this legocp reads version {VERSION})")
    shape = doc.get("shape")
    if (not isinstance(shape, list) or len(shape) != 3
            or not all(isinstance(s, int) and not isinstance(s, bool) and s > 0
                       for s in shape)):
        raise LayoutFormatError(f"{path}: 'shape' must be three positive integers")
    problem = grid_problem(shape, f"{path}: 'shape'")  # before any grid of that shape
    if problem:
        raise LayoutFormatError(problem)
    bricks = doc.get("bricks", [])
    # numpy would turn 1.5, "2" and true into integers: accept integral numbers only.
    if not isinstance(bricks, list) or not all(
            isinstance(row, list) and all(_is_json_int(v) for v in row) for row in bricks):
        raise LayoutFormatError(f"{path}: malformed 'bricks' (must be a list of "
                                f"[x, y, z, sx, sy] rows of integers)")
    try:
        layout = Layout.from_bricks(shape, np.asarray(bricks, dtype=object))
    except (LayoutError, ValueError, TypeError) as exc:
        raise LayoutFormatError(f"{path}: malformed 'bricks' ({exc})") from None
    colors = doc.get("colors")  # optional (coloured layouts); older files have none
    if colors is not None and (not isinstance(colors, list) or len(colors) != layout.n_bricks
                               or not all(_is_json_int(c) and c >= 0 for c in colors)):
        raise LayoutFormatError(f"{path}: malformed 'colors' (must be one non-negative "
                                f"LDraw colour code per brick)")
    hollow = doc.get("hollow")  # optional (solve --hollow K)
    if hollow is not None and not (isinstance(hollow, dict) and _is_json_int(hollow.get("k"))
                                   and hollow["k"] >= 1):
        raise LayoutFormatError(f"{path}: malformed 'hollow' (must be {{\"k\": K}}, K >= 1)")
    return layout, doc


def _is_json_int(v) -> bool:
    return (isinstance(v, int) and not isinstance(v, bool)) or (
        isinstance(v, float) and v.is_integer())
