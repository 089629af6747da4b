"""Lower bounds on every layout of a shape: bricks and connected components.

* **Components.** No brick spans two 6-connected islands of voxels, so every layout has at
  least as many components as islands. Proofs of :mod:`legocp.prove` add the components
  they force: proofs of one island whose *containers* (voxel sets that hold a stranded
  component in every layout) are pairwise disjoint strand pairwise distinct components.
* **Bricks.** Layers are independent as far as the brick count goes, so a layout has at
  least the sum over layers, and over the 4-connected regions of each layer, of the
  fewest bricks that tile the region exactly. CP-SAT finds that minimum (or a proven
  bound on it, within a time limit); the *fast* bound needs no solver. Any weights
  ``y(c) >= 0`` on cells with at most 1 on every placement bound the bricks of a tiling
  from below by ``sum of y`` (weak LP duality: each brick carries at most 1). Two such
  weightings: ``y(c) = 1 / a(c)``, ``a(c)`` the largest placement covering ``c`` (the
  *fractional* bound), and a compiled greedy ascent of the weights (the *dual* bound).

Examples
--------
An 8 x 8 layer needs four 2x8 bricks; an L of three cells needs two bricks:

>>> import numpy as np
>>> brick_lower_bound(np.ones((8, 8, 1), dtype=bool))["bound"]
4
>>> L = np.zeros((2, 2, 1), dtype=bool); L[0, :, 0] = True; L[1, 0, 0] = True
>>> brick_lower_bound(L)["bound"], brick_lower_bound(L, fast=True)["bound"]
(2, 2)
>>> component_lower_bound(np.ones((1, 3, 1), dtype=bool) & np.array([1, 0, 1], bool)[None, :, None])
2
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from . import _kernels
from .bricks import FOOTPRINTS, LEGAL, MAX_SIDE
from .regions import bounding_boxes, layer_labels

__all__ = [
    "brick_lower_bound",
    "BackgroundBound",
    "component_lower_bound",
    "layer_regions",
    "fractional_bound",
    "layer_fractional_bounds",
    "dual_bounds",
    "lp_bound",
    "cover_lp",
    "lp_tiling",
    "min_tiling",
    "layer_lp_bound",
    "lp_region_work",
    "attach_support",
]

#: Brick areas divide 48, so the fractional bound is exact in integers of 1/48.
_UNIT = 48


def layer_regions(voxels: np.ndarray):
    """Yield ``(z, mask)``: each 4-connected region of each layer, cropped to its bounding
    box (``mask`` is a 2-D ``bool`` array)."""
    for z in range(voxels.shape[2]):
        layer = voxels[:, :, z]
        if not layer.any():
            continue
        n, lab = layer_labels(layer)
        for i, sl in enumerate(bounding_boxes(lab, n), start=1):
            yield z, lab[sl] == i


def _window_full(mask: np.ndarray, sx: int, sy: int) -> np.ndarray:
    """Origins of all-filled ``sx`` by ``sy`` windows of a 2-D mask."""
    X, Y = mask.shape
    if sx > X or sy > Y:
        return np.zeros((0, 0), dtype=bool)
    p = np.zeros((X + 1, Y + 1), dtype=np.int32)
    p[1:, 1:] = np.cumsum(np.cumsum(mask, axis=0, dtype=np.int32), axis=1, dtype=np.int32)
    s = p[sx:, sy:] - p[:-sx, sy:] - p[sx:, :-sy] + p[:-sx, :-sy]
    return s == sx * sy


def _max_area(mask: np.ndarray) -> np.ndarray:
    """Per cell, the largest area of a legal all-filled placement covering it (0 outside)."""
    best = np.zeros(mask.shape, dtype=np.int32)
    for sx, sy in FOOTPRINTS:
        full = _window_full(mask, sx, sy)
        if not full.any():
            continue
        # Cells covered by some origin: a box count over [x-sx+1, x] x [y-sy+1, y].
        pad = np.zeros((mask.shape[0] + sx - 1, mask.shape[1] + sy - 1), dtype=np.int32)
        pad[sx - 1:sx - 1 + full.shape[0], sy - 1:sy - 1 + full.shape[1]] = full
        p = np.zeros((pad.shape[0] + 1, pad.shape[1] + 1), dtype=np.int32)
        p[1:, 1:] = pad.cumsum(0).cumsum(1)
        cov = (p[sx:, sy:] - p[:-sx, sy:] - p[sx:, :-sy] + p[:-sx, :-sy]) > 0
        best[cov] = np.maximum(best[cov], sx * sy)
    return best


def _layer_placements(layer: np.ndarray, mandatory: np.ndarray | None = None):
    """All legal all-filled placements of a 2-D layer as two CSR incidence structures:
    ``(cell_ptr, cell_pl, pl_ptr, pl_cell)`` over the layer's cells in ``np.argwhere``
    order. ``mandatory`` (a subset of ``layer``): the incidence lists only those cells,
    numbered over ``mandatory`` (see :func:`_placements_3d`)."""
    cells = layer if mandatory is None else mandatory
    idx = np.full(layer.shape, -1, dtype=np.int64)
    n = int(cells.sum())
    idx[cells] = np.arange(n)
    pl_cells = []
    for sx, sy in FOOTPRINTS:
        full = _window_full(layer, sx, sy)
        ox, oy = np.nonzero(full)
        if not len(ox):
            continue
        block = np.empty((len(ox), sx * sy), dtype=np.int64)
        k = 0
        for dx in range(sx):
            for dy in range(sy):
                block[:, k] = idx[ox + dx, oy + dy]
                k += 1
        pl_cells.append(block)
    counts = np.concatenate([(b >= 0).sum(axis=1) for b in pl_cells]).astype(np.int64)
    pl_ptr = np.concatenate([[0], np.cumsum(counts)])
    pl_cell = np.concatenate([b.ravel() for b in pl_cells])
    pl_cell = pl_cell[pl_cell >= 0]  # optional cells (-1) carry no weight
    pl_of = np.repeat(np.arange(len(counts)), counts)
    order = np.argsort(pl_cell, kind="stable")
    cell_pl = pl_of[order]
    cell_ptr = np.concatenate([[0], np.cumsum(np.bincount(pl_cell, minlength=n))])
    return cell_ptr, cell_pl, pl_ptr, pl_cell


def _dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell, order, passes):
    """A feasible solution of the tiling LP's dual: ``y >= 0`` per cell with every
    placement's cells summing to at most 1, raised cell by cell in ``order``; then passes
    that release one cell, re-raise its neighbours and itself, and keep gains (compiled:
    ``dual_ascent`` in ``legocp/_kernels.c``)."""
    idx = [np.ascontiguousarray(a, dtype=np.int64)
           for a in (cell_ptr, cell_pl, pl_ptr, pl_cell, order)]
    y = np.empty(len(idx[0]) - 1, dtype=np.float64)
    _kernels.dual_ascent(*idx, int(passes), y)
    return y


def dual_bounds(layer: np.ndarray, labels: np.ndarray, n: int, passes: int = 10,
                optional: np.ndarray | None = None) -> np.ndarray:
    """Per 4-connected region of a 2-D layer (``labels`` 1..n), a lower bound on its bricks
    from a dual-feasible solution of the tiling LP (weak duality: any exact tiling has at
    least ``sum of y`` bricks). ``(n,) int``. ``optional`` (2-D, a subset of ``layer``):
    cells covered at most once, not exactly once; they carry no weight."""
    mand = layer if optional is None else layer & ~optional
    cell_ptr, cell_pl, pl_ptr, pl_cell = _layer_placements(
        layer, None if optional is None else mand)
    area = _max_area(layer)[mand]
    order = np.lexsort((np.arange(len(area)), area))  # small bricks only: raise first
    y = _dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell, order, passes)
    per = np.bincount(labels[mand], weights=y, minlength=n + 1)[1:]
    return np.ceil(per - 1e-6).astype(np.int64)


def fractional_bound(mask: np.ndarray) -> int:
    """``ceil(sum over cells of 1 / a(c))`` for a 2-D region, ``a(c)`` the largest legal
    placement covering cell ``c``: a lower bound on its bricks, with no solver.

    >>> fractional_bound(np.ones((2, 8), dtype=bool)), fractional_bound(np.ones((3, 3), bool))
    (1, 2)
    """
    a = _max_area(np.asarray(mask, dtype=bool))
    a = a[mask]
    total = int((_UNIT // a).sum())
    return -(-total // _UNIT)


def _layer_regions(v: np.ndarray) -> tuple[np.ndarray, int]:
    """``(labels, count)``: the 4-connected regions of every layer of ``v`` in one
    labelling (no region spans two layers)."""
    n, lab = layer_labels(v)
    return lab, n


def _colour_masks(colour, shape) -> np.ndarray | None:
    """The allowed-colour masks (:mod:`legocp.colour.masks`) of a colour grid (masks or
    labels) of ``shape``, or None."""
    if colour is None:
        return None
    from .colour.masks import as_masks

    masks = as_masks(colour)
    if masks.shape != tuple(shape):
        raise ValueError(f"colour grid {masks.shape} does not match the voxels "
                         f"{tuple(shape)}")
    return masks


def _colour_legal(masks: np.ndarray, sx: int, sy: int) -> np.ndarray:
    """Per origin ``(X-sx+1, Y-sy+1, Z)`` of an ``sx`` by ``sy`` placement: do its cells'
    allowed-colour masks share a colour (their AND is not zero)? Separable ANDs, x then y."""
    X, Y, _ = masks.shape
    a = masks[:X - sx + 1].copy()
    for dx in range(1, sx):
        a &= masks[dx:X - sx + 1 + dx]
    b = a[:, :Y - sy + 1].copy()
    for dy in range(1, sy):
        b &= a[:, dy:Y - sy + 1 + dy]
    return b != 0


def _full_origins(v: np.ndarray, colour=None) -> list[tuple[int, int, np.ndarray]]:
    """Per footprint ``(sx, sy)`` with a legal all-filled placement somewhere in the
    ``(X, Y, Z)`` bool grid, the mask of its origins ``(X-sx+1, Y-sy+1, Z)``: one
    summed-area table over x and y for every layer at once, O(1) per position.

    ``colour`` (allowed-colour masks or a label grid of ``v``'s shape,
    :mod:`legocp.colour.masks`): only the placements whose cells share an allowed
    colour, the only ones a colour-legal layout can use."""
    masks = _colour_masks(colour, v.shape)
    X, Y, Z = v.shape
    p = np.zeros((X + 1, Y + 1, Z), dtype=np.int32)
    p[1:, 1:] = v.cumsum(0, dtype=np.int32).cumsum(1, dtype=np.int32)
    out = []
    for sx, sy in FOOTPRINTS:
        if sx > X or sy > Y:
            continue
        full = (p[sx:, sy:] - p[:-sx, sy:] - p[sx:, :-sy] + p[:-sx, :-sy]) == sx * sy
        if masks is not None and full.any():
            full &= _colour_legal(masks, sx, sy)
        if full.any():
            out.append((sx, sy, full))
    return out


def _max_area_3d(v: np.ndarray, origins=None) -> np.ndarray:
    """:func:`_max_area` of every layer at once: per cell of the ``(X, Y, Z)`` bool grid,
    the largest area of a legal all-filled placement of its layer covering it.
    ``origins``: :func:`_full_origins` of ``v``, when the caller has it already."""
    X, Y, Z = v.shape
    best = np.zeros(v.shape, dtype=np.int32)
    for sx, sy, full in _full_origins(v) if origins is None else origins:
        # cells covered by some full origin: a box count over [x-sx+1, x] x [y-sy+1, y]
        q = np.zeros((X + 1, Y + 1, Z), dtype=np.int32)
        q[sx:X + 1, sy:Y + 1] = full.cumsum(0, dtype=np.int32).cumsum(1, dtype=np.int32)
        qp = np.zeros((X + sx, Y + sy, Z), dtype=np.int32)
        qp[:X + 1, :Y + 1] = q
        qp[X + 1:, :Y + 1] = q[X:X + 1]
        qp[:, Y + 1:] = qp[:, Y:Y + 1]
        cov = (qp[sx:, sy:] - qp[:-sx, sy:] - qp[sx:, :-sy] + qp[:-sx, :-sy])[:X, :Y] > 0
        best[cov] = np.maximum(best[cov], sx * sy)
    return best


def _placements_3d(v: np.ndarray, origins=None, mandatory: np.ndarray | None = None):
    """:func:`_layer_placements` of every layer at once (placements never span layers),
    over the filled cells in C order, which keeps each layer's cells in its own
    ``np.argwhere`` order. ``origins``: :func:`_full_origins` of ``v``, if known.
    ``mandatory`` (a subset of ``v``): placements still lie anywhere in ``v``, but the
    incidence lists only their mandatory cells, numbered over ``mandatory`` (the dual of
    a cover where the other cells are optional: their weights are fixed at 0)."""
    cells = v if mandatory is None else mandatory
    idx = np.full(v.shape, -1, dtype=np.int64)
    n = int(cells.sum())
    idx[cells] = np.arange(n)
    pl_cells = []
    for sx, sy, full in _full_origins(v) if origins is None else origins:
        ox, oy, oz = np.nonzero(full)
        dx, dy = np.divmod(np.arange(sx * sy), sy)  # the 2-D version's (dx, dy) order
        pl_cells.append(idx[ox[:, None] + dx, oy[:, None] + dy, oz[:, None]])
    if mandatory is None:
        counts = np.concatenate([np.full(len(b), b.shape[1], np.int64) for b in pl_cells])
        pl_cell = np.concatenate([b.ravel() for b in pl_cells])
    else:  # drop the optional cells (-1) from each placement's list
        counts = np.concatenate([(b >= 0).sum(axis=1) for b in pl_cells]).astype(np.int64)
        pl_cell = np.concatenate([b.ravel() for b in pl_cells])
        pl_cell = pl_cell[pl_cell >= 0]
    pl_ptr = np.concatenate([[0], np.cumsum(counts)])
    # the transpose by a linear-time counting sort, not an argsort: each cell's
    # placements in increasing order, as the stable argsort of the 2-D version gives
    pl_ptr = pl_ptr.astype(np.int64)
    pl_cell = np.ascontiguousarray(pl_cell, dtype=np.int64)
    cell_ptr = np.empty(n + 1, dtype=np.int64)
    cell_pl = np.empty(len(pl_cell), dtype=np.int64)
    _kernels.csr_transpose(pl_ptr, pl_cell, n, cell_ptr, cell_pl)
    return cell_ptr, cell_pl, pl_ptr, pl_cell


#: Improvement passes of the fast bound's dual ascent by the size of the placement
#: incidence (placement cells): ``(limit, passes)`` pairs, the first that fits. Each pass
#: costs O(placement cells) and the passes after the first two gain next to nothing:
#: BRICKS low has about 10^5 cells (10 passes, a few ms); kitten medium 1.3 x 10^6
#: (2 passes: 1,088 against 1,090 with 10); kitten high 1.4 x 10^7 (1 pass: 8,138 against
#: 8,163, in 0.9 s where 10 passes took 3.9 s of a 10.8 s solve).
AUTO_PASSES = ((200_000, 10), (2_000_000, 2), (float("inf"), 1))


def auto_passes(placement_cells: int) -> int:
    """Dual-ascent passes for an incidence of ``placement_cells`` (see
    :data:`AUTO_PASSES`): depends on the shape only, never on the clock.

    >>> auto_passes(98_457), auto_passes(1_264_990), auto_passes(14_081_149)
    (10, 2, 1)
    """
    return next(passes for limit, passes in AUTO_PASSES if placement_cells <= limit)


def _fast_bound_3d(voxels: np.ndarray, passes: int | None,
                   optional: np.ndarray | None = None, colour=None) -> dict:
    """The fast bound of :func:`brick_lower_bound` with every layer at once: one labelling
    of the 4-connected regions of all layers, one placement incidence, one dual ascent
    (layers share no placement, so each layer's weights stay feasible on their own), no
    Python loop per layer. The passes stop only when no layer gains, so a layer may get
    more passes than alone: its bound is the same or higher (higher on 1 of 300 random
    shapes). CPU time on BRICKS: 0.006 to 0.009 s a low model against 0.04 to 0.05 s
    layer by layer, 0.11 to 0.14 s a medium one against 0.16 to 0.21 s.

    ``optional`` (a subset of ``voxels``, e.g. a hollow model's interior): cells a layout
    may cover or not. Regions and placements are those of ``voxels``; only the other,
    mandatory cells carry weights (an optional cell's dual weight is at most 0), so the
    bound holds for every layout covering the mandatory cells exactly once and the
    optional ones at most once.

    ``colour`` (allowed-colour masks or labels, :func:`_full_origins`): the placements
    are the colour-legal ones only, so the bound holds for every colour-legal layout
    (each of its bricks is such a placement: the dual weights carry at most 1 on each),
    and ``colour`` is True in the dict."""
    v = voxels
    if v.ndim != 3:
        raise ValueError(f"the brick bound takes a 3-D grid, not a {v.ndim}-D one")
    mand = v if optional is None else v & ~np.asarray(optional, dtype=bool)
    lab, n = _layer_regions(v)
    if n == 0 or not mand.any():
        return {"bound": 0, "optimal_layers": 0, "layers": 0, "regions": int(n),
                "optimal_regions": 0, "fast_bound": 0,
                "per_region": np.zeros(int(n), dtype=np.int64), "colour": colour is not None}
    origins = _full_origins(v, colour)  # shared by the areas and the placements
    best = _max_area_3d(v, origins)
    cell_lab = lab[mand]
    area = np.maximum(best[mand], 1)  # (0: a cell no colour-legal brick covers)
    frac = np.bincount(cell_lab, weights=_UNIT // area, minlength=n + 1)[1:]
    cell_ptr, cell_pl, pl_ptr, pl_cell = _placements_3d(
        v, origins, mandatory=None if optional is None else mand)
    order = np.lexsort((np.arange(len(area)), area))  # small bricks only: raise first
    if passes is None:
        passes = auto_passes(len(pl_cell))
    y = _dual_ascent(cell_ptr, cell_pl, pl_ptr, pl_cell, order, passes)
    dual = np.ceil(np.bincount(cell_lab, weights=y, minlength=n + 1)[1:] - 1e-6)
    lows = np.maximum(dual.astype(np.int64), -(-frac.astype(np.int64) // _UNIT))
    # a region that is one legal brick (its full bounding box) needs exactly one
    objs = bounding_boxes(lab, n)
    ext = np.array([[sl[0].stop - sl[0].start, sl[1].stop - sl[1].start, sl[2].start]
                    for sl in objs], dtype=np.int64)
    size = np.bincount(lab[v], minlength=n + 1)[1:]
    ok = (ext[:, 0] <= MAX_SIDE) & (ext[:, 1] <= MAX_SIDE)
    one = ok & (size == ext[:, 0] * ext[:, 1])
    one[ok] &= LEGAL[ext[ok, 0], ext[ok, 1]].astype(bool)
    if colour is not None:  # and one colour-legal brick: its cells share a colour
        cells = lab[v]
        order = np.argsort(cells, kind="stable")
        starts = np.searchsorted(cells[order], np.arange(1, n + 1))
        one &= np.bitwise_and.reduceat(_colour_masks(colour, v.shape)[v][order],
                                       starts) != 0
    # (a region without mandatory cells needs none: its ``lows`` are 0)
    per = np.where(one & (np.bincount(cell_lab, minlength=n + 1)[1:] > 0), 1, lows)
    one |= lows == 0
    layers = np.unique(ext[:, 2])
    all_one = np.bincount(ext[:, 2], weights=~one, minlength=v.shape[2])[layers] == 0
    total = int(per.sum())
    return {"bound": total, "optimal_layers": int(all_one.sum()), "layers": len(layers),
            "regions": int(n), "optimal_regions": int(one.sum()), "fast_bound": total,
            "per_region": per.astype(np.int64), "colour": colour is not None}


def layer_fractional_bounds(voxels: np.ndarray) -> np.ndarray:
    """Per layer z, ``ceil(sum over its cells of 1 / a(c))`` (:func:`fractional_bound` of
    the whole layer): ``(Z,) int64``, a lower bound on the bricks of layer z in any layout.

    All layers at once, one pass of summed-area tables per footprint (no Python loop per
    layer or cell): it guides where the LNS's exact windows go, so it must cost next to
    nothing (CPU time on BRICKS: 1 to 2 ms a low model, 7 to 23 ms a medium one).

    >>> layer_fractional_bounds(np.ones((2, 8, 3), dtype=bool)).tolist()
    [1, 1, 1]
    """
    v = np.asarray(voxels, dtype=bool)
    best = _max_area_3d(v)
    units = np.where(v, _UNIT // np.maximum(best, 1), 0).sum(axis=(0, 1))
    return -(-units // _UNIT)


def lp_bound(mask: np.ndarray, time_limit: float = 10.0,
             optional: np.ndarray | None = None) -> int | None:
    """The tiling LP's bound for a 2-D region, from a dual solution checked here: HiGHS
    (through scipy) solves the LP, and its dual values ``y`` are scaled down until every
    placement's cells sum to at most 1, so ``ceil(sum of y)`` is a valid bound whatever
    the solver's tolerances. None when HiGHS does not finish in ``time_limit``.
    ``optional`` (a subset of ``mask``): cells covered at most once (rows ``<= 1``, dual
    weights clipped to at most 0).

    >>> lp_bound(np.ones((3, 3), dtype=bool))
    2
    """
    import scipy.sparse as sp
    from scipy.optimize import linprog

    mask = np.asarray(mask, dtype=bool)
    _, _, pl_ptr, pl_cell = _layer_placements(mask)
    n, m = int(mask.sum()), len(pl_ptr) - 1
    cols = np.repeat(np.arange(m), np.diff(pl_ptr))
    a = sp.csr_matrix((np.ones(len(pl_cell)), (pl_cell, cols)), shape=(n, m))
    opt = np.zeros(n, dtype=bool) if optional is None else np.asarray(optional, bool)[mask]
    ub = {} if not opt.any() else {"A_ub": a[opt], "b_ub": np.ones(int(opt.sum()))}
    if opt.all():
        return 0
    try:  # interior point (with crossover) is the faster on big regions
        res = linprog(np.ones(m), A_eq=a[~opt], b_eq=np.ones(int((~opt).sum())),
                      bounds=(0, None), method="highs-ipm" if n > 300 else "highs-ds",
                      options={"time_limit": max(0.01, float(time_limit))}, **ub)
    except ValueError:  # pragma: no cover - malformed options on an old scipy
        return None
    if res.status != 0 or getattr(res, "eqlin", None) is None:
        return None
    y = np.zeros(n, dtype=np.float64)
    y[~opt] = np.asarray(res.eqlin.marginals, dtype=np.float64)
    if opt.any():  # a "<= 1" row's dual is <= 0 in a minimisation; clip what is not
        y[opt] = np.minimum(np.asarray(res.ineqlin.marginals, dtype=np.float64), 0.0)
    worst = max(1.0, float((a.T @ y).max()))
    return int(math.ceil(float(y.sum()) / worst - 1e-9))


#: One HiGHS instance per thread for :func:`cover_lp` (a new ``Highs()`` costs about as
#: much as a small window's LP).
_HIGHS = threading.local()


def attach_support(voxels: np.ndarray) -> np.ndarray:
    """The filled cells with a filled voxel directly above or below: ``(X, Y, Z) bool``.

    A brick covering none of them has nothing to attach to: in a layout with one
    component per island it is its island's only brick.

    >>> v = np.ones((1, 2, 2), dtype=bool); v[0, 1, 1] = False
    >>> attach_support(v)[0].tolist()
    [[True, True], [False, False]]
    """
    v = np.asarray(voxels, dtype=bool)
    near = np.zeros_like(v)
    near[:, :, :-1] |= v[:, :, 1:]
    near[:, :, 1:] |= v[:, :, :-1]
    return v & near


def cover_lp(voxels: np.ndarray, with_part: bool = False,
             support: np.ndarray | None = None, dive: int = 0, colour=None):
    """The tiling LP of every layer of ``voxels`` at once: ``(bound, rows)``.

    ``min sum x_p`` over the legal placements ``p`` (one layer each: layers share no
    placement, so one LP holds them all) subject to every voxel covered exactly once,
    ``x >= 0``, solved by HiGHS's dual simplex, no presolve, one thread. ``bound`` is
    ``ceil`` of a dual solution checked here (scaled down until every placement's cells
    sum to at most 1, as :func:`lp_bound` does), so it is a lower bound on the bricks of
    every exact cover of ``voxels`` whatever the solver's tolerances; 0 when HiGHS gives
    no optimum. ``rows`` is the LP's optimal solution as ``(k, 5)`` brick rows ``(x, y, z,
    sx, sy)`` when it is integral (then an exact cover with ``bound`` bricks), else None;
    ``with_part``: ``(bound, rows, integral)``, ``rows`` the placements at 1 in any case.
    ``support`` (:func:`attach_support` of the whole shape, cropped as ``voxels``): the
    attached LP of :func:`layer_lp_bound`, a bound on layouts with one component per
    island only (0 when no cover avoids the unattached placements).
    ``colour`` (allowed-colour masks or labels of ``voxels``' shape): only the
    colour-legal placements, a bound on colour-legal covers (0 when none exists).
    The bound is rounded up per 4-connected region of each layer (placements never span
    two), which a fractional optimum over several regions can make larger than ``ceil``
    of the LP's value.

    ``dive`` (steps): when the optimum is fractional, look for a cover with ``bound``
    bricks by diving (:func:`_dive`) from it, at most that many LP re-solves; ``rows``
    is then that cover if one is found. It only finds covers (each checked as one),
    the bound is the LP's either way.

    Why: on the windows the LNS draws once the greedy has stalled (one layer, 12 x 12, 100
    on BRICKS kitten medium) this bound equalled the exact minimum tiling of every window,
    and no window at it could be improved, where the fast bound closes a third of them;
    it costs about 4 ms there (the fast bound 1.5 ms, a CP-SAT window 14 ms).

    >>> b, rows = cover_lp(np.ones((8, 8, 2), dtype=bool)); b, len(rows)
    (8, 8)
    >>> cover_lp(np.ones((3, 3, 1), dtype=bool))[0]
    2
    """
    from .highs import quiet_highs

    _HIGHS.dive_steps = 0  # this call's dive, if any (last_dive_steps)
    v = np.ascontiguousarray(voxels, dtype=bool)
    n = int(v.sum())
    if n == 0:
        empty = np.zeros((0, 5), dtype=np.int32)
        return (0, empty) if not with_part else (0, empty, True)
    geo, sizes, pl_cell, pl_ptr = _cover_columns(v, support, colour)
    if not len(sizes):
        return (0, None) if not with_part else (0, None, False)
    h = getattr(_HIGHS, "h", None)
    if h is None:
        # no "threads" option (see legocp.highs); the serial dual simplex uses one anyway
        h = _HIGHS.h = quiet_highs(solver="simplex", simplex_strategy=1, presolve="off")
    if not _solve_cover_lp(h, n, sizes, pl_cell, pl_ptr):
        return (0, None) if not with_part else (0, None, False)
    sol = h.getSolution()
    y = np.asarray(sol.row_dual, dtype=np.float64)
    worst = max(1.0, float(np.add.reduceat(y[pl_cell], pl_ptr[:-1]).max()))
    # no placement spans two 4-connected regions of a layer: each region's weights bound
    # its own bricks, rounded up region by region
    lab, n_reg = _layer_regions(v)
    per = np.bincount(lab[v], weights=y / worst, minlength=n_reg + 1)[1:]
    bound = int(np.ceil(per - 1e-9).sum())
    x = np.asarray(sol.col_value, dtype=np.float64)
    integral = not np.any(np.abs(x - np.round(x)) > 1e-6)
    if not integral and dive > 0:
        dived = _dive(h, x, sizes, bound, dive)
        if dived is not None:
            x, integral = dived, True
    if not (integral or with_part):
        return bound, None
    use = x > 1 - 1e-6  # the bricks of an integral optimum, or its integral part
    rows = np.column_stack([np.concatenate([g[i] for g in geo])[use] for i in range(3)]
                           + [np.repeat([g[3] for g in geo], [len(g[0]) for g in geo])[use],
                              np.repeat([g[4] for g in geo], [len(g[0]) for g in geo])[use]])
    rows = rows.astype(np.int32)
    return (bound, rows) if not with_part else (bound, rows, integral)


#: The most LP re-solves of one :func:`_dive` in :func:`connected_brick_bound`: on the
#: fractional regions of BRICKS low (10 of them on bamboo_pen, bunny_alessia and
#: lion_head, 83 to 448 cells) a dive found a tiling at the LP bound in 1 to 8 re-solves,
#: with at most 2 backtracks.
DIVE_STEPS = 40

#: The work of one re-solve of a dive: ``DIVE_STEP_WORK * cells ** 2`` seconds (a
#: warm-started dual simplex after one bound change; fitted on 22 fractional regions of
#: six BRICKS low models, 53 to 448 cells: 1.5 to 30 ms a re-solve, load 7).
DIVE_STEP_WORK = 2.0e-7

#: On a work budget, the share of the work left (less the estimated work of every region
#: LP) that the dives may take together: the bound comes first, and the search needs the
#: rest (a mesh of 2,768 voxels, boot at 1.2 litres, has five fractional regions of 270
#: to 380 cells whose dives took 1 to 13 re-solves each: spent in turn, they left later
#: regions without their LP and the bound at 242 instead of 283).
DIVE_SHARE = 0.5


def _dive(h, x: np.ndarray, sizes: np.ndarray, bound: int, steps: int):
    """An integral solution of the tiling LP loaded in ``h`` (solved, optimum ``x``)
    with at most ``bound`` bricks, by diving: fix the fractional placement of largest
    value (ties: the larger brick) to 1 and re-solve (warm: a bound change); if that
    leaves no optimum within ``bound``, fix it to 0 instead and go on; stop when a
    solution is integral, after ``steps`` re-solves, or when neither value is left
    within ``bound``. Returns the 0/1 solution or None; ``h``'s bounds are left
    changed (the next model replaces them).

    The answer is a cover (every row an exact-cover row, ``0 <= x <= 1``, integral),
    so its placements tile the cells with ``bound`` bricks, the LP's lower bound: a
    minimum tiling. Nothing here is a bound."""
    import highspy

    def within() -> bool:
        return (h.getModelStatus() == highspy.HighsModelStatus.kOptimal
                and h.getInfo().objective_function_value <= bound + 1e-6)

    done = 0
    _HIGHS.dive_steps = 0
    while done < steps:
        _HIGHS.dive_steps = done
        frac = np.flatnonzero((x > 1e-6) & (x < 1 - 1e-6))
        if not len(frac):
            return np.round(x)
        j = int(frac[np.argmax(x[frac] + 1e-3 * sizes[frac])])
        h.changeColBounds(j, 1.0, 1.0)
        h.run()
        done += 1
        if not within():
            h.changeColBounds(j, 0.0, 0.0)
            h.run()
            done += 1
            if not within():
                _HIGHS.dive_steps = done
                return None
        x = np.asarray(h.getSolution().col_value, dtype=np.float64)
    _HIGHS.dive_steps = done
    return None


def last_dive_steps() -> int:
    """The LP re-solves of the dive of this thread's last :func:`cover_lp` call (0
    without one), for a work budget."""
    return int(getattr(_HIGHS, "dive_steps", 0))


def lp_tiling(voxels: np.ndarray, rest_time: float = 0.02,
              max_rest: int = 48) -> tuple[int, np.ndarray | None]:
    """:func:`cover_lp`'s bound and an exact cover of ``voxels`` from its optimum:
    ``(bound, rows)``, ``rows`` ``(k, 5)`` ``(x, y, z, sx, sy)`` or None.

    An integral optimum is the cover (``bound`` bricks, a minimum tiling of every layer).
    A fractional one keeps its bricks at 1 and tiles the cells they leave by CP-SAT
    (:func:`min_tiling`'s model, at most ``rest_time`` of deterministic time per layer),
    if they are at most ``max_rest``: else, or when CP-SAT finds no tiling of them in
    time, None. (On 14 x 14 one-layer windows of BRICKS kitten medium a tenth of the LPs
    are fractional; left-over regions of hundreds of cells took CP-SAT 0.1 s each.)

    >>> b, rows = lp_tiling(np.ones((3, 3, 1), dtype=bool)); b, len(rows)  # 2x3 and 1x3
    (2, 2)
    """
    bound, rows, integral = cover_lp(voxels, with_part=True)
    if integral or rows is None:
        return bound, rows
    v = np.asarray(voxels, dtype=bool)
    rest = v.copy()
    from .layout import expand_cells

    _, x, y, z = expand_cells(rows)
    rest[x, y, z] = False
    if int(rest.sum()) > max_rest:
        return bound, None
    parts = [rows]
    for zz in np.flatnonzero(rest.any(axis=(0, 1))):
        layer = rest[:, :, zz]
        cells = np.argwhere(layer)
        lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
        _, _, found = _tiling(layer[lo[0]:hi[0], lo[1]:hi[1]], deterministic_time=rest_time)
        if found is None:
            return bound, None
        found = np.asarray(found, dtype=np.int32)
        parts.append(np.column_stack([found[:, 0] + lo[0], found[:, 1] + lo[1],
                                      np.full(len(found), zz, np.int32), found[:, 2:4]]))
    return bound, np.concatenate(parts).astype(np.int32)


#: Estimated work (seconds of a quiet machine, :mod:`legocp.budget`) of one region's tiling
#: LP by :func:`cover_lp`: ``LP_WORK * cells ** 2.5``, fitted on BRICKS kitten (medium: 550
#: cells, 0.3-0.43 CPU s; high: 2,430 cells, 20-26 s; load 6).
LP_WORK = 6.0e-8


#: Regions of at least this many cells get the interior point method (no crossover)
#: in :func:`layer_lp_bound`: on BRICKS pug medium its 14 regions of 500-800 cells took
#: 7.8 CPU s against 13.5 s by the dual simplex (smaller ones: 1.0 s against 0.7 s),
#: with the same bound on every region; its work is ``IPM_WORK * cells ** 1.9``.
IPM_CELLS = 500
IPM_WORK = 2.0e-6


def lp_region_work(cells: int) -> float:
    """The estimated work of a region's tiling LP: :data:`LP_WORK` x ``cells ** 2.5``
    (dual simplex), or from :data:`IPM_CELLS` cells :data:`IPM_WORK` x ``cells ** 1.9``
    (interior point).

    >>> round(lp_region_work(450), 2), round(lp_region_work(780), 2)
    (0.26, 0.63)
    """
    if cells >= IPM_CELLS:
        return IPM_WORK * float(cells) ** 1.9
    return LP_WORK * float(cells) ** 2.5


def _ipm_region_bound(mask: np.ndarray, support: np.ndarray | None = None,
                      colour=None) -> int:
    """:func:`cover_lp`'s bound of a region by HiGHS's interior point method without
    crossover: its duals need not be exact, since they are checked against every
    placement and scaled down as there (0 when HiGHS gives no optimum)."""
    from .highs import quiet_highs

    v = np.ascontiguousarray(mask, dtype=bool)
    n = int(v.sum())
    _, sizes, pl_cell, pl_ptr = _cover_columns(v, support, colour)
    if not len(sizes):
        return 0
    h = getattr(_HIGHS, "ipm", None)
    if h is None:
        h = _HIGHS.ipm = quiet_highs(solver="ipm", run_crossover="off")
    if not _solve_cover_lp(h, n, sizes, pl_cell, pl_ptr):
        return 0
    y = np.asarray(h.getSolution().row_dual, dtype=np.float64)
    worst = max(1.0, float(np.add.reduceat(y[pl_cell], pl_ptr[:-1]).max()))
    return int(math.ceil(float(y.sum()) / worst - 1e-9))



def _cover_columns(v: np.ndarray, support: np.ndarray | None = None, colour=None):
    """The legal placements of the filled cells of ``v`` as CSC columns of the tiling LP:
    ``(geo, sizes, pl_cell, pl_ptr)``, ``geo`` a list of ``(ox, oy, oz, sx, sy)`` per
    footprint, column ``j``'s cell numbers (C order of ``v``'s filled cells) at
    ``pl_cell[pl_ptr[j]:pl_ptr[j + 1]]``. Built without _placements_3d's
    cell-to-placement transpose, which the LP does not need.

    ``support`` (a bool grid of ``v``'s shape, :func:`attach_support`): in a 4-connected
    region of a layer with a supported cell, only the placements covering one (see
    :func:`layer_lp_bound`, ``attached``). ``colour`` (allowed-colour masks or labels of
    ``v``'s shape): only the placements whose cells share an allowed colour."""
    idx = np.full(v.shape, -1, dtype=np.int32)
    idx[v] = np.arange(int(v.sum()), dtype=np.int32)
    if support is not None:
        sup = (np.asarray(support, dtype=bool) & v)[v]  # per cell number
        lab, n_reg = _layer_regions(v)
        cell_reg = lab[v]
        reg_sup = np.bincount(cell_reg[sup], minlength=n_reg + 1) > 0
    cols, geo = [], []
    for sx, sy, full in _full_origins(v, colour):
        ox, oy, oz = np.nonzero(full)
        dx, dy = np.divmod(np.arange(sx * sy), sy)
        block = idx[ox[:, None] + dx, oy[:, None] + dy, oz[:, None]]
        if support is not None:
            keep = sup[block].any(axis=1) | ~reg_sup[cell_reg[block[:, 0]]]
            if not keep.any():
                continue
            ox, oy, oz, block = ox[keep], oy[keep], oz[keep], block[keep]
        cols.append(block.ravel())
        geo.append((ox, oy, oz, sx, sy))
    if not geo:  # (only with ``support`` or ``colour``: no placement left)
        return geo, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(1, np.int32)
    sizes = np.concatenate([np.full(len(g[0]), g[3] * g[4], np.int32) for g in geo])
    pl_cell = np.concatenate(cols).astype(np.int32, copy=False)
    pl_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int32)
    return geo, sizes, pl_cell, pl_ptr


def _solve_cover_lp(h, n: int, sizes, pl_cell, pl_ptr) -> bool:
    """Minimise the bricks of the tiling LP (every one of ``n`` cells covered exactly
    once, ``0 <= x <= 1``, columns from :func:`_cover_columns`) with the HiGHS
    instance ``h``; True when it reports an optimum. The model goes in from flat arrays
    (0.14 ms on a 14 x 14 window where filling a HighsLp took 1.1)."""
    import highspy

    m = len(sizes)
    h.passModel(m, n, len(pl_cell), int(highspy.MatrixFormat.kColwise),
                int(highspy.ObjSense.kMinimize), 0.0, np.ones(m), np.zeros(m),
                np.full(m, highspy.kHighsInf), np.ones(n), np.ones(n), pl_ptr[:-1].copy(),
                pl_cell, np.ones(len(pl_cell)), np.zeros(m, dtype=np.int32))
    h.run()
    return h.getModelStatus() == highspy.HighsModelStatus.kOptimal


def layer_lp_bound(voxels: np.ndarray, budget=None, max_region_work: float = 2.0,
                   base: dict | None = None, attached: bool = True,
                   on_region=None, colour=None) -> dict:
    """The per-layer brick bound with each 4-connected region's tiling LP
    (:func:`cover_lp`): at least the fast bound, and on BRICKS nearly the per-layer
    minimum (kitten medium: 1,369 against 1,088 for the fast bound; 1,371 after 120 s
    of CP-SAT tilings).

    Sound region by region: a region's bricks in any layout are a tiling of it, at least
    the ceiling of any dual-feasible weighting (:func:`cover_lp` checks and scales the
    solver's duals), and regions share no brick, so the sum bounds every layout. Regions
    are solved (the dual simplex; from :data:`IPM_CELLS` cells the interior point
    method) smallest first while ``budget`` (:class:`legocp.budget.WorkBudget`) has
    work left for their estimated cost (:func:`lp_region_work`, charged before the
    solve: what is solved depends on the shape and the budget, never on the clock), and
    only when that estimate is at most ``max_region_work``; the others keep their fast
    bound. HiGHS's dual simplex has no time limit here, so the answer is deterministic.
    ``base``: :func:`brick_lower_bound` ``(fast=True, per_region=True)``'s dict if known.

    ``attached`` (default): a bound on the layouts with one component per island only
    (the ones :mod:`legocp.certify` certifies), and higher: in a region with a cell that
    has a filled voxel directly above or below (:func:`attach_support`), the LP has only
    the placements covering such a cell. Sound: that region's island reaches another
    layer, so it is larger than any brick of the region; a brick covering no supported
    cell shares a stud cell with no brick, so it would be a component of its own that is
    not its whole island. On BRICKS low it raised 5 of 25 models by 1 to 3 bricks.

    ``on_region(i, bound_i, total)``, if given, is called after each region's solve with
    its index (in :func:`_layer_regions`' labelling, from 0), its bound and the bound so
    far (:mod:`legocp.beside` publishes it to a search running beside).

    ``colour`` (allowed-colour masks or labels, :mod:`legocp.colour.masks`): a bound on
    the colour-legal layouts only (with ``attached``: those with one component per island
    too), and higher. Each region's LP (and its fast bound) has only the placements whose
    cells' masks share a colour. Sound: every brick of a colour-legal layout takes one
    colour that all its cells allow, so it is such a placement, and the region's bricks
    are an exact cover by such placements, at least the LP's checked dual; an attached
    brick of a colour-legal layout is both, so the intersection holds for those layouts.

    Returns ``bound``, ``fast_bound``, ``regions``, ``lp_regions`` (regions solved),
    ``integral_regions`` (whose LP optimum is a tiling: that region's minimum, over the
    attached placements with ``attached``),
    ``tilings`` (a dict region index -> (k, 5) rows of its minimum tiling in grid
    coordinates, for the integral ones) and ``seconds``.

    >>> layer_lp_bound(np.ones((3, 3, 2), dtype=bool))["bound"]
    4
    """
    t0 = time.perf_counter()
    v = np.asarray(voxels, dtype=bool)
    lab, n = _layer_regions(v)
    masks = _colour_masks(colour, v.shape)
    per = _fast_per_region(v, masks) if base is None else np.asarray(base["per_region"])
    fast_total = int(per.sum())
    sizes = np.bincount(lab[v], minlength=n + 1)[1:]
    objs = bounding_boxes(lab, n)
    per = per.astype(np.int64).copy()
    total = fast_total
    solved = integral = 0
    tilings: dict[int, np.ndarray] = {}
    support = attach_support(v) if attached else None
    for i in np.argsort(sizes, kind="stable"):
        work = lp_region_work(int(sizes[i]))
        if work > max_region_work:
            break  # the rest are larger still
        if budget is not None:
            if budget.left() < work:
                break
            budget.charge("lp", region_work=work)
        sl = objs[i]
        mask = lab[sl] == i + 1
        sup = None if support is None else support[sl] & mask
        col = None if masks is None else masks[sl]
        if int(sizes[i]) >= IPM_CELLS:
            b, rows = _ipm_region_bound(mask, sup, col), None
        else:
            b, rows = cover_lp(mask, support=sup, colour=col)
        if b == 0 and sup is not None:
            # no cover of the region by attached placements: no layout with one
            # component per island exists; the plain LP keeps a bound that says more
            b = _ipm_region_bound(mask, colour=col) if int(sizes[i]) >= IPM_CELLS \
                else cover_lp(mask, colour=col)[0]
        solved += 1
        if int(b) > per[i]:
            total += int(b) - int(per[i])
            per[i] = int(b)
        if on_region is not None:
            on_region(int(i), int(per[i]), total)
        if rows is not None and len(rows) == b:
            integral += 1
            tilings[int(i)] = rows + np.array([sl[0].start, sl[1].start, sl[2].start, 0, 0],
                                              dtype=np.int32)
    return {"bound": int(per.sum()), "fast_bound": fast_total, "regions": int(n),
            "lp_regions": solved, "integral_regions": integral, "tilings": tilings,
            "seconds": time.perf_counter() - t0}


def _fast_per_region(v: np.ndarray, colour=None) -> np.ndarray:
    """The fast bound of each 4-connected region of every layer (in the labelling of
    :func:`_layer_regions`): :func:`_fast_bound_3d`'s ``per_region``."""
    return np.asarray(_fast_bound_3d(v, None, colour=colour)["per_region"])


def _is_one_brick(mask: np.ndarray) -> bool:
    sx, sy = mask.shape
    return sx <= MAX_SIDE and sy <= MAX_SIDE and bool(LEGAL[sx, sy]) and bool(mask.all())


def min_tiling(mask: np.ndarray, time_limit: float = 10.0, workers: int = 1,
               lower: int = 0, optional: np.ndarray | None = None) -> tuple[int, bool]:
    """The fewest legal bricks tiling a 2-D region exactly: ``(bound, optimal)``.

    CP-SAT, one Boolean per placement, exactly one per cell, minimising the count; when
    the time runs out, ``bound`` is the solver's proven bound rounded up (at least
    ``lower``) and ``optimal`` is False. ``optional`` (a subset of ``mask``): cells
    covered at most once (the others exactly once).
    """
    bound, optimal, _ = _tiling(mask, time_limit, workers, lower, optional=optional)
    return bound, optimal


def _tiling(mask: np.ndarray, time_limit: float = 10.0, workers: int = 1, lower: int = 0,
            seed: int = 0, optional: np.ndarray | None = None,
            hint: np.ndarray | None = None, deterministic_time: float | None = None,
            budget=None, stop_at_lower: bool = False, support: np.ndarray | None = None
            ) -> tuple[int, bool, np.ndarray | None]:
    """:func:`min_tiling` and its best tiling as ``(k, 4)`` rows ``(x, y, sx, sy)`` of the
    mask (None when CP-SAT found none in time). ``hint``: a tiling in the same rows, given
    as a complete hint (without one, CP-SAT found no tiling at all in 5 s on 450-cell
    regions of BRICKS low). ``support`` (2-D, :func:`attach_support` of the region's
    cells): if it has a cell, only the placements covering one (the attached tilings of
    :func:`layer_lp_bound`)."""
    from .cpsat import cp_model, new_solver, run_solver  # no pandas; Ctrl-C stops a solve

    mask = np.asarray(mask, dtype=bool)
    opt = np.zeros(mask.shape, bool) if optional is None else np.asarray(optional, bool)
    if not (mask & ~opt).any():  # nothing mandatory: no brick
        return 0, True, np.zeros((0, 4), dtype=np.int64)
    if _is_one_brick(mask):
        return 1, True, np.array([[0, 0, *mask.shape]], dtype=np.int64)
    cells = np.argwhere(mask)
    idx = np.full(mask.shape, -1, dtype=np.int64)
    idx[mask] = np.arange(len(cells))
    by_cell: list[list] = [[] for _ in range(len(cells))]
    model = cp_model.CpModel()
    xs = []
    rows = []
    sup = None if support is None or not (np.asarray(support, bool) & mask).any() \
        else np.asarray(support, bool) & mask
    for sx, sy in FOOTPRINTS:
        full = _window_full(mask, sx, sy)
        for ox, oy in np.argwhere(full).tolist():
            if sup is not None and not sup[ox:ox + sx, oy:oy + sy].any():
                continue  # attaches to nothing
            v = model.new_bool_var("")
            xs.append(v)
            rows.append((ox, oy, sx, sy))
            for c in idx[ox:ox + sx, oy:oy + sy].ravel().tolist():
                by_cell[c].append(v)
    for vs, o in zip(by_cell, opt[mask].tolist()):
        if o:  # an optional cell: at most once
            model.add_at_most_one(vs)
        else:
            model.add_exactly_one(vs)
    # No "total >= lower" constraint: it slows CP-SAT's own bound down; ``lower`` is
    # applied to the answer instead.
    model.minimize(sum(xs))
    if hint is not None and len(hint):
        wanted = set(map(tuple, np.asarray(hint, dtype=np.int64).tolist()))
        for r, x in zip(rows, xs):
            model.add_hint(x, r in wanted)
    solver = new_solver()
    solver.parameters.max_time_in_seconds = max(0.01, float(time_limit))
    if deterministic_time is not None:  # the same answer however loaded the machine is
        solver.parameters.max_deterministic_time = float(deterministic_time)
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = int(seed)
    stop = None
    if stop_at_lower and lower > 0:  # a tiling with ``lower`` bricks is a minimum one
        class _Stop(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                if self.objective_value <= lower + 1e-9:
                    self.stop_search()

        stop = _Stop()
    status = run_solver(solver, model, stop)
    if budget is not None:  # legocp.budget.WorkBudget: the solve's work
        budget.charge("cpsat", det_time=solver.deterministic_time, placements=len(xs),
                      solves=1)
    found = None
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        found = np.array([r for r, x in zip(rows, xs) if solver.boolean_value(x)],
                         dtype=np.int64).reshape(-1, 4)
    if status == cp_model.OPTIMAL or (found is not None and len(found) <= lower):
        return max(int(round(solver.objective_value)), int(lower)), True, found
    bound = math.ceil(solver.best_objective_bound - 1e-6)
    return max(int(bound), int(lower)), False, found


def brick_lower_bound(voxels: np.ndarray, time_limit: float | None = None,
                      fast: bool = False, region_time_limit: float = 10.0,
                      workers: int = 1, passes: int | None = None, lp: bool = True,
                      cp_sat_cells: int = 800, optional: np.ndarray | None = None,
                      colour=None) -> dict:
    """A lower bound on the bricks of any layout of ``voxels``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    time_limit : float, optional
        Total CP-SAT seconds (None: no total); each region gets at most
        ``region_time_limit``. Regions left when the total runs out keep the fast bound.
    fast : bool
        No CP-SAT: per region the larger of the fractional bound and a dual-ascent bound
        (a feasible solution of the dual of the tiling LP, see :func:`dual_bounds`).
    lp : bool
        In full mode, also the LP bound of each region (:func:`lp_bound`), which is what
        keeps the bound strong on regions CP-SAT cannot finish.
    cp_sat_cells : int
        In full mode, regions of more cells skip CP-SAT (with a short time limit it proves
        nothing on them: its presolve alone takes seconds) and keep the LP bound.
    passes : int, optional
        Improvement passes of the dual ascent; default :func:`auto_passes` of the shape
        (fast mode) or 10 (per layer).
    optional : (X, Y, Z) bool, optional
        Voxels a layout may cover or leave empty (a hollow model's interior,
        :func:`legocp.shell.hollow`): the bound is then on layouts covering the other
        voxels exactly once and these at most once (placements may use them), per layer
        and 4-connected region of ``voxels``.
    colour : (X, Y, Z) uint64 or int, optional
        Allowed-colour masks or colour labels (:mod:`legocp.colour.masks`), with ``fast``
        only: the bound on every colour-legal layout (:func:`_fast_bound_3d`).

    Returns
    -------
    dict
        ``bound`` (int), ``optimal_layers`` (layers whose every region was solved to
        optimality, or is one brick), ``layers`` (non-empty layers), ``seconds``, and
        ``regions``, ``optimal_regions``, ``fast_bound`` (the bound without CP-SAT).

    Notes
    -----
    The fast bound is O(placements x passes) per layer, compiled; about 1 s at 130k
    voxels. Identical regions (same bytes and shape) are solved once by CP-SAT.
    """
    t0 = time.perf_counter()
    voxels = np.asarray(voxels, dtype=bool)
    if optional is not None:
        optional = np.asarray(optional, dtype=bool) & voxels
    if fast:
        return {**_fast_bound_3d(voxels, passes, optional, colour),
                "seconds": time.perf_counter() - t0}
    if colour is not None:
        raise ValueError("the colour-aware brick bound is the fast one (fast=True)")
    passes = 10 if passes is None else passes
    deadline = None if time_limit is None else t0 + float(time_limit)
    cache: dict[tuple, tuple[int, bool]] = {}
    bound = fast_total = regions = optimal_regions = layers = optimal_layers = 0
    for z in range(voxels.shape[2]):
        layer = voxels[:, :, z]
        if not layer.any():
            continue
        layers += 1
        n, lab = layer_labels(layer)
        olay = None if optional is None else optional[:, :, z]
        mand = layer if olay is None else layer & ~olay
        frac = np.bincount(lab[mand], weights=_UNIT // _max_area(layer)[mand],
                           minlength=n + 1)[1:]
        lows = np.maximum(dual_bounds(layer, lab, n, passes, optional=olay),
                          -(-frac.astype(np.int64) // _UNIT))
        layer_ok = True
        for i, sl in enumerate(bounding_boxes(lab, n)):
            mask = lab[sl] == i + 1
            omask = None if olay is None else olay[sl] & mask
            regions += 1
            lo = quick = int(lows[i])
            if omask is not None and not (mask & ~omask).any():
                b, opt, quick = 0, True, 0  # nothing mandatory: no brick needed
            elif _is_one_brick(mask):
                b, opt, quick = 1, True, 1
            elif fast:
                b, opt = lo, False
            else:
                key = (mask.shape, np.packbits(mask).tobytes(),
                       None if omask is None else np.packbits(omask).tobytes())
                if key not in cache:
                    left = None if deadline is None else deadline - time.perf_counter()
                    if left is not None and left <= 0:
                        b, opt = lo, False  # out of time: not cached, the fast bound
                    else:
                        limit = region_time_limit if left is None else min(
                            region_time_limit, left)
                        t_lp = time.perf_counter()
                        b_lp = lp_bound(mask, limit, optional=omask) if lp else None
                        lo = max(lo, b_lp or 0)
                        limit -= time.perf_counter() - t_lp
                        if int(mask.sum()) <= cp_sat_cells and limit > 0:
                            cache[key] = min_tiling(mask, limit, workers, lower=lo,
                                                    optional=omask)
                        else:
                            cache[key] = (lo, False)
                if key in cache:
                    b, opt = cache[key]
                    b = max(b, lo)
            fast_total += quick
            bound += b
            optimal_regions += bool(opt)
            layer_ok = layer_ok and bool(opt)
        optimal_layers += layer_ok
    return {"bound": int(bound), "optimal_layers": int(optimal_layers), "layers": layers,
            "seconds": time.perf_counter() - t0, "regions": regions,
            "optimal_regions": optimal_regions, "fast_bound": int(fast_total)}


class BackgroundBound:
    """The fast :func:`brick_lower_bound` of ``voxels``, computed in a daemon thread.

    The bound depends on the voxels alone, so :func:`legocp.solve.solve` starts it before
    the warm start and collects it after the search: its dual ascent (compiled, run
    without the GIL) and most of its numpy work overlap the search on a second core
    instead of adding to the wall clock (BRICKS high: 1 to 2 s of a 16 s solve).

    >>> job = BackgroundBound(np.ones((2, 8, 3), dtype=bool))
    >>> job.result()["bound"]
    3
    """

    def __init__(self, voxels: np.ndarray, optional: np.ndarray | None = None, colour=None):
        self._out: dict | None = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(voxels, optional, colour),
                                        daemon=True, name="legocp-brick-bound")
        self._thread.start()

    def _run(self, voxels: np.ndarray, optional: np.ndarray | None = None,
             colour=None) -> None:
        try:  # ``optional``, ``colour``: as in brick_lower_bound
            self._out = brick_lower_bound(voxels, fast=True, optional=optional,
                                          colour=colour)
        except BaseException as exc:  # re-raised in the caller's thread by result()
            self._error = exc

    def result(self) -> dict:
        """The bound's dict (as :func:`brick_lower_bound` returns it); waits if needed."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._out


def component_lower_bound(voxels: np.ndarray, proofs=(), labels: np.ndarray | None = None
                          ) -> int:
    """Components of any layout: islands plus, per island, the components the ``proofs``
    (from :func:`legocp.prove.prove`) force.

    In one island, ``k`` proofs that pairwise strand distinct components (see
    :class:`legocp.prove.Proof`) give ``k`` components; if some voxel of the island lies
    outside all their containers it is in yet another, so the island has ``k + 1``
    components, else at least ``max(k, 2)``. Proofs are chosen greedily, smallest
    container first.
    """
    from .regions import island_labels, region_voxels

    voxels = np.asarray(voxels, dtype=bool)
    if labels is None:
        n_isl, labels = island_labels(voxels)
    else:
        n_isl = int(labels.max())
    sizes = np.bincount(labels.ravel(), minlength=n_isl + 1)
    by_island: dict[int, list] = {}
    for p in proofs:
        if p.kind == "islands":
            continue
        isl = int(labels[tuple(p.core[0])])
        cont = p.container if p.container is not None else region_voxels(labels, isl,
                                                                          p.region)
        cont = np.asarray(cont, dtype=np.int64).reshape(-1, 3)
        keys = set(np.ravel_multi_index(tuple(cont.T), voxels.shape).tolist())
        core0 = int(np.ravel_multi_index(tuple(p.core[0]), voxels.shape))
        by_island.setdefault(isl, []).append((keys, getattr(p, "component", None), core0))
    extra = 0
    for isl, items in by_island.items():
        taken: list = []
        for keys, kind, core0 in sorted(items, key=lambda t: len(t[0])):
            if all(_distinct((keys, kind, core0), t) for t in taken):
                taken.append((keys, kind, core0))
        union = set().union(*(t[0] for t in taken))
        k = len(taken)
        extra += k if len(union) < sizes[isl] else max(k - 1, 1)
    return n_isl + extra


def _distinct(a, b) -> bool:
    """Do two proofs strand distinct components in every layout?"""
    (ka, ta, _), (kb, tb, cb) = a, b
    if ta and tb and ta != tb:
        return True  # a lonely brick is never part of an attachable component
    if ta == tb == "lonely-brick":
        return cb not in ka  # no placement covers both voxels
    return not (ka & kb)



def _run_components(rows: np.ndarray, runs: np.ndarray, n_runs: int) -> np.ndarray:
    """Component label per run under the bricks ``rows`` (two runs are joined when one
    brick covers cells of both): ``(n_runs,) int``."""
    from .graphs import pair_components
    from .layout import expand_cells

    rows = np.asarray(rows, dtype=np.int64).reshape(-1, 5)
    idx, x, y, z = expand_cells(rows)
    r = runs[x, y, z].astype(np.int64)
    first = np.concatenate([[0], np.cumsum(rows[:, 3] * rows[:, 4])[:-1]]).astype(np.int64)
    lead = r[first][idx]
    return pair_components(lead, r, n_runs)[1]


def _row_key(rows: np.ndarray, shape) -> np.ndarray:
    r = np.asarray(rows, dtype=np.int64).reshape(-1, 5)
    return (((r[:, 0] * shape[1] + r[:, 1]) * shape[2] + r[:, 2]) * 9 + r[:, 3]) * 9 + r[:, 4]


#: The share of the work left that :func:`connected_brick_bound`'s ``join`` may take
#: (it stops sooner once every island is one component: 0.04 to 0.22 s of work on nine
#: BRICKS low models).
JOIN_SHARE = 0.3

#: On a work budget, a round of :func:`connected_brick_bound`'s relaxation starts only
#: with at least this much work per placement left: CP-SAT does not stop within its
#: deterministic limit while it loads and presolves the model (BRICKS buste low, 18,991
#: placements: 0.99 deterministic seconds against a limit of 0.25).
RELAX_WORK = 5.0e-5


def _relaxation_placements(v: np.ndarray, isl: np.ndarray, island_size: np.ndarray
                           ) -> np.ndarray:
    """The placements of :func:`connected_brick_bound`'s relaxation, ``(m, 5) int64``:
    every legal placement but those with nothing above or below that are not their whole
    island (such a brick is a component on its own)."""
    from .exact.placements import enumerate_placements, never_attachable
    from .layout import expand_cells

    P = enumerate_placements(v).astype(np.int64)
    area = P[:, 3] * P[:, 4]
    starts = np.concatenate([[0], np.cumsum(area)[:-1]])
    _, px, py, pz = expand_cells(P)
    p_island = isl[px[starts], py[starts], pz[starts]]
    return P[~(never_attachable(v, P) & (area < island_size[p_island]))]


def connected_brick_bound(voxels: np.ndarray, time_limit: float = 30.0, *,
                          hint: np.ndarray | None = None, workers: int = 1, seed: int = 0,
                          region_time_limit: float = 5.0, repair=None,
                          repair_share: float = 0.5, budget=None,
                          target: float = 0.0, repair_first: float | None = None,
                          lp: bool = True, tiling_share: float = 1.0,
                          dive: int = DIVE_STEPS, join=None,
                          join_share: float = JOIN_SHARE) -> dict:
    """A lower bound on the bricks of every layout with one component per island, from
    the per-layer minimum tilings and the cuts that connectivity implies; often with a
    proven optimal layout.

    **Cuts.** A *run* is a vertical chain of voxels: its bricks always hold together, and
    a layout is connected exactly when its runs are, two runs being joined by a brick
    that covers cells of both. So for every set ``Q`` of runs of one island, neither
    empty nor all of them, a layout with one component per island has a brick covering a
    cell of a run in ``Q`` and a cell of a run outside ``Q`` (else ``Q`` is cut off).

    **Method.** (1) Each 4-connected region of each layer gets its fewest bricks
    (CP-SAT, :func:`min_tiling`; a proven bound when out of time): every layout has at
    least their sum ``L``. If those tilings together have one component per island, they
    are an optimal layout. (2) Otherwise the *relaxation*: every voxel covered exactly
    once, the fewest bricks, and only the cuts found so far. Every layout with one
    component per island meets every cut, so the relaxation's optimum (and CP-SAT's
    proven bound on it) bounds its bricks. Rounds: solve; if the answer splits an
    island, each of its components there is a cut it violates: add them, solve again. An
    optimal answer that splits no island is an optimal layout. Cuts present from the
    start: each run alone, the components of the tilings of (1), and no placement with
    nothing above or below unless it is its whole island (such a brick is a component
    on its own). A round stops as soon as its answer meets the best bound so far.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    time_limit : float
        Wall-clock seconds for everything.
    hint : (n, 5) int, optional
        A layout with one component per island (the LNS's), given to every round as a
        complete hint: it meets every cut, so each round starts from a solution.
    region_time_limit : float
        At most this long for each region's minimum tiling.
    budget : legocp.budget.WorkBudget, optional
        Work instead of the clock: every CP-SAT solve gets a deterministic limit within
        what is left of it and is charged to it (``time_limit`` is then ignored; one
        worker and a seed give the same answer however loaded the machine), and
        ``repair`` gets ``(rows, budget)``: a budget of ``repair_first`` (default a
        quarter of the work left) first, then ``repair_share`` of what is left.
    lp : bool
        Each region's tiling LP (:func:`cover_lp`) first: an integral optimum is its
        minimum tiling, and CP-SAT stops at the first tiling that meets its bound.
    dive : int
        A fractional LP optimum: at most this many re-solves of a dive from it
        (:func:`_dive`) for a tiling at the LP's bound, a minimum tiling (0: none). On
        BRICKS low every fractional region's LP rounded up is its minimum tiling, which
        CP-SAT took up to 1.7 s to find on a region (bamboo_pen, 448 cells) and the
        dive finds in 1 to 8 re-solves.
    tiling_share : float
        The share of the time (or work) the CP-SAT tilings of the regions whose LP is
        fractional may take together; the regions left keep their LP bound.
    target : float
        Stop as soon as the best layout found is within this share of the bound
        (``(bricks - bound) / bricks <= target``; status ``target``).
    join : callable, optional
        ``join(rows, budget)`` -> rows: with a work budget, when the tilings of (1) split
        an island, a search that joins their components first (within ``join_share`` of
        the work left; :func:`legocp.exact.join.join_components`): its answer, if valid
        with one component per island, is the best layout so far when it has fewer
        bricks. ``repair`` still starts from the tilings: from the joined layout (one
        brick above ``L`` on buddha and dragonstand low) the window search found nothing
        better, from the tilings it found layouts at ``L`` (proven optimal); with the
        join, 16 of the 25 BRICKS low models proven and 25 within 1 %, against 14 and 25
        when ``repair`` started from the joined layout. Like ``repair``, it never affects
        the bound.
    repair : callable, optional
        ``repair(rows, seconds)`` -> rows: a search that turns the tilings of (1), when
        they split an island, into a layout with fewer components (``seconds`` None: its
        default budget; then, unless that reached ``L``, ``repair_share`` of the time
        left, from its answer). :func:`legocp.exact.whole.prove_optimal` passes the
        window search (:func:`legocp.lns.exact_lns`): from the tilings it finds far
        better layouts than from its usual warm start. Its answer counts only if it is a
        valid layout with one component per island; it never affects the bound.

    Returns
    -------
    dict
        ``bound`` (int, over layouts with one component per island: if there is none,
        it bounds nothing), ``optimal`` (``rows`` attains ``bound``), ``rows`` (the best
        layout with one component per island found, or None), ``layer_bound`` (``L``),
        ``rounds`` (CP-SAT solves after the tilings), ``cuts``, ``status`` (what ended it:
        ``tilings``, ``connected``, ``time``), ``seconds``.

    Examples
    --------
    Two 8 x 4 layers: each alone takes two 2x8 bricks, but stacked they make two towers;
    no connected layout has 4 bricks, and one has 5:

    >>> r = connected_brick_bound(np.ones((8, 4, 2), dtype=bool), 20)
    >>> r["layer_bound"], r["bound"], r["optimal"], len(r["rows"])
    (4, 5, True, 5)
    """
    from .cpsat import cp_model, new_solver, run_solver
    from .exact.placements import run_ids
    from .layout import expand_cells
    from .regions import island_labels

    from .budget import DET_PER_SECOND

    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)

    def time_left() -> float:
        """Seconds left, or with a work budget its work left."""
        if budget is not None:
            return budget.left()
        return deadline - time.perf_counter()

    def det_limit(seconds: float) -> float | None:
        return None if budget is None else max(seconds * DET_PER_SECOND, 0.001)

    def within_target(rows, bound) -> bool:
        return rows is not None and len(rows) > 0 and \
            len(rows) - bound <= target * len(rows)

    v = np.asarray(voxels, dtype=bool)
    n_vox = int(v.sum())
    out = {"bound": 0, "optimal": True, "rows": np.zeros((0, 5), np.int64),
           "layer_bound": 0, "rounds": 0, "cuts": 0, "status": "tilings", "seconds": 0.0}
    if n_vox == 0:
        return out

    # (1) per region, the fewest bricks and a tiling
    n_reg, reg = layer_labels(v)
    tiles: list[np.ndarray] = []
    L = 0
    all_tiled = all_opt = True
    cache: dict[tuple, tuple] = {}
    if hint is not None:
        hint = np.asarray(hint, dtype=np.int64).reshape(-1, 5)
        hint_reg = reg[hint[:, 0], hint[:, 1], hint[:, 2]]  # each brick lies in one region
    objs = bounding_boxes(reg, n_reg)
    masks = [reg[sl][:, :, 0] == i for i, sl in enumerate(objs, start=1)]
    # each region's supported cells (attach_support): its LP drops the placements that
    # attach to nothing, which no layout with one component per island has (the
    # attached bound of layer_lp_bound); equal regions share a solve only if alike there
    support = attach_support(v)
    sups = [support[sl][:, :, 0] & m for sl, m in zip(objs, masks)]
    keys = [(m.shape, np.packbits(m).tobytes(), np.packbits(u).tobytes())
            for m, u in zip(masks, sups)]
    mines: list = [None] * len(objs)
    if hint is not None:  # the hint's bricks of each region: a tiling of it
        for i, sl in enumerate(objs):
            h = hint[hint_reg == i + 1]
            mines[i] = np.column_stack([h[:, 0] - sl[0].start, h[:, 1] - sl[1].start,
                                        h[:, 3:]])
    # (1a) each distinct region's tiling LP (milliseconds at low; its optimum is a
    # minimum tiling when integral, and its bound stops CP-SAT as soon as a tiling meets
    # it); without ``lp``, or out of time, the fractional bound
    lowers: dict[tuple, int] = {}
    attached: dict[tuple, bool] = {}  # the attached LP has an optimum: CP-SAT tiles so
    # on a budget, the dives share DIVE_SHARE of the work the region LPs leave
    lp_ahead = {key: lp_region_work(int(mask.sum())) for mask, key in zip(masks, keys)}
    dive_work = DIVE_SHARE * max(time_left() - sum(lp_ahead.values()), 0.0)
    for mask, key, sup in zip(masks, keys, sups):
        if key in lowers:
            continue
        lowers[key] = fractional_bound(mask)
        if lp and time_left() > 0.01:
            if budget is not None:
                budget.charge("lp", region_work=lp_region_work(int(mask.sum())))
            # a fractional optimum: a dive from it for a tiling at the bound (on a
            # budget, within what is left of the dives' share)
            steps, step = dive, DIVE_STEP_WORK * float(mask.sum()) ** 2
            if budget is not None:
                steps = min(dive, int(max(dive_work, 0.0) / step))
            b_lp, r_lp = cover_lp(mask[:, :, None], support=sup[:, :, None],
                                  dive=steps)
            if budget is not None and steps and last_dive_steps():
                budget.charge("lp", region_work=step * last_dive_steps())
                dive_work -= step * last_dive_steps()
            attached[key] = b_lp > 0
            if b_lp == 0:  # no attached cover (no connected layout): the plain LP
                b_lp, r_lp = cover_lp(mask[:, :, None])
            lowers[key] = max(lowers[key], int(b_lp))
            if r_lp is not None and len(r_lp) <= lowers[key]:
                cache[key] = (lowers[key], True, np.asarray(r_lp, np.int64)[:, [0, 1, 3, 4]])
    # (1b) CP-SAT on the others, within ``tiling_share`` of the time (each at most
    # ``region_time_limit``): what it does not finish keeps the LP's bound
    stage = tiling_share * time_left()
    used0 = budget.used if budget is not None else time.perf_counter()
    for mask, key, mine, sup in zip(masks, keys, mines, sups):
        if key in cache:
            continue
        spent = (budget.used if budget is not None else time.perf_counter()) - used0
        left = min(time_left(), stage - spent)
        if left <= 0.01:
            cache[key] = (lowers[key], False, None)
            continue
        limit = min(region_time_limit, left)
        cache[key] = _tiling(mask, limit if budget is None else 1e9, workers,
                             lower=lowers[key], seed=seed, hint=mine,
                             deterministic_time=det_limit(limit), budget=budget,
                             stop_at_lower=lp,
                             support=sup if attached.get(key) else None)
    for i, (sl, key, mine) in enumerate(zip(objs, keys, mines), start=1):
        b, opt, rows2 = cache[key]
        if rows2 is None and mine is not None:
            rows2 = mine  # out of time without a tiling: the hint's will do
        L += int(b)
        all_opt &= bool(opt)
        if rows2 is None:
            all_tiled = False
        else:
            o = np.array([sl[0].start, sl[1].start], dtype=np.int64)
            tiles.append(np.column_stack([rows2[:, :2] + o, np.full(len(rows2), sl[2].start),
                                          rows2[:, 2:]]))
    out.update(bound=L, layer_bound=L, optimal=False, rows=None)

    runs = run_ids(v)
    n_runs = int(runs.max()) + 1
    _, isl = island_labels(v)
    island_size = np.bincount(isl[v])
    run_island = np.zeros(n_runs, dtype=np.int64)
    run_island[runs[v]] = isl[v]
    n_isl = len(island_size)

    def split_islands(rows):
        """Component per run, and per component label whether its island is split."""
        comp = _run_components(rows, runs, n_runs)
        first = np.full(comp.max() + 1, -1, dtype=np.int64)
        first[comp[::-1]] = np.arange(n_runs)[::-1]
        labels = np.flatnonzero(first >= 0)
        per_isl = np.bincount(run_island[first[labels]], minlength=n_isl)
        bad = np.zeros(len(first), dtype=bool)
        bad[labels] = per_isl[run_island[first[labels]]] > 1
        return comp, bad

    best_rows = None
    if hint is not None:
        hint = np.asarray(hint, dtype=np.int64).reshape(-1, 5)
        if split_islands(hint)[1].any():
            raise ValueError("the hint must have one component per island")
        best_rows = hint
    rows0 = np.concatenate(tiles) if all_tiled and tiles else None
    if rows0 is not None and not split_islands(rows0)[1].any():
        if all_opt or best_rows is None or len(rows0) < len(best_rows):
            best_rows = rows0
        if all_opt:
            out.update(optimal=True, rows=rows0, status="tilings",
                       seconds=time.perf_counter() - t0)
            return out
    # the relaxation's placements (every one, but those that never attach unless they
    # are their whole island): on a budget its cost decides how the work is shared
    P = _relaxation_placements(v, isl, island_size)
    from .budget import RATES

    relax_cost = (RELAX_WORK + RATES["cpsat"]["placements"]) * len(P)
    if repair is not None and rows0 is not None:
        from .layout import Layout, validate_layout

        cand = rows0
        if join is not None and budget is not None and split_islands(rows0)[1].any():
            from .budget import WorkBudget

            sub = WorkBudget(join_share * time_left())
            got = np.asarray(join(rows0, sub), dtype=np.int64).reshape(-1, 5)
            budget.used += sub.used
            for k, w in sub.by_kind.items():
                budget.by_kind[k] = budget.by_kind.get(k, 0.0) + w
            validate_layout(v, Layout.from_bricks(v.shape, got))
            if not split_islands(got)[1].any() and (best_rows is None
                                                     or len(got) < len(best_rows)):
                best_rows = got
                out["joined"] = len(got)
        for share in (None, repair_share):
            if budget is not None and share is not None and \
                    (1.0 - share) * time_left() < relax_cost:
                # what the share would leave cannot pay for one round of the relaxation
                # (BRICKS low: about 1 of a 2-s budget): the window search gets it all
                share = 1.0
            if best_rows is not None and len(best_rows) <= L:
                break
            if within_target(best_rows, L):
                break
            left = time_left()
            if left <= 0.05:
                break
            if budget is not None:
                from .budget import WorkBudget

                # the window search's share of the work: its own default first, then
                # ``repair_share`` of what is left
                sub = WorkBudget(min(left, 0.25 * left if repair_first is None
                                     else repair_first) if share is None else share * left)
                got = repair(cand, sub)
                budget.used += sub.used
                for k, w in sub.by_kind.items():
                    budget.by_kind[k] = budget.by_kind.get(k, 0.0) + w
            else:
                got = repair(cand, None if share is None else share * left)
            if got is None:
                break
            got = np.asarray(got, dtype=np.int64).reshape(-1, 5)
            validate_layout(v, Layout.from_bricks(v.shape, got))
            cand = got
            if not split_islands(got)[1].any() and (best_rows is None
                                                     or len(got) < len(best_rows)):
                best_rows = got
                out["repaired"] = len(got)
    if best_rows is not None and len(best_rows) <= L:
        out.update(optimal=True, rows=best_rows, bound=len(best_rows), status="tilings",
                   seconds=time.perf_counter() - t0)
        return out
    if within_target(best_rows, L) or time_left() <= 0.01 or \
            (budget is not None and time_left() < relax_cost):
        # (on a budget too small for one round, the model is not even built)
        out.update(rows=best_rows, status="target" if within_target(best_rows, L)
                   else "time", seconds=time.perf_counter() - t0)
        return out

    # (2) the relaxation: exact cover, fewest bricks, the cuts found so far
    area = P[:, 3] * P[:, 4]
    pidx, px, py, pz = expand_cells(P)
    prun = runs[px, py, pz].astype(np.int64)
    m = len(P)

    model = cp_model.CpModel()
    xs = [model.new_bool_var("") for _ in range(m)]
    cell = np.full(v.shape, -1, dtype=np.int64)
    cell[v] = np.arange(n_vox)
    cid = cell[px, py, pz]
    order = np.argsort(cid, kind="stable")
    for lits in np.split(pidx[order], np.searchsorted(cid[order], np.arange(1, n_vox))):
        model.add_exactly_one([xs[i] for i in lits.tolist()])
    # no "bricks >= L" constraint: it slows CP-SAT down (see min_tiling); L is applied
    # to the answer, and a round stops when its solution meets it
    model.minimize(sum(xs))

    n_cuts = 0

    def add_cuts(groups: np.ndarray, members: np.ndarray) -> None:
        """One cut per group: ``members`` (placements) sorted by ``groups``."""
        nonlocal n_cuts
        for mem in np.split(members, np.searchsorted(groups, np.unique(groups)[1:])):
            model.add_bool_or([xs[i] for i in mem.tolist()])
            n_cuts += 1

    # each run of an island of several runs: some brick of 2+ cells covers one of its cells
    sel = (area[pidx] >= 2) & (np.bincount(run_island, minlength=n_isl)[run_island[prun]] > 1)
    pairs = np.unique(prun[sel] * m + pidx[sel])
    add_cuts(pairs // m, pairs % m)

    def cuts_from(rows) -> bool:
        """Add the cuts ``rows`` violates; False if it violates none."""
        comp, bad = split_islands(rows)
        if not bad.any():
            return False
        pc = np.unique(pidx * n_runs + comp[prun])  # (placement, component) pairs
        pp, cl = pc // n_runs, pc % n_runs
        cross = (np.bincount(pp, minlength=m)[pp] > 1) & bad[cl]
        o = np.argsort(cl[cross], kind="stable")
        add_cuts(cl[cross][o], pp[cross][o])
        return True

    if rows0 is not None:
        cuts_from(rows0)
    start = best_rows  # feasible in every round (rows0 is not: CP-SAT found no answer)
    if start is not None:
        keys = _row_key(P, v.shape)
        key_order = np.argsort(keys)
        hk = _row_key(start, v.shape)
        pos = np.minimum(np.searchsorted(keys[key_order], hk), m - 1)
        used = np.zeros(m, dtype=bool)
        used[key_order[pos[keys[key_order][pos] == hk]]] = True
        for x, u in zip(xs, used.tolist()):
            model.add_hint(x, u)

    class _StopAtBound(cp_model.CpSolverSolutionCallback):
        """Ends a round once a solution meets a known bound: nothing better exists."""

        def __init__(self, target: int):
            super().__init__()
            self.target = target

        def on_solution_callback(self) -> None:
            if self.objective_value <= self.target + 1e-9:
                self.stop_search()

    status_name = "time"
    if budget is not None:  # the relaxation's model, built once
        budget.charge("cpsat", placements=m)
    while True:
        left = time_left()
        if left <= 0.01:
            break
        if budget is not None and left < RELAX_WORK * m:
            break  # CP-SAT would overrun its deterministic limit just loading the model
        solver = new_solver()
        solver.parameters.max_time_in_seconds = left if budget is None else 1e9
        if budget is not None:
            solver.parameters.max_deterministic_time = det_limit(left)
        solver.parameters.num_workers = int(workers)
        solver.parameters.random_seed = int(seed)
        status = run_solver(solver, model, _StopAtBound(out["bound"]))
        if budget is not None:
            budget.charge("cpsat", det_time=solver.deterministic_time, placements=m,
                          solves=1)
        out["rounds"] += 1
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            break  # infeasible only if no layout joins every island, or out of time
        value = int(round(solver.objective_value))
        done = status == cp_model.OPTIMAL or value <= out["bound"]
        out["bound"] = max(out["bound"], value if done else
                           math.ceil(solver.best_objective_bound - 1e-6))
        sol = np.array([solver.boolean_value(x) for x in xs], dtype=bool)
        rows = P[sol]
        if not cuts_from(rows):
            if best_rows is None or len(rows) < len(best_rows):
                best_rows = rows
            if done:
                status_name = "connected"
                break
        if not done:
            break  # out of time: its bound stands
        if within_target(best_rows, out["bound"]):
            status_name = "target"
            break
    if best_rows is not None and len(best_rows) <= out["bound"]:
        out["optimal"] = True
    out.update(rows=best_rows, cuts=n_cuts, status=status_name,
               seconds=time.perf_counter() - t0)
    return out
