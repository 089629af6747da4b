"""The large-neighbourhood search: free a window of the layout, re-solve it, keep the best.

Three kinds of windows, cheapest first (see :func:`exact_lns` for the order of phases):

* the paper's Algorithm 2 (:mod:`legocp.reassembly`), kept only when no worse, while the
  layout is disconnected: milliseconds each, and made for OP layouts;
* greedy re-tiling windows (:mod:`legocp.retile`), compiled, thousands of times cheaper
  than an exact window: they take the easy savings of bricks;
* exact CP-SAT windows (:mod:`legocp.exact.window`). While the layout has more than one
  component, on a random secondary component (never the largest), centred on one of its
  bricks that touches another component in its layer (the paper's rule); once connected,
  once the greedy windows have stalled, brick-saving windows (the rule below).

Brick-saving exact windows: the greedy re-tiler stalls because it tiles a layer largest
brick first, which is not a minimum tiling, and it keeps only strict improvements. Once
it has stalled, windows of one layer, 14 x 14 (:data:`IMPROVE_SHAPES`), are chosen by
their *tiling LP* (``window_lp``, the default; :func:`legocp.bounds.cover_lp`: HiGHS, 4 to
10 ms on such a window). The LP of exact covers of a layer region is nearly integral: on
120 windows of a greedy-stalled BRICKS medium layout (kitten, 12 x 12) its bound equalled
the window's exact minimum tiling every time, and no window at its bound could be
improved, where the fast bound closes only a third of them. Rule: draw up to
:data:`IMPROVE_CANDIDATES` windows, each centred on a brick drawn with probability
inversely proportional to its area (small bricks are where bricks can be saved) times its
layer's excess over the layer's lower bound, less where a window was already found at its
LP bound (:func:`_improve_centre`, :data:`CHECKED_WEIGHT`); the first whose bricks exceed
its LP bound is the window. Its cover from the LP (the optimum when integral, else its
integral part plus CP-SAT on a few left-over cells: :func:`legocp.bounds.lp_tiling`) is
applied directly when the re-validated whole layout stays no worse
(:meth:`LnsState.try_rows`); otherwise (the cover splits a component, or there is none) CP-SAT solves the
window under connectivity with the LP bound as its objective's floor. After
:data:`CLOSED_STOP` draws in a row at their bound the windows grow (:data:`LP_GROW`).
Measured with equal CPU for both (experiments/bench_budget.py --clock cpu,
experiments/reports/exact, section 2): at 10 x the default budget 4.1 % fewer bricks than
greedy-only on the 25 BRICKS low models, 3.3 to 3.5 % on the 25 medium ones (three
runs), 4.2 % on 5 high
ones; at 1 x the same as greedy-only (0.0 to 0.25 % fewer). Before (the same
windows, 12 x 12, chosen among 4 by their excess over the fast region bound
:func:`legocp.exact.window.region_brick_bound`, every one solved by CP-SAT; still
``window_lp=False``): at 10 x the default budget 1.8 % fewer bricks than greedy-only on
the 25 BRICKS low models, 1.5 % on the 25 medium ones, 1.7 % on 5 high ones.

A window's answer is accepted only if the re-validated whole layout is lexicographically
no worse in (components, bricks). One window a solve: several disjoint windows in one
CP-SAT model were measured no cheaper (BRICKS low, 6 x 6 x 4 windows, CPU time: three in
one model 0.97 times the three solved apart, six 1.3 times). Connecting windows' sides
adapt (the CP-SAT Primer's LNS chapter), and brick-saving ones' with
``improve_shapes=None``: they grow while solves finish fast and nothing improves,
and shrink when a solve hits its time limit. The search stops on the time limit, an
iteration limit, or ``patience`` windows without improvement; Ctrl-C returns the best
layout so far.

Examples
--------
>>> import numpy as np
>>> from legocp.warm import op_warm_start
>>> vox = np.ones((6, 6, 4), dtype=bool)
>>> out = exact_lns(vox, op_warm_start(vox, seed=1), time_limit=5, seed=1)
>>> out.stats["components"], out.stats["bricks"] <= op_warm_start(vox, seed=1).n_bricks
(1, True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .exact.placements import run_ids
from .graphs import owner_components, pair_components, touching_other_component
from .layout import Layout, LayoutError, expand_cells, owner_grid, validate_layout
from .outcome import WindowOutcome
from .retile import greedy_windows
from .text import plural

__all__ = ["LnsState", "exact_lns", "greedy_lns", "auto_time_limit", "WindowSizer", "island_floor",
           "CONNECT_EXTENSION", "CONNECT_EXTRA_SECONDS"]

#: (side, height) of the greedy windows, in the order they run; measured on BRICKS low
#: and medium models, one-layer windows harvest fastest and 10 x 10 x 2 ones go deepest.
GREEDY_SHAPES = ((8, 1), (10, 2), (6, 2))

#: (x, y, z) sides of the brick-saving exact windows, in turn, once the greedy has stalled.
#: One layer: what the greedy cannot do is tile a layer's region optimally (it lays the
#: largest brick first) while keeping every bond the layout needs. Measured with CP-SAT
#: alone from greedy-stalled layouts of three BRICKS medium models, 90 windows each, 4
#: candidates (bricks saved / CPU seconds): 12x12x1 31 / 4.6 s, 16x16x1 59 / 10.3 s,
#: 24x24x1 83 / 62 s, 6x6x4 11 / 4.5 s, 12x12x3 53 / 23 s, 16x16x2 80 / 36 s. With the
#: tiling LP choosing them (10 x the budget, 6 medium models, bricks in all): 12 x 12
#: 8,979-8,944, 14 x 14 8,971, 16 x 16 8,957-8,984, 20 x 20 9,119 (the LP's time grows
#: faster than the windows' savings; greedy-only 9,239).
IMPROVE_SHAPES = ((14, 14, 1),)

#: Brick-saving windows drawn per solve; the one whose bricks exceed the bound of their
#: voxels the most is solved (:meth:`_Search._improve_window`). Measured as above on
#: 16x16x1 windows: 1 candidate 33 bricks saved in 90 windows, 4: 59, 8: 72 (the bound
#: costs 2 to 3 ms a candidate); 2 was worse than 4 at 10 x the default budget.
IMPROVE_CANDIDATES = 4

#: With ``window_lp``, a brick inside a window already found at its tiling LP bound is
#: drawn as a centre with this weight times the others' (see :func:`_improve_centre`).
#: Measured within the noise (6 BRICKS medium models, 10 x, bricks in all: 8,899 at 1.0,
#: 8,911 at 0.2, 8,917 at 0.05; greedy-only 9,239); so are 8 candidates instead of 4
#: (8,915) and queueing the windows next to one that saved bricks (8,896-8,913).
CHECKED_WEIGHT = 0.2

#: LP-chosen windows that met their bound :data:`CLOSED_STOP` times in a row grow by this
#: much a side, up to :data:`LP_MAX_SIDE` (a 24 x 24 layer window's LP: about 50 ms).
LP_GROW = 4
LP_MAX_SIDE = 26

#: The brick-saving phase ends after this many draws in a row whose every candidate met
#: its region bound (the layout is then at the bound wherever windows go: a solid box).
#: Draws for a second brick-saving window apart from the first (pairs, solved side by
#: side once a core is free: :class:`legocp.beside.Lockstep`).
PAIR_DRAWS = 3

CLOSED_STOP = 25

#: Under the automatic budget, how many times longer the connecting phases may go on while
#: the layout is disconnected (a few hard OP starts at low resolution connect only after
#: 0.1 to 0.3 s, where the budget is 0.05 s), but at most :data:`CONNECT_EXTRA_SECONDS`
#: more: a shape that cannot be connected (dragonstand high) would otherwise spend 10 x.
CONNECT_EXTENSION = 10.0
CONNECT_EXTRA_SECONDS = 2.0

# Brickr's mean time on BRICKS measured on this machine (low, medium, high resolution),
# against mean voxels. The default budget of the window search is 0.4 of it, interpolated
# in log-log, so that with the warm start and the last window's overrun the whole solve
# stays within half of Brickr's time (measured: 0.058 s at low with 0.45).
_BRICKR_VOXELS = np.log([1850.0, 14600.0, 128000.0])
_BRICKR_SECONDS = np.log([0.115, 0.91, 27.1])


def solve_region(*args, **kwargs):
    """:func:`legocp.exact.window.solve_region`, imported on the first exact window, so that
    OR-Tools is loaded only when a CP-SAT model is built (a small shape connected by the
    greedy windows in its budget never pays its import)."""
    from .exact.window import solve_region as real

    return real(*args, **kwargs)


def auto_time_limit(n_voxels: int, factor: float = 0.40) -> float:
    """Default time budget for a model of ``n_voxels``: ``factor`` x Brickr's time.

    Brickr's time is interpolated in log-log between the three BRICKS resolutions, taken
    as linear in the voxels below the smallest and extrapolated along the last segment
    above the largest; the budget is never under 0.02 s.
    """
    v = np.log(max(n_voxels, 1))
    if v < _BRICKR_VOXELS[0]:
        t = np.exp(_BRICKR_SECONDS[0]) * n_voxels / np.exp(_BRICKR_VOXELS[0])
    elif v > _BRICKR_VOXELS[2]:
        slope = ((_BRICKR_SECONDS[2] - _BRICKR_SECONDS[1])
                 / (_BRICKR_VOXELS[2] - _BRICKR_VOXELS[1]))
        t = np.exp(_BRICKR_SECONDS[2] + slope * (v - _BRICKR_VOXELS[2]))
    else:
        t = np.exp(np.interp(v, _BRICKR_VOXELS, _BRICKR_SECONDS))
    return float(max(factor * t, 0.02))


class LnsState:
    """The current layout as flat arrays: brick rows, owner grid, and a component label
    (a representative brick) per brick."""

    def __init__(self, voxels: np.ndarray, layout: Layout, colour: np.ndarray | None = None,
                 optional: np.ndarray | None = None, voxel_cost: bool = False):
        self.voxels = voxels
        self.colour = colour  # colour classes per voxel (legocp.colour.labels) or None
        # voxels covered at most once (a hollow model's interior), or None: windows then
        # also free the unused optional cells of their box (legocp.exact.optional)
        self.optional = optional
        # with optional voxels: the objective is (components, voxels covered, bricks)
        self.voxel_cost = bool(voxel_cost) and optional is not None
        self.runs = run_ids(voxels)
        self.n_runs = int(self.runs.max()) + 1
        self.rejected_invalid = 0  # window answers refused by the validator (a model bug)
        self._lp_cache: dict = {}  # region_lp's answers by the freed cells
        self.checked: np.ndarray | None = None  # cells of windows found at their LP bound
        self.checked_weight = CHECKED_WEIGHT  # a centre's weight there (_improve_centre)
        self.lp_solved = 0  # tiling LPs solved (cache misses)
        self.lp_cells = 0  # their cells, for a work budget (legocp.budget)
        self.set_rows(layout.bricks)

    def set_rows(self, rows: np.ndarray) -> None:
        self.rows = np.asarray(rows, dtype=np.int32)
        self.owner = owner_grid(self.voxels.shape, self.rows)
        self.n_components, self.labels = owner_components(self.owner, len(self.rows))
        self._pairs = None  # the run graph's edges, built on the first window that needs it

    def fixed_groups(self, is_freed: np.ndarray) -> tuple[int, np.ndarray]:
        """:func:`legocp.exact.window.run_groups` of the bricks not freed (``is_freed``
        per brick, one more False entry): from the run graph of the whole layout, built
        once per layout, less the freed bricks' edges, with no pass over the grid (a
        window on a BRICKS high model: 34 ms a window in ``run_groups``, 4 ms here)."""
        if self._pairs is None:
            a, b, who = [], [], []
            for axis in (0, 1):  # horizontal neighbours under one brick join their runs
                o = np.moveaxis(self.owner, axis, 0)
                r = np.moveaxis(self.runs, axis, 0)
                same = (o[:-1] >= 0) & (o[:-1] == o[1:])
                a.append(r[:-1][same])
                b.append(r[1:][same])
                who.append(o[:-1][same])
            self._pairs = (np.concatenate(a), np.concatenate(b), np.concatenate(who))
        a, b, who = self._pairs
        keep = ~is_freed[who]
        return pair_components(a[keep], b[keep], self.n_runs)

    @property
    def objective(self) -> tuple[int, ...]:
        """(components, bricks), or with ``voxel_cost`` (components, voxels covered,
        bricks)."""
        return self._objective(int(self.n_components), self.rows)

    def _objective(self, components: int, rows: np.ndarray) -> tuple[int, ...]:
        if self.voxel_cost:
            covered = int((rows[:, 3].astype(np.int64) * rows[:, 4]).sum()) if len(rows) else 0
            return (components, covered, len(rows))
        return (components, len(rows))

    def layout(self) -> Layout:
        return Layout.from_bricks(self.voxels.shape, self.rows)

    def box_bricks(self, lo, hi) -> np.ndarray:
        sub = self.owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        ids = np.unique(sub)
        return ids[ids >= 0]

    def _freed_box(self, freed_ids: np.ndarray):
        """``(lo, cells)``: the corner of the bounding box of the bricks ``freed_ids`` and
        their cells on that box (no pass over the whole grid)."""
        r = self.rows[freed_ids]
        lo = r[:, :3].min(axis=0)
        hi = np.max(r[:, :3] + np.column_stack([r[:, 3], r[:, 4], np.ones(len(r), r.dtype)]),
                    axis=0)
        is_freed = np.zeros(len(self.rows) + 1, dtype=bool)
        is_freed[freed_ids] = True
        return lo, is_freed[self.owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]]

    def region_bound(self, freed_ids: np.ndarray) -> int:
        """:func:`legocp.exact.window.region_brick_bound` of the cells of ``freed_ids``,
        computed on the bounding box of those bricks only (no pass over the whole grid)."""
        from .exact.window import region_brick_bound

        return region_brick_bound(self._freed_box(freed_ids)[1])

    def region_lp(self, freed_ids: np.ndarray) -> tuple[int, np.ndarray | None]:
        """:func:`legocp.bounds.lp_tiling` of the cells of ``freed_ids``: ``(bound,
        rows)``, ``rows`` a cover from the LP's optimum in grid coordinates, or None."""
        from .bounds import lp_tiling

        lo, cells = self._freed_box(freed_ids)
        # the LP depends on the cells alone: a window drawn again over the same cells
        # (the same bricks) is answered from the cache
        key = (*lo.tolist(), *cells.shape, np.packbits(cells).tobytes())
        hit = self._lp_cache.get(key)
        if hit is None:
            hit = self._lp_cache[key] = lp_tiling(cells)
            self.lp_solved += 1
            self.lp_cells += int(cells.sum())
        bound, rows = hit
        if self.checked is not None and bound >= len(freed_ids):
            x, y, z = np.nonzero(cells)
            self.checked[x + lo[0], y + lo[1], z + lo[2]] = True
        if rows is not None:
            rows = rows + np.concatenate([lo, [0, 0]]).astype(np.int32)
        return bound, rows

    def try_rows(self, freed_ids: np.ndarray, rows: np.ndarray) -> tuple[bool, bool]:
        """Replace the bricks ``freed_ids`` by ``rows`` (meant to cover their cells
        exactly) if the re-validated whole layout is no worse in (components, bricks).
        Returns ``(accepted, improved)``; a refused answer leaves everything as it was."""
        is_freed = np.zeros(len(self.rows) + 1, dtype=bool)
        is_freed[freed_ids] = True
        # no component count predicted: at best the current one
        return self._apply(is_freed, is_freed[self.owner], rows, self.n_components)

    def try_region(self, freed_ids: np.ndarray, box=None, **solve_options):
        """Re-solve the cells of ``freed_ids``; apply the answer if no worse. Returns
        ``(accepted, improved, result)``. With optional voxels, ``box`` (``(lo, hi)``)
        adds the unused optional cells inside it to the freed cells."""
        job = self.region_job(freed_ids, box, **solve_options)
        res = solve_region(*job["args"], **job["kwargs"])
        return (*self.apply_region(job, res), res)

    def region_job(self, freed_ids: np.ndarray, box=None, **solve_options) -> dict:
        """The model of :meth:`try_region` for the current layout, to solve with
        :func:`solve_region` (``args``, ``kwargs``) and apply with :meth:`apply_region`."""
        is_freed = np.zeros(len(self.rows) + 1, dtype=bool)
        is_freed[freed_ids] = True
        freed = is_freed[self.owner]  # owner -1 maps to the last, False entry
        fixed_owner = np.where(freed, -1, self.owner)
        opt = None
        if self.optional is not None:
            if box is not None:
                (x0, y0, z0), (x1, y1, z1) = box
                sl = np.s_[x0:x1, y0:y1, z0:z1]
                freed[sl] |= self.optional[sl] & (self.owner[sl] < 0)
            opt = self.optional
            solve_options["optional"] = opt
            if self.voxel_cost:
                solve_options["voxel_cost"] = True
        else:
            solve_options.setdefault("groups", self.fixed_groups(is_freed))
        return {"args": (self.voxels, self.runs, fixed_owner, freed),
                "kwargs": dict(hint_rows=self.rows[freed_ids], labels=self.colour,
                               **solve_options),
                "is_freed": is_freed, "freed": freed, "opt": opt, "rows": self.rows}

    def apply_region(self, job: dict, res) -> tuple[bool, bool]:
        """Apply ``res`` (:func:`solve_region` of ``job``) if no worse: ``(accepted,
        improved)``. The layout may have changed since the job was made, elsewhere: its
        freed bricks are then found again by their cells (their ids shift)."""
        if res.rows is None:
            return False, False
        is_freed, freed = job["is_freed"], job["freed"]
        if job["rows"] is not self.rows:
            ids = np.unique(self.owner[freed])
            is_freed = np.zeros(len(self.rows) + 1, dtype=bool)
            is_freed[ids[ids >= 0]] = True
            if job["opt"] is None and not np.array_equal(is_freed[self.owner], freed):
                return False, False  # a freed brick has changed meanwhile
        return self._apply(is_freed, freed, res.rows, res.components,
                           None if job["opt"] is None else freed & job["opt"])

    def _apply(self, is_freed: np.ndarray, freed: np.ndarray, rows: np.ndarray,
               components: int, optional: np.ndarray | None = None) -> tuple[bool, bool]:
        """Put ``rows`` in place of the bricks ``is_freed`` (per brick, one more False
        entry) if they are a legal exact cover of the ``freed`` voxels (``optional``: the
        freed cells covered at most once) and the whole layout is no worse in
        (components, bricks); ``components`` is what the caller expects, checked after.
        Returns ``(accepted, improved)``; a refused answer leaves everything as it was."""
        # The whole layout stays legal exactly when the new bricks are a legal exact cover
        # of the freed voxels: check that with the one validator before anything changes.
        try:
            validate_layout(freed, Layout.from_bricks(self.voxels.shape, rows),
                            optional=optional)
        except LayoutError:
            self.rejected_invalid += 1
            return False, False
        before = self.objective
        kept = ~is_freed[:-1]
        new = np.asarray(rows, dtype=np.int64).reshape(-1, 5)
        predicted = (components, int(kept.sum()) + len(new))
        if self.voxel_cost:  # the covered voxels less the freed bricks' plus the new ones'
            old = self.rows[~kept].astype(np.int64)
            predicted = (components, before[1] - int((old[:, 3] * old[:, 4]).sum())
                         + int((new[:, 3] * new[:, 4]).sum()), predicted[1])
        if predicted > before:
            return False, False
        # _replace and set_rows make new arrays: the old ones are the snapshot to go back to
        saved = (self.rows, self.owner, self.n_components, self.labels, self._pairs)
        if self.optional is None:
            self._replace(is_freed, rows)
        else:
            self.set_rows(np.concatenate([self.rows[kept], rows]))
        if self.objective > before:  # the model predicted wrongly: never accept worse
            self.rows, self.owner, self.n_components, self.labels, self._pairs = saved
            return False, False
        return True, self.objective < before

    def _replace(self, is_freed: np.ndarray, new: np.ndarray) -> None:
        """:meth:`set_rows` with the kept bricks first and ``new`` after them, updating
        the owner grid and the run graph's edges instead of rebuilding them from every
        brick: only the kept bricks' ids shift (a gather) and the new bricks' cells are
        written. On a BRICKS high model this took an accepted window's bookkeeping from
        about 30 ms (every brick's cells expanded) to a few."""
        keep = ~is_freed[:-1]
        n_keep = int(keep.sum())
        remap = np.append(np.cumsum(keep) - 1, -1).astype(np.int32)
        remap[:-1][~keep] = -1  # freed cells: empty until the new bricks are written
        owner = remap[self.owner]  # owner -1 maps to the appended -1
        new = np.asarray(new, dtype=np.int32)
        idx, x, y, z = expand_cells(new)
        owner[x, y, z] = n_keep + idx
        if self.checked is not None:
            self.checked[x, y, z] = False  # new bricks: worth a window again
        pairs = None
        if self._pairs is not None:
            a, b, who = self._pairs
            k = keep[who]
            na, nb, nw = _brick_pairs(self.runs, new, idx, x, y, z)
            pairs = (np.concatenate([a[k], na]), np.concatenate([b[k], nb]),
                     np.concatenate([remap[who[k]], n_keep + nw]))
        self.rows = np.concatenate([self.rows[keep], new])
        self.owner = owner
        self.n_components, self.labels = owner_components(self.owner, len(self.rows))
        self._pairs = pairs


