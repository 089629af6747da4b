"""An independent exact model of the minimum connected brick layout, for tiny shapes.

The tests hold legocp's exact engine and bounds against this module, which shares no code
with legocp's solver: it imports nothing from ``legocp`` and writes down the problem from
its definition (README, "What a layout is"; ``legocp.layout.validate_layout``,
``legocp.graphs``):

* a *placement* is a brick of one of the 11 sizes (either orientation) in one layer whose
  cells are all filled voxels;
* a *layout* chooses placements that cover every filled voxel exactly once;
* two bricks are *attached* when they lie in adjacent layers and their footprints share a
  cell (a stud); a layout is *connected* when every 6-connected island of voxels is one
  component of the attachment graph (no brick attaches across islands, so this is the
  fewest components any layout has).

Two solvers of it:

:func:`mip_optimum`
    a HiGHS MIP, island by island: a binary per placement, an exact-cover row per voxel,
    and connectivity as a single-commodity flow. A source feeds the placements that cover
    a fixed root voxel of the island (exactly one of them is chosen); every chosen
    placement consumes one unit; flow runs in both directions between attached placements,
    and only between chosen ones (capacity ``N x_p`` and ``N x_q``, ``N`` the island's
    voxels, which bounds its bricks). A feasible flow exists exactly when every chosen
    placement is reachable from the root's placement through chosen placements, that is,
    when the chosen bricks form one component. ``connected=False`` drops the flow: the
    minimum exact cover, the optimum every per-layer bound must stay under.
:func:`brute_force_optimum`
    enumerates every exact cover (always extending the first uncovered voxel, so each
    cover is met once) and counts components with a union-find: a check of the MIP on
    shapes of a dozen voxels.

:func:`fewest_components` (the MIP with a root allowed at every placement, each root
costing more than all bricks together) is the optimum legocp certifies where no layout
is connected: the fewest components, then the fewest bricks with that many.

The solvers return a :class:`Reference`: the optimum (None when no layout meets the rule) and
the rows ``(x, y, z, sx, sy)`` of one optimal layout.

>>> import numpy as np
>>> vox = np.ones((2, 2, 2), dtype=bool)
>>> mip_optimum(vox).bricks, brute_force_optimum(vox).bricks
(2, 2)
>>> flat_l = np.zeros((2, 2, 1), dtype=bool); flat_l[0, :, 0] = flat_l[1, 0, 0] = True
>>> mip_optimum(flat_l).bricks, mip_optimum(flat_l, connected=False).bricks
(None, 2)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SIZES", "MAX_NODES", "ReferenceUndecided", "Reference", "placements", "islands", "components", "mip_optimum",
           "fewest_components", "brute_force_optimum"]

#: The 11 bricks as (short side, long side): 1x1, 1x2, 1x3, 1x4, 1x6, 1x8, 2x2, 2x3, 2x4,
#: 2x6, 2x8 (written out here, not taken from legocp.bricks; a test compares the two).
SIZES = ((1, 1), (1, 2), (1, 3), (1, 4), (1, 6), (1, 8), (2, 2), (2, 3), (2, 4), (2, 6),
         (2, 8))
_FOOTPRINTS = sorted({fp for a, b in SIZES for fp in ((a, b), (b, a))})


#: The branch-and-bound nodes a MIP may take before :class:`ReferenceUndecided` (a count,
#: so that what the reference decides does not depend on the machine's load).
MAX_NODES = 20_000


class ReferenceUndecided(RuntimeError):
    """The MIP stopped at its node or time limit: no answer, not a wrong one."""


@dataclass
class Reference:
    """An optimum: ``bricks`` (None: no layout meets the rule) and one optimal layout's
    ``rows``; ``islands``: the shape's 6-connected islands."""

    bricks: int | None
    rows: list[tuple[int, int, int, int, int]]
    islands: int


def placements(vox: np.ndarray) -> list[tuple[int, int, int, int, int]]:
    """Every placement ``(x, y, z, sx, sy)`` whose cells are all filled."""
    X, Y, Z = vox.shape
    out = []
    for z in range(Z):
        for sx, sy in _FOOTPRINTS:
            for x in range(X - sx + 1):
                for y in range(Y - sy + 1):
                    if vox[x:x + sx, y:y + sy, z].all():
                        out.append((x, y, z, sx, sy))
    return out


def _cells(p) -> list[tuple[int, int, int]]:
    x, y, z, sx, sy = p
    return [(x + i, y + j, z) for i in range(sx) for j in range(sy)]


def _attached(p, q) -> bool:
    """Adjacent layers and overlapping footprints."""
    if abs(p[2] - q[2]) != 1:
        return False
    return (p[0] < q[0] + q[3] and q[0] < p[0] + p[3]
            and p[1] < q[1] + q[4] and q[1] < p[1] + p[4])


