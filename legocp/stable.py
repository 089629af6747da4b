"""Stability-aware search for solids: change the layout where the force analysis says it breaks.

:mod:`legocp.physics` says whether a layout stands under its own weight and names the
joints that break (a knob pulled past its capacity) and the bricks out of equilibrium. A
solid has no interior to add supports to (that is :mod:`legocp.hollow`'s ``--stable``),
so here the *layout itself* changes: the same voxels, bricks bonded differently.

:func:`make_stable` minimises, lexicographically,

    (components, stability failures, total overload, bricks)

where the failures are the failing joints plus the bricks out of equilibrium, and the
total overload is the newtons of pull past the knobs' capacity plus the equilibrium
shortfall (:class:`legocp.physics.StabilityReport`'s ``joint_overload`` and
``brick_slack``). Each round takes the worst failure not yet tried, as Luo et al. (2015)
refine around the weakest contact, frees the bricks of a window around it (the failing
joint's two layers and one on each side) and re-solves the window:

* by CP-SAT (:func:`legocp.exact.window.solve_region`) with a *crossing cost*
  (:func:`crossing_cost`): a brick over the failing joint's rectangle costs more the
  closer that rectangle lies to its end, so the solver prefers bricks that run across the
  weak interface with studs to spare on both sides; the two bricks of the failing joint
  cost the most, so it is not rebuilt as it was. First with the cost counted in bricks
  (a bad brick costs up to :data:`CROSS_STUDS` bricks: the repair adds few), then with
  the cost before the bricks;
* by a greedy re-tiling of the window biased the same way (:func:`greedy_cover`: lowest
  crossing cost first, then largest, random ties), twice, with different draws;
* by CP-SAT again with only the failing joints' own bricks penalised.

An answer is kept only when the whole layout passes :func:`legocp.layout.validate_layout`,
has no more components, and a fresh :func:`legocp.physics.analyze` finds the objective
above strictly lower; the next round then targets the new worst failure. When every
failure has been tried, the windows grow (margins of :data:`MARGINS` studs around the
joint), up to the largest, then the search stops. Last, a *tidy* pass re-solves each
kept window by CP-SAT for bricks alone, kept under the same rule (so only where the
fewer bricks still stand as well).

Some shapes cannot stand whatever the bricks: on a table a voxel island whose centre of
mass lies outside its base tips for every layout, and a thin post or neck may have too few
knobs to hold what is above it (on a table or a baseplate). :func:`cannot_stand` tests
every horizontal cut of every island, each part above the cut on its own, with a
three-row LP that holds for any layout (each
brick's mass per stud lies between the lightest and the heaviest part's); when a cut
cannot hold, the search does not start and says so.

Examples
--------
A 2x2 post with a 2-wide, 2-high arm of 24 studs on a baseplate. Built with the seams of
its two arm layers one stud apart at the post's edge, the joint across them holds with 2
knobs and breaks; :func:`make_stable` re-bonds the arm and it stands:

>>> import numpy as np
>>> from legocp.layout import Layout
>>> vox = np.zeros((26, 2, 8), bool); vox[:2, :2] = True; vox[:, :, 6:] = True
>>> rows = [[0, 0, z, 2, 2] for z in range(6)]
>>> rows += [[0, 0, 6, 1, 2], [1, 0, 6, 6, 2], [7, 0, 6, 8, 2], [15, 0, 6, 8, 2],
...          [23, 0, 6, 3, 2], [0, 0, 7, 8, 2], [8, 0, 7, 8, 2], [16, 0, 7, 8, 2],
...          [24, 0, 7, 2, 2]]
>>> weak = Layout.from_bricks(vox.shape, rows)
>>> from legocp.physics import analyze
>>> analyze(weak, "plate").stable
False
>>> lay, stats = make_stable(vox, weak, support="plate", time_limit=20, seed=0)
>>> stats["stable_after"], analyze(lay, "plate").stable
(True, True)
"""

from __future__ import annotations

import time

import numpy as np

from .exact.placements import enumerate_placements, run_ids
from .graphs import owner_components
from .layout import Layout, LayoutError, expand_cells, validate_layout
from .text import plural

__all__ = ["make_stable", "describe_search", "crossing_cost", "greedy_cover", "cannot_stand",
           "cut_failures", "physics_score", "charge_analysis", "analysis_work",
           "MARGINS", "CROSS_STUDS", "STABLE_SECONDS", "LIGHTEST_G_PER_STUD", "HEAVIEST_G_PER_STUD"]

#: Studs of margin around a failing joint's rectangle, in x and y, for the windows of
#: each level; a level is tried on every failure before the next, larger one.
MARGINS = (3, 5, 8)

#: A brick over a failing joint costs ``CROSS_STUDS - margin`` (at least 0), the margin
#: being how far it runs past the joint's rectangle on its shorter side, along its better
#: axis: bricks that overlap the weak interface by 3 studs or more on both sides are free.
CROSS_STUDS = 3

