"""The exact CP-SAT model of a freed region: exact cover, connectivity, lexicographic objective.

Given a layout, a set of *freed* voxels (the cells of the bricks that intersect a window)
and the *fixed* bricks elsewhere, the model chooses placements in the freed voxels that
minimise first the number of connected components of the *whole* resulting layout, then
the number of bricks.

Formulation
-----------
* ``x[p]``: placement p is used. One ``add_exactly_one`` per freed voxel.
* Connectivity lives on vertical runs (:mod:`legocp.exact.placements`). The runs joined by
  fixed bricks are contracted to *groups* (components of the run graph of the fixed bricks
  alone). A group without a freed voxel cannot change: it is one component of the result
  on its own (the constant ``outside``). The others, the *touched* groups, are the nodes of
  the flow network; a placement covering voxels of several groups joins them.
* Per pair of touched groups that some placement can join, ``y[e]`` may be true only if a
  chosen placement joins them (``add_bool_or(P_e).only_enforce_if(y[e])``).
* A single-commodity flow: every node consumes one unit; only roots (``r[v]``) have a
  supply; flow on an arc is zero unless its ``y`` is true. Each component of the chosen
  layout therefore holds a root, and at the optimum there is exactly one root per
  component: ``components = outside + sum(r)``.
* Objective: ``(freed voxels + 1) * sum(r) + sum(x)``, i.e. components first, then bricks.

The current bricks of the region are a complete hint (placements, indicators, and flows
along a spanning forest), so the solver starts from a feasible solution.

Examples
--------
Two 8x8 layers: four 2x8 bricks a layer, crossing, one component, proven optimal. (Two
8x4 layers would need 5: four parallel 2x8 bricks stack into two separate towers.)

>>> import numpy as np
>>> from legocp.exact.placements import run_ids
>>> vox = np.ones((8, 8, 2), dtype=bool)
>>> r = solve_region(vox, run_ids(vox), np.full(vox.shape, -1, np.int32), vox,
...                  time_limit=30, seed=1)
>>> r.status, len(r.rows), r.components
('optimal', 8, 1)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ortools.sat.python import cp_model_helper as cmh  # the C++ layer: no pandas

from ..cpsat import run_solver  # Ctrl-C stops a solve
from ..layout import expand_cells
from .model import (WindowModel, add_vars, forest_flows, run_groups, star_edges,
                    window_placements)

__all__ = ["RegionResult", "WindowModel", "build_region_model", "solve_region", "run_groups",
           "region_brick_bound", "DEFAULT_PARAMETERS", "WINDOW_PARAMETERS"]

#: CP-SAT parameters of every region solve, over CP-SAT's defaults. Measured on BRICKS
#: low models: the LP relaxation is what proves windows optimal (at linearization level 0
#: most windows time out); level 2 is faster on single windows but ended 2 s searches with
#: 334 bricks against 328 at the default level 1, and took 27 s instead of 0.8 s on a
#: whole 8x8x2 box. So the defaults stay for models without a hint.
DEFAULT_PARAMETERS: dict = {}

#: Over :data:`DEFAULT_PARAMETERS` for windows with a complete hint (the LNS's). Measured
#: on 36 windows of 9 BRICKS low models (CPU seconds of the solve, median; the same
#: optimum on every window): 6 x 6 x 4 windows 0.022 at CP-SAT's defaults, 0.009 without
#: probing, 0.007 without probing and cuts; 10 x 10 x 6 windows 0.117, 0.044, 0.037 (mean
#: 0.284, 0.230, 0.108). Symmetry detection off, linearization level 2 and no SAT
#: inprocessing gained nothing or lost. Probing and cut rounds pay off in long solves
#: from scratch, not in the few milliseconds a hinted window needs to prove its optimum.
WINDOW_PARAMETERS: dict = {"cp_model_probing_level": 0, "cut_level": 0}

_STATUS = {
    cmh.CpSolverStatus.OPTIMAL: "optimal",
    cmh.CpSolverStatus.FEASIBLE: "feasible",
    cmh.CpSolverStatus.INFEASIBLE: "infeasible",
    cmh.CpSolverStatus.MODEL_INVALID: "invalid",
    cmh.CpSolverStatus.UNKNOWN: "unknown",
}


@dataclass
class RegionResult:
    """The answer for one region.

    ``rows`` are the chosen placements (None without a solution); ``components`` is the
    predicted number of components of the whole layout (``outside + roots``);
    ``bound`` is CP-SAT's proven bound on the objective, ``objective`` its value.
    """

    status: str
    rows: np.ndarray | None
    components: int | None
    objective: float | None
    bound: float | None
    weight: int
    seconds: float
    n_free: int
    n_placements: int
    n_groups: int
    build_seconds: float = 0.0
    deterministic_time: float = 0.0

    @property
    def bricks(self) -> int | None:
        return None if self.rows is None else len(self.rows)


def build_region_model(voxels: np.ndarray, runs: np.ndarray, fixed_owner: np.ndarray,
                       freed: np.ndarray, hint_rows: np.ndarray | None = None, *,
                       drop_unattachable: bool = True, connectivity: bool = True,
                       labels: np.ndarray | None = None,
                       placement_cost=None, optional: np.ndarray | None = None,
                       groups: tuple | None = None, voxel_cost: bool = False) -> WindowModel:
    """The CP-SAT model of :func:`solve_region`, written straight into its protocol buffer.

    Every block of variables, the exact covers, the flow and the hint are filled from
    numpy arrays with one call per constraint at most (a variable block is one
    ``extend``), never one Python call per variable: on BRICKS low windows of 6 x 6 x 4
    that took the build from about 40 % of a window's time to a few per cent.

    ``placement_cost`` (see :func:`solve_region`) maps the ``(m, 5)`` placements to ``(m,)``
    non-negative integer costs, added to each placement's cost of one brick.
    ``groups``: :func:`run_groups` of ``(runs, fixed_owner)`` when the caller has it (the
    LNS computes it from its run graph without a pass over the grid).
    """
    if optional is not None:  # hollow models (runs of the covered cells, not voxels)
        if placement_cost is not None:
            raise ValueError("placement_cost is not supported with optional cells")
        from .optional import build_optional_model

        return build_optional_model(voxels, fixed_owner, freed, optional, hint_rows,
                                    drop_unattachable=drop_unattachable, labels=labels,
                                    voxel_cost=voxel_cost)
    P, hint_idx, lo, sub = window_placements(voxels, freed, hint_rows, drop_unattachable,
                                             labels)
    n_free = int(np.count_nonzero(sub))
    m = len(P)

    # Cells of placements, numbered as freed voxels (C order: the same numbers on the
    # freed voxels' box as on the whole grid, which a window must not pay for).
    pidx, x, y, z = expand_cells(P)
    cell_id = np.full(sub.shape, -1, dtype=np.int64)
    cell_id[sub] = np.arange(n_free)
    cid = cell_id[x - lo[0], y - lo[1], z - lo[2]]

    # Groups: components of the fixed run graph; touched groups become flow nodes.
    n_groups, group_of_run = run_groups(runs, fixed_owner) if groups is None else groups
    g_cell = group_of_run[runs[x, y, z]]
    touched, g_local = np.unique(g_cell, return_inverse=True)
    k = len(touched)
    outside = n_groups - k

    proto = cmh.CpModelProto()
    add_vars(proto, m, 0, 1)
    order = np.argsort(cid, kind="stable")
    cuts = np.searchsorted(cid[order], np.arange(1, n_free))
    for lits in np.split(pidx[order], cuts):
        proto.constraints.add().exactly_one.literals.extend(lits.tolist())

    flow = connectivity and k > 1
    edges = np.zeros((0, 2), dtype=np.int64)
    edge_members: list[np.ndarray] = []
    if flow:
        edges, edge_members = star_edges(pidx, g_local, k)
    n_e = len(edges)
    e0 = m
    f0 = e0 + n_e
    r0 = f0 + 2 * n_e
    s0 = r0 + k
    if flow:
        add_vars(proto, n_e, 0, 1)
        add_vars(proto, 2 * n_e, 0, k - 1)
        add_vars(proto, k, 0, 1)
        add_vars(proto, k, 0, k)
        for e, mem in enumerate(edge_members):
            c = proto.constraints.add()  # y[e] -> some placement joins the pair
            c.enforcement_literal.append(e0 + e)
            c.bool_or.literals.extend(mem.tolist())
        # Both arcs of a pair share its capacity: f(u, v) + f(v, u) <= (k - 1) y[e]; a
        # tighter LP than a capacity per arc, and one constraint a pair.
        for e in range(n_e):
            lin = proto.constraints.add().linear
            lin.vars.extend([f0 + 2 * e, f0 + 2 * e + 1, e0 + e])
            lin.coeffs.extend([1, 1, -(k - 1)])
            lin.domain.extend([-(k - 1), 0])
        for v in range(k):  # supply only at a root
            lin = proto.constraints.add().linear
            lin.vars.extend([s0 + v, r0 + v])
            lin.coeffs.extend([1, -k])
            lin.domain.extend([-k, 0])
        # Conservation: inflow - outflow + supply = 1 at every node.
        arc_tail = np.column_stack([edges[:, 0], edges[:, 1]]).ravel()
        arc_head = np.column_stack([edges[:, 1], edges[:, 0]]).ravel()
        arcs = f0 + np.arange(2 * n_e)
        node = np.concatenate([arc_head, arc_tail, np.arange(k)])
        var = np.concatenate([arcs, arcs, s0 + np.arange(k)])
        coef = np.concatenate([np.ones(2 * n_e, np.int64), -np.ones(2 * n_e, np.int64),
                               np.ones(k, np.int64)])
        norder = np.argsort(node, kind="stable")
        ncuts = np.searchsorted(node[norder], np.arange(1, k))
        for vs, cs in zip(np.split(var[norder], ncuts), np.split(coef[norder], ncuts)):
            lin = proto.constraints.add().linear
            lin.vars.extend(vs.tolist())
            lin.coeffs.extend(cs.tolist())
            lin.domain.extend([1, 1])
    weight = n_free + 1
    coeffs = [1] * m
    cost = None if placement_cost is None or not m else np.asarray(placement_cost(P), np.int64)
    if cost is not None and cost.any():
        # a placement costs 1 + cost; a component outweighs the most that an exact cover
        # can pick (n_free placements at most)
        coeffs = (cost + 1).tolist()
        weight = n_free * (int(cost.max()) + 1) + 1
    obj = proto.objective
    obj.vars.extend(range(m))
    obj.coeffs.extend(coeffs)
    if flow:
        obj.vars.extend(range(r0, r0 + k))
        obj.coeffs.extend([weight] * k)
    elif k >= 1:
        obj.offset = float(weight)  # one touched group: one component, whatever the cover

    if len(hint_idx):
        used = np.zeros(m, dtype=np.int64)
        used[hint_idx] = 1
        hint = proto.solution_hint
        hint.vars.extend(range(m))
        hint.values.extend(used.tolist())
        if flow:
            on, fl, root, supply = _hint_flows(k, edges, edge_members, used.astype(bool))
            hint.vars.extend(range(e0, s0 + k))
            hint.values.extend(np.concatenate([on, fl, root, supply]).astype(np.int64).tolist())
    return WindowModel(proto, P, outside, k, n_free, weight, r0, flow, bool(len(hint_idx)))


def solve_region(voxels: np.ndarray, runs: np.ndarray, fixed_owner: np.ndarray,
                 freed: np.ndarray, hint_rows: np.ndarray | None = None, *,
                 time_limit: float = 1.0, workers: int = 1, seed: int = 0,
                 presolve: bool | None = None, drop_unattachable: bool = True,
                 connectivity: bool = True, parameters: dict | None = None,
                 wall_limit: float | None = None, labels: np.ndarray | None = None,
                 objective_bound: int | None = None, tuned: bool | None = None,
                 placement_cost=None, optional: np.ndarray | None = None,
                 brick_bound: int | None = None, groups: tuple | None = None,
                 voxel_cost: bool = False) -> RegionResult:
    """Re-solve the ``freed`` voxels exactly, the bricks of ``fixed_owner`` staying as they are.

    Parameters
    ----------
    voxels, runs : (X, Y, Z) grids
        The shape and its run ids (:func:`legocp.exact.placements.run_ids`).
    fixed_owner : (X, Y, Z) int32
        Owner grid of the fixed bricks (-1 on freed and empty cells).
    freed : (X, Y, Z) bool
        Voxels to cover.
    hint_rows : (h, 5) int, optional
        The current bricks of the freed voxels, given as a complete hint.
    time_limit, workers, seed
        CP-SAT's deterministic time limit (about seconds), workers and seed; one worker
        with a given seed always gives the same answer.
    wall_limit : float, optional
        Wall-clock limit (default 4 x ``time_limit``).
    presolve : bool, optional
        CP-SAT presolve; default off with a hint (it dominates small windows' time), on
        without one.
    drop_unattachable : bool
        Leave out placements that can never attach (they are isolated bricks), except the
        hinted ones, so the hint stays feasible.
    connectivity : bool
        False drops the flow: pure brick minimisation (used for lower bounds and tests).
    parameters : dict, optional
        Extra CP-SAT parameters (name -> value), over :data:`DEFAULT_PARAMETERS`.
    labels : (X, Y, Z) int32, optional
        Colour classes (-1 any): a placement covers cells of at most one class >= 0
        (:func:`legocp.exact.placements.enumerate_placements`).
    objective_bound : int, optional
        A known lower bound on the objective (for example from :mod:`legocp.bounds`),
        added as a constraint: it cuts nothing off, and lets CP-SAT stop as soon as its
        solution meets it.
    tuned : bool, optional
        Apply :data:`WINDOW_PARAMETERS`; default: when a hint is given.
    placement_cost : callable, optional
        ``(m, 5)`` placement rows -> ``(m,)`` non-negative integer costs, in bricks: the
        objective becomes (components, bricks + total cost of the chosen placements);
        costs multiplied by (freed voxels + 1) make it (components, cost, bricks). Used
        by :mod:`legocp.stable` to steer windows towards bonds across a failing joint.
    optional : (X, Y, Z) bool, optional
        Freed cells in this mask are covered at most once, the others exactly once (a
        hollow model's interior): :func:`legocp.exact.optional.build_optional_model`,
        which ignores ``runs`` and ``connectivity`` (it always minimises components).
    voxel_cost : bool
        With ``optional``: every covered optional cell costs more than any number of the
        window's bricks, so the objective is (components, optional cells covered, bricks)
        (a hollow model's default objective).
    brick_bound : int, optional
        A lower bound on the bricks of any exact cover of ``freed``
        (:func:`region_brick_bound`): with one component's weight it bounds the objective
        (the objective's domain), so a solve stops as soon as its solution meets it.
        Ignored with ``optional`` or ``placement_cost``.
    groups : (int, (runs,) int), optional
        :func:`run_groups` of ``(runs, fixed_owner)``, if the caller has it.
    """
    t0 = time.perf_counter()
    wm = build_region_model(voxels, runs, fixed_owner, freed, hint_rows,
                            drop_unattachable=drop_unattachable, connectivity=connectivity,
                            labels=labels, placement_cost=placement_cost,
                            optional=optional, groups=groups, voxel_cost=voxel_cost)
    proto = wm.proto
    t_build = time.perf_counter() - t0
    if brick_bound is not None and optional is None and placement_cost is None and wm.k:
        # Some touched group holds a root (k >= 1), so the objective is at least one
        # component's weight plus the bricks. Given as the objective's domain: as a linear
        # constraint over the objective's terms it made 6 x 6 x 4 windows (BRICKS low,
        # CPU) 1.8 x slower; as the domain, no slower.
        obj = proto.objective
        obj.domain.extend([int(wm.weight + int(brick_bound) - obj.offset), 1 << 40])
    if objective_bound is not None:
        lin = proto.constraints.add().linear
        lin.vars.extend(proto.objective.vars)
        lin.coeffs.extend(proto.objective.coeffs)
        lin.domain.extend([int(objective_bound - proto.objective.offset), 1 << 40])
    prm = cmh.SatParameters()
    # The deterministic limit makes a window's answer independent of machine load (one
    # worker, same seed: same answer); the wall-clock limit only guards the overall budget.
    prm.max_deterministic_time = max(float(time_limit), 0.001)
    prm.max_time_in_seconds = max(float(wall_limit if wall_limit is not None
                                        else 4 * time_limit), 0.001)
    prm.num_workers = int(workers)
    # CP-SAT would otherwise take Ctrl-C for itself and end just this solve; left to
    # Python, it raises KeyboardInterrupt when the solve returns, and the LNS stops there.
    prm.catch_sigint_signal = False
    prm.random_seed = int(seed)
    prm.cp_model_presolve = (not wm.hinted) if presolve is None else bool(presolve)
    tuned = WINDOW_PARAMETERS if (wm.hinted if tuned is None else tuned) else {}
    for key, value in {**DEFAULT_PARAMETERS, **tuned, **(parameters or {})}.items():
        setattr(prm, key, value)
    # The solver's own wrapper, without cp_model.CpModel/CpSolver: their Python layer
    # costs milliseconds a window (CpModel() alone adds its aliases, about 3 ms).
    wrapper = cmh.SolveWrapper()
    wrapper.set_parameters(prm)
    resp = run_solver(wrapper, proto)
    name = _STATUS.get(resp.status, "unknown")
    rows = comps = obj = bnd = None
    if name in ("optimal", "feasible"):
        sol = np.asarray(resp.solution, dtype=np.int64)
        rows = wm.placements[sol[:len(wm.placements)] > 0]
        roots = int(sol[wm.r0:wm.r0 + wm.k].sum()) if wm.flow else min(wm.k, 1)
        comps = wm.outside + roots
        obj = resp.objective_value
        bnd = resp.best_objective_bound
    elif name == "unknown":
        bnd = resp.best_objective_bound
    return RegionResult(name, rows, comps, obj, bnd, wm.weight, time.perf_counter() - t0,
                        wm.n_free, len(wm.placements), wm.k, t_build,
                        resp.deterministic_time)


def region_brick_bound(freed: np.ndarray) -> int:
    """A lower bound on the bricks of every exact cover of the ``freed`` voxels.

    The fast bound of :func:`legocp.bounds.brick_lower_bound` (per 4-connected region of
    each layer, the larger of the fractional and the dual-ascent bound; no solver) on the
    freed voxels' bounding box. It holds whatever the fixed bricks, the colour classes or
    the connectivity (each only removes covers). A window whose current bricks already
    meet it cannot save a brick: the LNS skips it without building a model (about 3 ms
    against 10 to 100 ms for a solve; see :func:`legocp.lns._Search.exact`).

    >>> region_brick_bound(np.ones((8, 8, 2), dtype=bool))
    8
    """
    from ..bounds import brick_lower_bound  # bounds loads no OR-Tools for the fast bound

    cells = np.argwhere(freed)
    if len(cells) == 0:
        return 0
    lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
    crop = np.ascontiguousarray(freed[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], dtype=bool)
    return int(brick_lower_bound(crop, fast=True)["bound"])


def _hint_flows(k, edges, edge_members, used):
    """Hint values from the used placements: indicators, a spanning forest's arc flows
    (arc ``2e`` is ``u -> v``), roots (the first node of each component) and supplies.
    Every node of a solid window is present (covered); the edges are distinct pairs."""
    on = np.array([used[mem].any() for mem in edge_members], dtype=bool)
    return (on, *forest_flows(k, edges, on, np.ones(k, dtype=bool)))


