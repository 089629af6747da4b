"""The region model of a window that may choose *optional* voxels (hollow models).

A hollow model (:mod:`legocp.hollow`) covers its shell exactly once and any subset of its
interior at most once. A window over such a layout frees the cells of its bricks plus the
unused interior cells in its box; this model chooses placements in them so that every
freed *mandatory* cell is covered exactly once and every freed *optional* cell at most
once, minimising first the components of the whole layout, then the bricks, like
:func:`legocp.exact.window.build_region_model` (whose variable blocks and
:class:`~legocp.exact.model.WindowModel` it shares, so ``solve_region`` reads its answer
the same way). With ``voxel_cost`` every covered optional cell costs more than the
window's bricks: (components, optional cells covered, bricks), a hollow model's objective.

Connectivity
------------
The solid model's vertical runs assume every voxel of a run is covered. Here only the
*sure* cells are: those of fixed bricks and the freed mandatory ones. So

* runs are the vertical runs of sure cells, contracted by the fixed bricks to *groups*
  (:func:`legocp.exact.model.run_groups`); a group is *touched* when it holds a freed
  cell or lies directly above or below a freed optional cell; the others are constant
  components (``outside``);
* each freed optional cell ``o`` is a node of its own, present when covered:
  ``u[o] = sum of x[p] over placements p covering o`` (0 or 1: this is its "at most once");
* a placement joins the nodes it covers (star edges, as in the solid model); two
  vertically adjacent nodes, at least one optional, are joined when both are present
  (``y[e] <= u``);
* a single-commodity flow: every group node consumes one unit, an optional node ``u[o]``;
  roots supply, ``r[o] <= u[o]``. At the optimum one root per component:
  ``components = outside + sum(r)``.

Examples
--------
A 1 x 1 x 3 column whose middle voxel is optional: covering it joins the two ends, so the
optimum uses it (one component of three 1x1 bricks):

>>> import numpy as np
>>> from legocp.exact.window import solve_region
>>> vox = np.ones((1, 1, 3), dtype=bool)
>>> opt = np.zeros_like(vox); opt[0, 0, 1] = True
>>> r = solve_region(vox, None, np.full(vox.shape, -1, np.int32), vox, time_limit=5,
...                  optional=opt)
>>> r.status, r.components, len(r.rows)
('optimal', 1, 3)
"""

from __future__ import annotations

import numpy as np
from ortools.sat.python import cp_model_helper as cmh

from ..layout import expand_cells
from .model import WindowModel, add_vars, forest_flows, run_groups, star_edges, window_placements
from .placements import run_ids

__all__ = ["build_optional_model"]


