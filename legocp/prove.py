"""Proofs that a shape has no connected layout: cheap arguments first, then CP-SAT regions.

A *run* is a maximal vertical chain of filled voxels. Every voxel is covered exactly once,
so the bricks covering one run are attached to each other, and the layout is connected
exactly when the graph of runs is, two runs being joined when a chosen brick covers
voxels of both. The bricks live in one 6-connected *island* of voxels each, so a shape of
several islands has no connected layout, and the interesting question is whether an island
must fall apart. Four kinds of argument answer it:

* ``islands``: the shape has two or more 6-connected islands.
* ``isolated-voxel``: every legal placement covering some voxel is *never-attachable* (no
  cell of it has a filled voxel above or below), so the brick covering it is a one-layer
  island in every layout.
* ``isolated-run``: join two runs when an attachable placement covers voxels of both; a
  brick that is never-attachable is alone in its component anyway, so the component of a
  voxel with support above or below stays inside its group of runs, and an island of two
  or more groups falls apart in every layout.
* ``cp-sat-region``: a CP-SAT model of a box of the island that is a *relaxation* of the
  whole problem (see :func:`build_region_model`) has no solution in which all the *core*
  voxels reach the outside of the box; then in every layout some core voxel lies in a
  component that never leaves the box.

Every proof names a *container*, a set of voxels that holds the stranded component in
every layout; proofs of one island whose stranded components are provably distinct (for
instance, disjoint containers) count distinct components
(:func:`legocp.bounds.component_lower_bound`).

Examples
--------
The Figure-16 configuration: ``A`` and ``B`` touch ``C`` on perpendicular sides, ``C``
stands on a column and ``A``, ``B`` have nothing above or below. One brick can join ``C``
to ``A`` or to ``B``, never both (``A + C + B`` is an L):

>>> import numpy as np
>>> vox = np.zeros((3, 3, 2), dtype=bool)
>>> vox[1, 1, :] = True                      # C and the voxel under it
>>> vox[0, 1, 1] = vox[1, 0, 1] = True       # A and B
>>> res = prove(vox, time_limit=10)
>>> res.unbuildable, [p.kind for p in res.proofs], res.component_bound
(True, ['cp-sat-region'], 2)
>>> vox[0, 1, 0] = True                      # a voxel under A: A's run meets C's in layer 0
>>> prove(vox, time_limit=10).unbuildable
False
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from .bricks import FOOTPRINTS, LEGAL, MAX_SIDE
from .graphs import pair_components
from .layout import Layout
from .regions import Box, bounding_boxes, island_labels, region_voxels  # noqa: F401
from .voxels import check_voxels

__all__ = [
    "KINDS",
    "Proof",
    "RegionModel",
    "RegionAnswer",
    "ProveResult",
    "island_labels",
    "run_labels",
    "support_mask",
    "attachable_cover",
    "isolated_voxel_proofs",
    "isolated_run_proofs",
    "build_region_model",
    "solve_region",
    "prove_region",
    "prove",
    "parse_region",
    "region_voxels",
]

#: The kinds of argument, cheapest first.
KINDS = ("islands", "isolated-voxel", "isolated-run", "cp-sat-region")

#: How far a brick can reach beyond the cell it covers.
REACH = MAX_SIDE - 1



@dataclass
class Proof:
    """One argument that an island (or the shape) has no connected layout.

    ``claim`` is ``"detached"`` (in every layout some core voxel is in a component with no
    voxel outside ``region``; the island has voxels outside it), ``"split"`` (the region
    holds the whole island and no layout of it is connected; the core is then what the
    argument is about) or ``"islands"`` (the core voxels lie in different 6-connected
    islands). ``core`` and ``container`` are
    ``(k, 3) int`` voxel coordinates; ``container`` is None when it is ``region`` cut to the
    island. Two proofs of one island strand distinct components when their containers are
    disjoint, or when one component is a lonely brick and the other attachable, or when both
    are lonely bricks that no placement can cover together.
    """

    kind: str
    claim: str
    region: Box
    core: np.ndarray
    statement: str
    seconds: float = 0.0
    container: np.ndarray | None = None
    solver: dict = field(default_factory=dict)
    #: What the stranded component is known to be: "lonely-brick" (one never-attachable
    #: brick), "attachable" (bricks attached to one another), or None (unknown).
    component: str | None = None


@dataclass
class RegionAnswer:
    """CP-SAT's answer on one region model: ``status`` is ``"infeasible"`` (a proof),
    ``"feasible"`` (the core can reach outside in the relaxation) or ``"unknown"``."""

    status: str
    seconds: float
    voxels: int
    need_outside: bool
    chosen: np.ndarray | None = None  # (k, 5) rows x0, x1, y0, y1, z of chosen placements
    stats: dict = field(default_factory=dict)


@dataclass
class ProveResult:
    """Everything :func:`prove` found.

    ``components`` lists the layout's secondary components (per island, all but the
    largest) with ``voxels``, ``proven`` and the ``region`` tried last. ``layout`` is a
    connected layout of the whole shape when one turned up: the exact whole-island model's,
    or the layout examined when it is connected.
    """

    proofs: list[Proof]
    islands: int
    component_bound: int
    components: list[dict]
    layout: Layout | None
    seconds: float
    timed_out: bool = False
    #: The budget's figures (:meth:`legocp.budget.WorkBudget.record` and ``mode``:
    #: ``"work"`` or ``"wall-clock"``).
    budget: dict = field(default_factory=dict)

    @property
    def unbuildable(self) -> bool:
        return self.component_bound > 1


# ---------------------------------------------------------------------------------------
# Islands, runs and placements


def run_labels(voxels: np.ndarray) -> tuple[int, np.ndarray]:
    """Vertical runs: ``(count, labels)``, labels ``int64``, -1 on empty cells.

    A run starts at a filled voxel with nothing below; in C order z is the fastest axis, so
    numbering the starts by a cumulative sum labels each column segment at once.
    """
    v = np.asarray(voxels, dtype=bool)
    below = np.zeros_like(v)
    below[:, :, 1:] = v[:, :, :-1]
    starts = v & ~below
    labels = np.cumsum(starts.ravel()).reshape(v.shape) - 1
    labels[~v] = -1
    return int(starts.sum()), labels


def support_mask(voxels: np.ndarray) -> np.ndarray:
    """Filled voxels with a filled voxel directly above or below: the cells through which a
    brick can be attached to another."""
    v = np.asarray(voxels, dtype=bool)
    s = np.zeros_like(v)
    s[:, :, 1:] |= v[:, :, :-1]
    s[:, :, :-1] |= v[:, :, 1:]
    return v & s


def _integral(a: np.ndarray) -> np.ndarray:
    p = np.zeros((a.shape[0] + 1, a.shape[1] + 1) + a.shape[2:], dtype=np.int32)
    p[1:, 1:] = np.cumsum(np.cumsum(a, axis=0, dtype=np.int32), axis=1, dtype=np.int32)
    return p


def _window_sum(a: np.ndarray, sx: int, sy: int) -> np.ndarray:
    """Sum of ``a[x:x+sx, y:y+sy]`` per origin: shape ``(X-sx+1, Y-sy+1, ...)`` (may be
    empty)."""
    if sx > a.shape[0] or sy > a.shape[1]:
        return np.zeros((0, 0) + a.shape[2:], dtype=np.int32)
    p = _integral(a)
    return p[sx:, sy:] - p[:-sx, sy:] - p[sx:, :-sy] + p[:-sx, :-sy]


def _box_count(a: np.ndarray, wx: int, wy: int) -> np.ndarray:
    """Per cell (x, y), the sum of ``a[x-wx+1:x+1, y-wy+1:y+1]`` (clipped): how many origins
    of a ``wx`` by ``wy`` window cover the cell. Same shape as ``a``."""
    pad = np.zeros((a.shape[0] + wx - 1, a.shape[1] + wy - 1) + a.shape[2:], dtype=a.dtype)
    pad[wx - 1:, wy - 1:] = a
    return _window_sum(pad, wx, wy)


def _full_origins(windows: np.ndarray, shape) -> np.ndarray:
    out = np.zeros(shape, dtype=np.int32)
    out[:windows.shape[0], :windows.shape[1]] = windows
    return out


def _single_colour(colour):
    """:class:`legocp.colour.classes.SingleColour` of a label grid, or None."""
    if colour is None:
        return None
    from .colour.classes import SingleColour

    return SingleColour(colour)


def _colour_suffix(colour, voxels, cells, names, within: bool = False) -> str:
    """``"; " +`` the colour boundary around ``cells`` (``within``: inside them) in
    words, or "" (no colour, or no two colours meet there): part of a proof's statement
    on a coloured model (:func:`legocp.colour.classes.colour_boundary`)."""
    if colour is None:
        return ""
    from .colour.classes import boundary_sentence, colour_boundary

    text = boundary_sentence(colour_boundary(colour, voxels, cells, within=within), names)
    return f"; {text}" if text else ""


def attachable_cover(voxels: np.ndarray, colour: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where attachable placements reach: ``(cells, x_pairs, y_pairs)``.

    With ``colour`` (a label grid, :mod:`legocp.colour.labels`), only placements that
    cover one colour at most count (:class:`legocp.colour.classes.SingleColour`).

    ``cells[x, y, z]``: some legal placement covering the voxel has a cell with support
    above or below. ``x_pairs[x, y, z]``: some attachable placement covers both ``(x, y, z)``
    and ``(x+1, y, z)``; ``y_pairs`` likewise along y. All three have the grid's shape.

    Notes
    -----
    Per footprint, integral images: O(20 * cells).
    """
    v = np.asarray(voxels, dtype=bool)
    sup = support_mask(v).astype(np.int32)
    vi = v.astype(np.int32)
    cells = np.zeros(v.shape, dtype=bool)
    px = np.zeros(v.shape, dtype=bool)
    py = np.zeros(v.shape, dtype=bool)
    one = _single_colour(colour)
    for sx, sy in FOOTPRINTS:
        full = _window_sum(vi, sx, sy) == sx * sy
        if one is not None and full.size:
            full &= one.origins(sx, sy)
        if not full.any():
            continue
        att = full & (_window_sum(sup, sx, sy) > 0)
        origins = _full_origins(att, v.shape)
        cells |= _box_count(origins, sx, sy) > 0
        if sx >= 2:
            px |= _box_count(origins, sx - 1, sy) > 0
        if sy >= 2:
            py |= _box_count(origins, sx, sy - 1) > 0
    px[-1] = False
    py[:, -1] = False
    return cells & v, px, py


