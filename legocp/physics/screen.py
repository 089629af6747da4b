"""A sound screen in front of the LP: one explicit load path, built top down.

If the screen finds a force distribution that balances every brick exactly with no knob
beyond its capacity, that distribution is a feasible point of the LP with zero slack and
zero overload: the layout is stable, and the screen's worst joint utilisation is an upper
bound on the LP's (the LP may spread the pull better). When the screen finds none it
proves nothing, and the LP decides.

All loads on a brick add up to one downward force ``F`` (its weight plus what the bricks
above hand down; always positive) acting at a point ``q`` (the loads' centre of pressure,
outside the footprint when the brick carries a cantilever). Layer by layer, top down,
each brick hands ``F`` at ``q`` to the bricks below (or the support):

1. **press**: to one joint whose rectangle contains ``q``; it presses at ``q``;
2. **bridge**: split between two joints on a horizontal (then vertical) line through
   ``q``: the nearest joint on each side whose rectangle spans ``q`` across the line,
   pressing at its near edge, in the ratio of the lever arms;
3. **lever**: through the one joint that needs the least pull: one corner knob ``b`` of
   the joint (the one farthest from ``q``) pulls with ``f = F (1/t - 1)`` while the joint
   presses with ``F / t`` where the segment from ``b`` to ``q`` leaves the rectangle (at
   ``b + t (q - b)``). Net: ``F`` at ``q``, exactly. The step fails when ``f > T``.

The lowest layer hands its load to the support: on a table only by pressing (1), on a
baseplate by (1) or (3). Loops over layers only; within a layer everything is numpy.

Examples
--------
>>> from legocp.layout import Layout
>>> from legocp.physics.model import contacts
>>> bridge = Layout.from_bricks((4, 1, 2), [[0, 0, 0, 1, 1], [3, 0, 0, 1, 1],
...                                          [0, 0, 1, 4, 1]])
>>> load_path(contacts(bridge, "table"), bridge.bricks[:, 2]) is not None
True
>>> tip = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
>>> load_path(contacts(tip, "table"), tip.bricks[:, 2]) is None
True
>>> pull = load_path(contacts(tip, "plate"), tip.bricks[:, 2])
>>> (pull / 0.98).round(3).tolist()  # in units of T: the plate under the 1x2, the 1x2-1x8
[0.055, 0.182]
"""

from __future__ import annotations

import numpy as np

from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["load_path"]

_EPS = 1e-9


def load_path(c: Contacts, z: np.ndarray, capacity: float = KNOB_CAPACITY_N):
    """``(J,) float``, the pull (newtons) each joint's knobs carry in a load path that
    balances every brick with no knob over ``capacity``; None when the screen finds none.

    ``z`` is each brick's layer; the lowest layer stands on the support.
    """
    n = c.n_bricks
    pull = np.zeros(c.n_joints)
    if n == 0:
        return pull
    z = np.asarray(z, dtype=np.int64) - int(np.min(z))
    force = c.weight.astype(np.float64).copy()
    moment = force[:, None] * c.centre  # F * q, summed over the loads
    d = _ground_distance(c, z)
    if not np.isfinite(d).all():
        return None  # a part that touches neither the support nor anything that does
    d = d.astype(np.int64)
    lower_d = np.where(c.lower >= 0, d[np.maximum(c.lower, 0)], -1)
    down = lower_d == d[c.upper] - 1  # joints that hand a load towards the support
    up_ok = (c.lower >= 0) & (d[c.upper] == lower_d - 1)  # joints a brick can hang from
    # knobs holding each brick from below towards the support (the support counts a lot)
    area = (c.rect[:, 1] - c.rect[:, 0]) * (c.rect[:, 3] - c.rect[:, 2])
    held = np.bincount(c.upper[down], weights=np.where(c.lower[down] < 0, 1e6, area[down]),
                       minlength=n)
    for level in range(int(d.max()), -1, -1):
        done = np.zeros(n, dtype=bool)
        js = np.flatnonzero(down & (d[c.upper] == level))
        if len(js):
            _press_steps(c, js, force, moment, pull, capacity, held, done)
        # what cannot be handed down hangs from the knobs above
        hang = np.flatnonzero(up_ok & (lower_d == level) & ~done[np.maximum(c.lower, 0)])
        if len(hang):
            _hang(c, hang, force, moment, pull, capacity, done)
        if not done[d == level].all():
            return None
    return pull