def build_optional_model(voxels: np.ndarray, fixed_owner: np.ndarray, freed: np.ndarray,
                         optional: np.ndarray, hint_rows: np.ndarray | None = None, *,
                         drop_unattachable: bool = True, labels: np.ndarray | None = None,
                         voxel_cost: bool = False):
    """The CP-SAT model of a window with optional cells (see the module docstring).

    Parameters
    ----------
    voxels : (X, Y, Z) bool
        Every voxel a brick may cover (mandatory and optional); only used to drop
        placements that can never attach (a conservative test: any filled voxel above or
        below counts).
    fixed_owner : (X, Y, Z) int
        Owner grid of the fixed bricks (-1 on freed and empty cells).
    freed : (X, Y, Z) bool
        Cells the window may cover: the freed bricks' cells and unused optional cells.
    optional : (X, Y, Z) bool
        Cells covered at most once; the other freed cells exactly once.
    hint_rows : (h, 5) int, optional
        The freed bricks, as a complete hint (they must be placements in ``freed``).
    voxel_cost : bool
        Each covered optional cell costs ``n_free + 1`` (more than all the window's bricks
        can), a root ``(n_free + 1) * (n_o + 1)`` (more than every optional cell): the
        objective is then (components, optional cells covered, bricks), a hollow model's
        (supports only where they join components). Default: (components, bricks).

    Returns
    -------
    legocp.exact.model.WindowModel
    """
    shape = voxels.shape
    fo = freed & optional
    fm = freed & ~optional
    P, hint_idx, _, sub = window_placements(voxels, freed, hint_rows, drop_unattachable,
                                            labels)
    n_free = int(np.count_nonzero(sub))
    m = len(P)
    pidx, x, y, z = expand_cells(P)

    # Sure cells (always covered): fixed bricks and freed mandatory cells; their runs,
    # contracted by the fixed bricks, are the groups.
    sure = (fixed_owner >= 0) | fm
    runs = run_ids(sure)
    n_groups, group_of_run = run_groups(runs, fixed_owner) if sure.any() else (0, None)
    # Optional nodes: the freed optional cells some placement covers.
    opt_cover = fo[x, y, z]
    o_cells = np.unique(np.ravel_multi_index((x[opt_cover], y[opt_cover], z[opt_cover]),
                                             shape))
    n_o = len(o_cells)
    # Vertical pairs (lower, upper) with at least one optional node and both ends nodes
    # or sure cells: (x, y, z) optional node with its sure/optional neighbour above.
    ox, oy, oz = np.unravel_index(o_cells, shape)
    pairs_lo, pairs_hi = [], []  # flat cell ids
    for dz in (-1, 1):
        nz = oz + dz
        ok = (nz >= 0) & (nz < shape[2])
        nb = np.ravel_multi_index((ox[ok], oy[ok], nz[ok]), shape)
        nb_sure = sure.ravel()[nb]
        nb_opt = np.isin(nb, o_cells)
        take = nb_sure | (nb_opt & (dz == 1))  # an optional pair once, from below
        pairs_lo.append(o_cells[ok][take])
        pairs_hi.append(nb[take])
    v_a = np.concatenate(pairs_lo)
    v_b = np.concatenate(pairs_hi)
    # Node ids: touched groups 0 .. g-1, then optional nodes g .. g+n_o-1.
    flat_run = runs.ravel()
    g_of = (lambda flat: group_of_run[flat_run[flat]]) if group_of_run is not None else None
    p_flat = np.ravel_multi_index((x, y, z), shape)
    p_sure = ~opt_cover
    touched_list = [g_of(p_flat[p_sure])] if g_of is not None and p_sure.any() else []
    b_sure = sure.ravel()[v_b]
    if g_of is not None and b_sure.any():
        touched_list.append(g_of(v_b[b_sure]))
    touched = np.unique(np.concatenate(touched_list)) if touched_list else \
        np.zeros(0, np.int64)
    n_t = len(touched)
    k = n_t + n_o
    outside = n_groups - n_t

    def node_of(flat: np.ndarray, is_opt: np.ndarray) -> np.ndarray:
        out = np.empty(len(flat), dtype=np.int64)
        if (~is_opt).any():
            out[~is_opt] = np.searchsorted(touched, g_of(flat[~is_opt]))
        out[is_opt] = n_t + np.searchsorted(o_cells, flat[is_opt])
        return out

    p_node = node_of(p_flat, opt_cover)
    va_node = n_t + np.searchsorted(o_cells, v_a)
    vb_node = node_of(v_b, ~b_sure)

    proto = cmh.CpModelProto()
    add_vars(proto, m, 0, 1)
    # Covers: every freed mandatory cell exactly once (an empty list, a cell no placement
    # covers, makes the model infeasible, as in the solid model); optional ones by u.
    n_m = int(fm.sum())
    if n_m:
        m_id = np.full(shape, -1, dtype=np.int64)
        m_id[fm] = np.arange(n_m)
        mand = ~opt_cover
        mc = m_id[x[mand], y[mand], z[mand]]
        order = np.argsort(mc, kind="stable")
        cuts = np.searchsorted(mc[order], np.arange(1, n_m))
        for lits in np.split(pidx[mand][order], cuts):
            proto.constraints.add().exactly_one.literals.extend(lits.tolist())

    # Edges: one per pair of nodes some placement joins (star edges, as in the solid
    # model), then one per vertical pair (joined when both ends are present).
    p_edges, members = star_edges(pidx, p_node, k)
    vpair = np.unique(np.column_stack([np.minimum(va_node, vb_node),
                                       np.maximum(va_node, vb_node)]), axis=0)
    vpair = vpair[vpair[:, 0] != vpair[:, 1]].astype(np.int64)
    n_p = len(p_edges)
    edges = np.concatenate([p_edges.astype(np.int64), vpair.reshape(-1, 2)])
    n_e = len(edges)

    e0 = m
    f0 = e0 + n_e
    r0 = f0 + 2 * n_e
    s0 = r0 + k
    u0 = s0 + k
    add_vars(proto, n_e, 0, 1)
    add_vars(proto, 2 * n_e, 0, max(k - 1, 0))
    add_vars(proto, k, 0, 1)
    add_vars(proto, k, 0, k)
    add_vars(proto, n_o, 0, 1)
    # u[o] = number of chosen placements covering o (so at most one)
    o_of_cell = np.searchsorted(o_cells, p_flat[opt_cover])
    oorder = np.argsort(o_of_cell, kind="stable")
    ocuts = np.flatnonzero(np.diff(o_of_cell[oorder])) + 1
    for i, lits in enumerate(np.split(pidx[opt_cover][oorder], ocuts) if n_o else []):
        lin = proto.constraints.add().linear
        lin.vars.extend(lits.tolist() + [u0 + i])
        lin.coeffs.extend([1] * len(lits) + [-1])
        lin.domain.extend([0, 0])
    for e, mem in enumerate(members):  # y[e] -> some chosen placement joins the pair
        c = proto.constraints.add()
        c.enforcement_literal.append(e0 + e)
        c.bool_or.literals.extend(mem.tolist())
    for e in range(n_p, n_e):  # a vertical pair: y[e] <= u at each optional end
        for end in edges[e].tolist():
            if end >= n_t:
                lin = proto.constraints.add().linear
                lin.vars.extend([e0 + e, u0 + end - n_t])
                lin.coeffs.extend([1, -1])
                lin.domain.extend([-1, 0])
    for e in range(n_e):  # both arcs share the pair's capacity
        lin = proto.constraints.add().linear
        lin.vars.extend([f0 + 2 * e, f0 + 2 * e + 1, e0 + e])
        lin.coeffs.extend([1, 1, -(k - 1)])
        lin.domain.extend([-(k - 1), 0])
    for v in range(k):  # supply only at a root; a root only where a node is present
        lin = proto.constraints.add().linear
        lin.vars.extend([s0 + v, r0 + v])
        lin.coeffs.extend([1, -k])
        lin.domain.extend([-k, 0])
        if v >= n_t:
            lin = proto.constraints.add().linear
            lin.vars.extend([r0 + v, u0 + v - n_t])
            lin.coeffs.extend([1, -1])
            lin.domain.extend([-1, 0])
    if n_t:  # a group is always there, so some root is: a cut the LP would not see
        lin = proto.constraints.add().linear
        lin.vars.extend(range(r0, r0 + k))
        lin.coeffs.extend([1] * k)
        lin.domain.extend([1, k])
    # Conservation: inflow - outflow + supply = demand (1 for a group, u for an optional)
    arc_tail = np.column_stack([edges[:, 0], edges[:, 1]]).ravel()
    arc_head = np.column_stack([edges[:, 1], edges[:, 0]]).ravel()
    arcs = f0 + np.arange(2 * n_e)
    node = np.concatenate([arc_head, arc_tail, np.arange(k), np.arange(n_t, k)])
    var = np.concatenate([arcs, arcs, s0 + np.arange(k), u0 + np.arange(n_o)])
    coef = np.concatenate([np.ones(2 * n_e, np.int64), -np.ones(2 * n_e, np.int64),
                           np.ones(k, np.int64), -np.ones(n_o, np.int64)])
    norder = np.argsort(node, kind="stable")
    ncuts = np.searchsorted(node[norder], np.arange(1, k))
    for v, (vs, cs) in enumerate(zip(np.split(var[norder], ncuts),
                                     np.split(coef[norder], ncuts))):
        lin = proto.constraints.add().linear
        lin.vars.extend(vs.tolist())
        lin.coeffs.extend(cs.tolist())
        d = 1 if v < n_t else 0
        lin.domain.extend([d, d])
    weight = n_free + 1
    obj = proto.objective
    if voxel_cost:  # (components, optional cells covered, bricks)
        cell = weight
        weight = cell * (n_o + 1)
        obj.vars.extend(list(range(u0, u0 + n_o)))
        obj.coeffs.extend([cell] * n_o)
    obj.vars.extend(list(range(m)) + list(range(r0, r0 + k)))
    obj.coeffs.extend([1] * m + [weight] * k)

    if len(hint_idx):
        used = np.zeros(m, dtype=bool)
        used[hint_idx] = True
        present = np.ones(k, dtype=bool)
        cov = np.zeros(n_o, dtype=bool)
        if n_o:
            cov[o_of_cell[used[pidx[opt_cover]]]] = True
        present[n_t:] = cov
        on = np.concatenate([np.array([bool(used[mem].any()) for mem in members],
                                      dtype=bool),
                             present[vpair[:, 0]] & present[vpair[:, 1]]])
        fl, root, supply = forest_flows(k, edges, on, present)
        hint = proto.solution_hint
        hint.vars.extend(range(m))
        hint.values.extend(used.astype(np.int64).tolist())
        hint.vars.extend(range(e0, u0 + n_o))
        hint.values.extend(np.concatenate([on, fl, root, supply, cov]).astype(
            np.int64).tolist())
    return WindowModel(proto, P, outside, k, n_free, weight, r0, True, bool(len(hint_idx)))
