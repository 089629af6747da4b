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
import scipy.sparse as sp
from ortools.sat.python import cp_model
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ..layout import expand_cells
from .placements import enumerate_placements, never_attachable

__all__ = ["RegionResult", "solve_region", "run_groups", "DEFAULT_PARAMETERS"]

#: CP-SAT parameters of every region solve, over CP-SAT's defaults. Measured on BRICKS
#: low models: the LP relaxation is what proves windows optimal (at linearization level 0
#: most windows time out); level 2 is faster on single windows but ended 2 s searches with
#: 334 bricks against 328 at the default level 1, and took 27 s instead of 0.8 s on a
#: whole 8x8x2 box. So the defaults stay.
DEFAULT_PARAMETERS: dict = {}

_STATUS = {
    cp_model.OPTIMAL: "optimal",
    cp_model.FEASIBLE: "feasible",
    cp_model.INFEASIBLE: "infeasible",
    cp_model.MODEL_INVALID: "invalid",
    cp_model.UNKNOWN: "unknown",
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

    @property
    def bricks(self) -> int | None:
        return None if self.rows is None else len(self.rows)


def run_groups(runs: np.ndarray, fixed_owner: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of the run graph of the fixed bricks: ``(count, group per run)``.

    Two runs are joined when one fixed brick covers horizontally adjacent voxels of both.
    O(voxels).
    """
    n_runs = int(runs.max()) + 1
    parts = []
    for axis in (0, 1):
        a = np.moveaxis(fixed_owner, axis, 0)
        r = np.moveaxis(runs, axis, 0)
        same = (a[:-1] >= 0) & (a[:-1] == a[1:])
        parts.append(np.column_stack([r[:-1][same], r[1:][same]]))
    pairs = np.concatenate(parts)
    g = sp.csr_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])),
                      shape=(n_runs, n_runs))
    count, labels = connected_components(g, directed=False)
    return int(count), labels


def _row_keys(rows: np.ndarray, shape) -> np.ndarray:
    r = rows.astype(np.int64)
    return (((r[:, 0] * shape[1] + r[:, 1]) * shape[2] + r[:, 2]) * 9 + r[:, 3]) * 9 + r[:, 4]


def solve_region(voxels: np.ndarray, runs: np.ndarray, fixed_owner: np.ndarray,
                 freed: np.ndarray, hint_rows: np.ndarray | None = None, *,
                 time_limit: float = 1.0, workers: int = 1, seed: int = 0,
                 presolve: bool | None = None, drop_unattachable: bool = True,
                 connectivity: bool = True, parameters: dict | None = None,
                 wall_limit: float | None = None) -> RegionResult:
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
    """
    t0 = time.perf_counter()
    shape = voxels.shape
    cells = np.argwhere(freed)
    n_free = len(cells)
    lo = cells.min(axis=0)
    hi = cells.max(axis=0) + 1
    sub = freed[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    P = enumerate_placements(sub)
    P[:, :3] += lo.astype(np.int32)
    hint_idx = np.zeros(0, dtype=np.int64)
    if hint_rows is not None and len(hint_rows):
        keys = _row_keys(P, shape)
        order = np.argsort(keys)
        hk = _row_keys(np.asarray(hint_rows), shape)
        pos = np.searchsorted(keys[order], hk)
        if np.any(pos >= len(P)) or np.any(keys[order][np.minimum(pos, len(P) - 1)] != hk):
            raise ValueError("hint bricks must be placements inside the freed voxels")
        hint_idx = order[pos]
    if drop_unattachable and len(P):
        keep = ~never_attachable(voxels, P)
        keep[hint_idx] = True
        remap = np.cumsum(keep) - 1
        P = P[keep]
        hint_idx = remap[hint_idx]

    # Cells of placements, numbered as freed voxels.
    pidx, x, y, z = expand_cells(P)
    cell_id = np.full(shape, -1, dtype=np.int64)
    cell_id[freed] = np.arange(n_free)
    cid = cell_id[x, y, z]

    # Groups: components of the fixed run graph; touched groups become flow nodes.
    n_groups, group_of_run = run_groups(runs, fixed_owner)
    g_cell = group_of_run[runs[x, y, z]]
    touched, g_local = np.unique(g_cell, return_inverse=True)
    k = len(touched)
    outside = n_groups - k

    model = cp_model.CpModel()
    xs = [model.new_bool_var(f"p{i}") for i in range(len(P))]
    order = np.argsort(cid, kind="stable")
    bounds = np.searchsorted(cid[order], np.arange(n_free + 1))
    sorted_p = pidx[order].tolist()
    for c in range(n_free):
        model.add_exactly_one([xs[p] for p in sorted_p[bounds[c]:bounds[c + 1]]])

    roots = []
    edges = np.zeros((0, 2), dtype=np.int64)
    edge_members: list[list[int]] = []
    if connectivity and k > 1:
        # Star edges of each placement spanning several groups: (its lowest group, other).
        pg = np.unique(np.column_stack([pidx, g_local]), axis=0)
        first = np.ones(len(pg), dtype=bool)
        first[1:] = pg[1:, 0] != pg[:-1, 0]
        lead = np.maximum.accumulate(np.where(first, np.arange(len(pg)), 0))
        other = ~first
        trip = np.column_stack([pg[lead[other], 1], pg[other, 1], pg[other, 0]])
        if len(trip):
            ekey = trip[:, 0] * k + trip[:, 1]
            ukeys, einv = np.unique(ekey, return_inverse=True)
            edges = np.column_stack([ukeys // k, ukeys % k])
            eorder = np.argsort(einv, kind="stable")
            ebounds = np.searchsorted(einv[eorder], np.arange(len(ukeys) + 1))
            members = trip[eorder, 2].tolist()
            edge_members = [members[ebounds[e]:ebounds[e + 1]] for e in range(len(ukeys))]
        ys = [model.new_bool_var(f"y{e}") for e in range(len(edges))]
        inflow: list[list] = [[] for _ in range(k)]
        outflow: list[list] = [[] for _ in range(k)]
        flows = []
        for e, (u, v) in enumerate(edges.tolist()):
            model.add_bool_or([xs[p] for p in edge_members[e]]).only_enforce_if(ys[e])
            for a, b in ((u, v), (v, u)):
                f = model.new_int_var(0, k - 1, "")
                model.add(f == 0).only_enforce_if(ys[e].Not())
                outflow[a].append(f)
                inflow[b].append(f)
                flows.append((a, b, f))
        roots = [model.new_bool_var(f"r{v}") for v in range(k)]
        supply = [model.new_int_var(0, k, "") for _ in range(k)]
        for v in range(k):
            model.add(supply[v] == 0).only_enforce_if(roots[v].Not())
            model.add(sum(inflow[v]) - sum(outflow[v]) + supply[v] == 1)
    weight = n_free + 1
    n_roots = sum(roots) if roots else (1 if k >= 1 else 0)
    model.minimize(weight * n_roots + sum(xs))

    if len(hint_idx):
        used = np.zeros(len(P), dtype=bool)
        used[hint_idx] = True
        for i, var in enumerate(xs):
            model.add_hint(var, bool(used[i]))
        if roots:
            _hint_flows(model, k, edges, edge_members, used, ys, flows, roots, supply)

    solver = cp_model.CpSolver()
    prm = solver.parameters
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
    prm.cp_model_presolve = (len(hint_idx) == 0) if presolve is None else bool(presolve)
    for key, value in {**DEFAULT_PARAMETERS, **(parameters or {})}.items():
        setattr(prm, key, value)
    status = solver.solve(model)
    name = _STATUS.get(status, "unknown")
    rows = comps = obj = bnd = None
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        chosen = np.fromiter((solver.boolean_value(v) for v in xs), dtype=bool, count=len(xs))
        rows = P[chosen]
        nr = sum(solver.boolean_value(r) for r in roots) if roots else (1 if k >= 1 else 0)
        comps = outside + int(nr)
        obj = solver.objective_value
        bnd = solver.best_objective_bound
    elif status == cp_model.UNKNOWN:
        bnd = solver.best_objective_bound
    return RegionResult(name, rows, comps, obj, bnd, weight, time.perf_counter() - t0,
                        n_free, len(P), k)


def _hint_flows(model, k, edges, edge_members, used, ys, flows, roots, supply):
    """Hint the indicators, a spanning forest's flows and its roots from the used placements."""
    on = np.array([any(used[p] for p in mem) for mem in edge_members], dtype=bool)
    for e, var in enumerate(ys):
        model.add_hint(var, bool(on[e]))
    live = edges[on] if len(edges) else edges
    g = sp.csr_matrix((np.ones(2 * len(live), np.int8),
                       (np.concatenate([live[:, 0], live[:, 1]]),
                        np.concatenate([live[:, 1], live[:, 0]]))), shape=(k, k))
    _, labels = connected_components(g, directed=False)
    parent = np.full(k, -1)
    is_root = np.zeros(k, dtype=bool)
    size = np.ones(k, dtype=np.int64)
    for comp in np.unique(labels):
        root = int(np.flatnonzero(labels == comp)[0])
        is_root[root] = True
        order, pred = breadth_first_order(g, root, directed=False)
        parent[order[1:]] = pred[order[1:]]
        for v in order[::-1][:-1]:
            size[pred[v]] += size[v]
    tree = {(int(parent[v]), v): int(size[v]) for v in range(k) if parent[v] >= 0}
    for a, b, f in flows:
        model.add_hint(f, tree.get((a, b), 0))
    for v in range(k):
        model.add_hint(roots[v], bool(is_root[v]))
        model.add_hint(supply[v], int(size[v]) if is_root[v] else 0)