def _brick_pairs(runs, rows, idx, x, y, z):
    """The run graph's edges that ``rows`` make (cells ``idx, x, y, z`` of
    :func:`legocp.layout.expand_cells`): each pair of horizontally adjacent cells of one
    brick joins their runs, as in :meth:`LnsState.fixed_groups`."""
    r = rows[idx]
    a, b, who = [], [], []
    for axis in (0, 1):
        inner = (x if axis == 0 else y) < r[:, axis] + r[:, 3 + axis] - 1
        xs, ys, zs = x[inner], y[inner], z[inner]
        a.append(runs[xs, ys, zs])
        b.append(runs[xs + (axis == 0), ys + (axis == 1), zs])
        who.append(idx[inner])
    return np.concatenate(a), np.concatenate(b), np.concatenate(who).astype(np.int32)


@dataclass
class WindowSizer:
    """Adaptive window sides (x = y = ``side``, z = ``height``)."""

    side: int = 6
    height: int = 4
    min_side: int = 3
    max_side: int = 16
    fast: float = 0.3

    def dims(self) -> tuple[int, int, int]:
        return self.side, self.side, self.height

    def update(self, res, time_limit: float, improved: bool,
               deterministic: bool = False) -> None:
        """Shrink after a solve that was not proven optimal; grow after a fast optimal one
        that saved nothing. ``deterministic``: read no clock (a search bounded by window
        counts must not depend on machine load), so every optimal solve counts as fast."""
        if res.status not in ("optimal",):
            self.side = max(self.min_side, self.side - 1)
            self.height = max(2, min(self.height, self.side // 2 + 1))
        elif not improved and (deterministic or res.seconds < self.fast * time_limit):
            self.side = min(self.max_side, self.side + 1)
            self.height = min(6, max(self.height, self.side // 2))


def _det_per_second() -> float:
    from .budget import DET_PER_SECOND

    return DET_PER_SECOND


def _greedy_batches(n_windows: int, shape) -> int:
    """The batches :func:`legocp.retile.greedy_windows` runs ``n_windows`` in (each ends
    with a pass over the grid)."""
    from .retile import BATCH, BATCH_VOXELS

    size = int(np.prod(shape))
    batch = max(1, BATCH * BATCH_VOXELS // size) if size > BATCH_VOXELS else BATCH
    return -(-int(n_windows) // batch)


def _greedy_window_work(side: int, height: int, shape) -> float:
    """The work (:data:`legocp.budget.RATES`) of one greedy window of these sides, its
    share of a batch's pass over the grid included."""
    from .budget import RATES
    from .retile import BATCH, BATCH_VOXELS

    r = RATES["greedy"]
    size = int(np.prod(shape))
    batch = max(1, BATCH * BATCH_VOXELS // size) if size > BATCH_VOXELS else BATCH
    return r["window_cells"] * side * side * height + r["grid_passes"] * size / batch


def _charge_greedy(budget, n_windows: int, side: int, height: int, shape) -> None:
    budget.charge("greedy", window_cells=n_windows * side * side * height,
                  grid_passes=_greedy_batches(n_windows, shape) * int(np.prod(shape)),
                  calls=1)


def _window_box(centre, dims, shape):
    lo = np.array([max(0, c - d // 2) for c, d in zip(centre, dims)])
    hi = np.minimum(lo + np.array(dims), shape)
    return lo, hi


def _connect_centre(state: LnsState, rng) -> tuple | None:
    """A cell of a brick of a random secondary component that touches another component."""
    labels = state.labels
    sizes = np.bincount(labels, weights=state.rows[:, 3] * state.rows[:, 4])
    main = int(np.argmax(sizes))
    cand = np.flatnonzero(touching_other_component(state.owner, labels) & (labels != main))
    if len(cand) == 0:
        cand = np.flatnonzero(labels != main)
    comps = np.unique(labels[cand])
    comp = rng.choice(comps)
    brick = state.rows[rng.choice(cand[labels[cand] == comp])]
    return (int(brick[0] + rng.integers(brick[3])), int(brick[1] + rng.integers(brick[4])),
            int(brick[2]))


def _improve_centre(state: LnsState, rng, layer_bound: np.ndarray | None = None,
                    region_slack: tuple | None = None) -> tuple:
    """The origin of a brick drawn with weight ``1 / area`` (small bricks are where bricks
    can be saved), times, with ``layer_bound``, its layer's *excess*.

    The excess of layer z is ``bricks(z) - bound(z) + 1/4`` (``bound`` a lower bound on
    the layer's own tiling, :func:`legocp.bounds.layer_fractional_bounds`), shared among
    the layer's bricks: a layer far above its bound is where a window can still save
    bricks, while a layer at its bound can only gain when its neighbours change (the
    1/4).

    ``region_slack`` (``(labels, bounds)``: the layer regions of
    :func:`legocp.bounds.layer_lp_bound`, labelled from 1, and a bound per region, from
    a bound computed beside the search, :class:`legocp.beside.Lockstep`) does the same
    per region instead of per layer, with the region's LP bound: a brick lies in one
    region, and bricks above their region's LP value are where the certified gap is.
    """
    rows = state.rows
    w = 1.0 / (rows[:, 3] * rows[:, 4]).astype(float)
    if region_slack is not None:
        labels, bounds = region_slack
        reg = labels[rows[:, 0], rows[:, 1], rows[:, 2]] - 1
        count = np.bincount(reg, minlength=len(bounds)).astype(float)
        excess = np.maximum(count - bounds, 0.0) + 0.25
        w = w * (excess / np.maximum(count, 1.0))[reg]
    elif layer_bound is not None:
        z = rows[:, 2]
        count = np.bincount(z, minlength=len(layer_bound)).astype(float)
        excess = np.maximum(count - layer_bound[:len(count)], 0.0) + 0.25
        w = w * (excess / np.maximum(count, 1.0))[z]
    if state.checked is not None:
        # bricks inside a window whose tiling LP met its bricks: tried, most likely
        # nothing to save there until something near them changes
        seen = state.checked[rows[:, 0], rows[:, 1], rows[:, 2]]
        w = w * np.where(seen, state.checked_weight, 1.0)
    brick = rows[rng.choice(len(rows), p=w / w.sum())]
    return (int(brick[0]), int(brick[1]), int(brick[2]))


class _TargetReached(Exception):
    """The layout reached ``stop_at``: the search ends with it."""


class _Search:
    """Counters, clock, trace and the current layout of one LNS run."""

    def __init__(self, voxels, layout, time_limit, rng, deterministic, progress, trace,
                 connect_limit=None, colour=None, optional=None, voxel_cost=False,
                 budget=None, component_floor=None):
        self.voxels = voxels
        self.colour = colour  # colour classes that every window keeps, or None
        # fewest components of any layout (an int, a callable computing it, or None: 1)
        self.floor = component_floor
        self.optional = optional  # voxels covered at most once (hollow), or None
        self.voxel_cost = voxel_cost  # with optional: covered voxels before bricks
        self.t0 = time.perf_counter()
        # a work budget (legocp.budget): then "elapsed" is the work charged since the
        # start, and nothing the search decides reads the clock
        self.budget = budget
        self.work0 = 0.0 if budget is None else budget.used
        self.lp_cells_charged = 0
        self.time_limit = time_limit
        # the deadline of the phases that connect (components come first)
        self.connect_limit = max(time_limit, connect_limit or time_limit)
        self.rng = rng
        self.deterministic = deterministic  # bounded by window counts: never read the clock
        self.progress = progress
        self.rows = layout.bricks
        self.state: LnsState | None = None
        self.g_tried = self.g_accepted = 0
        self.r_tried = self.r_accepted = 0
        self.tried = self.accepted = self.improved = self.since = 0
        self.spent = 0.0
        self.t_connected = None
        self.trace: list | None = [] if trace else None
        self.layer_bound: np.ndarray | None = None  # per-layer bounds guiding the windows
        self.region_slack: tuple | None = None  # or per layer region (legocp.beside)
        # a budget for a second core (left free by a bound computed beside, its work
        # left: legocp.beside.Lockstep): brick-saving windows then come in pairs, the
        # second solved in a worker thread and charged to it
        self.spare = None
        self.paired = 0
        self._pool = None
        self.candidates = 1  # brick-saving windows drawn per solve, the largest gap solved
        self.shapes: tuple | None = None  # brick-saving window sides in turn (None: sizer)
        self.closed = 0  # brick-saving windows skipped: their bricks met the region bound
        self.n_drawn = 0
        self.closed_run = 0  # consecutive draws whose every candidate met its bound
        self.window_lp = False  # choose brick-saving windows by their tiling LP
        self.lp_applied = 0  # windows answered by the LP's integral optimum
        # (components, bricks) at which to stop (a certified gap reached), or None
        self.stop_at: tuple[int, int] | None = None
        self.target_reached = False
        # called with the budget's work at each stop check; a new stop_at at a
        # checkpoint (legocp.beside.Lockstep: a bound computed beside the search)
        self.checkpoint = None

    def elapsed(self) -> float:
        """Seconds since the start, or with a work budget the work charged since then
        (infinite once the budget's clock cap is passed)."""
        if self.budget is not None:
            if self.budget.wall is not None and self.budget.left() <= 0 and \
                    self.budget.capped:
                return float("inf")
            return self.budget.used - self.work0
        return time.perf_counter() - self.t0

    def must_connect(self) -> bool:
        """Is the layout in more components than every layout must be? A floor given as a
        callable (the colour classes' bound, :mod:`legocp.colour.connect`) is computed
        here, once, the first time the layout is disconnected when the connecting windows
        would start."""
        n = self.state.n_components
        if n <= 1:
            return False
        if callable(self.floor):
            self.floor = int(self.floor())
        return self.floor is None or n > self.floor

    def wall(self) -> float:
        """Wall-clock seconds since the start (for the record only)."""
        return time.perf_counter() - self.t0

    def charge_lps(self) -> None:
        """Charge the tiling LPs solved since the last call to the work budget."""
        state = self.state
        if self.budget is None or state is None:
            return
        cells = state.lp_cells - self.lp_cells_charged
        if cells:
            self.budget.charge("lp", cells=cells)
            self.lp_cells_charged = state.lp_cells

    def built(self, rows) -> np.ndarray:
        """The voxels the greedy windows and Algorithm 2 re-tile: all of them, or with
        optional voxels the covered ones (those kinds neither add nor drop voxels)."""
        if self.optional is None:
            return self.voxels
        return owner_grid(self.voxels.shape, rows) >= 0

    def _mark(self, components: int, bricks: int) -> None:
        if self.checkpoint is not None and self.budget is not None:
            stop_at = self.checkpoint(self.budget.used)
            if stop_at is not None:
                self.stop_at = stop_at
                self.region_slack = getattr(self.checkpoint, "slack", None)
                self.spare = getattr(self.checkpoint, "spare", None)
        if self.stop_at is not None and (components, bricks) <= tuple(self.stop_at):
            self.target_reached = True
            self._note(components, bricks)
            raise _TargetReached
        self._note(components, bricks)

    def _note(self, components: int, bricks: int) -> None:
        if components == 1 and self.t_connected is None:
            self.t_connected = self.wall()
        if self.trace is not None:
            self.trace.append((round(self.wall(), 4), int(components), int(bricks)))

    def greedy(self, share: float, cycles: int) -> None:
        """Greedy windows over :data:`GREEDY_SHAPES`, ``cycles`` times or until a cycle saves
        under 0.2%, within ``share`` of the time that remains (at least one batch)."""
        if self.state is not None:
            self.rows = self.state.rows
        # A search bounded by window counts runs its greedy cycles to the end: only the
        # total time limit, checked between batches, can cut them.
        now = self.elapsed()
        # (a work budget keeps the shares: they are then shares of work)
        limit = self.time_limit if self.deterministic and self.budget is None else (
            now + share * max(self.time_limit - now, 0.0))
        try:
            self._greedy_cycles(limit, cycles)
        finally:  # the state holds the greedy's rows, also when a target stopped it
            self.state = LnsState(self.voxels,
                                  Layout.from_bricks(self.voxels.shape, self.rows),
                                  self.colour, self.optional, self.voxel_cost)

    def _greedy_cycles(self, limit: float, cycles: int) -> None:
        comps = None
        first = True
        for _ in range(cycles):
            before = len(self.rows)
            for side, height in GREEDY_SHAPES:
                left = limit - self.elapsed()
                if left <= 0 and not first:
                    break
                first = False
                n_windows = max(1000, len(self.rows))
                wall_left = max(left, 1e-3)
                if self.budget is not None:  # as many windows as the work left pays for
                    per = _greedy_window_work(side, height, self.voxels.shape)
                    n_windows = int(min(n_windows, max(1, left / per)))
                    wall_left = 1e9
                self.rows, st = greedy_windows(self.built(self.rows), self.rows,
                                               n_windows=n_windows,
                                               side=side, height=height,
                                               time_limit=wall_left,
                                               seed=int(self.rng.integers(1 << 30)),
                                               labels=self.colour)
                if self.budget is not None:
                    _charge_greedy(self.budget, n_windows, side, height, self.voxels.shape)
                self.g_tried += st["windows"]
                self.g_accepted += st["accepted"]
                comps = st["components"]
                self._mark(comps, len(self.rows))
                if self.progress:
                    self.progress(f"greedy windows: {plural(comps, 'component')}, "
                                  f"{plural(len(self.rows), 'brick')}")
            if len(self.rows) > 0.998 * before or self.elapsed() >= limit:
                break

    def reassemble(self, warm: str) -> None:
        """While disconnected: the paper's Algorithm 2 windows (milliseconds each), kept
        only when no worse; it connected every OP warm start of BRICKS low and medium in
        the benchmark, where a single exact window under a 0.05 s budget sometimes did not."""
        from .reassembly import heuristic_reassembly

        state = self.state
        if state.n_components == 1:
            return
        # up to 40% of the budget from the start (at least one window); no clock when
        # deterministic: Algorithm 2's own bound of components + 20 windows then
        limit = None if self.deterministic else 0.4 * self.connect_limit - self.elapsed()
        out = heuristic_reassembly(self.built(state.rows), state.layout(), warm=warm,
                                   monotone=True,
                                   labels=self.colour,
                                   seed=int(self.rng.integers(1 << 30)),
                                   time_limit=None if limit is None else max(limit, 0.0))
        self.r_tried += out.stats["windows_tried"]
        self.r_accepted += out.stats["windows_accepted"]
        if self.budget is not None:
            self.budget.charge("reassembly", windows=out.stats["windows_tried"])
        if out.stats["windows_accepted"]:
            state.set_rows(out.layout.bricks)
        self._mark(state.n_components, len(state.rows))
        if out.interrupted:
            raise KeyboardInterrupt

    def _improve_window(self, state, rng, sizer):
        """The brick-saving window to solve: ``(lo, hi, brick ids, region bound)``, or None.

        Draws :attr:`candidates` windows (centres by :func:`_improve_centre`, sides from
        :attr:`shapes` in turn or the sizer) and keeps the one whose bricks exceed the
        region bound of their voxels (:func:`legocp.exact.window.region_brick_bound`) the
        most; None when every one meets its bound (no window there can save a brick).
        Without a bound (optional voxels) the first candidate, bound None.
        """
        best = None
        for _ in range(max(1, self.candidates)):
            dims = sizer.dims()
            if self.shapes:
                dims = self.shapes[self.n_drawn % len(self.shapes)]
            self.n_drawn += 1
            if self.budget is not None:  # the draw weighs every brick
                self.budget.charge("lp", draw_bricks=len(state.rows))
            lo, hi = _window_box(_improve_centre(state, rng, self.layer_bound,
                                                 self.region_slack),
                                 dims, self.voxels.shape)
            ids = state.box_bricks(lo, hi)
            if state.optional is not None or len(ids) == 0:
                return lo, hi, ids, None, None
            if self.window_lp:
                # The LP bound is at least the fast bound (both are dual solutions of the
                # same LP) and (nearly) the window's own minimum: the first window above
                # it is the one to solve, one at it cannot save a brick.
                lp, rows = state.region_lp(ids)
                self.charge_lps()
                if lp < len(ids):
                    return lo, hi, ids, lp, rows
                if not self.deterministic and self.elapsed() >= self.time_limit:
                    return None
                continue
            bound = state.region_bound(ids)
            gap = len(ids) - bound
            if gap > 0 and (best is None or gap > best[0]):
                best = (gap, lo, hi, ids, bound, None)
        return None if best is None else best[1:]

    def _grow_lp_windows(self) -> bool:
        """After :data:`CLOSED_STOP` draws in a row at their LP bound: LP-chosen windows
        grow by :data:`LP_GROW` a side (up to :data:`LP_MAX_SIDE`), and every cell may be
        drawn again; False when they cannot grow (the phase then ends). A BRICKS high
        model (kitten, 10 x the budget) otherwise ended the phase at 60 % of its time."""
        if not self.window_lp or not self.shapes:
            return False
        grown = tuple((min(sx + LP_GROW, LP_MAX_SIDE), min(sy + LP_GROW, LP_MAX_SIDE), sz)
                      for sx, sy, sz in self.shapes)
        if grown == tuple(self.shapes):
            return False
        self.shapes = grown
        self.closed_run = 0
        if self.state.checked is not None:
            self.state.checked[:] = False
        return True

    def _second_window(self, state, rng, sizer, lo, hi, ids):
        """A brick-saving window whose box does not meet ``lo, hi``'s and shares no brick
        with ``ids``, to solve beside it (:attr:`spare`): ``(lo, hi, ids, bound)`` or
        None after :data:`PAIR_DRAWS` draws. Its LP cover, if any, is left to CP-SAT
        (whose hint, the current bricks, it then improves on)."""
        for _ in range(PAIR_DRAWS):
            pick = self._improve_window(state, rng, sizer)
            if pick is None:
                continue
            lo2, hi2, ids2, bound2, _rows = pick
            apart = bool(np.any((hi2 <= lo) | (hi <= lo2)))
            if apart and not np.intersect1d(ids, ids2).size:
                return lo2, hi2, ids2, bound2
        return None

    def _solve_jobs(self, jobs: list) -> list:
        """:func:`solve_region` of each job, the second in a worker thread beside the
        first (CP-SAT and HiGHS release Python's lock while they solve)."""
        if len(jobs) == 1:
            return [solve_region(*jobs[0]["args"], **jobs[0]["kwargs"])]
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            from .cpsat import block_stop_signals

            self._pool = ThreadPoolExecutor(1, thread_name_prefix="legocp-window",
                                            initializer=block_stop_signals)
        future = self._pool.submit(solve_region, *jobs[1]["args"], **jobs[1]["kwargs"])
        first = solve_region(*jobs[0]["args"], **jobs[0]["kwargs"])
        return [first, future.result()]

    def exact(self, sizer, connect_only: bool, window_time, workers, max_windows, patience,
              parameters) -> None:
        """Exact windows until the time limit, the window limits, or (``connect_only``) the
        layout is connected."""
        state = self.state
        deadline = self.connect_limit if connect_only else self.time_limit
        while True:
            remaining = deadline - self.elapsed()
            if max_windows is not None and self.tried >= max_windows:
                break
            if patience is not None and self.since >= patience:
                break
            if remaining <= 0.005:
                break
            if not self.deterministic and remaining < (
                    self.spent / self.tried if self.tried else 0.02):
                break  # too little time left for a window: do not overrun the budget
            connecting = self.must_connect()
            if connect_only and not connecting:
                break
            rng = self.rng
            bound = None
            if connecting:
                lo, hi = _window_box(_connect_centre(state, rng), sizer.dims(),
                                     self.voxels.shape)
                ids = state.box_bricks(lo, hi)
            else:
                pick = self._improve_window(state, rng, sizer)
                if pick is None:  # every candidate already meets its bound: nothing to save
                    self.tried += 1
                    self.closed += 1
                    self.since += 1
                    self.closed_run += 1
                    if self.closed_run >= CLOSED_STOP:
                        if not self._grow_lp_windows():
                            break  # the layout meets the bound wherever windows are drawn
                    continue
                self.closed_run = 0
                lo, hi, ids, bound, rows = pick
                if rows is not None and self.colour is None and len(rows) < len(ids):
                    # a cover from the LP's optimum with fewer bricks (at the bound when
                    # the LP is integral); kept if the whole layout stays no worse (it
                    # may split a component: then CP-SAT solves the window under
                    # connectivity)
                    ok, better = state.try_rows(ids, rows)
                    if better:
                        self.tried += 1
                        self.accepted += 1
                        self.improved += 1
                        self.lp_applied += 1
                        self.since = 0
                        self._mark(state.n_components, len(state.rows))
                        continue
            wall = 1e9 if self.deterministic else remaining
            limit = window_time
            if self.budget is not None:  # no window may overrun the work left
                limit = max(min(window_time, remaining * _det_per_second()), 0.001)
            opts = dict(wall_limit=wall, workers=workers, parameters=parameters)
            jobs = [state.region_job(ids, box=(lo, hi), seed=int(rng.integers(1 << 30)),
                                     brick_bound=bound, time_limit=limit, **opts)]
            charged = [self.budget]
            spare = self.spare
            if spare is not None and not spare.exhausted() and not connecting \
                    and state.optional is None:
                # a second window, apart from the first, solved beside it on the core
                # the bound has left, and charged to that core's work
                other = self._second_window(state, rng, sizer, lo, hi, ids)
                if other is not None:
                    lo2, hi2, ids2, bound2 = other
                    jobs.append(state.region_job(
                        ids2, box=(lo2, hi2), seed=int(rng.integers(1 << 30)),
                        brick_bound=bound2,
                        time_limit=max(min(window_time, spare.left() * _det_per_second()),
                                       0.001), **opts))
                    charged.append(spare)
            results = self._solve_jobs(jobs)
            for job, res, budget in zip(jobs, results, charged):  # in a fixed order
                ok, better = state.apply_region(job, res)
                if budget is not None:
                    budget.charge("cpsat", det_time=res.deterministic_time,
                                  placements=res.n_placements, solves=1)
                self.tried += 1
                self.spent += res.seconds
                self.accepted += ok
                self.improved += better
                self.since = 0 if better else self.since + 1
                sizer.update(res, min(limit, wall), better, self.deterministic)
            self.paired += len(jobs) - 1
            self._mark(state.n_components, len(state.rows))
            if self.progress:
                self.progress(f"{plural(state.n_components, 'component')}, "
                              f"{plural(len(state.rows), 'brick')}, "
                              f"windows {self.accepted}/{self.tried} accepted, "
                              f"side {sizer.side}")


def island_floor(voxels: np.ndarray, optional: np.ndarray | None = None) -> int:
    """The fewest components of any layout as islands count them: the 6-connected islands
    of ``voxels`` with a voxel that must be covered (not all ``optional``). No brick spans
    two islands, and each such island holds at least one brick.

    >>> v = np.zeros((5, 1, 1), dtype=bool); v[[0, 1, 3]] = True
    >>> island_floor(v), island_floor(v, optional=v & (np.arange(5) == 3)[:, None, None])
    (2, 1)
    """
    from .regions import island_labels

    n, lab = island_labels(voxels)
    if optional is None or n == 0:
        return int(n)
    must = np.asarray(voxels, bool) & ~np.asarray(optional, bool)
    return int(np.count_nonzero(np.bincount(lab[must], minlength=n + 1)[1:]))


def exact_lns(voxels: np.ndarray, layout: Layout, *, time_limit: float | None = None,
              window_time: float = 1.0, workers: int = 1, seed: int = 0,
              max_windows: int | None = None, patience: int | None = None,
              progress=None, trace: bool = False, improve: bool = True,
              parameters: dict | None = None, sizer: "WindowSizer | None" = None,
              greedy: bool = True, greedy_share: float = 1.0, warm: str = "op",
              labels: np.ndarray | None = None, exact: bool = True,
              target: str = "gap", optional: np.ndarray | None = None,
              candidates: int | None = None, improve_shapes: tuple | None = (),
              window_lp: bool = True, checked_weight: float = CHECKED_WEIGHT,
              voxel_cost: bool = False, budget=None, connect_extra: bool = False,
              work: float | None = None, stop_at: tuple[int, int] | None = None,
              component_floor=None, checkpoint=None, **_ignored):
    """Improve ``layout`` with greedy, then exact CP-SAT windows. Returns a ``WindowOutcome``.

    exact : bool
        False: no CP-SAT window at all (``--windows greedy``): Algorithm 2 while
        disconnected, then greedy cycles until one saves under 0.2 %.
    candidates, improve_shapes : int, tuple
        Brick-saving windows drawn per solve (default :data:`IMPROVE_CANDIDATES`) and
        their sides in turn (default :data:`IMPROVE_SHAPES`; None: the adaptive
        ``sizer``), see the module docstring.
    target : str
        Where brick-saving exact windows are centred: ``"gap"`` (default), bricks drawn
        inversely to their area and in proportion to their layer's excess over its lower
        bound (see :func:`_improve_centre`); ``"area"``, inversely to area alone.

    ``labels`` (colour classes per voxel, -1 any; :mod:`legocp.colour.labels`) go to every
    window kind (greedy, Algorithm 2, CP-SAT), so a colour-legal layout stays colour-legal.

    Phases: while the layout is disconnected, the paper's Algorithm 2 windows (kept only
    when no worse, with the priorities of ``warm``; at most 40% of the time); one greedy
    cycle (half of ``greedy_share`` of the remaining time while disconnected, else all of
    it); exact windows around
    secondary components while still disconnected; greedy cycles until one saves under
    0.2 % (up to ``greedy_share`` of the remaining time); then, once the greedy has
    stalled, exact windows to save bricks until the time is up, centred where layers are
    furthest above their per-layer bound (``target``). Measured on BRICKS
    (experiments/bench_budget.py): with greedy cycles cut at half the time, as before, the
    default used 7.4 % more bricks than greedy-only at the default budget on medium
    models (0.7 % on low ones).

    Parameters
    ----------
    time_limit : float, optional
        Total seconds for the search. Default: :func:`auto_time_limit`, and while the
        layout is disconnected the connecting phases may go on up to
        :data:`CONNECT_EXTENSION` times as long (at most :data:`CONNECT_EXTRA_SECONDS`
        more), since components come first. A given limit is kept strictly.
    window_time : float
        CP-SAT's deterministic time limit per window (about seconds).
    budget, work : legocp.budget.WorkBudget, float, optional
        Work instead of the clock (:mod:`legocp.budget`): the search spends ``work`` of
        ``budget`` (default: all it has left), charging every window to it, and reads no
        clock, so the same seed gives the same layout however loaded the machine is
        (the budget's clock cap aside). ``connect_extra``: the connecting phases may go on
        past it as under the automatic budget.
    stop_at : (int, int), optional
        Stop as soon as the layout is at most this in (components, bricks): a
        certificate's target reached (:mod:`legocp.certify`). ``checkpoint`` (with a
        ``budget``): called with the budget's work wherever the stop is checked; a
        tuple it returns replaces ``stop_at`` (:class:`legocp.beside.Lockstep`: the
        bound of a thread beside the search, at fixed checkpoints of work).
    component_floor : int or callable, optional
        A lower bound on the components of every layout, or a function computing it
        (called at most once, and only if the layout is still disconnected when the exact
        connecting windows would start): no connecting window is drawn once the layout
        has that many, and the budget goes to saving bricks. Default: the islands
        (:func:`island_floor`), so a shape of separate islands stops connecting once each
        is one component (one island: 1, the search as without a floor). A coloured solve passes the
        colour classes' cheap bound (:class:`legocp.colour.connect.ColourFloor`): on
        BRICKS bunny_alessia high in diagonal colour bands, which colour forces into two
        components, the whole budget and its connecting extension went to windows that
        could not join them.
    max_windows, patience : int, optional
        Stop after this many exact windows, or after this many in a row without
        improvement. With ``max_windows``, no window is cut short by the clock (CP-SAT's
        limits are deterministic), so unless ``time_limit`` runs out first the same seed
        gives the same layout however loaded the machine is.
    improve : bool
        Continue reducing bricks once connected.
    greedy, greedy_share : bool, float
        Run greedy re-tiling windows (:mod:`legocp.retile`) within this share of the time.
    optional : (X, Y, Z) bool, optional
        Voxels a layout covers at most once (a hollow model's interior); the others
        exactly once. ``layout`` covers a subset of them; the exact windows may add or
        drop optional voxels (:mod:`legocp.exact.optional`), the greedy windows and
        Algorithm 2 re-tile the covered voxels only. Acceptance is unchanged: the whole
        layout is re-validated (``validate_layout(voxels, layout, optional=optional)``)
        and kept only if no worse in (components, bricks).
    voxel_cost : bool
        With ``optional``: the objective is (components, voxels covered, bricks), in the
        exact windows' models and in the acceptance (a hollow model's default
        objective, :mod:`legocp.hollow`): an optional voxel is covered only where it
        joins components.
    """
    if target not in ("gap", "area"):
        raise ValueError(f"unknown window target {target!r}; choose 'gap' or 'area'")
    connect_limit = None
    if budget is not None:  # work, not the clock: this much of what the budget has left
        if time_limit is not None:
            raise ValueError("give a work budget or a time limit, not both")
        time_limit = budget.left() if work is None else min(float(work), budget.left())
        if connect_extra:
            connect_limit = time_limit + min((CONNECT_EXTENSION - 1) * time_limit,
                                             CONNECT_EXTRA_SECONDS)
    elif time_limit is None:
        time_limit = auto_time_limit(int(voxels.sum()))
        connect_limit = time_limit + min((CONNECT_EXTENSION - 1) * time_limit,
                                         CONNECT_EXTRA_SECONDS)
    floor_given = component_floor is not None
    if not floor_given:
        # every layout has a component in each island with a voxel it must cover: no
        # connecting window can take a layout below that (two separate boxes: 0.66 of
        # work on windows that could not join them, against a budget of 0.057)
        component_floor = island_floor(voxels, optional)
    search = _Search(voxels, layout, time_limit, np.random.default_rng(seed),
                     deterministic=max_windows is not None or budget is not None,
                     progress=progress, trace=trace,
                     connect_limit=connect_limit, colour=labels, optional=optional,
                     voxel_cost=voxel_cost, budget=budget, component_floor=component_floor)
    search.stop_at = stop_at
    search.checkpoint = checkpoint
    search.region_slack = getattr(checkpoint, "slack", None)  # the last one's map
    search.spare = getattr(checkpoint, "spare", None)
    # Connect windows start small: under a tight budget the first one must finish (5 x 5 x 3
    # connected 40 of 40 OP runs of five hard BRICKS low models in 0.055 s, 6 x 6 x 4 37).
    connect_sizer = WindowSizer(side=5, height=3)
    sizer = sizer or WindowSizer()
    opts = dict(window_time=window_time, workers=workers, max_windows=max_windows,
                patience=patience, parameters=parameters)
    interrupted = False
    try:
        search.state = LnsState(voxels, layout, labels, optional, voxel_cost)
        search._mark(search.state.n_components, layout.n_bricks)
        search.reassemble(warm)  # components come first: connecting gets the first time
        if greedy:
            # half the share while exact connect windows must follow, else the whole share:
            # a first cycle cut at half the time never reaches the 10 x 10 x 2 windows
            floor = search.floor if isinstance(search.floor, int) else 1
            connect = exact and search.state.n_components > floor
            search.greedy(greedy_share / 2 if connect else greedy_share if exact else 1.0,
                          cycles=1)
        if exact:
            search.exact(connect_sizer, connect_only=True, **opts)
        if greedy and improve:
            # cycles until one saves under 0.2 % (or the share of the time is up): the
            # exact windows come once the greedy stalls, for what it cannot fix
            search.greedy(greedy_share if exact else 1.0, cycles=20)
        if improve and exact:
            if target == "gap":
                from .bounds import layer_fractional_bounds

                search.layer_bound = layer_fractional_bounds(search.built(search.state.rows))
            search.candidates = IMPROVE_CANDIDATES if candidates is None else candidates
            search.shapes = IMPROVE_SHAPES if improve_shapes == () else improve_shapes
            search.window_lp = window_lp
            if window_lp and checked_weight < 1:
                search.state.checked = np.zeros(voxels.shape, dtype=bool)
                search.state.checked_weight = float(checked_weight)
            search.exact(sizer, connect_only=False, **opts)
    except KeyboardInterrupt:
        interrupted = True
    except _TargetReached:
        pass
    finally:
        if search._pool is not None:
            search._pool.shutdown()
    state = search.state or LnsState(voxels, Layout.from_bricks(voxels.shape, search.rows),
                                     labels, optional, voxel_cost)
    layout_out = state.layout()
    validate_layout(voxels, layout_out, optional=optional)
    stats = {"windows_tried": search.tried, "windows_accepted": search.accepted,
             "windows_improved": search.improved, "windows_closed": search.closed,
             "windows_lp": search.lp_applied, "windows_paired": search.paired,
             "window_lps": 0 if search.state is None else search.state.lp_solved,
             "greedy_windows_tried": search.g_tried,
             "greedy_windows_accepted": search.g_accepted,
             "reassembly_windows_tried": search.r_tried,
             "reassembly_windows_accepted": search.r_accepted,
             "time_to_one_component": None if search.t_connected is None
             else round(search.t_connected, 4),
             "lns_seconds": round(search.wall(), 4), "time_limit": time_limit,
             "start_bricks": layout.n_bricks, "components": int(state.n_components),
             "windows_invalid": state.rejected_invalid,
             "bricks": len(state.rows), "target_reached": search.target_reached}
    if isinstance(search.floor, int) and (floor_given or search.floor > 1):
        stats["components_floor"] = search.floor  # (a given floor, or several islands)
    if search.budget is not None:
        stats["work_used"] = round(search.budget.used - search.work0, 4)
    if trace:
        stats["trace"] = search.trace
    return WindowOutcome(layout_out, stats, interrupted)


def greedy_lns(voxels: np.ndarray, layout: Layout, **kw):
    """``--windows greedy``: :func:`exact_lns` without CP-SAT (Algorithm 2 while
    disconnected, then greedy re-tiling cycles), so that greedy-only against the default
    is one flag."""
    kw["exact"] = False
    return exact_lns(voxels, layout, **kw)
