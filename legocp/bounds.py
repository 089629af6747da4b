"""Lower bounds on every layout of a shape: bricks and connected components.

* **Components.** No brick spans two 6-connected islands of voxels, so every layout has at
  least as many components as islands. Proofs of :mod:`legocp.prove` add the components
  they force: proofs of one island whose *containers* (voxel sets that hold a stranded
  component in every layout) are pairwise disjoint strand pairwise distinct components.
* **Bricks.** Layers are independent as far as the brick count goes, so a layout has at
  least the sum over layers, and over the 4-connected regions of each layer, of the
  fewest bricks that tile the region exactly. CP-SAT finds that minimum (or a proven
  bound on it, within a time limit); the *fast* bound needs no solver: each brick ``P``
  covers ``|P|`` cells, each of which can lie in no placement larger than ``a(c)``, so
  ``sum over cells of 1 / a(c)`` counts each brick at most once.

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
import time

import numpy as np
from scipy import ndimage

from .bricks import FOOTPRINTS, LEGAL, MAX_SIDE

__all__ = [
    "brick_lower_bound",
    "component_lower_bound",
    "layer_regions",
    "fractional_bound",
    "min_tiling",
]

#: Brick areas divide 48, so the fractional bound is exact in integers of 1/48.
_UNIT = 48


def layer_regions(voxels: np.ndarray):
    """Yield ``(z, mask)``: each 4-connected region of each layer, cropped to its bounding
    box (``mask`` is a 2-D ``bool`` array)."""
    four = ndimage.generate_binary_structure(2, 1)
    for z in range(voxels.shape[2]):
        layer = voxels[:, :, z]
        if not layer.any():
            continue
        lab, n = ndimage.label(layer, structure=four)
        for i, sl in enumerate(ndimage.find_objects(lab), start=1):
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


def _is_one_brick(mask: np.ndarray) -> bool:
    sx, sy = mask.shape
    return sx <= MAX_SIDE and sy <= MAX_SIDE and bool(LEGAL[sx, sy]) and bool(mask.all())


def min_tiling(mask: np.ndarray, time_limit: float = 10.0, workers: int = 1,
               lower: int = 0) -> tuple[int, bool]:
    """The fewest legal bricks tiling a 2-D region exactly: ``(bound, optimal)``.

    CP-SAT, one Boolean per placement, exactly one per cell, minimising the count; when
    the time runs out, ``bound`` is the solver's proven bound rounded up (at least
    ``lower``) and ``optimal`` is False.
    """
    from ortools.sat.python import cp_model

    mask = np.asarray(mask, dtype=bool)
    if _is_one_brick(mask):
        return 1, True
    cells = np.argwhere(mask)
    idx = np.full(mask.shape, -1, dtype=np.int64)
    idx[mask] = np.arange(len(cells))
    by_cell: list[list] = [[] for _ in range(len(cells))]
    model = cp_model.CpModel()
    xs = []
    for sx, sy in FOOTPRINTS:
        full = _window_full(mask, sx, sy)
        for ox, oy in np.argwhere(full).tolist():
            v = model.new_bool_var("")
            xs.append(v)
            for c in idx[ox:ox + sx, oy:oy + sy].ravel().tolist():
                by_cell[c].append(v)
    for vs in by_cell:
        model.add_exactly_one(vs)
    total = sum(xs)
    if lower:
        model.add(total >= lower)
    model.minimize(total)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(0.01, float(time_limit))
    solver.parameters.num_workers = int(workers)
    status = solver.solve(model)
    if status == cp_model.OPTIMAL:
        return int(round(solver.objective_value)), True
    bound = math.ceil(solver.best_objective_bound - 1e-6)
    return max(int(bound), int(lower)), False


def brick_lower_bound(voxels: np.ndarray, time_limit: float | None = None,
                      fast: bool = False, region_time_limit: float = 10.0,
                      workers: int = 1) -> dict:
    """A lower bound on the bricks of any layout of ``voxels``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    time_limit : float, optional
        Total CP-SAT seconds (None: no total); each region gets at most
        ``region_time_limit``. Regions left when the total runs out get the fast bound.
    fast : bool
        No CP-SAT: per region the fractional bound (see the module docstring).

    Returns
    -------
    dict
        ``bound`` (int), ``optimal_layers`` (layers whose every region was solved to
        optimality, or is one brick), ``layers`` (non-empty layers), ``seconds``, and
        ``regions``, ``optimal_regions``, ``fast_bound``.

    Notes
    -----
    Identical regions (same bytes and shape) are solved once.
    """
    t0 = time.perf_counter()
    voxels = np.asarray(voxels, dtype=bool)
    deadline = None if time_limit is None else t0 + float(time_limit)
    cache: dict[tuple, tuple[int, bool, int]] = {}  # (bound, optimal, fast bound)
    layer_ok: dict[int, bool] = {}
    bound = fast_total = regions = optimal_regions = 0
    for z, mask in layer_regions(voxels):
        regions += 1
        key = (mask.shape, np.packbits(mask).tobytes())
        if key not in cache:
            if _is_one_brick(mask):
                cache[key] = (1, True, 1)
            else:
                lo = fractional_bound(mask)
                left = None if deadline is None else deadline - time.perf_counter()
                if fast or (left is not None and left <= 0):
                    cache[key] = (lo, False, lo)
                else:
                    limit = region_time_limit if left is None else min(region_time_limit, left)
                    b, opt = min_tiling(mask, limit, workers, lower=lo)
                    cache[key] = (max(b, lo), opt, lo)
        b, opt, lo = cache[key]
        fast_total += lo
        bound += b
        optimal_regions += bool(opt)
        layer_ok[z] = layer_ok.get(z, True) and bool(opt)
    return {"bound": int(bound), "optimal_layers": int(sum(layer_ok.values())),
            "layers": len(layer_ok), "seconds": time.perf_counter() - t0,
            "regions": regions, "optimal_regions": optimal_regions,
            "fast_bound": int(fast_total)}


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
    from .prove import island_labels, region_voxels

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
    (ka, ta, ca), (kb, tb, cb) = a, b
    if ta and tb and ta != tb:
        return True  # a lonely brick is never part of an attachable component
    if ta == tb == "lonely-brick":
        return cb not in ka  # no placement covers both voxels
    return not (ka & kb)
