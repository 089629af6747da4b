"""The *tiling* warm start: every layer tiled by tiling LPs on blocks, bonded like a wall.

At high resolution (about 150,000 voxels) the window search reaches a small part of the
shape within its budget, so the layout it returns stays near its start's quality: from
the OP warm start (24,334 bricks on BRICKS kitten high) the certified default ended at
11,255. This start is far nearer the per-layer minimum, and the search then spends its
budget on connecting and on the seams.

Method. Each layer is cut into square blocks of ``block`` cells a side; each block's
filled cells are tiled by the tiling LP (:func:`legocp.bounds.cover_lp`'s model: a column
per legal placement, every cell covered exactly once, HiGHS's dual simplex, no presolve).
Its optimum is a tiling when integral; a fractional optimum is rounded greedily (the
placements by their LP value, then by area, each kept when its cells are still free),
which always ends in a tiling since 1x1 placements exist. A full block whose sides suit
2x8 bricks is tiled by them without an LP. Only bricks inside a block are possible, so
the seams cost bricks; the blocks of odd layers are shifted by about half a block (an odd
offset), so that no seam lies above a seam, and ``passes`` > 1 re-solves windows
straddling the seams (the bricks wholly inside each, kept when fewer).

Bond. Each brick's cost is 1 plus a tie-break under 1 / (2 n) for a block of ``n``
cells (so the LP's fewest bricks are unchanged): in even layers a brick longer along y
than x costs the extra, in odd layers one longer along x. Layers then alternate their
bricks' direction as a running bond does, so that bricks cross the joints of the layers
above and below and the layout is nearly one component: the window search's connecting
windows (Algorithm 2, then CP-SAT) join what is left.

Work. HiGHS's dual simplex has no time limit here, so the layout depends on the shape
alone; its cost is charged as :func:`tiling_work` (estimated seconds of a quiet machine,
:mod:`legocp.budget`) from the blocks and cells solved.

Examples
--------
>>> import numpy as np
>>> from legocp.layout import validate_layout
>>> vox = np.ones((16, 16, 2), dtype=bool)
>>> lay = tiling_warm_start(vox)
>>> validate_layout(vox, lay); lay.n_bricks  # 16 2x8 in layer 0; layer 1's seams cost 9
41
>>> r = lay.bricks
>>> int((r[:, 2] == 0).sum()), bool((r[r[:, 2] == 0, 3] == 8).all())  # along x
(16, True)
>>> int(((r[:, 2] == 1) & (r[:, 4] > r[:, 3])).sum()) > int((r[:, 2] == 1).sum()) // 2
True
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..layout import Layout, validate_layout
from ..voxels import check_voxels

__all__ = ["tiling_warm_start", "tile_block", "tiling_work", "BLOCK", "PASSES",
           "BLOCK_WORK", "CELL_WORK"]

#: The side of the blocks (cells). Measured on BRICKS kitten high (load 6-10, CPU s of one
#: pass, every layer's blocks shifted by half a block in odd layers): 8: 11,304 bricks by
#: the LP, 3.3 s; 16: 11,009, 12 s; 24: 10,690 (106 of 594 blocks fractional), 38 s.
#: Blocks long along the layer's direction (32 x 8 ... 64 x 8) saved at most 2.6 % on a
#: sample of its layers, for 1.7 x the time.
BLOCK = 16

#: Passes: the blocks, then windows straddling the seams (offset by half a block).
PASSES = 1

#: The work of one block's LP: ``BLOCK_WORK + CELL_WORK * cells`` (seconds of a quiet
#: machine, :mod:`legocp.budget`): kitten high 5.2 (898 LPs, 85,951 cells) for 6.5 CPU
#: s, 3_holes high 6.1 (973, 104,870) for 10.5 CPU s, both at a load of 18-24.
BLOCK_WORK = 2.0e-3
CELL_WORK = 4.0e-5


def tiling_work(blocks: int, cells: int) -> float:
    """The estimated work of ``blocks`` tiling LPs over ``cells`` cells in all.

    >>> round(tiling_work(1000, 120000), 2)
    6.8
    """
    return BLOCK_WORK * blocks + CELL_WORK * cells


def _highs():
    from ..highs import quiet_highs

    return quiet_highs(solver="simplex", simplex_strategy=1, presolve="off")


def tile_block(mask: np.ndarray, along_y: bool = False, h=None) -> tuple[np.ndarray, bool]:
    """A tiling of the filled cells of the 2-D ``mask`` with (nearly) its fewest bricks:
    ``(rows, integral)``, ``rows`` ``(k, 4)`` as ``(x, y, sx, sy)``, ``integral`` True when
    the LP's optimum was a tiling (then a minimum one).

    Ties go to bricks long along x (``along_y``: along y). ``h``: a HiGHS instance to
    reuse.

    >>> tile_block(np.ones((3, 3), dtype=bool))[0].tolist()
    [[0, 0, 3, 1], [0, 1, 3, 2]]
    >>> tile_block(np.ones((3, 3), dtype=bool), along_y=True)[0].tolist()
    [[2, 0, 1, 3], [0, 0, 2, 3]]
    """
    import highspy

    from ..bounds import _cover_columns

    v = np.ascontiguousarray(np.asarray(mask, dtype=bool)[:, :, None])
    n = int(v.sum())
    if n == 0:
        return np.zeros((0, 4), dtype=np.int64), True
    geo, sizes, pl_cell, pl_ptr = _cover_columns(v)
    counts = [len(g[0]) for g in geo]
    sx = np.repeat([g[3] for g in geo], counts)
    sy = np.repeat([g[4] for g in geo], counts)
    ox = np.concatenate([g[0] for g in geo])
    oy = np.concatenate([g[1] for g in geo])
    m = len(sizes)
    off = (sx > sy) if along_y else (sy > sx)  # across the layer's direction
    cost = 1.0 + off / (2.0 * (n + 1))  # under 1/2 in all: the fewest bricks stay fewest
    h = _highs() if h is None else h
    h.passModel(m, n, len(pl_cell), int(highspy.MatrixFormat.kColwise),
                int(highspy.ObjSense.kMinimize), 0.0, cost, np.zeros(m),
                np.full(m, highspy.kHighsInf), np.ones(n), np.ones(n), pl_ptr[:-1].copy(),
                pl_cell, np.ones(len(pl_cell)), np.zeros(m, dtype=np.int32))
    h.run()
    ok = h.getModelStatus() == highspy.HighsModelStatus.kOptimal
    x = np.asarray(h.getSolution().col_value, dtype=np.float64) if ok else np.zeros(m)
    integral = ok and not np.any(np.abs(x - np.round(x)) > 1e-6)
    if integral:
        use = np.flatnonzero(x > 0.5)
    else:
        use = _round(x, sx * sy, pl_cell, pl_ptr, n)
    rows = np.column_stack([ox[use], oy[use], sx[use], sy[use]]).astype(np.int64)
    return rows, bool(integral)


def _round(x, area, pl_cell, pl_ptr, n) -> np.ndarray:
    """Greedy rounding of a fractional tiling LP: placements by LP value, then area, each
    kept when its cells are all still free; 1x1 placements finish any tiling."""
    covered = np.zeros(n, dtype=bool)
    use = []
    left = n
    for j in np.lexsort((-area, -np.round(x, 6))).tolist():
        cs = pl_cell[pl_ptr[j]:pl_ptr[j + 1]]
        if not covered[cs].any():
            covered[cs] = True
            use.append(j)
            left -= len(cs)
            if not left:
                break
    return np.asarray(use, dtype=np.int64)


def _full_rows(a: int, b: int, along_y: bool) -> np.ndarray | None:
    """2x8 bricks tiling a full ``a`` x ``b`` block in the layer's direction, if they fit."""
    lx, ly = (2, 8) if along_y else (8, 2)
    if a % lx or b % ly:
        return None
    gx, gy = np.meshgrid(np.arange(0, a, lx), np.arange(0, b, ly), indexing="ij")
    k = gx.size
    return np.column_stack([gx.ravel(), gy.ravel(), np.full(k, lx), np.full(k, ly)])


