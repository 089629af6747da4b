"""Hollow models: a mandatory shell, supports chosen from the interior, then bricks.

``legocp solve INPUT --hollow K`` builds only the shell of Chebyshev thickness ``K``
(:func:`legocp.shell.hollow`, Brickr's pre-hollowing rule) plus whatever interior voxels
it needs as *supports*. The objective is lexicographic (``objective``,
:data:`OBJECTIVES`): ``"voxels"`` (the default), (components, stability failures when
``stable``, voxels built, bricks): the interior is support only, a support voxel is used
where connectivity or stability needs it, since a builder hollows a model to spend less
plastic; ``"bricks"``, (components, stability failures, bricks), supports free (they may
save bricks). The search works on an ordinary solid, the *built solid*
``shell | supports``, and changes that solid only by adding interior voxels (and the
pruning, by dropping them), so every phase of the solid search (OP warm start,
Algorithm 2, greedy and CP-SAT windows) is reused unchanged; with ``interior_windows``
the exact windows choose optional voxels themselves, each at its cost under
``"voxels"``:

1. **Warm start** (``warm_mode``, default :data:`DEFAULT_WARM` of the objective):
   ``"shell"`` for ``"voxels"``; ``"pruned"`` for ``"bricks"``, the solid solved as by
   ``legocp solve`` in half the budget, then pruned (:func:`prune_supports`); on the 25
   BRICKS models it gave the fewest bricks (medium, K=1: 0.86 of the solid layout's,
   ``"solid"`` 0.93, ``"shell"`` 1.06). ``"solid"``, OP on the whole solid, then
   hollowed: bricks wholly inside the interior are dropped, bricks that reach the shell
   are kept with their interior cells as the first supports; ``"shell"``, OP on the shell
   alone (far fewer voxels kept, but thin walls take small bricks); ``"best"`` runs
   ``"solid"`` and ``"shell"`` and keeps the one better in (components, bricks) after
   the first connecting search.
2. **Connect**: under ``"voxels"``, the connect windows first join what they can of the
   bare shell (no voxel added, :data:`CONNECT_FIRST_SHARE` of the budget). Then, while the
   layout has several components, the cheapest supports of interior voxels join them
   (:func:`connect_supports`): a *column* is a vertical run of unused interior cells
   between two covered voxels of different components in the same (x, y) stack, a stack
   of 1x1 bricks; a *stitch* (:func:`stitch_edges`) a 1x2 brick of two interior cells
   right under or over two side-by-side voxels of different components (a roof one layer
   thick, K=1, is held by stitches under its seams). Components are joined along a
   minimum spanning tree of those supports, weighted by their voxels
   (``scipy.sparse.csgraph.minimum_spanning_tree``); each is attached to both components
   by construction: the layout is then connected wherever a support exists, before any
   search. Components that no support reaches are left to the solid search's connect windows (with the extension a solid
   solve gets under the automatic budget); under ``"voxels"`` then to exact windows that
   choose interior voxels at their cost, then the interior near the detached components
   is made available (:data:`NEAR_SPAN`, :data:`NEAR_MARGIN`); if they stay apart, every
   interior voxel is made available and the windows try again (phase 3 prunes what is
   not needed).
3. **Bricks**: :func:`legocp.lns.exact_lns` on the built solid, in two slices. Its
   windows accept only answers no worse in (components, bricks), so connectivity is never
   lost. After each slice, bricks wholly inside the interior whose removal keeps the
   component count are dropped (:func:`prune_supports`): supports the model turned out
   not to need, and a brick saved each; the built solid shrinks with them.
4. **Stand** (``stable``), on the final bricks (:func:`_stand_phase`): the force
   analysis of :mod:`legocp.physics` on a table (the expensive part: seconds at medium,
   so a layout that stands costs one analysis); where it fails, the supports builders
   use, placed where the analysis says the load goes, fewest interior voxels first
   (:data:`STAND_MOVES`): a thicker wall at the failing joints, columns and ribs (walls)
   under the failing bricks down to what
   lies below, re-bonding (:func:`legocp.stable.make_stable`), slabs (a thick floor
   around the failing joints, :func:`slab_supports`), and the whole interior as the last
   resort; one rule keeps a candidate (fewer failures, decided), and the solid's own
   verdict (:func:`legocp.stable.cannot_stand`) says where no layout stands. Once it
   stands, the *prune* move drops the supports it does not need, the least loaded
   first (:func:`_prune`), and :func:`support_lower_bound` bounds the support any
   standing layout needs from the shell's own cuts.

With ``interior_windows``, phase 3 runs on the whole solid with the interior optional
(``exact_lns(voxels, layout, optional=interior, voxel_cost=...)``): its exact windows
free the unused interior cells of their box too, and may add or drop interior voxels
(:mod:`legocp.exact.optional`; under ``"voxels"`` each covered one costs more than any
number of the window's bricks, and the acceptance compares (components, voxels,
bricks)); the greedy windows and Algorithm 2 re-tile the covered voxels. Under
``"bricks"``, measured on the 25 BRICKS models at medium, K=2 (seed 0, default budget):
0.9997 of the bricks without it (12 models better, 6 worse), 1.0002 with a 2 s budget on 8
models; so it is not the default. The shell warm start with these windows took 1.077 of
``"pruned"``'s bricks.

Bounds: the brick bound of a hollow solve is the *hollow* bound,
``brick_lower_bound(voxels, optional=interior)`` (per layer, the shell covered exactly
once and the interior at most once; computed beside the search), valid whatever the
supports; ``metrics["bounds"]["gap_percent"]`` is the gap to it and
``metrics["hollow"]["bricks_bound"]`` the bound. Where the shell stays disconnected, the
summary says so; the prover is run by :func:`legocp.solve.add_bounds` on the built solid
like on any solid.

Examples
--------
>>> import numpy as np
>>> box = np.ones((8, 8, 6), dtype=bool)
>>> r = solve_hollow(box, 1, seed=1, max_windows=10, warm_mode="shell", physics=False)
>>> h = r.metrics["hollow"]
>>> h["shell_voxels"], h["interior_voxels"], r.metrics["components"]
(240, 144, 1)
>>> h["built_voxels"] == h["shell_voxels"] + h["support_voxels"] < 384  # hollow inside
True
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np

from .layout import Layout, expand_cells, validate_layout
from .shell import hollow
from .text import plural

__all__ = ["solve_hollow", "column_edges", "connect_columns", "support_columns",
           "slab_supports", "stitch_edges", "connect_supports", "support_lower_bound",
           "hollow_from_solid", "prune_supports", "cut_open",
           "layout_interior", "WARM_MODES", "Hollowed"]

#: ``warm_mode`` choices, see the module docstring.
WARM_MODES = ("shell", "solid", "pruned", "best")

#: ``objective`` choices: ``"voxels"`` (components, stability failures, voxels built,
#: bricks), the default; ``"bricks"`` (components, stability failures, bricks), where
#: supports are free.
OBJECTIVES = ("voxels", "bricks")

#: The warm start of each objective when ``warm_mode`` is not given: OP on the shell
#: alone for ``"voxels"`` (kitten medium K=1: 1.05 x the shell's voxels, where the solid
#: solved and pruned keeps 2.2 x), the solid solved and pruned for ``"bricks"``.
DEFAULT_WARM = {"voxels": "shell", "bricks": "pruned"}

#: At most this many connect / stand rounds (each adds columns, then re-runs the search).
MAX_ROUNDS = 6

#: Slab rounds of the stand phase (each fills the interior around the failing joints and
#: re-tiles it); the share of the search budget each gets at least; the layers above and
#: below a failing joint's bricks, and the studs around them, that the first slab fills.
SLAB_ROUNDS = 4
SLAB_SHARE = 0.5
SLAB_SPAN = 1
SLAB_MARGIN = 8

#: ``(span, margin)`` of the slab rounds: the next, larger size is tried when a round
#: does not lower the failures (kitten high: one joint left after the first size).
SLAB_SIZES = ((SLAB_SPAN, SLAB_MARGIN), (2, 16), (3, 32))

#: Share of the search budget the connect windows get on the bare shell before any
#: column (objective ``"voxels"``).
CONNECT_FIRST_SHARE = 0.3

#: The connect fallback of objective ``"voxels"``: the interior within this many layers
#: and studs of the detached components' bricks is made available (before all of it).
NEAR_SPAN = 2
NEAR_MARGIN = 4

#: Slices of the brick search (each followed by pruning, and with ``stable`` by an
#: analysis); one fewer without ``stable``. Every slice restarts the window search, which
#: costs about a second at 125k voxels.
SLICES = 3


@dataclass
class Hollowed:
    """A hollow layout in the making: the bricks and the built solid they tile."""

    solid: np.ndarray  # (X, Y, Z) bool: shell | supports
    layout: Layout

    def objective(self, voxel_cost: bool = False) -> tuple[int, ...]:
        """(components, bricks); with ``voxel_cost`` (components, voxels built, bricks),
        the objective ``"voxels"`` (:data:`OBJECTIVES`)."""
        from .graphs import owner_components

        comps = owner_components(self.layout.owner, self.layout.n_bricks)[0]
        if voxel_cost:
            return comps, int(self.solid.sum()), self.layout.n_bricks
        return comps, self.layout.n_bricks


def _voxel_labels(layout: Layout) -> np.ndarray:
    """Component label per voxel (-1 where no brick)."""
    from .graphs import components

    _, labels = components(layout)
    own = layout.owner
    out = np.full(own.shape, -1, dtype=np.int64)
    m = own >= 0
    out[m] = labels[own[m]]
    return out


def column_edges(labels: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Every column of ``free`` cells between two covered voxels of different components.

    Parameters
    ----------
    labels : (X, Y, Z) int
        Component label per voxel, -1 where nothing is covered.
    free : (X, Y, Z) bool
        Cells a support may use (unused interior).

    Returns
    -------
    (E, 6) int64
        Rows ``(label_low, label_high, x, y, z_low, z_high)``: the covered voxels at
        ``z_low`` and ``z_high`` bound a run of ``z_high - z_low - 1 >= 1`` free cells.

    Examples
    --------
    >>> lab = -np.ones((1, 1, 4), dtype=int); lab[0, 0, 0], lab[0, 0, 3] = 0, 1
    >>> column_edges(lab, lab < 0).tolist()
    [[0, 1, 0, 0, 0, 3]]
    """
    xyz = np.argwhere(labels >= 0)  # C order: sorted by x, then y, then z
    if len(xyz) < 2:
        return np.zeros((0, 6), dtype=np.int64)
    lo, hi = xyz[:-1], xyz[1:]
    same = (lo[:, 0] == hi[:, 0]) & (lo[:, 1] == hi[:, 1])
    lo, hi = lo[same], hi[same]
    gap = hi[:, 2] - lo[:, 2] - 1
    # free cells strictly between: a cumulative count along z, read at both ends
    cum = np.cumsum(free, axis=2, dtype=np.int64)
    between = cum[hi[:, 0], hi[:, 1], hi[:, 2] - 1] - cum[lo[:, 0], lo[:, 1], lo[:, 2]]
    la = labels[lo[:, 0], lo[:, 1], lo[:, 2]]
    lb = labels[hi[:, 0], hi[:, 1], hi[:, 2]]
    ok = (gap >= 1) & (between == gap) & (la != lb)
    return np.column_stack([la[ok], lb[ok], lo[ok, 0], lo[ok, 1], lo[ok, 2],
                            hi[ok, 2]]).astype(np.int64)