def _single_brick_islands(labels: np.ndarray, n: int,
                          colour: np.ndarray | None = None) -> set[int]:
    """Islands that are one flat legal rectangle (of one colour, with ``colour``):
    buildable with one brick."""
    out = set()
    for i, sl in enumerate(bounding_boxes(labels, n), start=1):
        if sl is None:
            continue
        dx, dy, dz = (s.stop - s.start for s in sl)
        if dz == 1 and dx <= MAX_SIDE and dy <= MAX_SIDE and LEGAL[dx, dy] and bool(
                (labels[sl] == i).all()):
            if colour is not None:
                from .colour.classes import single_colour_rect

                if not single_colour_rect(colour, sl[0].start, sl[1].start, sl[2].start,
                                          dx, dy):
                    continue
            out.add(i)
    return out


def _placement_union(voxels: np.ndarray, v, colour: np.ndarray | None = None) -> np.ndarray:
    """``(m, 3)`` cells of every legal all-filled placement covering voxel ``v`` (of one
    colour at most, with ``colour``)."""
    x, y, z = (int(c) for c in v)
    X, Y, _ = voxels.shape
    x0, x1 = max(0, x - REACH), min(X, x + REACH + 1)
    y0, y1 = max(0, y - REACH), min(Y, y + REACH + 1)
    layer = voxels[x0:x1, y0:y1, z].astype(np.int32)[:, :, None]
    union = np.zeros(layer.shape[:2], dtype=bool)
    one = None if colour is None else _single_colour(colour[x0:x1, y0:y1, z:z + 1])
    for sx, sy in FOOTPRINTS:
        full = _window_sum(layer, sx, sy)[:, :, 0] == sx * sy
        if one is not None and full.size:
            full &= one.origins(sx, sy)[:, :, 0]
        for ox, oy in np.argwhere(full).tolist():
            if ox <= x - x0 < ox + sx and oy <= y - y0 < oy + sy:
                union[ox:ox + sx, oy:oy + sy] = True
    cells = np.argwhere(union)
    return np.column_stack([cells[:, 0] + x0, cells[:, 1] + y0,
                            np.full(len(cells), z)]).astype(np.int64)