def _shift(z: int, block: int) -> int:
    """The blocks' offset in layer ``z``: 0 in even layers, about half a block and odd in
    odd ones. Odd, since 2x8 bricks tile even runs from a block's corner: the direction
    of odd layers crosses the joints of even ones only if their bricks start at the other
    parity (with a shift of exactly 8, a 16 x 16 x 4 box fell into four columns)."""
    return (block // 2) | 1 if z % 2 else 0


def _blocks(shape, z: int, block: int, shift: int):
    X, Y = shape[:2]
    for x0 in range(-shift, X, block):
        for y0 in range(-shift, Y, block):
            yield max(x0, 0), max(y0, 0), min(x0 + block, X), min(y0 + block, Y)


def tiling_warm_start(voxels: np.ndarray, *, seed: int = 0, surface=None,
                      schedule: str = "full", progress: Callable[[str], None] | None = None,
                      block: int = BLOCK, passes: int = PASSES,
                      stats: dict | None = None) -> Layout:
    """Every layer tiled by block tiling LPs, layers bonded by alternating directions.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    seed, surface, schedule
        Taken for the registry's signature (:data:`legocp.warm.WARM_STARTS`); the tiling
        depends on the shape alone.
    progress : callable(str), optional
        Receives a line per pass.
    block, passes : int
        The blocks' side and the passes (see the module docstring).
    stats : dict, optional
        Filled with ``blocks`` (LPs solved), ``fractional`` (of those, rounded),
        ``cells`` (in them), ``work`` (:func:`tiling_work`), ``saved`` (by passes after
        the first), ``bricks`` and ``seconds``.

    Returns
    -------
    Layout
        Valid (:func:`legocp.layout.validate_layout`); not connected in general.
    """
    t0 = time.perf_counter()
    voxels = check_voxels(voxels)
    block = int(block)
    if block < 8:
        raise ValueError(f"block must be at least 8 cells, got {block}")
    h = _highs()
    info = {"blocks": 0, "fractional": 0, "cells": 0, "saved": 0}

    def solve(mask, along_y):
        rows, integral = tile_block(mask, along_y, h)
        info["blocks"] += 1
        info["fractional"] += not integral
        info["cells"] += int(mask.sum())
        return rows

    if progress:
        progress(f"warm start tiling: {voxels.shape[2]} layers in blocks of {block}")
    parts = []
    for z in range(voxels.shape[2]):
        along_y = bool(z % 2)
        for xa, ya, xb, yb in _blocks(voxels.shape, z, block, _shift(z, block)):
            mask = voxels[xa:xb, ya:yb, z]
            if not mask.any():
                continue
            rows = _full_rows(xb - xa, yb - ya, along_y) if mask.all() else None
            if rows is None:
                rows = solve(mask, along_y)
            parts.append(np.column_stack([rows[:, 0] + xa, rows[:, 1] + ya,
                                          np.full(len(rows), z), rows[:, 2:]]))
    rows = np.concatenate(parts) if parts else np.zeros((0, 5), dtype=np.int64)
    for p in range(1, int(passes)):
        if progress:
            progress(f"warm start tiling: pass {p + 1}, the seams")
        rows = _seam_pass(voxels.shape, rows, block, (block // 2) if p % 2 else 0, solve, info)
    layout = Layout.from_bricks(voxels.shape, rows)
    validate_layout(voxels, layout)
    info.update(work=round(tiling_work(info["blocks"], info["cells"]), 4),
                bricks=int(layout.n_bricks), seconds=time.perf_counter() - t0)
    if stats is not None:
        stats.update(info)
    return layout


def _seam_pass(shape, rows: np.ndarray, block: int, shift: int, solve, info) -> np.ndarray:
    """Re-tile the bricks wholly inside each window of a grid shifted by ``shift`` from
    the blocks of each layer (so straddling their seams), kept when fewer."""
    keep = np.ones(len(rows), dtype=bool)
    new = []
    order = np.argsort(rows[:, 2], kind="stable")
    starts = np.searchsorted(rows[order, 2], np.arange(shape[2] + 1))
    for z in range(shape[2]):
        idx = order[starts[z]:starts[z + 1]]
        r = rows[idx]
        ex, ey = r[:, 0] + r[:, 3], r[:, 1] + r[:, 4]
        s = (_shift(z, block) + shift) % block
        for xa, ya, xb, yb in _blocks(shape, z, block, s):
            inside = (r[:, 0] >= xa) & (r[:, 1] >= ya) & (ex <= xb) & (ey <= yb)
            k = int(inside.sum())
            if k < 2:
                continue
            mask = np.zeros((xb - xa, yb - ya), dtype=bool)
            for bx, by, _, sx, sy in r[inside].tolist():
                mask[bx - xa:bx - xa + sx, by - ya:by - ya + sy] = True
            got = solve(mask, bool(z % 2))
            if len(got) < k:
                info["saved"] += k - len(got)
                keep[idx[inside]] = False
                new.append(np.column_stack([got[:, 0] + xa, got[:, 1] + ya,
                                            np.full(len(got), z), got[:, 2:]]))
    return np.concatenate([rows[keep], *new]) if new else rows