#: The most freed voxels in one window: CP-SAT proves 600-voxel windows within a second.
MAX_FREE = 700

#: Wall-clock seconds for each force analysis of a ``wall_clock`` search unless told (the
#: LP is undecided past them). By default the analyses stop on their iteration budgets
#: (:func:`legocp.physics.analyze` without ``time_limit``).
PHYSICS_SECONDS = 10.0

#: Default budget of ``legocp solve --stable``'s search (``--stable-time``), in seconds of
#: work (:mod:`legocp.budget`: estimated seconds of a quiet machine): it stops as soon as
#: the layout stands, so this is what a layout that cannot be repaired costs.
STABLE_SECONDS = 10.0


def analysis_work(report) -> dict:
    """The counts of :data:`legocp.budget.RATES` ``["stable"]`` for one force analysis
    (:class:`legocp.physics.StabilityReport`), from what its steps counted
    (``report.steps``): the simplex LP by its iterations times its matrix's nonzeros,
    Clarabel's maximin by its matrix's nonzeros ** 1.5 (the KKT system's ordering and
    symbolic factorisation) and by its iterations times the nonzeros ** 1.15 (a numeric
    factorisation each, with fill), the interior point by its iterations times bricks **
    1.3 (its sparse factorisations), and per analysis its bricks (the contacts and the
    report).
    Every count is the solvers' own, so the charge does not depend on the load."""
    out = {"analyses": 1.0, "analysis_bricks": 0.0, "simplex_work": 0.0,
           "maximin_setup": 0.0, "maximin_work": 0.0, "ipm_work": 0.0}
    steps = list(getattr(report, "steps", ()) or ())
    if steps:
        out["analysis_bricks"] = float(steps[0]["bricks"])
    for s in steps:
        it = float(s.get("iterations") or 0)
        if s["method"] == "lp":
            out["simplex_work"] += it * float(s.get("nnz") or 0)
        elif s["method"] == "maximin":
            nnz = float(s.get("nnz") or 0)
            out["maximin_setup"] += nnz ** 1.5
            out["maximin_work"] += it * nnz ** 1.15
        elif s["method"] == "ipm":
            out["ipm_work"] += it * float(s["bricks"]) ** 1.3
    return out


def charge_analysis(budget, report) -> float:
    """Charge one force analysis (its :class:`legocp.physics.StabilityReport`) to
    ``budget`` (a :class:`legocp.budget.WorkBudget`; kind ``"stable"``) by the counts of
    :func:`analysis_work`; returns the charge."""
    return budget.charge("stable", **analysis_work(report))

#: Mass per stud cell of the lightest (2x8: 4.30 g / 16) and heaviest (1x1) brick, from
#: :data:`legocp.physics.model.MASS_G`: every layout's weight is spread over its cells
#: between these two densities (each brick's weight acts at its centre, the mean of its
#: cells' centres).
LIGHTEST_G_PER_STUD = 4.30 / 16
HEAVIEST_G_PER_STUD = 0.43

#: The window kinds of a round, in order (the first answer that improves is kept):
#: CP-SAT with the crossing cost counted in bricks (a bad brick over the joint costs up
#: to :data:`CROSS_STUDS` bricks: the fewest extra bricks), CP-SAT with the crossing cost
#: before bricks, two biased greedy covers, CP-SAT avoiding the failing joints' bricks.
KINDS = ("cpsat-trade", "cpsat-cross", "greedy", "greedy", "cpsat-avoid")

#: Overloads within this many newtons count as equal (the LPs' answers differ by more
#: than rounding only when the forces do).
OVERLOAD_TOL_N = 1e-4


def physics_score(report) -> tuple[int, float]:
    """``(failures, overload)`` of a :class:`legocp.physics.StabilityReport`: failing joints
    plus bricks out of equilibrium, and the newtons of overload plus equilibrium shortfall.
    ``(0, 0.0)`` exactly when the layout is stable."""
    fails = int(len(report.failing_joints) + len(report.failing_bricks))
    over = float(report.joint_overload[report.failing_joints].sum()
                 + report.brick_slack[report.failing_bricks].sum())
    return fails, over