def isolated_voxel_proofs(voxels: np.ndarray, labels: np.ndarray | None = None,
                          n_islands: int | None = None,
                          cover: np.ndarray | None = None,
                          colour: np.ndarray | None = None, names=None) -> list[Proof]:
    """One ``isolated-voxel`` proof per voxel whose every legal placement is
    never-attachable, except in islands that are a single brick.

    The container is the union of the voxel's placements (the region its bounding box):
    the brick covering the voxel lies in it and is attached to nothing. With ``colour``
    (label grid) placements over two colours are not legal; the statement then names the
    colour boundary around the container (``names``: colour names by label).
    """
    voxels = np.asarray(voxels, dtype=bool)
    if labels is None:
        n_islands, labels = island_labels(voxels)
    if cover is None:
        cover = attachable_cover(voxels, colour)[0]
    lonely = voxels & ~cover
    if not lonely.any():
        return []
    trivial = _single_brick_islands(labels, n_islands, colour)
    sizes = np.bincount(labels.ravel(), minlength=n_islands + 1)
    proofs = []
    for v in np.argwhere(lonely):
        isl = int(labels[tuple(v)])
        if isl in trivial:
            continue
        t0 = time.perf_counter()
        union = _placement_union(voxels, v, colour)
        box = _bbox(union)
        claim = _claim_for(labels, isl, box, sizes[isl])
        proofs.append(Proof(
            kind="isolated-voxel", claim=claim, region=box, core=v[None, :].astype(np.int64),
            statement=isolated_voxel_statement(v) + _colour_suffix(colour, voxels, union,
                                                                   names),
            seconds=time.perf_counter() - t0, container=union, component="lonely-brick"))
    return proofs


def isolated_voxel_statement(v) -> str:
    """The sentence of an ``isolated-voxel`` proof of voxel ``v`` (before any colour
    boundary)."""
    return (f"every brick that can cover voxel {tuple(int(c) for c in v)} has nothing "
            f"above or below it, so it is alone in its component")


def isolated_run_proofs(voxels: np.ndarray, labels: np.ndarray | None = None,
                        n_islands: int | None = None,
                        pairs: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                        colour: np.ndarray | None = None, names=None) -> list[Proof]:
    """``isolated-run`` proofs: per island split into two or more groups of runs by the
    attachable placements, one proof per group but the largest.

    Groups made of one isolated voxel are left to :func:`isolated_voxel_proofs`. The
    container of a proof is its group: the component of any voxel of the group with support
    above or below stays inside it.
    """
    voxels = np.asarray(voxels, dtype=bool)
    if labels is None:
        n_islands, labels = island_labels(voxels)
    cover, px, py = attachable_cover(voxels, colour) if pairs is None else pairs
    n_runs, runs = run_labels(voxels)
    a = [runs[:-1][px[:-1]], runs[:, :-1][py[:, :-1]]]
    b = [runs[1:][px[:-1]], runs[:, 1:][py[:, :-1]]]
    u, w = np.concatenate(a), np.concatenate(b)
    _, group_of_run = pair_components(u, w, n_runs)
    filled = runs >= 0
    group = np.full(voxels.shape, -1, dtype=np.int64)
    group[filled] = group_of_run[runs[filled]]
    g_flat = group[filled]
    isl_flat = labels[filled]
    lonely_flat = ~cover[filled]
    n_groups = int(group_of_run.max()) + 1 if n_runs else 0
    g_size = np.bincount(g_flat, minlength=n_groups)
    g_lonely = np.bincount(g_flat, weights=lonely_flat, minlength=n_groups)
    g_island = np.zeros(n_groups, dtype=np.int64)
    g_island[g_flat] = isl_flat
    real = g_lonely < g_size  # not a single isolated voxel
    sizes = np.bincount(labels.ravel(), minlength=n_islands + 1)
    proofs = []
    coords = np.argwhere(filled)
    for isl in np.unique(g_island[real]):
        gs = np.flatnonzero(real & (g_island == isl))
        if len(gs) < 2:
            continue
        t0 = time.perf_counter()
        main = gs[np.argmax(g_size[gs])]
        for g in gs:
            if g == main:
                continue
            cells = coords[g_flat == g]
            lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
            box = _clip_box((lo[0] - REACH, hi[0] + REACH, lo[1] - REACH, hi[1] + REACH,
                             lo[2], hi[2]), voxels.shape)
            claim = _claim_for(labels, int(isl), box, sizes[isl])
            proofs.append(Proof(
                kind="isolated-run", claim=claim, region=box, core=cells.astype(np.int64),
                container=cells.astype(np.int64), component="attachable",
                statement=f"no attachable brick joins these {len(cells)} voxels to the rest "
                          f"of island {int(isl)}, so they never share its component"
                          + _colour_suffix(colour, voxels, cells, names),
                seconds=time.perf_counter() - t0))
    return proofs


def _clip_box(box, shape) -> Box:
    x0, x1, y0, y1, z0, z1 = (int(b) for b in box)
    return (max(0, x0), min(shape[0], x1), max(0, y0), min(shape[1], y1),
            max(0, z0), min(shape[2], z1))


def _claim_for(labels: np.ndarray, island: int, box: Box, island_size: int) -> str:
    x0, x1, y0, y1, z0, z1 = box
    inside = int((labels[x0:x1, y0:y1, z0:z1] == island).sum())
    return "detached" if inside < island_size else "split"


# ---------------------------------------------------------------------------------------
# The region model


