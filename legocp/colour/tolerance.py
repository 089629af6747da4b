"""Fidelity against bricks: let visible voxels take a colour near their own to save bricks.

With a tolerance ``DE`` (``--colour-tolerance``, CIEDE2000), a visible voxel may be built
in any palette colour whose CIEDE2000 to its sampled colour is at most ``DE`` more than
that of the nearest palette colour (and always in its matched colour, the nearest or the
dithered one): no visible voxel's colour error grows by more than ``DE``. The rule is
relative to the nearest colour because the palette itself is far from most sampled
colours (bob with the 44 ``current`` colours: 4.6 on average), so "within ``DE`` of the
sampled colour" would leave most voxels no choice at all for ``DE`` up to 5 (measured on
bob at 0.7 L: 0.7 palette colours within 5 per visible voxel, against 2.1 by this rule).

Who chooses among the allowed colours (:data:`legocp.colour.colored.COLOUR_CHOICES`):

* ``search`` (the default): the voxel keeps the set of its allowed colours
  (:func:`allowed_colours`, as a bit mask, :mod:`legocp.colour.masks`) and the search's
  windows place a brick wherever its cells allow a common colour; the brick then takes the
  one of those with the least error over its seen faces.
* ``fixed``: one colour per voxel is chosen before the search, to leave it large regions
  of one colour in each layer (bricks are one layer high and cover one colour, so what
  costs bricks is the regions and boundaries of colours inside a layer), and kept.
  :func:`choose_colours` works in two steps over the allowed colours:

  1. :func:`merge_regions`: a region (visible voxels of one colour joined side by side in
     a layer) whose every voxel allows the colour of a larger neighbouring region takes
     it, smallest regions first, in rounds until none can: small islands of one colour (a
     voxel or two on a face) merge into the colour around them.
  2. Iterated conditional modes on the boundary, the number of side-by-side pairs of
     visible voxels of one layer with two colours: each visible voxel in turn takes the
     allowed colour most of its four neighbours in the layer have (ties: the smaller
     error), when that is strictly better. Voxels of one parity of ``x + y`` have no
     neighbour of their own parity in a layer, so each half is updated at once; every
     change lowers the boundary (or, at an equal boundary, the colour error), so it ends.

  Measured on bob (``experiments/bench_colour.py``), the search's choice needs fewer
  bricks at every tolerance; the fixed choice keeps the colour error lower.

Hidden voxels are not involved: they take any colour anyway (label -1). ``DE = 0`` keeps
the matched colours (today's behaviour).

Examples
--------
>>> from legocp.colour.match import match_colors
>>> from legocp.colour.palette import load_palette
>>> pal = load_palette("bricks")
>>> solid = np.ones((3, 1, 1), bool)
>>> rgb = np.array([[200, 0, 0], [120, 40, 20], [200, 0, 0]], np.uint8).reshape(3, 1, 1, 3)
>>> index = match_colors(rgb.reshape(3, 3), pal)[0].reshape(3, 1, 1)
>>> [pal.names[k] for k in index.ravel()]               # as matched
['Red', 'Reddish_Brown', 'Red']
>>> index, info = choose_colours(solid, rgb, pal, index, 12.0)  # Red is 11.7 away
>>> [pal.names[k] for k in index.ravel()], info["boundary_before"], info["boundary_after"]
(['Red', 'Red', 'Red'], 2, 0)
"""

from __future__ import annotations

import numpy as np

from .match import delta_e, rgb_to_lab
from .palette import Palette

__all__ = ["choose_colours", "allowed_colours", "merge_regions", "MAX_PASSES"]

#: Upper limit of the passes of :func:`choose_colours` (each pass is two half-updates);
#: it stops earlier when a pass changes nothing (bob at 0.7 to 70 L: within 10 passes).
MAX_PASSES = 50

#: Weight of the colour error against one boundary pair in a voxel's choice: a tie-break
#: only (an error of 100 weighs less than one pair).
ERROR_WEIGHT = 1e-3


