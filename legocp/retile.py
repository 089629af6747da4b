"""Greedy re-tiling windows: a fast neighbourhood that runs before the exact windows.

A window frees the bricks that intersect a small box and re-tiles their cells layer by
layer with the largest bricks first (long side along the layer's preferred direction,
scan direction drawn at random). The answer is kept only if the whole layout becomes
lexicographically better in (components, bricks); components are recounted over the
whole layout with a union-find, so a kept window never disconnects anything.

Each window costs microseconds (compiled: ``retile_many`` in ``legocp/_kernels.c``), against tens of milliseconds for a
CP-SAT window, so thousands run in the time one exact window takes: they harvest the easy
savings (two 1x3 and two 1x1 become one 2x4) and leave the exact windows the hard ones.

Examples
--------
>>> import numpy as np
>>> from legocp.warm import op_warm_start
>>> from legocp.layout import validate_layout
>>> from legocp.graphs import components
>>> from legocp.layout import Layout
>>> vox = np.ones((8, 8, 4), dtype=bool)
>>> warm = op_warm_start(vox, seed=0)
>>> rows, stats = greedy_windows(vox, warm.bricks, n_windows=500, seed=0)
>>> lay = Layout.from_bricks(vox.shape, rows); validate_layout(vox, lay)
>>> components(lay)[0] == 1 and lay.n_bricks < warm.n_bricks
True
"""

from __future__ import annotations

import numpy as np

from . import _kernels
from .bricks import FOOTPRINTS
from .layout import owner_grid
from .warm.merge import preferred_directions

__all__ = ["greedy_windows"]


def _footprint_orders() -> np.ndarray:
    """``(2, 20, 2)``: footprints by decreasing area, long side along x first (row 0) or
    along y first (row 1)."""
    out = np.zeros((2, len(FOOTPRINTS), 2), dtype=np.int32)
    for d in (0, 1):
        key = sorted(FOOTPRINTS, key=lambda f: (-f[0] * f[1],
                                                 (f[0] < f[1]) if d == 0 else (f[1] < f[0])))
        out[d] = np.array(key, dtype=np.int32)
    return out


#: Windows per batch of the compiled kernel (``retile_many``: each batch seeded by the
#: windows before it, the live bricks renumbered after it). A window that touches two
#: components recounts them over the whole grid, so on grids of more than BATCH_VOXELS
#: cells the batch shrinks in proportion (a pure function of the grid size, so results
#: stay reproducible) and the kernel still checks the clock and Ctrl-C, between batches,
#: about as often as on a grid of that size: a batch took 0.2-0.4 s on armadillo high
#: (1.06M cells, 24 components). Every BRICKS grid (at most 1.06M cells) keeps batches
#: of 200.
BATCH = 200
BATCH_VOXELS = 1 << 21


def greedy_windows(voxels: np.ndarray, rows: np.ndarray, *, n_windows: int = 1000,
                   side: int = 4, height: int = 2, seed: int = 0,
                   time_limit: float = 1e9,
                   labels: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Run ``n_windows`` greedy windows (or until ``time_limit`` seconds); returns the new
    brick rows and ``{"windows": n, "accepted": a, "components": c}``.

    ``labels`` (an int grid of the voxels' shape, -1 "any colour", >= 0 a colour class, or
    a ``uint64`` grid of allowed-colour masks, :mod:`legocp.colour.masks`) restricts the
    re-tiling to bricks whose cells allow a common colour; the rows given must already
    respect it.
    """
    rows = np.asarray(rows, dtype=np.int32)
    n = len(rows)
    size = int(np.prod(voxels.shape))
    batch = max(1, BATCH * BATCH_VOXELS // size) if size > BATCH_VOXELS else BATCH
    if labels is not None:
        from .colour.masks import as_masks

        labels = np.ascontiguousarray(as_masks(labels), dtype=np.uint64)
        if labels.shape != tuple(voxels.shape):
            raise ValueError(f"labels have shape {labels.shape}, the voxels {voxels.shape}")
    cap = n + batch * 64 + 1024  # ids for the bricks that a batch of windows may add
    bx = np.zeros(cap, np.int32)
    by = np.zeros(cap, np.int32)
    bz = np.zeros(cap, np.int32)
    bsx = np.zeros(cap, np.int32)
    bsy = np.zeros(cap, np.int32)
    alive = np.zeros(cap, np.bool_)
    bx[:n], by[:n], bz[:n], bsx[:n], bsy[:n] = rows.T
    alive[:n] = True
    own = np.ascontiguousarray(owner_grid(voxels.shape, rows), dtype=np.int32)
    pref = np.ascontiguousarray(preferred_directions(voxels), dtype=np.int8)
    orders = _footprint_orders()
    stats = np.zeros(3, dtype=np.int64)
    # batch by batch (seeded by the windows before it, the live bricks compacted to ids
    # 0.. after it, the clock checked before it), all in the compiled kernel
    n = _kernels.retile_many(own, own.shape, bx, by, bz, bsx, bsy, alive, n, pref, orders,
                             labels, n_windows, batch, side, height, seed,
                             float(time_limit), stats)
    out = np.column_stack([bx[:n], by[:n], bz[:n], bsx[:n], bsy[:n]]).astype(np.int32)
    return out, {"windows": int(stats[0]), "accepted": int(stats[1]),
                 "components": int(stats[2])}