def connect_columns(labels: np.ndarray, free: np.ndarray, rng=None) -> np.ndarray:
    """The columns of a minimum spanning forest of the components (fewest support voxels).

    Returns ``(C, 4)`` rows ``(x, y, z_low, z_high)``: fill ``z_low+1 .. z_high-1``.
    Among columns of equal length between the same two components, ``rng`` picks one
    (default: the first in grid order).
    """
    edges = column_edges(labels, free)
    chosen = _spanning(edges[:, 0], edges[:, 1], edges[:, 5] - edges[:, 4] - 1, rng)
    return edges[chosen][:, 2:6]


def stitch_edges(labels: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Every *stitch*: a 1x2 brick of two ``free`` cells right under (or over) two
    horizontally adjacent covered voxels of different components. It overlaps one cell of
    each, so it is attached to both: two support voxels join them, where a column through
    the interior costs its height (a roof or floor one layer thick, :func:`legocp.shell.
    hollow` at K=1, is held together by stitches under its seams).

    Returns ``(E, 7)`` rows ``(label_a, label_b, x, y, z, w, d)``: the stitch brick.

    >>> lab = -np.ones((2, 1, 2), dtype=int); lab[0, 0, 1], lab[1, 0, 1] = 0, 1
    >>> stitch_edges(lab, lab < 0).tolist()   # the two cells under the pair
    [[0, 1, 0, 0, 0, 2, 1]]
    """
    out = []
    Z = labels.shape[2]
    for axis, (w, d) in ((0, (2, 1)), (1, (1, 2))):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(None, -1), slice(1, None)
        a, b = labels[tuple(lo)], labels[tuple(hi)]
        pair = (a >= 0) & (b >= 0) & (a != b)
        both = free[tuple(lo)] & free[tuple(hi)]  # the stitch's two cells, per layer
        for dz in (-1, 1):  # under the pair, over it
            ok = np.zeros_like(pair)
            if dz < 0:
                ok[:, :, 1:] = pair[:, :, 1:] & both[:, :, :-1]
            else:
                ok[:, :, :Z - 1] = pair[:, :, :Z - 1] & both[:, :, 1:]
            x, y, z = np.nonzero(ok)
            if len(x):
                out.append(np.column_stack([a[x, y, z], b[x, y, z], x, y, z + dz,
                                            np.full(len(x), w), np.full(len(x), d)]))
    if not out:
        return np.zeros((0, 7), dtype=np.int64)
    return np.vstack(out).astype(np.int64)


def _spanning(la: np.ndarray, lb: np.ndarray, weight: np.ndarray, rng=None) -> np.ndarray:
    """Indices of the edges ``(la, lb)`` of a minimum spanning forest of the components,
    ``weight`` their support voxels: the lightest edge of each pair first (ties in
    ``rng`` order, default grid order)."""
    if not len(la):
        return np.zeros(0, dtype=np.int64)
    # imported here: a shell that needs no support never loads scipy.sparse
    import scipy.sparse as sp
    from scipy.sparse.csgraph import minimum_spanning_tree

    uniq, comp = np.unique(np.column_stack([la, lb]), return_inverse=True)
    comp = comp.reshape(-1, 2)
    a, b = comp.min(axis=1), comp.max(axis=1)
    tie = rng.random(len(la)) if rng is not None else np.arange(len(la))
    order = np.lexsort((tie, weight, b, a))  # lightest edge first per pair
    first = np.ones(len(order), dtype=bool)
    first[1:] = (a[order][1:] != a[order][:-1]) | (b[order][1:] != b[order][:-1])
    pick = order[first]
    n = len(uniq)
    graph = sp.csr_matrix((weight[pick].astype(float), (a[pick], b[pick])), shape=(n, n))
    tree = minimum_spanning_tree(graph).tocoo()
    key = {(int(i), int(j)): int(e) for i, j, e in zip(a[pick], b[pick], pick)}
    return np.array([key[(min(int(i), int(j)), max(int(i), int(j)))]
                     for i, j in zip(tree.row, tree.col)], dtype=np.int64)


def connect_supports(labels: np.ndarray, free: np.ndarray,
                     rng=None) -> tuple[np.ndarray, int]:
    """The support bricks of a minimum spanning forest of the components over columns
    (:func:`column_edges`, a stack of 1x1 bricks, weighing their length) and stitches
    (:func:`stitch_edges`, one 1x2 brick, weighing 2): ``(B, 5)`` brick rows, each
    support attached to the two components it joins, and the number of supports
    (columns and stitches) placed. A stitch whose cells another chosen
    stitch took is left out (the next connect round joins what it would have); a column
    through a stitch's cell is attached to it.

    >>> lab = -np.ones((2, 1, 6), dtype=int); lab[:, 0, 5] = 0, 1; lab[:, 0, 0] = 0
    >>> rows, n = connect_supports(lab, lab < 0); rows.tolist(), n   # a stitch, top pair
    ([[0, 0, 4, 2, 1]], 1)
    """
    cols = column_edges(labels, free)
    st = stitch_edges(labels, free)
    la = np.concatenate([cols[:, 0], st[:, 0]])
    lb = np.concatenate([cols[:, 1], st[:, 1]])
    weight = np.concatenate([cols[:, 5] - cols[:, 4] - 1, np.full(len(st), 2)])
    chosen = _spanning(la, lb, weight, rng)
    is_col = chosen < len(cols)
    taken = np.zeros(labels.shape, dtype=bool)
    rows = []
    for x, y, z, w, d in st[chosen[~is_col] - len(cols), 2:]:
        if not taken[x:x + w, y:y + d, z].any():
            taken[x:x + w, y:y + d, z] = True
            rows.append((x, y, z, w, d))
    col = cols[chosen[is_col], 2:6]
    length = col[:, 3] - col[:, 2] - 1
    rep = np.repeat(np.arange(len(col)), length)
    start = np.cumsum(length) - length
    z = col[rep, 2] + 1 + (np.arange(int(length.sum())) - start[rep])
    cells = np.unique(np.column_stack([col[rep, 0], col[rep, 1], z]), axis=0) \
        if len(z) else np.zeros((0, 3), dtype=np.int64)
    cells = cells[~taken[cells[:, 0], cells[:, 1], cells[:, 2]]]
    ones = np.column_stack([cells, np.ones((len(cells), 2), dtype=np.int64)])
    return (np.vstack([np.array(rows, dtype=np.int64).reshape(-1, 5), ones]).astype(np.int64),
            len(rows) + len(col))


def support_columns(layout: Layout, bricks: np.ndarray, free: np.ndarray,
                    every_cell: bool = False) -> np.ndarray:
    """For each brick in ``bricks`` (row ids), the shortest column of ``free`` cells from
    under one of its cells down to a covered voxel; ``(C, 4)`` rows as
    :func:`connect_columns` (bricks with no free cell under them get none). With
    ``every_cell``, one column under every cell of the brick that has one: a wall (a
    *rib*) under a 1xN brick, two under a 2xN, each down to what lies below it.

    >>> lay = Layout.from_bricks((4, 1, 3), [[0, 0, 0, 4, 1], [0, 0, 2, 4, 1]])
    >>> free = np.zeros((4, 1, 3), bool); free[:, 0, 1] = True
    >>> support_columns(lay, np.array([1]), free).tolist()
    [[0, 0, 0, 2]]
    >>> len(support_columns(lay, np.array([1]), free, every_cell=True))
    4
    """
    if not len(bricks):
        return np.zeros((0, 4), dtype=np.int64)
    covered = layout.owner >= 0
    X, Y, Z = covered.shape
    big = np.iinfo(np.int64).max // 4
    # down[x, y, z]: free cells from z-1 downwards before a covered voxel (big: none)
    down = np.full((X, Y, Z), big, dtype=np.int64)
    for z in range(1, Z):  # one vector step per layer
        below = down[:, :, z - 1]
        down[:, :, z] = np.where(free[:, :, z - 1], below + 1,
                                 np.where(covered[:, :, z - 1], 0, big))
    row, x, y, z = expand_cells(layout.bricks[np.asarray(bricks)])
    d = down[x, y, z]
    ok = (d >= 1) & (d < big)
    if not ok.any():
        return np.zeros((0, 4), dtype=np.int64)
    row, x, y, z, d = row[ok], x[ok], y[ok], z[ok], d[ok]
    if every_cell:
        return np.column_stack([x, y, z - d - 1, z]).astype(np.int64)
    order = np.lexsort((d, row))
    first = np.ones(len(order), dtype=bool)
    first[1:] = row[order][1:] != row[order][:-1]
    k = order[first]
    return np.column_stack([x[k], y[k], z[k] - d[k] - 1, z[k]]).astype(np.int64)


def slab_supports(state: Hollowed, report, free: np.ndarray, span: int = SLAB_SPAN,
                  margin: int = SLAB_MARGIN) -> Hollowed | None:
    """The state with the ``free`` cells around every failing joint and brick of
    ``report`` filled as 1x1 bricks (None when there are none): per failing joint, the box
    of its two bricks' footprints grown by ``margin`` studs, over their layers and
    ``span`` more above and below. Cells that would join nothing (a run of new cells
    with nothing covered above or below it) are left out, so the component count does
    not rise; the window search then tiles the slab into large bricks bonded to the
    walls.

    >>> from legocp.layout import Layout
    >>> lay = Layout.from_bricks((4, 1, 3), [[0, 0, 0, 1, 1], [3, 0, 0, 1, 1],
    ...                                     [0, 0, 1, 4, 1], [0, 0, 2, 4, 1]])
    >>> free = np.zeros((4, 1, 3), bool); free[1:3, 0, 0] = True
    >>> from types import SimpleNamespace
    >>> rep = SimpleNamespace(failing_joints=np.array([0]), joint_lower=np.array([0]),
    ...                       joint_upper=np.array([2]), failing_bricks=np.zeros(0, int))
    >>> slab_supports(Hollowed(lay.owner >= 0, lay), rep, free).layout.n_bricks
    6
    """
    b = state.layout.bricks
    j = np.asarray(report.failing_joints, dtype=np.int64)
    ids = np.concatenate([report.joint_lower[j], report.joint_upper[j],
                          np.asarray(report.failing_bricks, dtype=np.int64)])
    ids = np.unique(ids[ids >= 0]).astype(np.int64)
    if not len(ids):
        return None
    X, Y, Z = state.solid.shape
    box = np.zeros((X, Y, Z), dtype=bool)
    for x, y, z, w, d in b[ids].astype(np.int64):  # one slice per failing brick
        box[max(x - margin, 0):x + w + margin, max(y - margin, 0):y + d + margin,
            max(z - span, 0):z + span + 1] = True
    new = box & free
    # a new cell joins something when its vertical run of new cells touches a covered
    # voxel at either end (side contacts carry no joint)
    covered = state.layout.owner >= 0
    up = np.zeros_like(new)  # joined through the run above it
    down = np.zeros_like(new)  # through the run below it
    for z in range(Z - 2, -1, -1):  # one vector step per layer
        up[:, :, z] = new[:, :, z] & (covered[:, :, z + 1] | up[:, :, z + 1])
    for z in range(1, Z):
        down[:, :, z] = new[:, :, z] & (covered[:, :, z - 1] | down[:, :, z - 1])
    cells = np.argwhere(up | down)
    if not len(cells):
        return None
    solid = state.solid.copy()
    solid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    ones = np.column_stack([cells, np.ones((len(cells), 2), dtype=np.int64)])
    return Hollowed(solid, Layout.from_bricks(solid.shape, np.vstack([b, ones])))


def _add_bricks(state: Hollowed, rows: np.ndarray) -> tuple[Hollowed, int]:
    """Add support bricks ``rows`` on unbuilt cells (:func:`connect_supports`); returns
    the new state and the number of voxels added."""
    if not len(rows):
        return state, 0
    solid = state.solid.copy()
    row, x, y, z = expand_cells(rows)
    solid[x, y, z] = True
    layout = Layout.from_bricks(solid.shape, np.vstack([state.layout.bricks, rows]))
    return Hollowed(solid, layout), len(x)


def _add_columns(state: Hollowed, columns: np.ndarray) -> tuple[Hollowed, int]:
    """Fill the columns with 1x1 bricks (each attached to the next, so a column joins its
    two ends); returns the new state and the number of voxels added."""
    if not len(columns):
        return state, 0
    length = columns[:, 3] - columns[:, 2] - 1
    rep = np.repeat(np.arange(len(columns)), length)
    start = np.cumsum(length) - length
    z = columns[rep, 2] + 1 + (np.arange(int(length.sum())) - start[rep])
    cells = np.column_stack([columns[rep, 0], columns[rep, 1], z])
    cells = np.unique(cells, axis=0)  # two columns may share a cell
    cells = cells[~state.solid[cells[:, 0], cells[:, 1], cells[:, 2]]]
    if not len(cells):
        return state, 0
    solid = state.solid.copy()
    solid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    ones = np.column_stack([cells, np.ones((len(cells), 2), dtype=np.int64)])
    layout = Layout.from_bricks(solid.shape, np.vstack([state.layout.bricks, ones]))
    return Hollowed(solid, layout), len(cells)


def support_lower_bound(shell: np.ndarray, interior: np.ndarray, support: str = "table",
                        capacity: float | None = None) -> tuple[int, list[dict]]:
    """A sound lower bound on the support voxels of any hollow layout that stands on
    ``support``, and the cuts behind it: ``(bound, findings)``.

    The argument. Let a layout of ``shell | S`` (``S`` the support, interior voxels)
    stand, and let ``P`` be a part of the shell above a cut between layers ``z`` and
    ``z + 1`` (or under the lowest layer) that no choice of bricks balances on its own cut
    cells (:func:`legocp.stable.cut_failures`: the LP of
    :func:`legocp.stable.cannot_stand`, which depends only on the part and its cut cells).
    Its *hood* ``N(P)`` is the interior cells face-adjacent to ``P`` in layers ``z`` and
    up. If ``S`` missed ``N(P)``, the part of the built solid above the cut that contains
    ``P`` would be ``P`` itself (a path of built voxels leaving ``P`` above the cut starts
    at a face neighbour: a shell one is in ``P``, an interior one in ``N(P)``), with the
    same cut cells (a built cell under ``P`` in layer ``z`` is shell, or in ``N(P)``), so
    the same LP would show that no layout stands: a contradiction. So ``S`` meets the
    hood of every such part, and where hoods are pairwise disjoint it holds a voxel in
    each: the bound is the size of a set of such parts with disjoint hoods (chosen
    greedily, smallest hood first; any such set is sound). 0 where no cut of the shell
    fails (nothing proven). A part whose hood is empty has no support that could help; it
    is counted in the findings but not in the bound.

    Returns ``bound`` and one ``{"island", "layer", "voxels" (of the part), "hood",
    "counted", "reason"}`` per failing part, lowest cut first.

    >>> vox = np.zeros((10, 1, 3), bool); vox[0, 0, :2] = True; vox[:, 0, 2] = True
    >>> none = np.zeros_like(vox)
    >>> support_lower_bound(vox, none)[0]   # it tips, and no interior could change that
    0
    """
    from scipy import ndimage

    from .stable import cut_failures

    out, hoods = [], []
    for r in cut_failures(shell, support, capacity):
        part = r["part"]
        hood = ndimage.binary_dilation(part) & ~part & interior  # face neighbours
        hood[:, :, :max(r["layer"], 0)] = False  # layers z and up
        idx = np.flatnonzero(hood)
        hoods.append(idx)
        out.append({"island": int(r["island"]), "layer": int(r["layer"]),
                    "voxels": int(part.sum()), "hood": int(len(idx)), "counted": False,
                    "reason": r["reason"]})
    taken = np.zeros(shell.size, dtype=bool)
    bound = 0
    for i in sorted(range(len(out)), key=lambda i: len(hoods[i])):
        idx = hoods[i]
        if len(idx) and not taken[idx].any():
            taken[idx] = True
            out[i]["counted"] = True
            bound += 1
    return bound, out


def hollow_from_solid(layout: Layout, shell: np.ndarray) -> Hollowed:
    """A solid layout hollowed: bricks wholly inside the interior dropped, the others kept
    with their interior cells as supports."""
    row, x, y, z = expand_cells(layout.bricks)
    touches = np.zeros(layout.n_bricks, dtype=bool)
    touches[row[shell[x, y, z]]] = True
    kept = Layout.from_bricks(layout.shape, layout.bricks[touches])
    return Hollowed(kept.owner >= 0, kept)


def prune_supports(state: Hollowed, shell: np.ndarray, rng=None,
                   limit: int = 5000) -> tuple[Hollowed, int]:
    """Drop bricks wholly inside the interior whose removal keeps the component count:
    each is a brick saved and a support the model does not need.

    Smallest bricks are tried first (ties in ``rng`` order), at most ``limit`` of them, in
    groups: a group whose removal keeps the count goes at once, one that does not is
    halved (each test one compiled component count, O(voxels)). Returns the new state and
    the bricks dropped.
    """
    from .graphs import owner_components
    b = state.layout.bricks
    n = len(b)
    if not n:
        return state, 0
    row, x, y, z = expand_cells(b)
    on_shell = np.bincount(row, weights=shell[x, y, z], minlength=n)
    cand = np.flatnonzero(on_shell == 0)
    if not len(cand):
        return state, 0
    area = b[cand, 3] * b[cand, 4]
    tie = rng.random(len(cand)) if rng is not None else np.zeros(len(cand))
    cand = cand[np.lexsort((tie, area))][:limit]
    owner = state.layout.owner.copy()
    base = owner_components(owner, n)[0]
    dropped = np.zeros(n, dtype=bool)
    # the cells of a group of bricks, as indices into the expanded cells
    cell_of = np.repeat(np.arange(n), b[:, 3] * b[:, 4])
    in_cand = np.zeros(n, dtype=bool)

    def cells(group):
        in_cand[:] = False
        in_cand[group] = True
        m = in_cand[cell_of]
        return x[m], y[m], z[m], cell_of[m]

    def try_drop(group) -> None:
        # Group testing: drop the whole group, one compiled recount; if components rose,
        # put it back and try its halves. Most supports come out in few recounts.
        cx, cy, cz, rows = cells(group)
        owner[cx, cy, cz] = -1
        # a dropped brick stays a node without cells: one live root each
        if owner_components(owner, n)[0] - int(dropped.sum()) - len(group) <= base:
            dropped[group] = True
            return
        owner[cx, cy, cz] = rows
        if len(group) > 1:
            half = len(group) // 2
            try_drop(group[:half])
            try_drop(group[half:])

    for lo in range(0, len(cand), 64):  # groups of 64, smallest bricks first
        try_drop(cand[lo:lo + 64])
    k = int(dropped.sum())
    if not k:
        return state, 0
    layout = Layout.from_bricks(state.layout.shape, b[~dropped])
    return Hollowed(layout.owner >= 0, layout), k


#: Colours of :func:`cut_open`: shell bricks light bluish grey, support bricks orange
#: (LDraw 71 and 25, RGB from LDConfig).
SHELL_RGB = (160, 165, 169)
SUPPORT_RGB = (254, 138, 24)


#: Camera azimuth (degrees, :class:`legocp.render.Camera`) facing the cut of
#: :func:`cut_open` along each axis: towards +x, +y, from a little aside.
CUT_AZIMUTH = {0: -30.0, 1: 60.0}


def cut_open(layout: Layout, interior: np.ndarray | None, axis: int = 1):
    """The model cut open for a picture: the bricks wholly on the low side of the middle
    of ``axis`` (0: x, 1: y), shell bricks grey, bricks that use interior voxels orange.

    Returns ``(layout, rgb)``: the half layout and one ``uint8`` RGB per brick, for
    :func:`legocp.render.render_model` (``brick_rgb=rgb``), so a builder sees the
    supports inside. The cut face looks towards +y (``axis=1``): a camera at azimuth 60
    degrees faces it (:data:`CUT_AZIMUTH`); towards +x for ``axis=0`` (azimuth -30).
    """
    b = layout.bricks
    row, x, y, z = expand_cells(b)
    inside = np.zeros(len(b), dtype=bool) if interior is None else np.bincount(
        row, weights=interior[x, y, z], minlength=len(b)) > 0
    covered = np.argwhere(layout.owner >= 0)[:, axis]
    mid = (int(covered.min()) + int(covered.max()) + 1) / 2.0
    side = (3, 4)[axis]
    keep = b[:, axis] + b[:, side] <= mid
    rgb = np.where(inside[keep, None], np.array(SUPPORT_RGB), np.array(SHELL_RGB))
    return Layout.from_bricks(layout.shape, b[keep]), rgb.astype(np.uint8)


def layout_interior(path, voxels=None) -> np.ndarray | None:
    """The interior (optional voxels) of a hollow layout file (``solve --hollow K --out``),
    re-created from its recorded input or from the grid ``voxels``; None for a layout
    that is not hollow (LDraw, or a solid's JSON). For ``legocp render --cut``, after the
    layout was checked against the same input (:func:`legocp.source.load_layout`).
    Raises :class:`legocp.source.SourceError` for an input that cannot be re-created."""
    from pathlib import Path

    from .layout import read_layout
    from .source import MESH_KIND, SourceError, load_input, source_voxels

    path = Path(path)
    if path.suffix.lower() in (".ldr", ".mpd"):
        return None
    _, doc = read_layout(path)
    h = doc.get("hollow")
    if not isinstance(h, dict):
        return None
    source = doc.get("source") if isinstance(doc.get("source"), dict) else {}
    if voxels is not None:
        rec = source if source.get("kind") == MESH_KIND else {}
        grid, _ = load_input(voxels, up=rec.get("up"), volume=rec.get("volume", 0.7),
                             orient=rec.get("orient", True))
    elif source.get("path"):
        grid = source_voxels(source, base=path.parent)
    else:
        raise SourceError(f"{path}: a hollow layout without its input: give --voxels")
    return hollow(np.asarray(grid, dtype=bool), int(h["k"]))[1]


#: Window counts of :func:`legocp.lns.exact_lns` that a hollow solve adds up over its
#: searches (warm start, connect phase, brick slices, stand phase) for its summary.
_SUMMED = ("windows_tried", "windows_accepted", "windows_improved", "windows_closed",
           "windows_lp", "window_lps", "greedy_windows_tried", "greedy_windows_accepted",
           "reassembly_windows_tried", "reassembly_windows_accepted", "windows_invalid",
           "lns_seconds")


class _WindowCounts:
    """The window counts of every search of one hollow solve, added up, and the time from
    the solve's start to the first layout of one component (``time_to_one_component``)."""

    def __init__(self, t0: float):
        self.t0 = t0
        self.sums: dict = {}
        self.t_connected: float | None = None

    def add(self, stats: dict, began: float) -> None:
        for key in _SUMMED:
            value = stats.get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                self.sums[key] = self.sums.get(key, 0) + value
        t = stats.get("time_to_one_component")
        if self.t_connected is None and t is not None:
            self.t_connected = round(began - self.t0 + t, 4)

    def record(self) -> dict:
        out = {key: self.sums.get(key, 0) for key in _SUMMED}
        out["lns_seconds"] = round(float(out["lns_seconds"]), 4)
        out["time_to_one_component"] = self.t_connected
        return out


class _Meter:
    """The hollow search's budget of ``seconds``: of *work* by default (each search slice
    spends a :class:`legocp.budget.WorkBudget` of its share, charged by its windows, and
    reads no clock), of the clock with ``clock`` (``time_limit`` given). The force
    analyses are not part of it (the stand phase bounds them by counts); under the clock
    their time is added back (:meth:`pause`). Nothing is left without a search."""

    def __init__(self, seconds: float, clock: bool, search: bool = True):
        self.seconds = float(seconds)
        self.clock = bool(clock)
        self.search = search
        self.used = 0.0  # work spent by the slices (work mode)
        self.paused = 0.0  # seconds of analyses (clock mode)
        self.t0 = time.perf_counter()

    def left(self, share: float = 1.0) -> float:
        if not self.search:
            return 0.0
        spent = (time.perf_counter() - self.t0 - self.paused) if self.clock else self.used
        return max(0.0, (self.seconds - spent) * share)

    def pause(self, seconds: float) -> None:
        self.paused += seconds


def _search(state: Hollowed, time_limit: float, seed: int, improve: bool, workers: int,
            progress, optional: tuple | None = None, voxel_cost: bool = False,
            counts: _WindowCounts | None = None, meter: _Meter | None = None,
            **window_options) -> tuple[Hollowed, dict, bool]:
    """The window search on the built solid; with ``optional`` = ``(voxels, interior)``,
    on the whole solid with the interior optional, so the exact windows may add and drop
    interior voxels (:mod:`legocp.exact.optional`; with ``voxel_cost`` each at a cost
    above any bricks, so only where it joins components). The answer is kept when no
    worse in (components, bricks), with ``voxel_cost`` (components, voxels, bricks).
    ``counts`` adds the search's window counts up with the solve's other searches.
    ``time_limit`` is seconds of work spent from ``meter`` (:class:`_Meter`), or of the
    clock when the meter is the clock's (or absent)."""
    from .budget import WorkBudget
    from .lns import exact_lns

    if time_limit <= 0:
        return state, {}, False
    began = time.perf_counter()
    work = None if meter is None or meter.clock else WorkBudget(time_limit)
    limit = {"time_limit": time_limit} if work is None else {"budget": work}
    if optional is None:
        out = exact_lns(state.solid, state.layout, seed=seed, improve=improve,
                        workers=workers, progress=progress, **limit, **window_options)
        new = Hollowed(state.solid, out.layout)
    else:
        voxels, interior = optional
        out = exact_lns(voxels, state.layout, seed=seed, improve=improve, workers=workers,
                        progress=progress, optional=interior, voxel_cost=voxel_cost,
                        **limit, **window_options)
        new = Hollowed(out.layout.owner >= 0, out.layout)
    if work is not None:
        meter.used += work.used
    if counts is not None:
        counts.add(out.stats, began)
    # the windows accept only answers no worse in the objective; keep it so
    better = new.objective(voxel_cost) <= state.objective(voxel_cost)
    return (new if better else state), out.stats, out.interrupted


def _stability(layout: Layout, support: str, time_limit: float | None):
    """The force analysis (:func:`legocp.physics.analyze`: its iteration budgets, or
    ``time_limit`` wall-clock seconds when given); ``stable`` may be None (undecided)."""
    from .physics import analyze

    return analyze(layout, support=support, time_limit=time_limit)


#: The stand phase's moves, fewest interior voxels first (see :func:`_stand_phase`).
STAND_MOVES = ("thicken", "columns", "ribs", "rebond", "slabs", "interior")

#: ``(span, margin)`` of the ``thicken`` rounds: the interior within ``margin`` studs of a
#: failing joint's two bricks, over their layers and ``span`` more: the wall made thicker
#: where it breaks, so the tiling can bond the joint over more knobs (armadillo medium
#: K=1: 111 failing joints spread over 40 of its 50 layers, 95 of them of 1 or 2 knobs).
THICKEN_SIZES = ((1, 1), (1, 2))

#: Share of the search budget (at least) of the window slice that tiles a round of
#: columns or ribs before its analysis.
TILE_SHARE = 0.25

#: At most this many analyses drop supports a standing layout does not need
#: (:func:`_prune`, objective ``"voxels"``).
PRUNE_ANALYSES = 6

#: The last resort's analysis (the whole interior built: the most bricks) gets this many
#: times an analysis's seconds.
INTERIOR_ANALYSIS_FACTOR = 3.0


@dataclass
class _StandContext:
    """What the stand phase needs from :func:`solve_hollow`."""

    voxels: np.ndarray
    shell: np.ndarray
    interior: np.ndarray
    support: str
    analyse: object  # (layout, seconds) -> StabilityReport; counts and times the analyses
    stand_time: float | None  # wall-clock seconds per analysis (None: its iterations)
    seed: int
    workers: int
    progress: object
    k: int
    cost: bool  # the "voxels" objective
    budget: float  # the search's budget
    search: bool  # windows "exact"
    meter: _Meter  # the search budget: work, or the clock with a time limit
    rebond_time: float  # legocp.stable.make_stable's seconds (work, or the clock's)
    opts: dict
    counts: _WindowCounts | None = None  # the solve's window counts


def _failing(report) -> np.ndarray:
    """Row ids of the bricks a report finds failing: out of balance, or above a failing
    joint."""
    j = np.asarray(report.failing_joints, dtype=np.int64)
    ids = np.concatenate([np.asarray(report.failing_bricks, dtype=np.int64),
                          np.asarray(report.joint_upper, dtype=np.int64)[j]])
    return np.unique(ids[ids >= 0])


def _fails(report) -> int | None:
    if report is None or report.stable is None:
        return None
    return int(len(report.failing_joints) + len(report.failing_bricks))


def _without_cells(state: Hollowed, cells: np.ndarray) -> Hollowed:
    """``state`` with the voxels ``cells`` (``(n, 3)``) no longer built: the bricks that
    cover one are broken into 1x1 bricks on their other cells (a legal layout of the
    smaller solid, to be tiled again)."""
    solid = state.solid.copy()
    solid[cells[:, 0], cells[:, 1], cells[:, 2]] = False
    b = state.layout.bricks
    row, x, y, z = expand_cells(b)
    hit = np.zeros(len(b), dtype=bool)
    hit[row[~solid[x, y, z]]] = True
    broken = hit[row] & solid[x, y, z]
    ones = np.column_stack([x[broken], y[broken], z[broken],
                            np.ones((int(broken.sum()), 2), dtype=np.int64)])
    return Hollowed(solid, Layout.from_bricks(solid.shape, np.vstack([b[~hit], ones])))


def _reconnect(state: Hollowed, interior: np.ndarray, rng=None) -> Hollowed:
    """``state`` joined again where it fell apart: rounds of :func:`connect_supports`
    (stitches and columns of unused interior cells) while they join something."""
    from .graphs import owner_components

    for _ in range(MAX_ROUNDS):
        if owner_components(state.layout.owner, state.layout.n_bricks)[0] <= 1:
            break
        sup, _ = connect_supports(_voxel_labels(state.layout), interior & ~state.solid, rng)
        state, added = _add_bricks(state, sup)
        if not added:
            break
    return state


def _prune(cur: dict, interior: np.ndarray, offer, tile=None, rng=None,
           analyses: int | None = None) -> None:
    """Drop the supports a standing layout does not need (objective ``"voxels"``), the
    ones the force analysis loads least first: the bricks that use interior voxels, by
    their utilisation in ``cur["report"]`` (:attr:`legocp.physics.StabilityReport.
    brick_utilisation`, the worst of their joints; then the largest first). The first
    ``share`` of them (all, then half, a quarter ... after a candidate that is not kept;
    the same share again from the new layout after one that is) lose their interior
    cells: the bricks broken into 1x1s on their other cells, the layout joined again
    where it fell apart (:func:`_reconnect`: stitches, columns), then ``tile``. A
    candidate goes through the stand phase's one rule, ``offer(..., must_stand=True)``:
    kept when it stands, has no more components and fewer voxels. At most
    :data:`PRUNE_ANALYSES` analyses (each candidate one); the tiling is charged to the
    search's work budget."""
    left = PRUNE_ANALYSES if analyses is None else analyses
    share = 1.0
    while left > 0:
        st, rep = cur["state"], cur["report"]
        b = st.layout.bricks
        row, x, y, z = expand_cells(b)
        inside = interior[x, y, z]
        ids = np.unique(row[inside])  # the support bricks
        if not len(ids):
            return
        util = np.asarray(rep.brick_utilisation, dtype=float)
        util = np.where(np.isfinite(util), util, 0.0)[ids] if len(util) == len(b) else \
            np.zeros(len(ids))
        area = b[ids, 3].astype(np.int64) * b[ids, 4]
        ids = ids[np.lexsort((-area, util))]
        n = int(np.ceil(share * len(ids)))
        if n < 1:
            return
        pick = np.zeros(len(b), dtype=bool)
        pick[ids[:n]] = True
        m = pick[row] & inside
        cand = _reconnect(_without_cells(st, np.column_stack([x[m], y[m], z[m]])),
                          interior, rng)
        if tile is not None:
            cand = tile(cand)
        left -= 1
        if not offer(cand, "prune", must_stand=True):
            if n == 1:
                return
            share /= 2


def _stand_phase(ctx: _StandContext, state: Hollowed):
    """Make the hollow layout stand on ``ctx.support``; returns ``(state, report, record,
    interrupted)``.

    One analysis first: a layout that stands costs no more. Otherwise the moves of
    :data:`STAND_MOVES`, each repeated while it helps, in the order of the interior they
    add, and all placed where the analysis says the load goes (the failing joints and
    the bricks above them):

    * ``thicken``: the interior within a stud or two of each failing joint's bricks, over
      their layers and one more above and below (:data:`THICKEN_SIZES`, the smallest
      slabs): a thicker wall where it breaks, tiled so the joint bonds over more knobs;
    * ``columns``: under each failing brick, the shortest column of interior voxels down
      to the covered voxel below (:func:`support_columns`);
    * ``ribs``: under each failing brick, a column under every cell (a wall, down to what
      lies below); columns and ribs are tiled by a window slice (:data:`TILE_SHARE`)
      before their analysis, so they bond to the walls;
    * ``rebond``: :func:`legocp.stable.make_stable` re-bonds the bricks of the built solid
      around the failures (no voxel added);
    * ``slabs``: the interior around the failing joints filled (a few layers, a few studs
      around) and tiled by the windows into a thick floor bonded to the walls, larger
      while a round does not help (:data:`SLAB_SIZES`);
    * ``interior``: the last resort, every interior voxel joined to the layout, tiled,
      then re-bonded again where it still fails (its analyses get
      :data:`INTERIOR_ANALYSIS_FACTOR` times the time: the most bricks).

    Every candidate goes through one rule (``offer``): tiled by a window slice where the
    move adds many cells, analysed, and kept only when it has no more components and
    strictly fewer failures, then less overload (:func:`legocp.stable.physics_score`), with
    a decided answer. Once it stands, one more window slice tiles the supports into larger
    bricks, kept only if it still stands (the same rule, with "stands and a lower
    objective"), and under ``"voxels"`` the *prune* move drops the supports it turns out
    not to need, the least loaded first, joined again by stitches where they connected
    something (:func:`_prune`, the same rule). Where it still fails,
    :func:`legocp.stable.cannot_stand` on the solid says
    whether any choice of bricks of the solid could stand (its centre of mass outside its
    base on a table, too few knobs at a neck): then no interior is added past the ribs,
    and the record says why.

    The record (``metrics["stable_search"]``): ``result`` (``stable``: stood already,
    ``repaired``, ``unstable``, ``impossible``, ``undecided``), ``moves`` (kept rounds per
    move), ``tried``, ``failing_before`` / ``failing_after``, ``bricks_before``,
    ``support_voxels_before`` (and, filled by the caller, ``bricks_after``,
    ``support_voxels_after``), ``impossible`` (the solid's verdict), ``support_bound``
    (a sound lower bound on the support voxels any standing layout needs, computed where
    the first layout fails: :func:`support_lower_bound`, one voxel per part of the shell
    that no choice of bricks balances on its cut, over parts with disjoint hoods, its
    first findings in ``shell_cannot_stand``; 0, nothing proven, where no cut of the
    shell fails), ``seconds``.
    """
    from .stable import cannot_stand, make_stable, physics_score

    t0 = time.perf_counter()
    report = ctx.analyse(state.layout, ctx.stand_time)
    free = ctx.interior
    rec = {"support": ctx.support, "result": None, "stable_before": report.stable,
           "failing_before": _fails(report), "bricks_before": int(state.layout.n_bricks),
           "support_voxels_before": int((state.solid & free).sum()),
           "moves": {}, "tried": {}, "rounds": 0, "windows_tried": 0,
           "windows_accepted": 0, "impossible": [], "columns": 0, "repair": None,
           "rebond_analyses": 0, "rebond_seconds": 0.0, "support_bound": 0,
           "shell_cannot_stand": []}
    cur = {"state": state, "report": report}
    interrupted = False

    def say(text):
        if ctx.progress:
            ctx.progress(f"hollow K={ctx.k}: {text}")

    def tile(cand, share):
        nonlocal interrupted
        limit = max(ctx.meter.left(1.0), share * ctx.budget) if ctx.search else 0.0
        out, _, intr = _search(cand, limit, ctx.seed + 7, True, ctx.workers, None,
                               counts=ctx.counts, meter=ctx.meter, **ctx.opts)
        interrupted |= intr
        return out

    def offer(cand, move, must_stand=False, analysis_time=None) -> bool:
        # the one rule: analyse the candidate, keep it when it is better (see above)
        rec["windows_tried"] += 1
        rec["tried"][move] = rec["tried"].get(move, 0) + 1
        if interrupted or cand.objective()[0] > cur["state"].objective()[0]:
            return False
        rep = ctx.analyse(cand.layout, analysis_time or ctx.stand_time)
        if must_stand:
            better = bool(rep.stable) and \
                cand.objective(ctx.cost) < cur["state"].objective(ctx.cost)
        else:
            better = rep.stable is not None and \
                physics_score(rep) < physics_score(cur["report"])
        if not better:
            say(f"{move} did not help; not kept")
            return False
        cur["state"], cur["report"] = cand, rep
        rec["windows_accepted"] += 1
        rec["moves"][move] = rec["moves"].get(move, 0) + 1
        say(f"{move}: {plural(_fails(rep) or 0, 'failure')} left")
        return True

    def failing() -> bool:
        return cur["report"].stable is False and not interrupted

    # the solid's own verdict: where no layout of the solid stands, say so
    if failing():
        rec["impossible"] = cannot_stand(ctx.voxels, ctx.support)
        # a sound bound on the support: one voxel in the hood of each part of the shell
        # that no choice of bricks balances on its cut, over parts with disjoint hoods
        if not rec["impossible"]:
            rec["support_bound"], found = support_lower_bound(ctx.shell, ctx.interior,
                                                              ctx.support)
            rec["shell_cannot_stand"] = found[:3]
    possible = not rec["impossible"]
    for span, margin in THICKEN_SIZES:  # a thicker wall at the failing joints
        for _ in range(MAX_ROUNDS):
            if not failing():
                break
            st = cur["state"]
            cand = slab_supports(st, cur["report"], free & ~st.solid, span, margin)
            if cand is None or not offer(tile(cand, TILE_SHARE), "thicken"):
                break
            rec["rounds"] += 1
    for move, every_cell in (("columns", False), ("ribs", True)):
        for _ in range(MAX_ROUNDS):
            if not failing():
                break
            st = cur["state"]
            cols = support_columns(st.layout, _failing(cur["report"]), free & ~st.solid,
                                   every_cell=every_cell)
            cand, added = _add_columns(st, cols)
            # tiled before the analysis: a stack of 1x1 bricks holds one knob a joint
            if not added or not offer(tile(cand, TILE_SHARE), move):
                break
            rec["rounds"] += 1
            rec["columns"] += len(cols)
    def rebond(analysis_time=None):
        # re-bond the built solid's bricks around the failures (legocp.stable)
        st = cur["state"]
        reps: list = []
        t = time.perf_counter()
        lay, repair = make_stable(
            st.solid, st.layout, support=ctx.support, seed=ctx.seed, workers=ctx.workers,
            time_limit=ctx.rebond_time, physics_time=analysis_time or ctx.stand_time,
            report=cur["report"], reports=reps, progress=ctx.progress,
            wall_clock=ctx.meter.clock)
        rec["rebond_analyses"] += int(repair.get("analyses", 0))
        rec["rebond_seconds"] += time.perf_counter() - t
        rec["repair"] = repair.get("result")
        rec["tried"]["rebond"] = rec["tried"].get("rebond", 0) + 1
        if reps and physics_score(reps[-1]) < physics_score(cur["report"]):
            rec["moves"]["rebond"] = rec["moves"].get("rebond", 0) + 1
        cur["state"], cur["report"] = Hollowed(st.solid, lay), reps[-1]

    if failing() and possible:
        rebond()
    size = 0
    for _ in range(SLAB_ROUNDS):  # thick floors around the failing joints
        if not failing() or not possible or size >= len(SLAB_SIZES):
            break
        span, margin = SLAB_SIZES[size]
        st = cur["state"]
        cand = slab_supports(st, cur["report"], free & ~st.solid, span, margin)
        if cand is None:
            break
        if not offer(tile(cand, SLAB_SHARE), "slabs"):
            size += 1  # no better: a larger slab from the same layout
    if failing() and possible:  # the last resort: the whole interior, tiled
        st = cur["state"]
        X, Y, Z = st.solid.shape
        cand = slab_supports(st, cur["report"], free & ~st.solid, Z, max(X, Y))
        longer = None if ctx.stand_time is None else INTERIOR_ANALYSIS_FACTOR * ctx.stand_time
        if cand is not None and offer(tile(cand, 1.0), "interior", analysis_time=longer) \
                and failing():
            # what is left on the built interior: a weak bond or two
            rebond(longer)
    # tidy: the windows tile the supports into larger bricks, kept if it still stands
    st = cur["state"]
    if cur["report"].stable and st.layout.n_bricks > rec["bricks_before"] and ctx.search \
            and not interrupted:
        offer(tile(st, 0.0), "tidy", must_stand=True)
    # prune ("voxels"): the supports (any phase's) the standing layout turns out not to need
    if ctx.cost and cur["report"].stable and not interrupted:
        _prune(cur, free, offer, lambda c: tile(c, TILE_SHARE),
               rng=np.random.default_rng(ctx.seed))
    rep = cur["report"]
    rec["failing_after"] = _fails(rep)
    rec["result"] = ("stable" if rec["stable_before"] else "repaired") if rep.stable else \
        "undecided" if rep.stable is None else "impossible" if rec["impossible"] else \
        "unstable"
    rec["seconds"] = round(time.perf_counter() - t0, 3)
    return cur["state"], rep, rec, interrupted


def solve_hollow(voxels: np.ndarray, k: int, *, stable: bool = False,
                 support: str = "table", physics: bool = True,
                 objective: str = "voxels", warm_mode: str | None = None,
                 windows: str = "exact", seed: int = 0,
                 time_limit: float | None = None, workers: int = 1, progress=None,
                 bounds: bool = True, prove_time: float = 10.0, bound_time: float = 0.0,
                 surface: np.ndarray | None = None, border: np.ndarray | None = None,
                 schedule: str = "full", interior_windows: bool = False,
                 physics_time: float | None = None, stable_time: float | None = None,
                 **window_options):
    """Solve the hollow model of ``voxels`` with a shell of thickness ``k``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
        The solid.
    k : int
        Shell thickness (:func:`legocp.shell.hollow`).
    stable : bool
        Add supports under bricks that the force LP (:mod:`legocp.physics`) finds failing
        on ``support`` (``"table"`` or ``"plate"``), and keep a stable layout once found.
        The analyses are not part of the search's budget (the stand phase bounds them by
        counts): each stops on its iteration budgets (:func:`legocp.physics.analyze`), or
        after ``physics_time`` wall-clock seconds when given (undecided stops the
        supports).
    stable_time : float, optional
        With ``stable``: seconds of work (of the clock with ``time_limit``) for
        :func:`legocp.stable.make_stable`'s re-bonding where the columns do not make the
        layout stand (default :data:`legocp.stable.STABLE_SECONDS`).
    physics : bool
        Without ``stable``, analyse the result once, as :func:`legocp.solve.solve` does
        (its iteration budgets; ``physics_time`` wall-clock seconds when given).
    objective : {"voxels", "bricks"}
        ``"voxels"`` (default): (components, stability failures, voxels built, bricks),
        the interior is support only; ``"bricks"``: (components, stability failures,
        bricks), supports free (:data:`OBJECTIVES`).
    warm_mode : {"shell", "solid", "pruned", "best"}, optional
        The warm start, see the module docstring; default :data:`DEFAULT_WARM` of the
        objective.
    windows : {"exact", "none"}
        ``"none"``: no search after the warm start and the columns.
    surface, border : (X, Y, Z) bool, optional
        As in :func:`legocp.solve.solve`: where the metrics look for secondary components,
        and the border voxels of OP's Equation 1 on the solid.
    time_limit : float, optional
        The whole search's budget in wall-clock seconds. Default:
        :func:`legocp.lns.auto_time_limit` of the *solid*'s voxel count (the budget a
        solid solve of the same shape gets) in seconds of *work* (:mod:`legocp.budget`):
        every window is charged by what it does and no clock is read, so the same input
        and seed give the same layout, verdict and figures whatever the machine's load.
    interior_windows : bool
        The brick search (phase 3) on the whole solid with the interior optional: its
        exact windows may add and drop interior voxels (:mod:`legocp.exact.optional`;
        CP-SAT's limit per window 0.25 unless ``window_time`` says otherwise), instead
        of re-tiling the built solid.

    Returns
    -------
    legocp.solve.SolveResult
        ``metrics`` are those of the built solid, plus ``metrics["hollow"]``: ``k``,
        ``shell_voxels``, ``interior_voxels``, ``support_voxels``, ``built_voxels``,
        ``rounds``, ``columns`` (connecting supports, columns and stitches, plus the stand
        phase's columns and ribs), ``warm_mode``, ``stable`` and ``max_utilisation`` (None
        when not checked or undecided), ``failing_bricks``, ``analyses`` and
        ``stand_seconds`` (the count and seconds of the ``stable`` phase's analyses and
        re-bonding), ``repair`` (:func:`legocp.stable.make_stable`'s result where it ran),
        ``stand_bricks_added`` (bricks the stand phase added, net of its tidy slice),
        ``slabs`` (slab rounds kept), ``objective``; with ``stable``,
        ``metrics["stable_search"]`` (also ``metrics["hollow"]["stable_search"]``), the
        stand phase's record (:func:`_stand_phase`). The layout has passed
        ``validate_layout(voxels, layout, optional=interior)``.
    """
    from . import __version__
    from .lns import CONNECT_EXTENSION, CONNECT_EXTRA_SECONDS, auto_time_limit
    from .metrics import layout_metrics
    from .solve import SolveResult, add_bounds
    from .voxels import check_voxels
    from .warm import op_warm_start

    if objective not in OBJECTIVES:
        raise ValueError(f"unknown hollow objective {objective!r}; choose from {OBJECTIVES}")
    cost = objective == "voxels"  # voxels built come before bricks
    if warm_mode is None:
        warm_mode = DEFAULT_WARM[objective]
    if warm_mode not in WARM_MODES:
        raise ValueError(f"unknown hollow warm start {warm_mode!r}; choose from {WARM_MODES}")
    if windows not in ("exact", "none"):
        raise ValueError(f"hollow solves support --windows exact or none, not {windows!r}")
    voxels = check_voxels(voxels)
    t0 = time.perf_counter()
    shell, interior = hollow(voxels, k)
    # The hollow brick bound (the shell exactly once, the interior at most once; per
    # layer, legocp.bounds) depends on the shape alone: computed beside the search.
    hollow_bound = None
    if bounds and bound_time <= 0:
        from .bounds import BackgroundBound

        hollow_bound = BackgroundBound(voxels, optional=interior)
    budget = auto_time_limit(int(voxels.sum())) if time_limit is None else float(time_limit)
    search = windows == "exact"
    # work by default (the same layout whatever the load), the clock with a time limit
    meter = _Meter(budget, clock=time_limit is not None, search=search)
    stand_time = None if physics_time is None else float(physics_time)
    rng = np.random.default_rng(seed)
    interrupted = False
    opts = dict(window_options)

    stand_seconds, analyses = 0.0, 0  # the stand phase's analyses (``stable``)

    def analyse(layout: Layout, limit: float):
        # the analyses are not the search's budget (under the clock: it waits for them)
        nonlocal stand_seconds, analyses
        t = time.perf_counter()
        rep = _stability(layout, support, limit)
        spent = time.perf_counter() - t
        meter.pause(spent)
        stand_seconds += spent
        analyses += 1
        return rep

    left = meter.left
    counts = _WindowCounts(t0)  # every search's windows, for the summary
    counted_search = functools.partial(_search, counts=counts, meter=meter)

    if progress:
        progress(f"hollow K={k}: warm start {warm_mode}")
    starts = []
    pruned0 = 0  # bricks the pruning drops, over all phases
    if warm_mode in ("shell", "best"):
        lay = op_warm_start(shell, seed=seed, schedule=schedule)
        starts.append(("shell", Hollowed(shell.copy(), lay)))
    if warm_mode in ("solid", "best"):
        lay = op_warm_start(voxels, seed=seed, surface=border, schedule=schedule)
        starts.append(("solid", hollow_from_solid(lay, shell)))
    if warm_mode == "pruned":  # the solid solved as by `legocp solve`, then pruned
        lay = op_warm_start(voxels, seed=seed, surface=border, schedule=schedule)
        solid_state, _, interrupted = counted_search(
            Hollowed(voxels.copy(), lay), left(0.5), seed, True, workers, progress, **opts)
        pruned_state, pruned0 = prune_supports(solid_state, shell, rng)
        starts.append(("pruned", pruned_state))
    warm_seconds = time.perf_counter() - t0
    stats: dict = {}
    rounds = columns_added = 0
    chosen = starts[0][0]
    if len(starts) > 1:  # "best": the first connecting search decides
        results = []
        for name, st in starts:
            st, _, intr = counted_search(st, left(0.15), seed, False, workers, progress,
                                         **opts)
            interrupted |= intr
            results.append((st.objective(cost), name, st))
        results.sort(key=lambda r: r[0])
        _, chosen, state = results[0]
    else:
        state = starts[0][1]
    free_mask = interior  # cells a support may take: unused interior

    # 2. connect: under "voxels", first the connect windows on the shell alone (they join
    # components without a voxel); then columns along a minimum spanning forest for what
    # is left, then the connect windows again
    if cost and search and not interrupted and state.objective()[0] > 1:
        state, _, interrupted = counted_search(state, left(CONNECT_FIRST_SHARE), seed, False,
                                               workers, progress, **opts)
    while not interrupted and rounds < MAX_ROUNDS:
        n_comp = state.objective()[0]
        if n_comp <= 1:
            break
        labels = _voxel_labels(state.layout)
        sup, n_sup = connect_supports(labels, free_mask & ~state.solid, rng)
        state, added = _add_bricks(state, sup)
        rounds += 1
        columns_added += n_sup
        if not added:
            break
        if progress:
            progress(f"hollow K={k}: {plural(n_sup, 'connecting support')} (columns and "
                     f"stitches, {added} voxels)")
    # What no column joins goes to the connect windows, with the extension a solid solve
    # gets under the automatic budget (components come first); if that fails, every
    # interior voxel is made available (as 1x1 bricks) and the windows try again: the
    # pruning of phase 3 takes back what is not needed. Under "voxels", before that, the
    # exact windows choose interior voxels themselves, each at its cost
    # (legocp.exact.optional): only those that join components.
    for fallback in (False, "optional", "near", True) if cost else (False, True):
        if not search or interrupted or state.objective()[0] <= 1:
            break
        if fallback == "optional":
            if progress:
                progress(f"hollow K={k}: windows that choose interior voxels")
            state, _, interrupted = counted_search(
                state, max(left(0.5), 0.5 * budget), seed + 1, False, workers, progress,
                optional=(voxels, interior), voxel_cost=True,
                **{"window_time": 0.25, **opts})
            continue
        if fallback == "near":  # the interior around the smaller components only
            from types import SimpleNamespace

            from .graphs import components as brick_components

            _, lab = brick_components(state.layout)
            main = np.bincount(lab).argmax()
            none = np.zeros(0, dtype=np.int64)
            near = SimpleNamespace(failing_joints=none, joint_lower=none, joint_upper=none,
                                   failing_bricks=np.flatnonzero(lab != main))
            cand = slab_supports(state, near, interior & ~state.solid, NEAR_SPAN, NEAR_MARGIN)
            if cand is None:
                continue
            state = cand
            if progress:
                progress(f"hollow K={k}: the interior near the detached components made "
                         "available")
        if fallback is True:
            free = np.argwhere(interior & ~state.solid)
            state, added = _add_columns(state, np.column_stack(
                [free[:, :2], free[:, 2] - 1, free[:, 2] + 1]))
            if not added:
                break
            if progress:
                progress(f"hollow K={k}: every interior voxel made available")
        limit = left(0.5)
        if time_limit is None:
            limit = max(limit, min(CONNECT_EXTENSION * budget, budget + CONNECT_EXTRA_SECONDS))
        state, _, interrupted = counted_search(state, limit, seed, False, workers, progress,
                                               **opts)

    # Under "voxels", a shell still disconnected with every interior voxel made available
    # gets the solid's own pipeline (the warm start "pruned": OP on the solid, its search,
    # then pruned), kept when it has fewer components (components come first).
    if cost and search and not interrupted and state.objective()[0] > 1:
        if progress:
            progress(f"hollow K={k}: still disconnected: the solid solved, then pruned")
        lay = op_warm_start(voxels, seed=seed, surface=border, schedule=schedule)
        solid_state, _, interrupted = counted_search(
            Hollowed(voxels.copy(), lay), max(left(0.5), budget), seed, False, workers,
            progress, **opts)
        solid_state, dropped = prune_supports(solid_state, shell, rng)
        if solid_state.objective()[0] < state.objective()[0]:
            state, chosen = solid_state, "pruned"
            pruned0 += dropped

    # 4. bricks, as without ``stable``; with it, one more slice is kept for after the
    # stand phase (the windows tile the columns it adds into larger bricks).
    slices = max(1, SLICES - 1)
    pruned = pruned0
    brick_opts = dict(opts)
    if interior_windows:
        brick_opts.setdefault("window_time", 0.25)
    for i in range(slices):
        if not search or interrupted:
            break
        state, stats, interrupted = counted_search(
            state, left(1.0 / (slices - i + int(stable))), seed + i, True, workers, progress,
            optional=(voxels, interior) if interior_windows else None, voxel_cost=cost,
            **brick_opts)
        if interrupted:
            break
        if state.objective()[0] == 1:  # a disconnected one keeps its whole solid (prover)
            state, dropped = prune_supports(state, shell, rng)
            pruned += dropped

    # 4. stand (``stable``), on the final bricks: the analyses are the expensive part
    # (seconds each at medium; an analysis of the layout before the brick search would be
    # thrown away), so a layout that stands costs one. See _stand_phase.
    report = None
    stand_record = None
    if stable and not interrupted:
        from .stable import STABLE_SECONDS

        stand_budget = STABLE_SECONDS if stable_time is None else float(stable_time)
        ctx = _StandContext(voxels=voxels, shell=shell, interior=interior, support=support,
                            analyse=analyse, stand_time=stand_time, seed=seed,
                            workers=workers, progress=progress, k=k, cost=cost,
                            budget=budget, search=search, meter=meter,
                            rebond_time=stand_budget, opts=opts, counts=counts)
        state, report, stand_record, interrupted = _stand_phase(ctx, state)
        rounds += stand_record["rounds"]
        columns_added += stand_record["columns"]
        analyses += stand_record["rebond_analyses"]
        stand_seconds = stand_record["seconds"]
    seconds = time.perf_counter() - t0
    if report is None and physics and not interrupted:  # the solve's analysis
        report = _stability(state.layout, support, physics_time)
    validate_layout(voxels, state.layout, optional=interior)
    # secondary components on the given surface, where it is built (default: the built
    # solid's own border)
    metrics = layout_metrics(state.solid, state.layout, seed=seed,
                             surface=None if surface is None else surface & state.solid)
    used = int((state.solid & interior).sum())
    metrics["hollow"] = {
        "k": int(k), "shell_voxels": int(shell.sum()), "interior_voxels": int(interior.sum()),
        "support_voxels": used, "built_voxels": int(state.solid.sum()),
        "solid_voxels": int(voxels.sum()), "rounds": rounds, "columns": columns_added,
        "pruned_bricks": pruned,
        "objective": objective, "warm_mode": warm_mode, "warm_chosen": chosen,
        "support": support,
        "stable": None if report is None or report.stable is None else bool(report.stable),
        "stability_method": None if report is None else report.method,
        "max_utilisation": None if report is None or report.stable is None
        or not np.isfinite(report.max_utilisation)  # the "ipm" answer measures none
        else round(float(report.max_utilisation), 4),
        "failing_bricks": None if report is None else int(len(report.failing_bricks)),
        "analyses": analyses, "stand_seconds": round(stand_seconds, 3),
        "repair": None if stand_record is None else stand_record["repair"],
        "slabs": 0 if stand_record is None else stand_record["moves"].get("slabs", 0),
        "stand_bricks_added": None if stand_record is None
        else int(state.layout.n_bricks - stand_record["bricks_before"]),
    }
    metrics["seconds"] = seconds
    if stand_record is not None:  # the stand phase's outcome, as a solid's --stable has
        stand_record.update(bricks_after=int(state.layout.n_bricks),
                            support_voxels_after=used,
                            stable_after=metrics["hollow"]["stable"])
        metrics["hollow"]["stable_search"] = metrics["stable_search"] = {
            f: v for f, v in stand_record.items()
            if f not in ("rebond_analyses", "rebond_seconds", "columns", "repair")}
    if report is not None:
        metrics["physics"] = report.record(state.layout.bricks)
    info = {"name": "legocp", "version": __version__, "warm": "op", "windows": windows,
            "seed": seed, "schedule": schedule, "warm_seconds": warm_seconds,
            "seconds": seconds, "window_stats": {**stats, **counts.record()},
            "hollow": int(k)}
    if bounds and not interrupted:
        try:
            if hollow_bound is not None:
                hb = hollow_bound.result()
            else:
                from .bounds import brick_lower_bound

                hb = brick_lower_bound(voxels, time_limit=bound_time, optional=interior)
            # bricks: the hollow bound (valid for every choice of supports), not the
            # bound of the built solid; components: the built solid's islands and proofs
            add_bounds(state.solid, state.layout, metrics, prove_time=prove_time,
                       bound_time=bound_time, seed=seed, brick_bound=hb)
            metrics["hollow"]["bricks_bound"] = int(hb["bound"])
        except KeyboardInterrupt:
            metrics.pop("bounds", None)
            interrupted = True
    return SolveResult(state.layout, metrics, info, seconds, True, interrupted)