def allowed_colours(rgb: np.ndarray, palette: Palette, tolerance: float,
                    matched: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(allowed, error)``, both ``(n, K)``: palette colours within ``tolerance``
    CIEDE2000 of each of ``n`` sRGB colours, or the one it was matched to; and their
    CIEDE2000 (float32). Computed once per distinct colour."""
    rgb = np.asarray(rgb, np.uint8).reshape(-1, 3)
    key = (rgb[:, 0].astype(np.int64) << 16) | (rgb[:, 1].astype(np.int64) << 8) | rgb[:, 2]
    uniq, inverse = np.unique(key, return_inverse=True)
    u_rgb = np.column_stack([uniq >> 16, (uniq >> 8) & 255, uniq & 255]).astype(np.uint8)
    d = delta_e(rgb_to_lab(u_rgb)[:, None, :],
                rgb_to_lab(palette.rgb)[None, :, :]).astype(np.float32)  # (u, K)
    error = d[inverse.ravel()]
    allowed = error <= error.min(axis=1, keepdims=True) + float(tolerance)
    allowed[np.arange(len(rgb)), np.asarray(matched, np.int64)] = True
    return allowed, error


def choose_colours(solid: np.ndarray, rgb: np.ndarray, palette: Palette,
                   index: np.ndarray, tolerance: float,
                   visible: np.ndarray | None = None,
                   max_region: int | None = None) -> tuple[np.ndarray, dict]:
    """Palette positions for the visible voxels that leave the fewest colour boundaries in
    each layer, each within ``tolerance`` of the voxel's colour (see the module docstring).

    Parameters
    ----------
    solid : (X, Y, Z) bool
    rgb : (X, Y, Z, 3) uint8
        Sampled colours.
    palette : Palette
    index : (X, Y, Z) int
        Matched palette positions (used on visible voxels; the starting point).
    tolerance : float
        CIEDE2000; 0 returns ``index`` as it is.
    visible : (X, Y, Z) bool, optional
        Default :func:`legocp.colour.labels.visible_voxels`.

    Returns
    -------
    index : (X, Y, Z) int32
        ``index`` with the visible voxels' choices.
    info : dict
        ``tolerance``, ``recoloured`` (visible voxels whose colour changed), ``passes``,
        ``boundary_before`` and ``boundary_after`` (pairs of side-by-side visible voxels of
        one layer with two colours).

    Notes
    -----
    Vectorised over the voxels of one parity: O(passes x visible voxels x palette).
    """
    from .labels import visible_voxels

    solid = np.asarray(solid, bool)
    out = np.asarray(index).astype(np.int32).copy()
    vis = visible_voxels(solid) if visible is None else np.asarray(visible, bool) & solid
    cells = np.argwhere(vis)
    n = len(cells)
    lab = out[vis].astype(np.int64)
    info = {"tolerance": float(tolerance), "recoloured": 0, "passes": 0}
    neigh = _layer_neighbours(vis, cells)
    info["boundary_before"] = _boundary(lab, neigh)
    if tolerance <= 0 or n == 0:
        info["boundary_after"] = info["boundary_before"]
        return out, info
    allowed, error = allowed_colours(np.asarray(rgb)[vis], palette, tolerance, lab)
    cost = np.where(allowed, ERROR_WEIGHT * error, np.inf).astype(np.float64)
    start = lab.copy()
    info["merges"] = merge_regions(lab, allowed, neigh, max_size=max_region)
    parity = (cells[:, 0] + cells[:, 1]) % 2
    halves = [np.flatnonzero(parity == p) for p in (0, 1)]
    K = len(palette)
    for it in range(MAX_PASSES):
        changed = 0
        for sel in halves:
            if not len(sel):
                continue
            score = cost[sel].copy()  # lower is better: error tie-break + boundary pairs
            nb = neigh[sel]
            count = np.zeros((len(sel), K), np.float64)
            for j in range(nb.shape[1]):
                ok = nb[:, j] >= 0
                np.add.at(count, (np.flatnonzero(ok), lab[nb[ok, j]]), 1.0)
            degree = (nb >= 0).sum(axis=1)[:, None]
            score += degree - count  # neighbours of another colour
            best = np.argmin(score, axis=1)
            rows = np.arange(len(sel))
            better = score[rows, best] < score[rows, lab[sel]] - 1e-9
            lab[sel[better]] = best[better]
            changed += int(better.sum())
        info["passes"] = it + 1
        if not changed:
            break
    out[vis] = lab
    info["recoloured"] = int((lab != start).sum())
    info["boundary_after"] = _boundary(lab, neigh)
    return out, info


def merge_regions(lab: np.ndarray, allowed: np.ndarray, neigh: np.ndarray,
                  max_size: int | None = None, max_rounds: int = 50) -> int:
    """Recolour whole regions into a neighbouring region's colour, smallest first.

    A *region* is a set of visible voxels of one colour joined side by side in a layer
    (``neigh``, :func:`_layer_neighbours`). Each region of at most ``max_size`` voxels
    (None: any) takes the colour of the neighbouring region it shares most sides with,
    among the colours every one of its voxels allows, when that region is larger; in a
    round a region changes or is merged into at most once. Rounds repeat until none
    changes. ``lab`` (per visible voxel) is changed in place; returns the merges made.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n, K = allowed.shape
    merges = 0
    for _ in range(max_rounds):
        a = np.repeat(np.arange(n), neigh.shape[1])
        b = neigh.ravel()
        ok = b >= 0
        a, b = a[ok], b[ok]
        same = lab[a] == lab[b]
        g = sp.csr_matrix((np.ones(int(same.sum()), np.int8), (a[same], b[same])),
                          shape=(n, n))
        n_reg, reg = connected_components(g, directed=False)
        size = np.bincount(reg, minlength=n_reg)
        # allowed for every voxel of a region: count of allowing voxels == size
        allow = np.zeros((n_reg, K), np.int64)
        np.add.at(allow, reg, allowed.astype(np.int64))
        allow = allow == size[:, None]
        # shared sides between regions of two colours
        cross = ~same
        ra, rb = reg[a[cross]], reg[b[cross]]
        if not len(ra):
            break
        key = ra.astype(np.int64) * n_reg + rb
        pair, shared = np.unique(key, return_counts=True)
        src, dst = pair // n_reg, pair % n_reg
        colour = lab[_member(reg, n_reg)[dst]]
        fit = allow[src, colour] & (size[dst] > size[src])
        if max_size is not None:
            fit &= size[src] <= max_size
        if not fit.any():
            break
        src, dst, shared, colour = src[fit], dst[fit], shared[fit], colour[fit]
        # per source region, the target with the most shared sides (then the largest)
        order = np.lexsort((-size[dst], -shared, size[src], src))
        src, dst, colour = src[order], dst[order], colour[order]
        first = np.ones(len(src), bool)
        first[1:] = src[1:] != src[:-1]
        src, dst, colour = src[first], dst[first], colour[first]
        # smallest regions first; a region changed or merged into is left for next round
        busy = np.zeros(n_reg, bool)
        take = []
        for i in np.argsort(size[src], kind="stable").tolist():
            s_, d_ = src[i], dst[i]
            if busy[s_] or busy[d_]:
                continue
            busy[s_] = busy[d_] = True
            take.append(i)
        if not take:
            break
        take = np.asarray(take)
        recolour = np.full(n_reg, -1, np.int64)
        recolour[src[take]] = colour[take]
        new = recolour[reg]
        lab[new >= 0] = new[new >= 0]
        merges += len(take)
    return merges


def _member(reg: np.ndarray, n_reg: int) -> np.ndarray:
    """Per region, one of its voxels (any: they share the colour)."""
    out = np.full(n_reg, -1, np.int64)
    out[reg] = np.arange(len(reg))
    return out


def _layer_neighbours(vis: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``(n, 4)``: the index (in ``cells``) of each visible voxel's visible neighbours
    along +-x and +-y in its layer, -1 where there is none."""
    pos = np.full(vis.shape, -1, np.int64)
    pos[vis] = np.arange(len(cells))
    X, Y, _ = vis.shape
    out = np.full((len(cells), 4), -1, np.int64)
    for j, (dx, dy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        x, y = cells[:, 0] + dx, cells[:, 1] + dy
        ok = (x >= 0) & (x < X) & (y >= 0) & (y < Y)
        out[ok, j] = pos[x[ok], y[ok], cells[ok, 2]]
    return out


def _boundary(lab: np.ndarray, neigh: np.ndarray) -> int:
    """Side-by-side pairs of visible voxels of one layer with two colours (each once)."""
    total = 0
    for j in range(neigh.shape[1]):
        ok = neigh[:, j] >= 0
        total += int((lab[ok] != lab[neigh[ok, j]]).sum())
    return total // 2