def _ground_distance(c: Contacts, z: np.ndarray) -> np.ndarray:
    """``(n,) float``: joints between each brick and the support (0 for the lowest layer;
    inf where there is no path). Loads flow from each brick to neighbours one closer, so
    processing far to near meets every brick after all that hand it a load."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import shortest_path

    n = c.n_bricks
    pair = c.lower >= 0
    ground = np.flatnonzero(z == 0)
    a = np.concatenate([c.lower[pair], np.full(len(ground), n)])
    b = np.concatenate([c.upper[pair], ground])
    g = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n + 1, n + 1)).tocsr()
    return shortest_path(g, directed=False, unweighted=True, indices=n)[:n] - 1


def _press_steps(c, js, force, moment, pull, capacity, held, done) -> None:
    """Steps 1-3 for the joints ``js`` (each handing its upper brick's load down); marks
    the bricks handled in ``done``."""
    n = c.n_bricks
    lo, up, r = c.lower[js], c.upper[js], c.rect[js]
    q = moment[up] / force[up][:, None]
    # 1. press: per brick, of the joints whose rectangle contains q, the one onto the
    # best-held brick (most knobs under it), so that loads go where they can go on
    inside = ((r[:, 0] - _EPS <= q[:, 0]) & (q[:, 0] <= r[:, 1] + _EPS)
              & (r[:, 2] - _EPS <= q[:, 1]) & (q[:, 1] <= r[:, 3] + _EPS))
    sc = np.where(lo >= 0, held[np.maximum(lo, 0)], np.inf)
    best = np.full(n, -np.inf)
    np.maximum.at(best, up[inside], sc[inside])
    take = _first_per_brick(np.flatnonzero(inside & (sc == best[up])), up)
    _hand(force, moment, lo[take], up[take], q[take], np.ones(len(take)))
    done[up[take]] = True
    # 2. bridge, along x then along y, then in any direction
    for axis in (0, 1):
        todo = np.flatnonzero(~done[up])
        if len(todo):
            _bridge(force, moment, lo[todo], up[todo], r[todo], q[todo], axis, done)
    todo = np.flatnonzero(~done[up] & (lo >= 0))
    if len(todo):
        _ray_bridge(force, moment, lo[todo], up[todo], r[todo], q[todo], done)
    # 3. lever through the joint needing the least pull, where that is within capacity
    todo = np.flatnonzero(~done[up] & (c.knobs[js] > 0))
    if len(todo):
        t = _lever_t(r[todo], q[todo])
        best = np.zeros(n)
        np.maximum.at(best, up[todo], t)
        pick = _first_per_brick(todo[(t > 0) & (t == best[up[todo]])], up)
        t = best[up[pick]]
        f = force[up[pick]] * (1.0 / t - 1.0)
        ok = f <= capacity
        pick, f = pick[ok], f[ok]
        pull[js[pick]] = f
        _hand(force, moment, lo[pick], up[pick], q[pick], np.ones(len(pick)))
        done[up[pick]] = True


def _hang(c: Contacts, js, force, moment, pull, capacity, done) -> None:
    """Hang bricks from one of the joints ``js`` above them (their lower brick is the one
    that hangs). The knob centre ``b`` nearest ``q`` (shared between the up to four knobs
    around it) pulls the brick up with ``P``; when ``b`` is not ``q`` the upper brick also
    presses it down with ``P - F`` where the ray from ``q`` through ``b`` leaves the
    rectangle, at ``b + s (b - q)``: ``P = F (1 + 1/s)``. The joint needing the least pull
    per knob is chosen, if within ``capacity``; the brick above then carries ``F`` at
    ``q``. Marks the bricks handled in ``done``."""
    n = c.n_bricks
    h = c.lower[js]
    r = c.rect[js]
    q = moment[h] / force[h][:, None]
    lo = np.column_stack([r[:, 0], r[:, 2]]) + 0.5
    hi = np.column_stack([r[:, 1], r[:, 3]]) - 0.5
    b = np.clip(q, lo, hi)
    d = b - q
    s = np.full(len(js), np.inf)
    for axis in (0, 1):
        edge = np.where(d[:, axis] > 0, r[:, 2 * axis + 1], r[:, 2 * axis])
        with np.errstate(divide="ignore", invalid="ignore"):
            sa = np.where(np.abs(d[:, axis]) > _EPS, (edge - b[:, axis]) / d[:, axis], np.inf)
        s = np.minimum(s, sa)
    # bilinear shares of the knob centres around b; the largest one binds
    t = b - np.floor(b - 0.5) - 0.5
    share = np.prod(np.maximum(t, 1 - t), axis=1)
    need = force[h] * (1.0 + 1.0 / s) * share  # pull on the busiest knob
    best = np.full(n, np.inf)
    np.minimum.at(best, h, need)
    take = _first_per_brick(np.flatnonzero(need == best[h]), h)
    take = take[need[take] <= capacity]
    pull[js[take]] = force[h[take]] * (1.0 + 1.0 / s[take])
    up = c.upper[js[take]]
    f = force[h[take]]
    np.add.at(force, up, f)
    np.add.at(moment, up, f[:, None] * q[take])
    done[h[take]] = True


def _first_per_brick(idx: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Of the joint positions ``idx``, the first one per upper brick."""
    _, first = np.unique(up[idx], return_index=True)
    return idx[first]


def _hand(force, moment, lower, upper, point, share):
    """Add ``share`` of each upper brick's force, acting at ``point``, to ``lower`` (the
    support, -1, takes it without further ado)."""
    m = lower >= 0
    f = force[upper[m]] * share[m]
    np.add.at(force, lower[m], f)
    np.add.at(moment, lower[m], f[:, None] * point[m])


def _lever_t(r: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Step 3's ``t`` per joint: where the segment from the corner knob farthest from
    ``q`` to ``q`` leaves the rectangle (1 when ``q`` is inside)."""
    mid_x, mid_y = (r[:, 0] + r[:, 1]) / 2, (r[:, 2] + r[:, 3]) / 2
    b = np.column_stack([np.where(q[:, 0] >= mid_x, r[:, 0] + 0.5, r[:, 1] - 0.5),
                         np.where(q[:, 1] >= mid_y, r[:, 2] + 0.5, r[:, 3] - 0.5)])
    d = q - b
    t = np.ones(len(q))
    for axis in (0, 1):
        edge = np.where(d[:, axis] > 0, r[:, 2 * axis + 1], r[:, 2 * axis])
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = np.where(np.abs(d[:, axis]) > _EPS, (edge - b[:, axis]) / d[:, axis], np.inf)
        t = np.minimum(t, ta)
    return t


def _ray_bridge(force, moment, lo, up, r, q, done) -> None:
    """Step 2 in any direction: press at ``a``, the point of the nearest joint's rectangle
    closest to ``q``, and at ``b``, where the ray from ``a`` through ``q`` first enters
    another joint's rectangle; ``q`` lies between them, so both shares are positive."""
    n = len(force)
    a_all = np.clip(q, r[:, [0, 2]], r[:, [1, 3]])
    dist = np.hypot(*(q - a_all).T)
    best = np.full(n, np.inf)
    np.minimum.at(best, up, dist)
    ja = _first_per_brick(np.flatnonzero(dist == best[up]), up)
    a_of = np.zeros((n, 2))
    dir_of = np.zeros((n, 2))
    ja_of = np.full(n, -1)
    a_of[up[ja]] = a_all[ja]
    dir_of[up[ja]] = q[ja] - a_all[ja]
    ja_of[up[ja]] = ja
    d = dir_of[up]
    t_in = np.zeros(len(up))
    t_out = np.full(len(up), np.inf)
    for axis in (0, 1):
        lo_e, hi_e = r[:, 2 * axis], r[:, 2 * axis + 1]
        dv = d[:, axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo_e - q[:, axis]) / dv
            t2 = (hi_e - q[:, axis]) / dv
        flat = np.abs(dv) <= _EPS
        within = (lo_e - _EPS <= q[:, axis]) & (q[:, axis] <= hi_e + _EPS)
        t_in = np.maximum(t_in, np.where(flat, np.where(within, 0, np.inf), np.minimum(t1, t2)))
        t_out = np.minimum(t_out, np.where(flat, np.where(within, np.inf, -np.inf),
                                           np.maximum(t1, t2)))
    hit = (t_in <= t_out) & (t_in > _EPS) & np.isfinite(t_in) & (np.arange(len(up)) != ja_of[up])
    hit &= ~done[up] & (ja_of[up] >= 0)
    if not hit.any():
        return
    best_s = np.full(n, np.inf)
    np.minimum.at(best_s, up[hit], t_in[hit])
    jb = _first_per_brick(np.flatnonzero(hit & (t_in == best_s[up])), up)
    bricks = up[jb]
    jb_a = ja_of[bricks]
    sv = best_s[bricks]
    pb = q[jb] + sv[:, None] * d[jb]
    _hand(force, moment, lo[jb_a], bricks, a_of[bricks], sv / (1 + sv))
    _hand(force, moment, lo[jb], bricks, pb, 1 / (1 + sv))
    done[bricks] = True


def _bridge(force, moment, lo, up, r, q, axis, done) -> None:
    """Step 2 along ``axis`` (0: a line along x through q): the nearest joint on each side
    whose rectangle spans q across the line. Marks the bricks handled in ``done``."""
    other = 1 - axis
    lo_edge, hi_edge = r[:, 2 * axis], r[:, 2 * axis + 1]
    spans = (r[:, 2 * other] - _EPS <= q[:, other]) & (q[:, other] <= r[:, 2 * other + 1] + _EPS)
    left = spans & (hi_edge <= q[:, axis] + _EPS) & (lo >= 0)
    right = spans & (lo_edge >= q[:, axis] - _EPS) & (lo >= 0)
    if not (left.any() and right.any()):
        return
    n = len(force)
    best_l = np.full(n, -np.inf)
    best_r = np.full(n, np.inf)
    np.maximum.at(best_l, up[left], hi_edge[left])
    np.minimum.at(best_r, up[right], lo_edge[right])
    ok = np.isfinite(best_l) & np.isfinite(best_r) & ~done
    jl = _first_per_brick(np.flatnonzero(left & ok[up] & (hi_edge == best_l[up])), up)
    jr = _first_per_brick(np.flatnonzero(right & ok[up] & (lo_edge == best_r[up])), up)
    both = np.intersect1d(up[jl], up[jr])
    if not len(both):
        return
    jl = jl[np.isin(up[jl], both)]
    jr = jr[np.isin(up[jr], both)]  # both sorted by brick, as np.unique left them
    a, b = best_l[both], best_r[both]
    qa = q[jl, axis]
    share_l = np.where(b - a > _EPS, (b - qa) / np.maximum(b - a, _EPS), 0.5)
    pl, pr = q[jl].copy(), q[jr].copy()
    pl[:, axis], pr[:, axis] = a, b
    _hand(force, moment, lo[jl], both, pl, share_l)
    _hand(force, moment, lo[jr], both, pr, 1.0 - share_l)
    done[both] = True