def crossing_cost(P: np.ndarray, rect, layers, studs: int = CROSS_STUDS) -> np.ndarray:
    """``(m,) int64``: how badly each placement of ``P`` bonds across the rectangle ``rect``.

    ``rect`` is ``(x0, x1, y0, y1)`` in stud cells (a failing joint's knobs), ``layers``
    the layers it joins. A placement in one of those layers that overlaps the rectangle
    has a *margin*: along x, how far it extends past the rectangle on its shorter side
    (``min(x0 - px0, px1 - x1)``, negative when it ends inside), likewise along y, and the
    better of the two. Its cost is ``studs - margin`` clipped to ``[0, studs]``; every
    other placement costs 0. Vectorised, O(m).

    >>> P = np.array([[0, 0, 1, 8, 1], [4, 0, 1, 8, 1], [7, 0, 1, 1, 1], [7, 0, 3, 1, 1]])
    >>> crossing_cost(P, (7, 8, 0, 1), layers=[0, 1]).tolist()   # ends at it, crosses, 1x1, elsewhere
    [3, 0, 3, 0]
    """
    P = np.asarray(P, dtype=np.int64).reshape(-1, 5)
    x0, x1, y0, y1 = (int(v) for v in rect)
    px0, py0, pz = P[:, 0], P[:, 1], P[:, 2]
    px1, py1 = px0 + P[:, 3], py0 + P[:, 4]
    hits = (np.isin(pz, np.asarray(layers)) & (px0 < x1) & (px1 > x0)
            & (py0 < y1) & (py1 > y0))
    margin = np.maximum(np.minimum(x0 - px0, px1 - x1), np.minimum(y0 - py0, py1 - y1))
    return np.where(hits, np.clip(studs - margin, 0, studs), 0).astype(np.int64)