@dataclass
class RegionModel:
    """A box of one island as a relaxation of the whole layout problem.

    Cells are the island's voxels in the box (``cells``, ``(n, 3)`` global coordinates).
    Placements (``rects``: ``(p, 5)`` rows ``x0, x1, y0, y1, z``, the part inside the box)
    are every legal all-filled placement that meets the box, cut to the box; ``leaves``
    marks those with a cell outside it, which join their cells to the outside node.
    ``pieces`` are the runs cut to the box; ``continues_out`` marks those whose run goes on
    above or below it. ``edges`` are horizontally adjacent cell pairs and ``edge_places``
    (CSR ``indptr``, ``indices``) the placements covering both cells of each.
    """

    box: Box
    cells: np.ndarray
    piece: np.ndarray
    n_pieces: int
    continues_out: np.ndarray
    rects: np.ndarray
    leaves: np.ndarray
    place_indptr: np.ndarray
    place_cells: np.ndarray
    edges: np.ndarray
    edge_indptr: np.ndarray
    edge_places: np.ndarray
    core_pieces: np.ndarray
    need_outside: bool

    @property
    def n_cells(self) -> int:
        return len(self.cells)


def _expand_rects(rects: np.ndarray, wx: np.ndarray, wy: np.ndarray):
    """For rects with per-row extents ``wx, wy`` (>= 0), the (row, dx, dy) of every offset."""
    area = wx * wy
    row = np.repeat(np.arange(len(rects)), area)
    start = np.cumsum(area) - area
    rank = np.arange(int(area.sum())) - start[row]
    w = np.maximum(wx[row], 1)
    return row, rank % w, rank // w


