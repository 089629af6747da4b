"""Colour classes for the prover: which placements one colour allows, and where colours meet.

The colour rule (:mod:`legocp.colour.labels`) makes a placement legal only when the voxels
it covers carry at most one label ``>= 0`` (hidden voxels, label -1, take any colour). The
prover (:mod:`legocp.prove`) and the certificate checker (:mod:`legocp.certificate`)
enumerate placements footprint by footprint over whole grids; :class:`SingleColour` gives
them, per footprint, the origins whose rectangle holds one colour at most, with two
sliding maxima per axis (O(cells x (sx + sy)) a footprint), so that every argument of the
prover holds for coloured layouts too: a voxel whose legal bricks all show another colour
next to it, with nothing above or below, is alone in every coloured layout.

:func:`colour_boundary` names what splits a model that colour forces apart: the pairs of
side-by-side voxels of one layer, one inside a proof's container and one outside it, that
show two different colours (no brick may cover both), and :func:`boundary_sentence` says
it in words for the proof's statement.

Examples
--------
>>> lab = np.array([0, 0, 1, -1], np.int32).reshape(4, 1, 1)
>>> SingleColour(lab).origins(2, 1)[:, 0, 0].tolist()   # [0,0] [0,1] [1,-1]
[True, False, True]
>>> colour_boundary(lab, np.ones((4, 1, 1), bool), np.array([[2, 0, 0]]))
[((2, 0, 0), 1, (1, 0, 0), 0)]
"""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["SingleColour", "single_colour_rect", "colour_boundary", "boundary_sentence",
           "statement_boundary", "labels_hash"]

_BIG = np.int32(1 << 30)


def _window_reduce(a: np.ndarray, size: int, axis: int, ufunc) -> np.ndarray:
    """``ufunc``'s reduction of ``a`` over windows of ``size`` along ``axis`` (the axis
    shrinks by size-1)."""
    from numpy.lib.stride_tricks import sliding_window_view

    if size == 1:
        return a
    if a.shape[axis] < size:
        shape = list(a.shape)
        shape[axis] = 0
        return np.zeros(shape, a.dtype)
    return ufunc.reduce(sliding_window_view(a, size, axis=axis), axis=-1)


def _window_max(a: np.ndarray, size: int, axis: int) -> np.ndarray:
    """Max of ``a`` over windows of ``size`` along ``axis``."""
    return _window_reduce(a, size, axis, np.maximum)


class SingleColour:
    """Per footprint ``(sx, sy)``, the origins ``(x, y, z)`` whose ``sx`` by ``sy``
    rectangle in layer ``z`` covers at most one label ``>= 0`` of ``colour``.

    ``colour`` is a label grid (``(X, Y, Z)`` int, -1 any colour), or a grid of
    allowed-colour masks (``uint64``, :mod:`legocp.colour.masks`): then the origins whose
    rectangle's cells allow a common colour (the AND of their masks is not zero). The
    passes along x are kept per ``sx`` (six distinct sides), so the twenty footprints cost
    twelve passes.
    """

    def __init__(self, colour: np.ndarray):
        from .masks import is_masks

        self._masks = np.asarray(colour) if is_masks(colour) else None
        self._x: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        if self._masks is not None:
            self.shape = self._masks.shape
            return
        lab = np.asarray(colour).astype(np.int32)
        self.shape = lab.shape
        self._hi = np.where(lab >= 0, lab, -1).astype(np.int32)
        self._lo = np.where(lab >= 0, _BIG - lab, -1).astype(np.int32)  # max = BIG - min

    def origins(self, sx: int, sy: int) -> np.ndarray:
        """``(X - sx + 1, Y - sy + 1, Z) bool`` (empty when the footprint does not fit)."""
        if self._masks is not None:
            if sx not in self._x:
                self._x[sx] = (_window_and(self._masks, sx, 0), None)
            return _window_and(self._x[sx][0], sy, 1) != 0
        if sx not in self._x:
            self._x[sx] = (_window_max(self._hi, sx, 0), _window_max(self._lo, sx, 0))
        hx, lx = self._x[sx]
        hi, lo = _window_max(hx, sy, 1), _window_max(lx, sy, 1)
        return (hi < 0) | (_BIG - lo == hi)


def _window_and(a: np.ndarray, size: int, axis: int) -> np.ndarray:
    """AND of ``a`` (uint64 masks) over windows of ``size`` along ``axis``."""
    return _window_reduce(a, size, axis, np.bitwise_and)


def single_colour_rect(colour: np.ndarray, x0: int, y0: int, z: int, sx: int,
                       sy: int) -> bool:
    """Does the rectangle ``[x0, x0+sx) x [y0, y0+sy)`` of layer ``z`` hold one colour at
    most (a label grid), or allow a common colour (a mask grid)? (A plain check, for the
    certificate's own re-derivation.)"""
    from .masks import is_masks

    block = np.asarray(colour)[x0:x0 + sx, y0:y0 + sy, z]
    if is_masks(colour):
        return bool(np.bitwise_and.reduce(block, axis=None))
    return len(np.unique(block[block >= 0])) <= 1