def islands(vox: np.ndarray) -> list[list[tuple[int, int, int]]]:
    """The 6-connected islands of filled voxels, each a list of cells (breadth first)."""
    seen = np.zeros(vox.shape, dtype=bool)
    out = []
    for start in zip(*np.nonzero(vox)):
        start = tuple(int(c) for c in start)
        if seen[start]:
            continue
        seen[start] = True
        island, queue = [], [start]
        while queue:
            c = queue.pop()
            island.append(c)
            for axis in range(3):
                for step in (-1, 1):
                    n = list(c)
                    n[axis] += step
                    n = tuple(n)
                    if 0 <= n[axis] < vox.shape[axis] and vox[n] and not seen[n]:
                        seen[n] = True
                        queue.append(n)
        out.append(sorted(island))
    return out


def components(rows) -> int:
    """Components of the attachment graph of ``rows`` (a union-find over pairs)."""
    rows = list(rows)
    parent = list(range(len(rows)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(len(rows)):
        for j in range(i + 1, len(rows)):
            if _attached(rows[i], rows[j]):
                parent[find(i)] = find(j)
    return len({find(i) for i in range(len(rows))})


def _island_mip(vox: np.ndarray, cells, connected: bool, time_limit: float,
                any_root: bool = False, max_nodes: int = MAX_NODES):
    """The optimum of one island: ``(bricks or None, rows)``. ``any_root``: every chosen
    placement may be a root (a source arc each, and a cost of ``N + 1`` per root used):
    the fewest components, then the fewest bricks, ``(bricks, rows)`` of that optimum."""
    import highspy

    mask = np.zeros(vox.shape, dtype=bool)
    for c in cells:
        mask[c] = True
    pls = placements(mask)
    index = {c: i for i, c in enumerate(cells)}
    n_pl, n = len(pls), len(cells)
    whole = [p for p in pls if len(_cells(p)) == n]
    if whole:  # one brick is the island: the optimum whatever the rule
        return 1, whole[:1]
    pairs = ([(i, j) for i in range(n_pl) for j in range(n_pl) if _attached(pls[i], pls[j])]
             if connected else [])  # both directions: an arc each
    roots = ([] if not connected else list(range(n_pl)) if any_root
             else [i for i, p in enumerate(pls) if cells[0] in _cells(p)])
    # columns: x_p (binary), then one flow per arc, then one per source arc, then (with
    # any_root) r_p, the binary "p is a root"
    n_cols = n_pl + len(pairs) + len(roots) + (n_pl if any_root else 0)
    cost = np.zeros(n_cols)
    cost[:n_pl] = 1.0
    upper = np.full(n_cols, float(n))
    upper[:n_pl] = 1.0
    root_col = n_pl + len(pairs) + len(roots)  # the first r_p
    if any_root:
        cost[root_col:] = float(n + 1)
        upper[root_col:] = 1.0
    rows_lo, rows_hi, entries = [], [], []

    def row(lo, hi, coeffs):
        rows_lo.append(lo)
        rows_hi.append(hi)
        entries.append(coeffs)

    cover = [[] for _ in range(n)]
    for i, p in enumerate(pls):
        for c in _cells(p):
            cover[index[c]].append(i)
    for pl_list in cover:  # every voxel exactly once
        row(1.0, 1.0, [(i, 1.0) for i in pl_list])
    if connected:
        flow_in = [[] for _ in range(n_pl)]
        flow_out = [[] for _ in range(n_pl)]
        for a, (i, j) in enumerate(pairs):
            col = n_pl + a
            flow_out[i].append(col)
            flow_in[j].append(col)
            row(-highspy.kHighsInf, 0.0, [(col, 1.0), (i, -float(n))])  # only from chosen
            row(-highspy.kHighsInf, 0.0, [(col, 1.0), (j, -float(n))])  # only to chosen
        for k, i in enumerate(roots):
            col = n_pl + len(pairs) + k
            flow_in[i].append(col)
            # a source arc carries flow only into a chosen placement (and a root)
            row(-highspy.kHighsInf, 0.0, [(col, 1.0), (i, -float(n))])
            if any_root:
                row(-highspy.kHighsInf, 0.0, [(col, 1.0), (root_col + i, -float(n))])
        for i in range(n_pl):  # in - out = x_i: each chosen placement keeps one unit
            row(0.0, 0.0, [(c, 1.0) for c in flow_in[i]] + [(c, -1.0) for c in flow_out[i]]
                + [(i, -1.0)])
        if not any_root:
            # no one brick is the island, so in a connected layout every chosen brick
            # has a chosen neighbour (implied by the flow; it tightens the relaxation)
            neighbours = [[] for _ in range(n_pl)]
            for i, j in pairs:
                neighbours[i].append(j)
            for i in range(n_pl):
                row(0.0, highspy.kHighsInf, [(j, 1.0) for j in neighbours[i]] + [(i, -1.0)])
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("mip_max_nodes", int(max_nodes))
    h.addCols(n_cols, cost, np.zeros(n_cols), upper, 0, np.zeros(0, np.int32),
              np.zeros(0, np.int32), np.zeros(0))
    starts, idx, val = [], [], []
    for coeffs in entries:
        starts.append(len(idx))
        idx += [c for c, _ in coeffs]
        val += [v for _, v in coeffs]
    h.addRows(len(entries), np.array(rows_lo), np.array(rows_hi), len(idx),
              np.array(starts, np.int32), np.array(idx, np.int32), np.array(val))
    binary = np.r_[np.arange(n_pl), np.arange(root_col, n_cols) if any_root else []]
    h.changeColsIntegrality(len(binary), binary.astype(np.int32),
                            np.array([highspy.HighsVarType.kInteger] * len(binary)))
    h.run()
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible:
        return None, []
    if status != highspy.HighsModelStatus.kOptimal:
        raise ReferenceUndecided(f"HiGHS stopped with {h.modelStatusToString(status)}")
    x = np.asarray(h.getSolution().col_value[:n_pl])
    chosen = [pls[i] for i in range(n_pl) if x[i] > 0.5]
    return len(chosen), chosen


def mip_optimum(vox: np.ndarray, connected: bool = True,
                time_limit: float = 60.0) -> Reference:
    """The fewest bricks of a layout of ``vox`` with one component per island
    (``connected``) or of any exact cover; by the HiGHS MIP, island by island."""
    vox = np.asarray(vox, dtype=bool)
    parts = islands(vox)
    total, rows = 0, []
    for cells in parts:
        bricks, chosen = _island_mip(vox, cells, connected, time_limit)
        if bricks is None:
            return Reference(None, [], len(parts))
        total += bricks
        rows += chosen
    return Reference(total, rows, len(parts))


def fewest_components(vox: np.ndarray, time_limit: float = 60.0,
                      max_nodes: int = MAX_NODES, max_island: int = 20
                      ) -> tuple[int, Reference]:
    """``(components, reference)``: the fewest components any layout of ``vox`` has, and
    the fewest bricks of a layout with that many (the reference's ``bricks``, ``rows``):
    the lexicographic optimum, by the any-root MIP island by island. Raises
    :class:`ReferenceUndecided` past ``max_nodes``, or for an island with no connected
    layout of more than ``max_island`` voxels (the any-root model is much weaker than
    the connected one: on a 28-voxel island it did not finish in minutes)."""
    vox = np.asarray(vox, dtype=bool)
    parts = islands(vox)
    comps, total, rows = 0, 0, []
    for cells in parts:
        # a connected island is its own lexicographic optimum; the any-root model (weaker:
        # a component may have its root anywhere) only for the islands that are not
        bricks, chosen = _island_mip(vox, cells, True, time_limit)
        if bricks is None:
            if len(cells) > max_island:
                raise ReferenceUndecided(f"an island of {len(cells)} voxels with no "
                                         f"connected layout: above {max_island}")
            _, chosen = _island_mip(vox, cells, True, time_limit, any_root=True,
                                    max_nodes=max_nodes)
        comps += components(chosen)
        total += len(chosen)
        rows += chosen
    return comps, Reference(total, rows, len(parts))


def brute_force_optimum(vox: np.ndarray, connected: bool = True,
                        max_voxels: int = 16, fewest: bool = False):
    """The same optimum as :func:`mip_optimum` by enumerating every exact cover (shapes of
    at most ``max_voxels`` voxels); ``fewest``: ``(components, reference)`` as
    :func:`fewest_components` instead."""
    vox = np.asarray(vox, dtype=bool)
    cells = sorted(tuple(int(v) for v in c) for c in zip(*np.nonzero(vox)))
    if len(cells) > max_voxels:
        raise ValueError(f"{len(cells)} voxels: too many to enumerate")
    n_islands = len(islands(vox))
    by_cell: dict = {c: [] for c in cells}
    for p in placements(vox):
        for c in _cells(p):
            by_cell[c].append(p)
    covered: set = set()
    chosen: list = []
    best: list = [None, []]
    lex: list = [(len(cells) + 1, 0), []]  # (components, bricks), rows

    def extend(start: int) -> None:
        if not fewest and best[0] is not None and len(chosen) >= best[0]:
            return  # no better than a layout found
        k = start
        while k < len(cells) and cells[k] in covered:
            k += 1
        if k == len(cells):
            if fewest:
                key = (components(chosen), len(chosen))
                if key < lex[0]:
                    lex[0], lex[1] = key, list(chosen)
            elif not connected or components(chosen) == n_islands:
                best[0], best[1] = len(chosen), list(chosen)
            return
        for p in by_cell[cells[k]]:
            pc = _cells(p)
            if any(c in covered for c in pc):
                continue
            covered.update(pc)
            chosen.append(p)
            extend(k + 1)
            chosen.pop()
            covered.difference_update(pc)

    extend(0)
    if fewest:
        return lex[0][0], Reference(lex[0][1], lex[1], n_islands)
    return Reference(best[0], best[1], n_islands)