def _csr(rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(indptr, rows + 1, 1)
    return np.cumsum(indptr), cols.astype(np.int64)


def build_region_model(island: np.ndarray, box: Box, core: np.ndarray,
                       colour: np.ndarray | None = None) -> RegionModel:
    """The region model of ``box`` for the island mask ``island`` (grid-shaped ``bool``).

    With ``colour`` (label grid) the placements are those of one colour at most: the
    model is then a relaxation of the coloured problem, by the same argument.

    Soundness: take any layout of the whole shape and keep the bricks that meet the box.
    They are disjoint legal all-filled placements (so their cut parts cover each cell of
    the box at most once), and two voxels joined in the layout are joined here too: a path
    of runs maps to pieces of the box, with every run or brick that leaves the box mapped
    to the outside node. So every layout gives a solution of this model, and a model with
    no solution in which the core reaches outside proves the claim for every layout.

    Exact cover is relaxed to *packing*: a cell not covered by a chosen placement is a 1x1
    brick, which joins nothing, so a packing with the core connected extends to an exact
    cover with the core connected and the two questions have the same answer.
    """
    island = np.asarray(island, dtype=bool)
    shape = island.shape
    box = _clip_box(box, shape)
    x0, x1, y0, y1, z0, z1 = box
    bx, by, bz = x1 - x0, y1 - y0, z1 - z0
    sub = island[x0:x1, y0:y1, z0:z1]
    cells = np.argwhere(sub)
    idx = np.full(sub.shape, -1, dtype=np.int64)
    idx[sub] = np.arange(len(cells))

    # Pieces: the runs of the island cut to the box.
    n_pieces, piece_grid = run_labels(sub)
    piece = piece_grid[sub]
    below = np.zeros(n_pieces, dtype=bool)
    above = np.zeros(n_pieces, dtype=bool)
    if z0 > 0:
        bottom = sub[:, :, 0] & island[x0:x1, y0:y1, z0 - 1]
        below[piece_grid[:, :, 0][bottom]] = True
    if z1 < shape[2]:
        top = sub[:, :, -1] & island[x0:x1, y0:y1, z1]
        above[piece_grid[:, :, -1][top]] = True
    continues_out = below | above

    # Placements meeting the box, on the island padded by REACH around the box.
    ext = np.zeros((bx + 2 * REACH, by + 2 * REACH, bz), dtype=np.int32)
    gx0, gx1 = max(0, x0 - REACH), min(shape[0], x1 + REACH)
    gy0, gy1 = max(0, y0 - REACH), min(shape[1], y1 + REACH)
    ext[gx0 - x0 + REACH:gx1 - x0 + REACH, gy0 - y0 + REACH:gy1 - y0 + REACH] = \
        island[gx0:gx1, gy0:gy1, z0:z1]
    one = None
    if colour is not None:
        colour = np.asarray(colour)
        masks = colour.dtype == np.uint64  # allowed-colour masks: all ones is "any colour"
        ext_colour = np.full(ext.shape, np.uint64(0xFFFFFFFFFFFFFFFF) if masks else -1,
                             dtype=np.uint64 if masks else np.int32)
        ext_colour[gx0 - x0 + REACH:gx1 - x0 + REACH, gy0 - y0 + REACH:gy1 - y0 + REACH] = \
            np.asarray(colour)[gx0:gx1, gy0:gy1, z0:z1]
        one = _single_colour(ext_colour)
    rows = []
    for sx, sy in FOOTPRINTS:
        if sx * sy == 1:
            continue  # a 1x1 inside the box joins nothing
        full = _window_sum(ext, sx, sy) == sx * sy
        if one is not None and full.size:
            full &= one.origins(sx, sy)
        # origins whose rectangle meets the box: local x in [1 - sx, bx - 1]
        win = full[REACH - sx + 1:REACH + bx, REACH - sy + 1:REACH + by]
        i, j, z = np.nonzero(win)
        if not len(i):
            continue
        lx, ly = i - sx + 1, j - sy + 1
        cx0, cx1 = np.maximum(lx, 0), np.minimum(lx + sx, bx)
        cy0, cy1 = np.maximum(ly, 0), np.minimum(ly + sy, by)
        leaves = (cx1 - cx0) * (cy1 - cy0) < sx * sy
        rows.append(np.column_stack([cx0, cx1, cy0, cy1, z, leaves]))
    rects = np.unique(np.concatenate(rows), axis=0) if rows else np.zeros((0, 6), np.int64)
    # A cut part reachable both by a leaving placement and by one inside is dominated by the
    # leaving one; np.unique sorted rows so the two variants are adjacent.
    same_next = np.zeros(len(rects), dtype=bool)
    if len(rects) > 1:
        same_next[:-1] = np.all(rects[:-1, :5] == rects[1:, :5], axis=1)
    rects = rects[~same_next]
    leaves = rects[:, 5].astype(bool)
    rects = rects[:, :5].astype(np.int64)

    wx, wy = rects[:, 1] - rects[:, 0], rects[:, 3] - rects[:, 2]
    row, dx, dy = _expand_rects(rects, wx, wy)
    pc = idx[rects[row, 0] + dx, rects[row, 2] + dy, rects[row, 4]]
    place_indptr, place_cells = _csr(row, pc, len(rects))

    # Edges: horizontally adjacent cell pairs, and the placements covering both.
    ex = np.full((max(bx - 1, 0), by, bz), -1, dtype=np.int64)
    ey = np.full((bx, max(by - 1, 0), bz), -1, dtype=np.int64)
    mx = sub[:-1] & sub[1:]
    my = sub[:, :-1] & sub[:, 1:]
    nx = int(mx.sum())
    ex[mx] = np.arange(nx)
    ey[my] = nx + np.arange(int(my.sum()))
    edges = np.concatenate([
        np.column_stack([idx[:-1][mx], idx[1:][mx]]),
        np.column_stack([idx[:, :-1][my], idx[:, 1:][my]]),
    ]).astype(np.int64).reshape(-1, 2)
    er, ec = [], []
    for grid, wxx, wyy, sx_ in ((ex, np.maximum(wx - 1, 0), wy, 1),
                                (ey, wx, np.maximum(wy - 1, 0), 0)):
        row, dx, dy = _expand_rects(rects, wxx, wyy)
        if len(row):
            er.append(grid[rects[row, 0] + dx, rects[row, 2] + dy, rects[row, 4]])
            ec.append(row)
    er_a = np.concatenate(er) if er else np.zeros(0, np.int64)
    ec_a = np.concatenate(ec) if ec else np.zeros(0, np.int64)
    edge_indptr, edge_places = _csr(er_a, ec_a, len(edges))

    core = np.asarray(core, dtype=np.int64).reshape(-1, 3)
    local = core - np.array([x0, y0, z0])
    ok = np.all((local >= 0) & (local < np.array([bx, by, bz])), axis=1)
    local = local[ok]
    ci = idx[local[:, 0], local[:, 1], local[:, 2]] if len(local) else np.zeros(0, np.int64)
    core_pieces = np.unique(piece[ci[ci >= 0]])
    need_outside = int(island.sum()) > len(cells)
    return RegionModel(box=box, cells=cells + np.array([x0, y0, z0]), piece=piece,
                       n_pieces=n_pieces, continues_out=continues_out,
                       rects=rects + np.array([x0, x0, y0, y0, z0]), leaves=leaves,
                       place_indptr=place_indptr, place_cells=place_cells, edges=edges,
                       edge_indptr=edge_indptr, edge_places=edge_places,
                       core_pieces=core_pieces, need_outside=need_outside)


def solve_region(model: RegionModel, time_limit: float = 10.0, workers: int = 1,
                 seed: int = 0, det_limit: float | None = None) -> RegionAnswer:
    """Can every core piece reach the outside node (or, when the box holds the whole
    island, one another) in some packing of the region model?

    ``time_limit`` is CP-SAT's limit in seconds of the clock, or with ``det_limit`` in
    its deterministic seconds (no clock: with one worker the same model and seed give
    the same answer and statistics whatever the machine's load; the statistics then
    hold ``det_time`` and ``lp_iterations`` instead of ``wall_time``).

    Connectivity is a single-commodity flow: the root (the outside node, or the first
    core piece) sends one unit to every other core piece, through edges whose two cells
    share a chosen placement, and through the outside node into pieces whose run leaves
    the box or that a chosen leaving placement covers.
    """
    from .cpsat import cp_model, new_solver, run_solver  # Ctrl-C stops a solve

    t0 = time.perf_counter()
    m = model
    n_cells = m.n_cells
    demand = m.core_pieces.astype(np.int64)
    root = -1
    if not m.need_outside:
        if len(demand) <= 1:
            return RegionAnswer("feasible", time.perf_counter() - t0, n_cells, False,
                                np.zeros((0, 5), np.int64))
        root, demand = int(demand[0]), demand[1:]
    elif len(demand) == 0:
        return RegionAnswer("feasible", time.perf_counter() - t0, n_cells, True,
                            np.zeros((0, 5), np.int64))
    big = len(demand)
    cp = cp_model.CpModel()
    x = [cp.new_bool_var(f"p{i}") for i in range(len(m.rects))]

    # Each cell in at most one chosen placement.
    pr = np.repeat(np.arange(len(m.rects)), np.diff(m.place_indptr))
    cell_indptr, cell_places = _csr(m.place_cells, pr, n_cells)
    for c in range(n_cells):
        ps = cell_places[cell_indptr[c]:cell_indptr[c + 1]]
        if len(ps) > 1:
            cp.add_at_most_one(x[p] for p in ps)

    inflow: list[list] = [[] for _ in range(m.n_pieces)]
    touching: list[list] = [[] for _ in range(m.n_pieces)]
    for c in range(n_cells):
        r = m.piece[c]
        touching[r].extend(cell_places[cell_indptr[c]:cell_indptr[c + 1]].tolist())
    for e, (a, b) in enumerate(m.edges):
        ps = m.edge_places[m.edge_indptr[e]:m.edge_indptr[e + 1]]
        if not len(ps):
            continue
        f = cp.new_int_var(-big, big, f"f{e}")
        used = sum(x[p] for p in ps)
        cp.add(f <= big * used)
        cp.add(f >= -big * used)
        inflow[m.piece[b]].append(f)
        inflow[m.piece[a]].append(-f)
    if m.need_outside:
        leaving = set(np.flatnonzero(m.leaves).tolist())
        for r in range(m.n_pieces):
            if m.continues_out[r]:
                inflow[r].append(cp.new_int_var(0, big, f"s{r}"))
                continue
            out_ps = [p for p in touching[r] if p in leaving]
            if out_ps:
                s = cp.new_int_var(0, big, f"s{r}")
                cp.add(s <= big * sum(x[p] for p in out_ps))
                inflow[r].append(s)
    need = np.zeros(m.n_pieces, dtype=np.int64)
    need[demand] = 1
    for r in range(m.n_pieces):
        if r == root:
            continue
        cp.add(sum(inflow[r]) == int(need[r]))
        if need[r] and not (m.need_outside and m.continues_out[r]):
            # Redundant but strong: a piece that must be reached has a chosen placement.
            if not touching[r]:
                return RegionAnswer("infeasible", time.perf_counter() - t0, n_cells,
                                    m.need_outside, stats={"trivial": True})
            cp.add_bool_or([x[p] for p in touching[r]])

    solver = new_solver()
    if det_limit is None:
        solver.parameters.max_time_in_seconds = max(0.01, float(time_limit))
    else:
        solver.parameters.max_deterministic_time = max(0.001, float(det_limit))
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = int(seed)
    status = run_solver(solver, cp)
    name = solver.status_name(status)
    stats = {"status": name, "placements": len(m.rects), "cells": n_cells,
             "pieces": m.n_pieces,
             **({"wall_time": round(solver.wall_time, 4)} if det_limit is None else
                {"det_time": round(solver.deterministic_time, 4),
                 "lp_iterations": int(solver.response_proto.num_lp_iterations)}),
             "conflicts": int(solver.num_conflicts), "branches": int(solver.num_branches)}
    chosen = None
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        out = "feasible"
        chosen = m.rects[[i for i in range(len(x)) if solver.boolean_value(x[i])]]
    elif status == cp_model.INFEASIBLE:
        out = "infeasible"
    else:
        out = "unknown"
    return RegionAnswer(out, time.perf_counter() - t0, n_cells, m.need_outside, chosen,
                        stats)


def prove_region(voxels: np.ndarray, box: Box, core: np.ndarray, *,
                 labels: np.ndarray | None = None, time_limit: float = 10.0,
                 workers: int = 1, colour: np.ndarray | None = None
                 ) -> tuple[RegionAnswer, RegionModel]:
    """Build and solve the region model of ``box`` in the island of ``core[0]``."""
    if labels is None:
        labels = island_labels(voxels)[1]
    core = np.asarray(core, dtype=np.int64).reshape(-1, 3)
    isl = int(labels[tuple(core[0])])
    if isl <= 0:
        raise ValueError(f"core voxel {tuple(core[0])} is not filled")
    model = build_region_model(labels == isl, box, core, colour)
    return solve_region(model, time_limit=time_limit, workers=workers), model


# ---------------------------------------------------------------------------------------
# The driver


def _grow(box: Box, by: int, shape) -> Box:
    x0, x1, y0, y1, z0, z1 = box
    return _clip_box((x0 - by, x1 + by, y0 - by, y1 + by, z0 - by, z1 + by), shape)


def _bbox(cells: np.ndarray) -> Box:
    lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
    return (int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1]), int(lo[2]), int(hi[2]))