def greedy_cover(freed: np.ndarray, cost: np.ndarray | None = None, *, rng=None,
                 labels: np.ndarray | None = None) -> np.ndarray:
    """An exact cover of the ``freed`` voxels by legal bricks, greedily: placements by
    increasing ``cost`` (a function of the placement rows, e.g. :func:`crossing_cost`),
    then decreasing area, ties broken at random; each is taken when all its cells are
    still free. 1x1 placements exist for every voxel, so the cover is always complete.

    ``labels`` (colour classes, -1 any) keeps every brick within one class. The loop runs
    over placements (the window's, a few thousand), never over voxels.

    >>> freed = np.zeros((4, 2, 1), bool); freed[:, :, 0] = True
    >>> greedy_cover(freed, rng=np.random.default_rng(0)).tolist()
    [[0, 0, 0, 4, 2]]
    """
    rng = np.random.default_rng(0) if rng is None else rng
    cells = np.argwhere(freed)
    lo = cells.min(axis=0)
    hi = cells.max(axis=0) + 1
    sub = freed[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    sub_labels = None if labels is None else labels[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    P = enumerate_placements(sub, labels=sub_labels).astype(np.int64)
    P[:, :3] += lo
    c = np.zeros(len(P), np.int64) if cost is None else np.asarray(cost(P), np.int64)
    order = np.lexsort((rng.random(len(P)), -(P[:, 3] * P[:, 4]), c))
    pidx, x, y, z = expand_cells(P)
    X, Y, Z = freed.shape
    flat = (x * Y + y) * Z + z
    start = np.concatenate([[0], np.cumsum(P[:, 3] * P[:, 4])])
    taken = np.zeros(X * Y * Z, dtype=bool)
    chosen = []
    left = int(len(cells))
    for p in order:
        f = flat[start[p]:start[p + 1]]
        if not taken[f].any():
            taken[f] = True
            chosen.append(p)
            left -= len(f)
            if left == 0:
                break
    return P[np.array(chosen, dtype=np.int64)].astype(np.int32)


def cannot_stand(voxels: np.ndarray, support: str = "table",
                 capacity: float | None = None, counts: dict | None = None) -> list[dict]:
    """Voxel islands that no layout can make stand on ``support``: a sound test.

    Cut an island between layers z and z + 1 (or between the support and its lowest
    layer). Whatever the bricks, every force on the bricks above the cut comes from
    gravity or through the joints that cross it, and those have their knobs on exactly the
    cells filled on both sides of the cut: the upper part can stand only if presses
    (upwards, anywhere on those cells), pulls (downwards, at most ``capacity`` per knob,
    at the cells' centres; none from a table) and its weight balance in force and in both
    torques; each face-connected part above the cut is joined to the rest only through
    its own cut cells, so each part is tested on its own. Every layout spreads the weight over the cells with a density between
    :data:`LIGHTEST_G_PER_STUD` and :data:`HEAVIEST_G_PER_STUD` (each brick's weight at
    its centre, the mean of its cells' centres), so one small LP per cut, with the
    density of each column of cells above it free in that range, decides whether *some*
    layout could balance there: when none can, the island is reported. The LP allows the
    tolerances of :func:`legocp.physics.analyze` (a knob 1e-3 T over, a brick 1e-5 T out of
    balance) and a little more, so a report is never contradicted by a stable layout.

    On a table the cut under the lowest layer is the centre-of-mass test (the centre of
    mass over the base's convex hull); on a baseplate that cut holds with the plate's
    knobs. An island that does not reach the lowest layer floats.

    Returns a list of ``{"island": i, "voxels": n, "layer": z, "reason": text}`` (empty:
    none shown; ``layer`` -1 is the cut under the lowest layer). O(islands x layers) LPs
    of three rows; milliseconds each. ``counts`` (a dict), when given, gets the work done
    (for :mod:`legocp.budget`): ``cut_calls`` (1), ``cut_lps`` (LPs solved) and
    ``cut_cells`` (grid cells scanned by the passes over the layers above each cut).

    >>> vox = np.zeros((10, 1, 2), bool); vox[0, 0, 0] = True; vox[:, 0, 1] = True
    >>> [r["reason"] for r in cannot_stand(vox)]   # a 1x1 post under a 10-stud arm
    ['its centre of mass is outside its base on the table for every choice of bricks']
    >>> cannot_stand(vox, "plate")   # the post's one knob holds the arm down
    []
    """
    tally = {"cut_calls": 1.0, "cut_lps": 0.0, "cut_cells": 0.0}
    if counts is not None:
        counts.update(tally)
        tally = counts
    return [{f: r[f] for f in ("island", "voxels", "layer", "reason")}
            for r in cut_failures(voxels, support, capacity, tally=tally, first=True)]


def cut_failures(voxels: np.ndarray, support: str = "table", capacity: float | None = None,
                 tally: dict | None = None, first: bool = False):
    """Every cut of :func:`cannot_stand` that cannot hold, island by island, lowest cut
    first: yields ``{"island", "voxels", "layer", "reason", "part"}``, ``part`` the
    ``(X, Y, Z)`` bool mask of the part above the cut that no choice of bricks balances
    there (the whole island for the support's cut and for a floating island, whose
    ``layer`` is the one under its lowest). Each cut is one LP of three rows per part.
    With ``first``, only the lowest failing part of each island (the LPs stop there, as
    :func:`cannot_stand` needs); ``tally`` gets ``cut_lps`` and ``cut_cells`` added.

    >>> vox = np.zeros((10, 1, 3), bool); vox[0, 0, :2] = True; vox[:, 0, 2] = True
    >>> [(r["layer"], int(r["part"].sum())) for r in cut_failures(vox)]   # the table's cut
    [(-1, 12)]
    """
    from scipy import ndimage

    from .physics import KNOB_CAPACITY_N

    T = KNOB_CAPACITY_N if capacity is None else float(capacity)
    vox = np.asarray(voxels, dtype=bool)
    if not vox.any():
        return
    if tally is None:
        tally = {"cut_lps": 0.0, "cut_cells": 0.0}
    zmin = int(np.flatnonzero(vox.any(axis=(0, 1)))[0])
    lab, n = ndimage.label(vox)  # face-connected: no joint joins two islands
    for i in range(1, n + 1):
        isl = lab == i
        size = int(isl.sum())
        zs = np.flatnonzero(isl.any(axis=(0, 1)))
        if zs[0] != zmin:
            yield {"island": i, "voxels": size, "layer": int(zs[0]) - 1, "part": isl,
                   "reason": "it does not reach the lowest layer: it floats"}
            continue
        for z in range(zmin - 1, int(zs[-1])):
            above = isl[:, :, z + 1:]
            if z < zmin:  # the support's cut: the lowest layer's cells
                parts = [(above, isl[:, :, zmin])]
            else:
                parts = _parts_above(above, isl[:, :, z] & isl[:, :, z + 1])
            pull = 0.0 if (z < zmin and support == "table") else T
            tally["cut_cells"] += above.size * (1 + (len(parts) if len(parts) > 1 else 0))
            found = False
            for bad in parts:
                if _cut_can_hold(bad[0], bad[1], pull, tally):
                    continue
                found = True
                if z < zmin:
                    why = ("its centre of mass is outside its base on the table for every "
                           "choice of bricks" if support == "table" else
                           "the baseplate's knobs cannot hold it for any choice of bricks")
                else:
                    part = "what is above them" if len(parts) == 1 else \
                        f"the part of {int(bad[0].sum())} voxels above them"
                    why = (f"the {int(bad[1].sum())} knob(s) between layers {z} and {z + 1} "
                           f"cannot hold {part} for any choice of bricks")
                full = np.zeros_like(isl)
                full[:, :, z + 1:] = bad[0]
                yield {"island": i, "voxels": size, "layer": z, "reason": why, "part": full}
                if first:
                    break
            if found and first:
                break


def _parts_above(above: np.ndarray, cut: np.ndarray) -> list[tuple]:
    """The face-connected parts of ``above`` (the voxels over a cut; its layer 0 lies on
    the cut), each with the ``cut`` cells under it: ``[(part, part_cut), ...]``. No brick
    or joint joins two parts above the cut (bricks are face-connected within a layer,
    joints vertical), so each part hangs on its own cut cells and must balance there."""
    from scipy import ndimage

    lab, n = ndimage.label(above)
    if n <= 1:
        return [(above, cut)]
    parts = []
    for j in range(1, n + 1):
        part = lab == j
        parts.append((part, cut & part[:, :, 0]))
    return parts


def _cut_can_hold(above: np.ndarray, cut: np.ndarray, pull: float,
                  tally: dict | None = None) -> bool:
    """Whether presses on the ``cut`` cells, pulls of at most ``pull`` N at their centres
    and some density of the ``above`` cells within the brick range balance (the LP of
    :func:`cannot_stand`; True when unsure)."""
    from scipy.optimize import linprog

    from .physics import G, OVER_TOL, SLACK_TOL

    if not cut.any():
        return False  # nothing joins the part above to the rest
    if tally is not None:
        tally["cut_lps"] += 1
    col = above.sum(axis=2)  # cells above the cut per (x, y) column
    cx, cy = np.nonzero(col)
    n_col = col[cx, cy].astype(float)
    kx, ky = np.nonzero(cut)
    corners = np.unique(np.concatenate([np.column_stack([kx + dx, ky + dy])
                                        for dx in (0, 1) for dy in (0, 1)]), axis=0)
    g = G * 1e-3  # newtons per gram
    # columns: presses at the corners (>= 0), pulls at the knob centres, column weights
    px, py = corners[:, 0].astype(float), corners[:, 1].astype(float)
    qx, qy = kx + 0.5, ky + 0.5
    wx, wy = cx + 0.5, cy + 0.5
    A = np.vstack([np.concatenate([np.ones(len(px)), -np.ones(len(qx)), -np.ones(len(wx))]),
                   np.concatenate([px, -qx, -wx]), np.concatenate([py, -qy, -wy])])
    # generous tolerances: never claim what a stable verdict could contradict
    loose = 1e-3
    bounds = ([(0, None)] * len(px) + [(0, pull * (1 + 2 * OVER_TOL / 1.0) + 1e-9)] * len(qx)
              + [(n * LIGHTEST_G_PER_STUD * g * (1 - loose), n * HEAVIEST_G_PER_STUD * g
                  * (1 + loose)) for n in n_col])
    slack = (SLACK_TOL * 0.98 * int(above.sum()) * (above.shape[0] + above.shape[1] + 1)
             + 1e-9)
    A_ub = np.vstack([A, -A])
    b_ub = np.full(6, slack)
    res = linprog(np.zeros(A.shape[1]), A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    return res.status != 2  # 2: infeasible; anything else (solved, numerical trouble): unsure


def _targets(report, bricks: np.ndarray) -> list[tuple]:
    """The failures, worst first: ``(key, rect, layers, newtons)``; a joint's key is its
    two bricks' rows, a brick's its row (so a rebuilt joint is a new target)."""
    out = []
    z = bricks[:, 2]
    for j in report.failing_joints:
        lo, up = int(report.joint_lower[j]), int(report.joint_upper[j])
        b = bricks[up]
        if lo >= 0:
            a = bricks[lo]
            rect = (max(a[0], b[0]), min(a[0] + a[3], b[0] + b[3]),
                    max(a[1], b[1]), min(a[1] + a[4], b[1] + b[4]))
            key = ("joint", tuple(int(v) for v in a), tuple(int(v) for v in b))
            layers = (int(z[lo]), int(z[up]))
        else:  # the support's joint: the bottom brick's footprint
            rect = (b[0], b[0] + b[3], b[1], b[1] + b[4])
            key = ("ground", tuple(int(v) for v in b))
            layers = (int(z[up]),)
        out.append((key, rect, layers, float(report.joint_overload[j])))
    for i in report.failing_bricks:
        b = bricks[i]
        out.append((("brick", tuple(int(v) for v in b)), (b[0], b[0] + b[3], b[1], b[1] + b[4]),
                    (int(z[i]),), float(report.brick_slack[i])))
    out.sort(key=lambda t: -t[3])
    return out


class _Layouts:
    """The current layout with its objective parts."""

    def __init__(self, voxels, rows, report):
        self.rows = np.asarray(rows, dtype=np.int32)
        self.layout = Layout.from_bricks(voxels.shape, self.rows)
        self.components = owner_components(self.layout.owner, len(self.rows))[0]
        self.report = report
        self.fails, self.overload = physics_score(report)

    def objective(self) -> tuple:
        return (int(self.components), self.fails, round(self.overload / OVERLOAD_TOL_N),
                len(self.rows))


def make_stable(voxels: np.ndarray, layout: Layout, *, support: str = "table",
                time_limit: float = 10.0, seed: int = 0, workers: int = 1, progress=None,
                physics_time: float | None = None, window_time: float = 0.2,
                labels: np.ndarray | None = None, report=None,
                reports: list | None = None,
                wall_clock: bool = False) -> tuple[Layout, dict]:
    """Re-bond ``layout`` of the solid ``voxels`` until it stands on ``support`` or
    ``time_limit`` seconds of work are spent; returns ``(layout, stats)``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    layout : Layout
        A legal layout of ``voxels`` (:func:`legocp.layout.validate_layout`).
    support : {"table", "plate"}
    time_limit : float
        Seconds for the whole search, analyses included (a window started is finished):
        by default seconds of *work* (:class:`legocp.budget.WorkBudget`: every analysis
        charged by its bricks, :func:`charge_analysis`, every CP-SAT window by its
        deterministic time and placements, every greedy cover by its placements), so the
        same input and seed give the same layout whatever the machine's load; with
        ``wall_clock``, seconds of the clock.
    seed, workers : int
        Draws of the greedy windows and CP-SAT's seeds; CP-SAT workers per window.
    progress : callable, optional
        Called with one line of text per window.
    physics_time : float, optional
        Wall-clock seconds for each force analysis (default: the analysis's iteration
        budgets; with ``wall_clock`` :data:`PHYSICS_SECONDS`, never more than the time
        left): an undecided candidate is refused.
    window_time : float
        CP-SAT's deterministic limit per window. 0.2 measured better than 0.5 (the same
        7 failing layouts all repaired, 0-4 fewer bricks, 1.1-2.8 s instead of 2.6-5.1)
        and than 0.1 (one left unstable, up to 6 more bricks).
    labels : (X, Y, Z) int32, optional
        Colour classes (-1 any) that every new brick respects.
    report : StabilityReport, optional
        The analysis of ``layout`` on ``support`` when already computed.
    reports : list, optional
        The returned layout's :class:`legocp.physics.StabilityReport` is appended to it
        (so a caller need not analyse it again).

    Returns
    -------
    (Layout, dict)
        The layout (never worse than ``layout`` in (components, failures, overload,
        bricks); it passed ``validate_layout``) and the stats: ``result`` (``"stable"``:
        it stood already; ``"repaired"``; ``"unstable"``: time or windows ran out;
        ``"impossible"``: :func:`cannot_stand` shows no layout stands; ``"undecided"``:
        the first analysis ran out of time), ``rounds``, ``windows_tried``,
        ``windows_accepted`` (and per kind ``cpsat_*``, ``greedy_*``), ``analyses``,
        ``undecided``, ``failing_before`` / ``failing_after`` (failures),
        ``work_used`` (seconds of work charged; 0 with ``wall_clock``),
        ``overload_before_n`` / ``overload_after_n``, ``bricks_before`` / ``bricks_after``,
        ``stable_before`` / ``stable_after``, ``impossible`` (what :func:`cannot_stand`
        found), ``interrupted`` and ``seconds``.

    Notes
    -----
    Each window costs one CP-SAT solve or one greedy cover (milliseconds) and one force
    analysis of the whole layout (:func:`legocp.physics.analyze`: milliseconds for the
    screen, 0.05-1 s for the LP at hundreds to thousands of bricks), which dominates.
    """
    from .budget import WorkBudget
    from .physics import analyze

    t0 = time.perf_counter()
    voxels = np.asarray(voxels, dtype=bool)
    validate_layout(voxels, layout)
    rng = np.random.default_rng(seed)
    work = None if wall_clock else WorkBudget(time_limit)

    def left() -> float:
        if work is not None:
            return work.left()
        return time_limit - (time.perf_counter() - t0)

    def analysis(lay: Layout):
        # work: the analysis's own iteration budgets (or physics_time), charged by what
        # its solvers counted (analysis_work);
        # the clock: at most the time left
        if work is not None:
            rep = analyze(lay, support, time_limit=physics_time)
            charge_analysis(work, rep)
            return rep
        ptime = PHYSICS_SECONDS if physics_time is None else float(physics_time)
        return analyze(lay, support, time_limit=max(min(ptime, left()), 0.1))

    stats = {"support": support, "time_limit": time_limit, "rounds": 0, "windows_tried": 0,
             "windows_accepted": 0, "cpsat_tried": 0, "cpsat_accepted": 0,
             "greedy_tried": 0, "greedy_accepted": 0, "tidy_tried": 0, "tidy_accepted": 0,
             "analyses": 0, "undecided": 0,
             "bricks_before": layout.n_bricks, "impossible": [], "interrupted": False}
    if report is None:
        report = analysis(layout)
        stats["analyses"] += 1
    cur = _Layouts(voxels, layout.bricks, report)
    stats.update(stable_before=report.stable, failing_before=cur.fails,
                 overload_before_n=round(cur.overload, 6))

    def finish(result: str):
        rep = cur.report
        if reports is not None:
            reports.append(rep)
        stats.update(result=result, stable_after=rep.stable, failing_after=cur.fails,
                     overload_after_n=round(cur.overload, 6), bricks_after=len(cur.rows),
                     seconds=round(time.perf_counter() - t0, 4),
                     work_used=0.0 if work is None else round(work.used, 4))
        validate_layout(voxels, cur.layout)
        return cur.layout, stats

    if report.stable is None:
        return finish("undecided")
    if report.stable:
        return finish("stable")
    cuts: dict = {}
    stats["impossible"] = cannot_stand(voxels, support, counts=cuts)
    if work is not None:
        work.charge("stable", **cuts)
    if stats["impossible"]:
        return finish("impossible")

    runs = run_ids(voxels)

    def attempt(kind, freed_ids, rect, layers):
        """The layout with the freed bricks re-solved by ``kind``, analysed; None when it
        is no legal cover, has more components, or its analysis is undecided."""
        family = "cpsat" if kind.startswith("cpsat") else "greedy"
        stats["windows_tried"] += 1
        stats[f"{family}_tried"] += 1
        rows = _candidate(kind, voxels, runs, cur, freed_ids, rect, layers, labels=labels,
                          rng=rng, window_time=window_time, workers=workers, work=work,
                          wall=1e9 if work is not None else max(left(), 0.01))
        if rows is None:
            return None
        new_rows = np.concatenate([np.delete(cur.rows, freed_ids, axis=0), rows])
        lay = Layout.from_bricks(voxels.shape, new_rows)
        try:
            validate_layout(voxels, lay)
        except LayoutError:  # a window answer that is no exact cover: never kept
            return None
        if owner_components(lay.owner, len(new_rows))[0] > cur.components:
            return None
        rep = analysis(lay)
        stats["analyses"] += 1
        if rep.stable is None:
            stats["undecided"] += 1
            return None
        return _Layouts(voxels, new_rows, rep)

    def accept(cand, kind):
        stats["windows_accepted"] += 1
        stats[("cpsat" if kind.startswith("cpsat") else "greedy") + "_accepted"] += 1
        return cand

    tried: set = set()
    repairs = []  # the windows that were kept: (rect, layers, margin), for the tidy pass
    level = 0
    try:
        while left() > 0 and not cur.report.stable:
            targets = [t for t in _targets(cur.report, cur.rows) if (t[0], level) not in tried]
            if not targets:
                if level + 1 >= len(MARGINS):
                    break
                level += 1
                continue
            key, rect, layers, _ = targets[0]
            tried.add((key, level))
            stats["rounds"] += 1
            freed_ids = _window(cur, rect, layers, MARGINS[level], voxels.shape)
            if len(freed_ids) < 2:
                continue
            for kind in KINDS:
                if left() <= 0:
                    break
                cand = attempt(kind, freed_ids, rect, layers)
                if cand is not None and cand.objective() < cur.objective():
                    cur = accept(cand, kind)
                    repairs.append((rect, layers, MARGINS[level]))
                    level = 0  # a new layout: its failures start from the small windows
                    break
            if progress:
                progress(f"stable: {plural(cur.fails, 'failure')} "
                         f"({cur.overload:.3f} N over), {plural(len(cur.rows), 'brick')}, "
                         f"windows {stats['windows_accepted']}/{stats['windows_tried']}")
        # Tidy: the repairs traded bricks for bonds; where a plain window (bricks only)
        # finds fewer bricks that the analysis still finds no worse, keep them.
        for rect, layers, margin in reversed(repairs):
            if left() <= 0:
                break
            freed_ids = _window(cur, rect, layers, margin, voxels.shape)
            if len(freed_ids) < 2:
                continue
            stats["tidy_tried"] += 1
            cand = attempt("cpsat-plain", freed_ids, rect, layers)
            if cand is not None and cand.objective() < cur.objective():
                cur = accept(cand, "cpsat-plain")
                stats["tidy_accepted"] += 1
    except KeyboardInterrupt:
        stats["interrupted"] = True
    if cur.report.stable:
        return finish("repaired")
    return finish("unstable")


def _window(cur: _Layouts, rect, layers, margin: int, shape) -> np.ndarray:
    """Ids of the bricks meeting the box of ``rect`` grown by ``margin`` studs in x and y,
    over ``layers`` and one layer on each side, shrunk until at most :data:`MAX_FREE`
    voxels are freed."""
    x0, x1, y0, y1 = rect
    z0 = max(min(layers) - 1, 0)
    z1 = min(max(layers) + 2, shape[2])
    area = cur.rows[:, 3].astype(np.int64) * cur.rows[:, 4]
    for m in range(margin, -1, -1):
        sub = cur.layout.owner[max(x0 - m, 0):min(x1 + m, shape[0]),
                               max(y0 - m, 0):min(y1 + m, shape[1]), z0:z1]
        ids = np.unique(sub)
        ids = ids[ids >= 0]
        if area[ids].sum() <= MAX_FREE or m == 0:
            return ids
    return ids


def _candidate(kind, voxels, runs, cur: _Layouts, freed_ids, rect, layers, *, labels, rng,
               window_time, wall, workers, work=None):
    """New bricks for the freed cells by one window kind, or None; charged to ``work``
    (a :class:`legocp.budget.WorkBudget`) when given, and then CP-SAT's limit is its
    deterministic time alone (``wall`` does not bind)."""
    is_freed = np.zeros(len(cur.rows) + 1, dtype=bool)
    is_freed[freed_ids] = True
    freed = is_freed[cur.layout.owner]  # owner -1 maps to the last, False entry
    # the failing joints' own bricks inside the window: rebuilt as they were, they fail
    fail_rows = np.unique(np.concatenate([
        cur.report.joint_lower[cur.report.failing_joints],
        cur.report.joint_upper[cur.report.failing_joints]]))
    fail_rows = fail_rows[(fail_rows >= 0)]
    fail_rows = cur.rows[fail_rows[is_freed[fail_rows]]].astype(np.int64)

    def same_as_failing(P):
        if not len(fail_rows):
            return np.zeros(len(P), bool)
        return (P[:, None, :] == fail_rows[None, :, :]).all(axis=2).any(axis=1)

    def cross(P):
        P = np.asarray(P, np.int64)
        return np.maximum(crossing_cost(P, rect, layers),
                          np.where(same_as_failing(P), CROSS_STUDS, 0))

    def avoid(P):
        return same_as_failing(np.asarray(P, np.int64)).astype(np.int64)

    if kind == "greedy":
        rows = greedy_cover(freed, cross, rng=rng, labels=labels)
        if work is not None:
            work.charge("stable", greedy_cells=int(freed.sum()))
        return rows
    from .exact.window import solve_region

    # solve_region counts a cost in bricks; times (freed voxels + 1) it outweighs them all
    lex = int(freed.sum()) + 1
    cost = {"cpsat-trade": cross, "cpsat-cross": lambda P: lex * cross(P),
            "cpsat-avoid": lambda P: lex * avoid(P), "cpsat-plain": None}[kind]
    fixed_owner = np.where(freed, -1, cur.layout.owner)
    limit = window_time
    if work is not None:  # no window may overrun the work left
        from .budget import STAND_DET_PER_SECOND, cpsat_det_limit

        limit = cpsat_det_limit(work, window_time, STAND_DET_PER_SECOND)
    res = solve_region(voxels, runs, fixed_owner, freed, hint_rows=cur.rows[freed_ids],
                       time_limit=limit,
                       wall_limit=wall if work is not None else min(4 * window_time, wall),
                       workers=workers, seed=int(rng.integers(1 << 30)), labels=labels,
                       placement_cost=cost)
    if work is not None:  # the stand phase's own window rates (RATES["stable"])
        work.charge("stable", window_det_time=res.deterministic_time,
                    window_placements=res.n_placements, windows=1)
    return res.rows


def describe_search(stats: dict) -> str:
    """One summary line for the stats of :func:`make_stable`.

    >>> describe_search({"support": "plate", "result": "repaired", "failing_before": 1,
    ...     "failing_after": 0, "bricks_before": 15, "bricks_after": 16, "rounds": 2,
    ...     "windows_accepted": 2, "windows_tried": 8, "seconds": 1.09, "impossible": []})
    '  stable search (plate): repaired, 1 -> 0 failures, 15 -> 16 bricks, windows 2/8 accepted in 2 rounds, 1.09 s'
    """
    what = {"stable": "stood already", "repaired": "repaired",
            "unstable": "still unstable (time or windows ran out)",
            "impossible": "no layout of this shape stands",
            "undecided": "undecided (the analysis ran out of time)"}[stats["result"]]
    line = (f"  stable search ({stats['support']}): {what}, {stats['failing_before']} -> "
            f"{stats['failing_after']} failures, {stats['bricks_before']} -> "
            f"{plural(stats['bricks_after'], 'brick')}, windows {stats['windows_accepted']}/"
            f"{stats['windows_tried']} accepted in {plural(stats['rounds'], 'round')}, "
            f"{stats['seconds']:.2f} s")
    if "support_voxels_after" in stats:  # a hollow model's stand phase (legocp.hollow)
        moves = ", ".join(f"{m} {n}" for m, n in stats.get("moves", {}).items())
        line += (f"; support voxels {stats['support_voxels_before']} -> "
                 f"{stats['support_voxels_after']}" + (f" (kept: {moves})" if moves else ""))
        if stats.get("support_bound"):  # legocp.hollow.support_lower_bound
            line += (f", at least {stats['support_bound']} needed (shell parts that no "
                     "bricks balance on their cuts)")
    for r in stats.get("impossible", [])[:3]:
        line += f"; voxel island {r['island']} ({r['voxels']} voxels): {r['reason']}"
    return line