def colour_boundary(colour: np.ndarray, voxels: np.ndarray, cells: np.ndarray,
                    limit: int | None = None, within: bool = False) -> list[tuple]:
    """Side-by-side voxel pairs of one layer across the edge of ``cells`` that show two
    colours: ``[(inside, colour, outside, colour), ...]`` sorted, at most ``limit``.

    ``cells`` (``(k, 3)`` int) is a proof's container; the pairs are where a brick would
    have to cross from it to the rest of the model and the colour rule forbids it. With
    ``within``, the pairs inside ``cells`` instead (each once): for a proof that a whole
    island, ``cells``, cannot be built in one piece.

    On a mask grid (:mod:`legocp.colour.masks`) the pairs are those with no colour in
    common, each named by its lowest allowed bit.
    """
    from .masks import is_masks

    colour = np.asarray(colour)
    if is_masks(colour):
        def low(m) -> int:
            m = int(m)
            return (m & -m).bit_length() - 1

        return _boundary_pairs(colour, voxels, cells, limit, within,
                               lambda a, b: (a & b) == 0, low)
    return _boundary_pairs(colour, voxels, cells, limit, within,
                           lambda a, b: (a >= 0) & (b >= 0) & (a != b), int)


def _boundary_pairs(colour, voxels, cells, limit, within, split, name) -> list[tuple]:
    """The pairs of :func:`colour_boundary` whose classes ``split(a, b)`` (arrays of the
    two sides' entries of ``colour``) says no brick may join, each side named by
    ``name(entry)``."""
    voxels = np.asarray(voxels, bool)
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    inside = np.zeros(voxels.shape, bool)
    inside[tuple(cells.T)] = True
    out = []
    X, Y, _ = voxels.shape
    for dx, dy in ((1, 0), (0, 1)) if within else ((1, 0), (-1, 0), (0, 1), (0, -1)):
        n = cells + np.array([dx, dy, 0])
        ok = (n[:, 0] >= 0) & (n[:, 0] < X) & (n[:, 1] >= 0) & (n[:, 1] < Y)
        a, b = cells[ok], n[ok]
        ta, tb = tuple(a.T), tuple(b.T)
        there = inside[tb] if within else ~inside[tb]
        keep = voxels[tb] & there & split(colour[ta], colour[tb])
        out += [(tuple(int(v) for v in p), name(colour[tuple(p)]), tuple(int(v) for v in q),
                 name(colour[tuple(q)])) for p, q in zip(a[keep], b[keep])]
    out.sort()
    return out if limit is None else out[:limit]


def boundary_sentence(pairs: list[tuple], names=None, shown: int = 3) -> str:
    """The colour boundary in words: which colours meet, how often, the first pairs.

    ``names`` maps a label to a colour name (a list or dict); without it, ``colour k``.
    Empty when there is no pair (colour is not what the proof rests on).
    """
    if not pairs:
        return ""

    def name(k: int) -> str:
        try:
            return str(names[k]) if names is not None else f"colour {k}"
        except (IndexError, KeyError, TypeError):
            return f"colour {k}"

    meets = sorted({(a, b) for _, a, _, b in pairs})
    kinds = ", ".join(f"{name(a)} against {name(b)}" for a, b in meets[:4])
    if len(meets) > 4:
        kinds += f" and {len(meets) - 4} more"
    first = "; ".join(f"{p} {name(a)} | {q} {name(b)}" for p, a, q, b in pairs[:shown])
    more = f" and {len(pairs) - shown} more" if len(pairs) > shown else ""
    return (f"the colour boundary ({kinds}) keeps bricks from crossing at "
            f"{len(pairs)} voxel pair(s): {first}{more}")


def statement_boundary(statement: str) -> str | None:
    """The colour-boundary part of a proof's statement (:func:`boundary_sentence`), or
    None when the proof does not rest on colour."""
    head = "the colour boundary ("
    i = statement.find(head)
    return statement[i:] if i >= 0 else None


def labels_hash(colour: np.ndarray) -> str:
    """sha256 of a label grid (shape, then the int32 labels in C order): what a
    certificate of a coloured model records of its colour classes; of a mask grid,
    :func:`legocp.colour.masks.masks_hash`."""
    from .masks import is_masks, masks_hash

    if is_masks(colour):
        return masks_hash(colour)
    lab = np.ascontiguousarray(np.asarray(colour), dtype="<i4")
    h = hashlib.sha256()
    h.update(np.asarray(lab.shape, dtype="<i8").tobytes())
    h.update(lab.tobytes())
    return h.hexdigest()