def parse_region(text: str, shape=None) -> Box:
    """``"x0:x1,y0:y1,z0:z1"`` (half-open, any bound may be empty) as a box.

    >>> parse_region("0:4,2:5,:3", (10, 10, 10))
    (0, 4, 2, 5, 0, 3)
    """
    parts = text.split(",")
    if len(parts) != 3 or any(p.count(":") != 1 for p in parts):
        raise ValueError(f"region {text!r} is not of the form x0:x1,y0:y1,z0:z1")
    out = []
    for axis, p in enumerate(parts):
        lo, hi = p.split(":")
        try:
            a = int(lo) if lo.strip() else 0
            b = int(hi) if hi.strip() else (shape[axis] if shape else None)
        except ValueError:
            raise ValueError(f"region {text!r}: bounds must be integers") from None
        if b is None:
            raise ValueError(f"region {text!r}: upper bound needed")
        if shape is not None:
            a, b = max(0, a), min(shape[axis], b)
        if b <= a:
            raise ValueError(f"region {text!r}: empty along axis {'xyz'[axis]}")
        out.extend([a, b])
    return tuple(out)  # type: ignore[return-value]


def _explaining(cells: np.ndarray, proofs: Iterable[Proof]) -> Proof | None:
    """A proof (other than ``islands``) whose core meets ``cells``: it already strands
    voxels of this component in every layout."""
    key = set(map(tuple, np.asarray(cells).tolist()))
    for p in proofs:
        if p.kind != "islands" and any(tuple(c) in key for c in p.core.tolist()):
            return p
    return None


