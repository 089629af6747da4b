"""The pieces of a window's CP-SAT model that the solid model (:mod:`legocp.exact.window`)
and the optional-cell model of hollow interiors (:mod:`legocp.exact.optional`) share.

Both build their protocol buffer from the same parts: the placements inside the freed
voxels (:func:`window_placements`), the run groups of the fixed bricks that the flow
connects (:func:`run_groups`), the star edges each placement adds between groups
(:func:`star_edges`), blocks of variables appended in one copied message
(:func:`add_vars`) and a spanning forest's flows as the hint (:func:`forest_flows`); the
result is a :class:`WindowModel`, which :func:`legocp.exact.window.solve_region` solves
and reads back. Kept here, below both, so that neither model imports the other's module
for them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ortools.sat.python import cp_model_helper as cmh  # the C++ layer: no pandas

from ..graphs import breadth_first_trees, pair_components
from .placements import enumerate_placements, never_attachable, whole_island

__all__ = ["WindowModel", "run_groups", "window_placements", "star_edges", "add_vars",
           "forest_flows"]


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
    return pair_components(pairs[:, 0], pairs[:, 1], n_runs)


def _row_keys(rows: np.ndarray, shape) -> np.ndarray:
    r = rows.astype(np.int64)
    return (((r[:, 0] * shape[1] + r[:, 1]) * shape[2] + r[:, 2]) * 9 + r[:, 3]) * 9 + r[:, 4]


@dataclass
class WindowModel:
    """A built region model: the CP-SAT model and how its variables map back.

    Variables are numbered in blocks: placements ``x`` (``0 .. m-1``), then per touched
    group pair ``y`` (``e0 ..``), the two arc flows per pair (``f0 ..``: arc ``2e`` runs
    ``u -> v``, ``2e + 1`` ``v -> u``), roots ``r`` (``r0 ..``) and supplies ``s``.
    """

    proto: cmh.CpModelProto
    placements: np.ndarray
    outside: int
    k: int
    n_free: int
    weight: int
    r0: int
    flow: bool
    hinted: bool


def window_placements(voxels: np.ndarray, freed: np.ndarray, hint_rows, drop_unattachable: bool,
                      labels: np.ndarray | None):
    """The placements of a window: ``(P, hint_idx, lo, sub)``.

    ``P`` every legal placement inside ``freed`` (in grid coordinates; with
    ``drop_unattachable``, less those that can never attach to anything in ``voxels``,
    hint bricks always kept), ``hint_idx`` the rows of ``hint_rows`` in ``P`` (ValueError
    when a hint brick is not one of them), ``lo`` the corner of the freed cells' box and
    ``sub`` ``freed`` cropped to that box. Shared by the solid and the optional-cell
    (:mod:`legocp.exact.optional`) window models.
    """
    shape = voxels.shape
    cells = np.argwhere(freed)
    lo = cells.min(axis=0)
    hi = cells.max(axis=0) + 1
    sub = freed[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    sub_labels = None if labels is None else labels[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    P = enumerate_placements(sub, labels=sub_labels)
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
        # a brick that is a whole island alone stays (it must: nothing else covers it)
        keep = ~never_attachable(voxels, P) | whole_island(voxels, P)
        keep[hint_idx] = True
        remap = np.cumsum(keep) - 1
        P = P[keep]
        hint_idx = remap[hint_idx]
    return P, hint_idx, lo, sub


def star_edges(pidx: np.ndarray, node: np.ndarray, k: int):
    """The flow edges of a window model: ``(edges, members)``.

    ``pidx`` and ``node`` pair each placement cell with its placement and its flow node
    (of ``k``). Each placement spanning several nodes gives the star edges (its lowest
    node, each other one); ``edges`` are the distinct ``(u, v)`` pairs, ``u < v``,
    ``(E, 2) int64``, and ``members[e]`` the placements that give edge ``e``. Shared by
    the solid and the optional-cell (:mod:`legocp.exact.optional`) models.
    """
    kk = max(int(k), 1)
    # unique (placement, node) pairs, as one int64 key (np.unique(axis=0) is slower)
    key = np.unique(pidx * kk + node)
    pg = np.column_stack([key // kk, key % kk])
    first = np.ones(len(pg), dtype=bool)
    first[1:] = pg[1:, 0] != pg[:-1, 0]
    lead = np.maximum.accumulate(np.where(first, np.arange(len(pg)), 0))
    other = ~first
    trip = np.column_stack([pg[lead[other], 1], pg[other, 1], pg[other, 0]])
    if not len(trip):
        return np.zeros((0, 2), dtype=np.int64), []
    ukeys, einv = np.unique(trip[:, 0] * kk + trip[:, 1], return_inverse=True)
    eorder = np.argsort(einv, kind="stable")
    ecuts = np.searchsorted(einv[eorder], np.arange(1, len(ukeys)))
    return (np.column_stack([ukeys // kk, ukeys % kk]).astype(np.int64),
            np.split(trip[eorder, 2], ecuts))


def add_vars(proto, n: int, lo: int, hi: int) -> None:
    """Append ``n`` integer variables of domain ``[lo, hi]`` (one copied message)."""
    if n <= 0:
        return
    first = proto.variables.add()
    first.domain.extend([lo, hi])
    if n > 1:
        proto.variables.extend([first] * (n - 1))


def forest_flows(k, edges, on, present):
    """Hint flows along a spanning forest of the present nodes over the active edges
    (arc ``2e`` is ``u -> v``): each present node consumes one unit, its component's
    first node supplies them. Returns ``(flows, is_root, supply)``; shared by the solid
    window model and the optional-cell one (:mod:`legocp.exact.optional`)."""
    live = edges[on]
    _, labels = pair_components(live[:, 0], live[:, 1], k)
    parent = np.full(k, -1)
    is_root = np.zeros(k, dtype=bool)
    size = present.astype(np.int64)
    roots = [int(np.flatnonzero((labels == comp) & present)[0])
             for comp in np.unique(labels[present])]
    for root, (order, pred) in zip(roots, breadth_first_trees(live[:, 0], live[:, 1], k,
                                                               roots)):
        is_root[root] = True
        parent[order[1:]] = pred[order[1:]]
        for v in order[::-1][:-1]:
            size[pred[v]] += size[v]
    fl = np.zeros(2 * len(edges), dtype=np.int64)
    if len(edges):
        u, v = edges[:, 0], edges[:, 1]
        down = on & (parent[v] == u)  # u is v's parent: flow u -> v on arc 2e
        up = on & (parent[u] == v)
        # parallel edges (a placement and a vertical pair between the same nodes): the
        # tree edge's flow goes on the first of them only
        for mask in (down, up):
            idx = np.flatnonzero(mask)
            pair = u[idx] * k + v[idx]
            _, first = np.unique(pair, return_index=True)
            keep = np.zeros(len(idx), dtype=bool)
            keep[first] = True
            mask[idx[~keep]] = False
        fl[0::2] = np.where(down, size[v], 0)
        fl[1::2] = np.where(up, size[u], 0)
    return fl, is_root, np.where(is_root, size, 0)