def prove(voxels: np.ndarray, layout: Layout | None = None, regions: Iterable[Box] = (),
          *, time_limit: float = 60.0, region_time_limit: float = 5.0, margin: int = 2,
          grow: int = 2, max_region_voxels: int = 1500, exact_island_voxels: int = 200,
          workers: int = 1, seed: int = 0,
          progress: Callable[[str], None] | None = None,
          colour: np.ndarray | None = None, colour_names=None,
          wall_clock: bool = False) -> ProveResult:
    """Look for proofs that ``voxels`` has no connected layout.

    Cheap arguments first (islands, isolated voxels, isolated runs). Islands of at most
    ``exact_island_voxels`` voxels are then decided whole by the exact model (a region
    holding the whole island). Then CP-SAT on boxes: each of ``regions`` (core: the
    island's voxels in the box), and a box around each secondary component (per island,
    all but the largest) of ``layout`` (default: the OP warm start, computed only when some
    island is too big to decide whole). A box starts at the component's bounding box plus
    ``margin``. The core is every voxel of the box (then, once that is proven, the
    component alone for a sharper statement); when the relaxation lets the core reach
    outside, the box grows by ``grow`` a side, up to ``max_region_voxels`` voxels or the
    whole island (where the model is exact, and a solution is a connected layout of the
    island).

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    layout : Layout, optional
        A layout of ``voxels`` whose detached components are to be explained.
    regions : iterable of (x0, x1, y0, y1, z0, z1)
        Boxes to examine as well.
    time_limit : float
        Seconds for the whole search; each CP-SAT call gets at most ``region_time_limit``.
        By default seconds of *work* (:class:`legocp.budget.WorkBudget`): every region
        solve stops on CP-SAT's deterministic time (``region_time_limit`` x
        :data:`legocp.budget.DET_PER_SECOND`, never more than the work left) and is
        charged by it and by its placements, so the same input and seed give the same
        proofs, certificate and figures whatever the machine's load; a solve that
        reaches its limit answers "unknown" by the work done, not by the clock. With
        ``wall_clock``, seconds of the clock (``--time-limit``).
    colour : (X, Y, Z) int, optional
        Colour classes (:mod:`legocp.colour.labels`: a visible voxel's class is fixed, -1
        any colour): every argument then counts only placements of one colour, so the
        bound is over coloured layouts, and the statements name the colour boundary that
        strands a component (``colour_names``: a name per class, for the sentences).

    Returns
    -------
    ProveResult
    """
    t_start = time.perf_counter()
    meter = _Meter(float(time_limit), wall_clock)
    voxels = check_voxels(voxels)
    regions = list(regions)
    n_isl, labels = island_labels(voxels)
    sizes = np.bincount(labels.ravel(), minlength=n_isl + 1)
    proofs: list[Proof] = []
    if n_isl > 1:
        seeds = np.array([np.argwhere(labels == i)[0] for i in range(1, n_isl + 1)])
        proofs.append(Proof(kind="islands", claim="islands",
                            region=(0, voxels.shape[0], 0, voxels.shape[1], 0,
                                    voxels.shape[2]),
                            core=seeds.astype(np.int64),
                            statement=f"the shape has {n_isl} separate 6-connected islands "
                                      f"of voxels, and no brick spans two"))
    if progress:
        progress("cheap arguments")
    pairs = attachable_cover(voxels, colour)
    proofs += isolated_voxel_proofs(voxels, labels, n_isl, pairs[0], colour, colour_names)
    proofs += isolated_run_proofs(voxels, labels, n_isl, pairs, colour, colour_names)
    if not wall_clock:  # work: the cheap arguments charge none (a few passes over the grid)
        for p in proofs:
            p.seconds = 0.0
    cheap_islands = {int(labels[tuple(p.core[0])]) for p in proofs if p.kind != "islands"}
    search = _BoxSearch(voxels, labels, sizes, proofs, meter, region_time_limit, grow,
                        max_region_voxels, workers, seed, progress, colour, colour_names)

    # Small islands: the exact question, whole.
    boxes = bounding_boxes(labels, int(labels.max(initial=0)))
    for isl in range(1, n_isl + 1):
        if sizes[isl] <= exact_island_voxels and isl not in cheap_islands:
            sl = boxes[isl - 1]
            box = tuple(int(v) for s in sl for v in (s.start, s.stop))
            search.run(box, region_voxels(labels, isl, box), None)

    # Explicit boxes, then the secondary components of a layout.
    for box in regions:
        box = _clip_box(box, voxels.shape)
        sub = labels[box[0]:box[1], box[2]:box[3], box[4]:box[5]]
        for isl in np.unique(sub[sub > 0]):
            search.run(box, region_voxels(labels, int(isl), box), None)
    components: list[dict] = []
    big = [i for i in range(1, n_isl + 1) if i not in search.exact and i not in
           search.decided]
    if layout is None and not regions and big:
        from .warm import WARM_STARTS

        layout = WARM_STARTS["op"](voxels, seed=seed,
                                   **({} if colour is None else {"labels": colour}))
    if layout is not None:
        for comp in _secondary_components(voxels, layout, labels):
            isl = int(labels[tuple(comp[0])])
            entry = {"voxels": len(comp), "island": isl, "proven": False, "kind": None,
                     "region": None, "seconds": 0.0}
            components.append(entry)
            why = _explaining(comp, proofs)
            if why is not None:
                entry["proven"], entry["kind"] = True, why.kind
                entry["statement"] = why.statement
            elif isl not in search.exact:
                search.run(_grow(_bbox(comp), margin, voxels.shape), comp, entry)

    from .bounds import component_lower_bound

    bound = component_lower_bound(voxels, proofs, labels=labels)
    found = None
    if n_isl == 1 and 1 in search.exact and bound == 1:
        found = _layout_from_packing(voxels, search.exact[1])
    elif n_isl == 1 and layout is not None and not components:
        found = layout  # the given (or OP) layout is connected
    return ProveResult(proofs=proofs, islands=n_isl, component_bound=bound,
                       components=components, layout=found,
                       seconds=time.perf_counter() - t_start, timed_out=search.timed_out,
                       budget=meter.record())


#: A work budget's cap on this process's CPU seconds, as a multiple of the budget (plus
#: 5 s): it ends only a runaway search, and says so (``wall_capped``), as
#: :mod:`legocp.certify`'s does.
CPU_CAP = 30.0


class _Meter:
    """What :func:`prove`'s region solves spend: work (a :class:`legocp.budget.WorkBudget`
    charged by each solve's deterministic time, LP iterations and placements,
    ``RATES["region"]``) or,
    with ``wall_clock``, the clock. ``spent()`` is what a proof or component records as
    its ``seconds``: work seconds, or the clock's."""

    def __init__(self, seconds: float, wall_clock: bool):
        from .budget import WorkBudget

        self.seconds, self.wall_clock = seconds, wall_clock
        self.t0 = time.perf_counter()
        self.work = None if wall_clock else WorkBudget(
            seconds, wall=CPU_CAP * seconds + 5.0, cpu_cap=True)

    def spent(self) -> float:
        if self.work is None:
            return time.perf_counter() - self.t0
        return self.work.used

    def left(self) -> float:
        if self.work is None:
            return self.seconds - (time.perf_counter() - self.t0)
        return self.work.left()

    def solve(self, model: RegionModel, limit: float, workers: int, seed: int
              ) -> RegionAnswer:
        """:func:`solve_region` within ``limit`` seconds and what is left."""
        if self.work is None:
            return solve_region(model, min(limit, max(self.left(), 0.01)), workers, seed)
        from .budget import REGION_DET_PER_SECOND as per_second
        from .budget import cpsat_det_limit

        ans = solve_region(model, workers=workers, seed=seed,
                           det_limit=cpsat_det_limit(self.work, limit * per_second,
                                                     per_second))
        self.work.charge("region", det_time=ans.stats.get("det_time", 0.0),
                         lp_iterations=ans.stats.get("lp_iterations", 0),
                         placements=len(model.rects), solves=1)
        return ans

    def record(self) -> dict:
        if self.work is None:
            return {"mode": "wall-clock", "seconds": round(self.seconds, 4)}
        return {"mode": "work", **self.work.record()}


class _BoxSearch:
    """The region loop of :func:`prove`: solve a box, widen the core, grow the box."""

    def __init__(self, voxels, labels, sizes, proofs, meter, region_time_limit, grow,
                 max_region_voxels, workers, seed, progress, colour=None, colour_names=None):
        self.voxels, self.labels, self.sizes, self.proofs = voxels, labels, sizes, proofs
        self.meter, self.region_time_limit = meter, region_time_limit
        self.grow, self.max_region_voxels = grow, max_region_voxels
        self.workers, self.seed, self.progress = workers, seed, progress
        self.exact: dict[int, np.ndarray] = {}  # island -> packing of a connected layout
        self.decided: set[int] = set()           # islands proven split whole
        self.timed_out = False
        self.colour, self.colour_names = colour, colour_names

    def run(self, box: Box, core: np.ndarray, entry: dict | None) -> None:
        labels, shape = self.labels, self.voxels.shape
        isl = int(labels[tuple(core[0])])
        if isl in self.exact or isl in self.decided:
            return
        island = labels == isl
        meter = self.meter
        t0 = meter.spent()
        while True:
            if meter.left() <= 0:
                self.timed_out = True
                break
            if self.progress:
                self.progress(f"region {box}: {len(core)} core voxels")
            # Every voxel of the box as the core first: the easiest claim to prove (a
            # superset of the component's), and the relaxation's answer for the component
            # when feasible. When it is proven, the component alone is tried briefly, for
            # the sharper statement.
            full = region_voxels(labels, isl, box)
            model = build_region_model(island, box, full, self.colour)
            ans = meter.solve(model, self.region_time_limit, self.workers, self.seed)
            done = ans.status == "infeasible" or (ans.status == "feasible"
                                                  and not model.need_outside)
            if ans.status == "infeasible":
                cs, stats = full, ans.stats
                if model.need_outside and len(core) < len(full):
                    sharp = build_region_model(island, box, core, self.colour)
                    a2 = meter.solve(sharp, min(1.0, self.region_time_limit), self.workers,
                                     self.seed)
                    if a2.status == "infeasible":
                        cs, stats = core, a2.stats
                claim = "detached" if model.need_outside else "split"
                self.proofs.append(Proof(
                    kind="cp-sat-region", claim=claim, region=model.box,
                    core=np.asarray(cs, dtype=np.int64),
                    statement=_region_statement(claim, len(cs), model.box)
                    + _colour_suffix(self.colour, self.voxels,
                                     region_voxels(labels, isl, model.box),
                                     self.colour_names, within=claim == "split"),
                    seconds=meter.spent() - t0, solver=stats))
                if claim == "split":
                    self.decided.add(isl)
                if entry is not None:
                    entry["proven"], entry["kind"] = True, "cp-sat-region"
                    entry["statement"] = self.proofs[-1].statement
            elif ans.status == "feasible" and not model.need_outside:
                self.exact[isl] = ans.chosen  # exact model: the island is buildable
            elif ans.status == "unknown" and meter.left() <= 0:
                self.timed_out = True
            if entry is not None:
                entry["region"] = list(box)
                entry["seconds"] = round(meter.spent() - t0, 4)
            if done or ans.status == "unknown":
                break  # a bigger box would be harder still
            bigger = _grow(box, self.grow, shape)
            if bigger == box or int((labels[bigger[0]:bigger[1], bigger[2]:bigger[3],
                                            bigger[4]:bigger[5]] == isl).sum()) > \
                    self.max_region_voxels:
                break
            box = bigger


def _region_statement(claim: str, n_core: int, box: Box) -> str:
    x0, x1, y0, y1, z0, z1 = box
    where = f"[{x0}:{x1}, {y0}:{y1}, {z0}:{z1}]"
    if claim == "detached":
        return (f"no layout connects all {n_core} core voxels to the voxels outside the box "
                f"{where}: some core voxel's component never leaves the box")
    return f"no layout of the island (inside the box {where}) connects its {n_core} voxels"


def _secondary_components(voxels: np.ndarray, layout: Layout,
                          labels: np.ndarray) -> list[np.ndarray]:
    """Voxels of each component of ``layout`` that is not the largest of its island."""
    from .graphs import components

    n, lab = components(layout)
    if n <= 1:
        return []
    owner = layout.owner
    comp = np.full(voxels.shape, -1, dtype=np.int64)
    comp[owner >= 0] = lab[owner[owner >= 0]]
    filled = comp >= 0
    c_flat, i_flat = comp[filled], labels[filled]
    size = np.bincount(c_flat, minlength=n)
    isl_of = np.zeros(n, dtype=np.int64)
    isl_of[c_flat] = i_flat
    coords = np.argwhere(filled)
    out = []
    for isl in np.unique(isl_of):
        cs = np.flatnonzero(isl_of == isl)
        main = cs[np.argmax(size[cs])]
        for c in sorted(cs, key=lambda c: size[c]):
            if c != main:
                out.append(coords[c_flat == c])
    return out


def _layout_from_packing(voxels: np.ndarray, chosen: np.ndarray) -> Layout:
    """Chosen placements (``x0, x1, y0, y1, z`` rows) plus 1x1 bricks elsewhere."""
    rows = [[r[0], r[2], r[4], r[1] - r[0], r[3] - r[2]] for r in np.asarray(chosen).tolist()]
    covered = np.zeros(voxels.shape, dtype=bool)
    for x, y, z, sx, sy in rows:
        covered[x:x + sx, y:y + sy, z] = True
    rows += [[x, y, z, 1, 1] for x, y, z in np.argwhere(voxels & ~covered).tolist()]
    return Layout.from_bricks(voxels.shape, np.asarray(rows, dtype=np.int64).reshape(-1, 5))
