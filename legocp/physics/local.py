"""Exact LPs on the neighbourhood of bricks the layered witness could not balance.

When :func:`legocp.physics.witness.layered_witness` leaves some bricks out of equilibrium
it proves nothing: its greedy, level-by-level split may have handed them a load another
split would have avoided. :func:`refute` tries to prove the opposite cheaply, on small
regions ``R`` (the failing bricks and every brick within ``h`` joints of them, split into
clusters connected through joints inside ``R``):

* a **relaxation** of the global force LP: only the bricks of ``R`` must balance, and
  every joint touching ``R`` (also those to bricks outside, whose own balance is dropped)
  takes any force within its bounds (press ``>= 0``, pull per knob in ``[0, T]`` plus a
  penalised overload). Any force distribution of the whole layout restricts to a feasible
  point of it, so when even the relaxation needs slack or overload (by the criteria of
  :mod:`legocp.physics.lp`: a brick's slack above ``SLACK_TOL`` or a knob's overload above
  ``OVER_TOL``) the layout is unstable, and the relaxation names failing joints and
  bricks inside ``R``. It catches what fails locally: a cantilever on too few knobs, a
  brick on a table whose load lies beyond its footprint.

When no cluster is refuted nothing is proved; the caller then solves the whole LP.

:func:`repair` goes the other way: it re-solves, exactly, the sub-structure around the
failing bricks (with everything under it down to the support) with the forces on the
joints crossing its boundary fixed, so that the witness's distribution becomes balanced
everywhere; the verdict is measured from the spliced forces. :func:`polish` lowers the
worst utilisation of a balanced distribution in the same way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .lp import OVER_TOL, SLACK_TOL, ForceSolution, solve_forces
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["residuals", "support_forces", "refute", "polish", "repair", "Repair",
           "SIMPLEX_BRICKS", "REPAIR_HOPS"]

#: Clusters up to this many bricks get a relaxation (HiGHS simplex); larger ones none.
SIMPLEX_BRICKS = 120


def support_forces(c: Contacts, press: np.ndarray, pull: np.ndarray,
                   joints: np.ndarray | None = None) -> np.ndarray:
    """``(n, 3)``: what the given forces do to each brick's balance rows (units of T):
    vertical force (up positive), then the torque rows as :func:`legocp.physics.lp.assemble`
    orders them (``sign * (y - cy)``, ``sign * (x - cx)``). ``press`` ``(J, 4)`` at the
    rectangles' corners, ``pull`` ``(K,)`` at the knobs (overload included); ``joints``
    (bool ``(J,)``) keeps only those joints' forces."""
    n, J = c.n_bricks, c.n_joints
    px = c.rect[:, [0, 1, 0, 1]]
    py = c.rect[:, [2, 2, 3, 3]]
    pm = press if joints is None else press * joints[:, None]
    km = pull if joints is None else pull * joints[c.knob_joint]
    fx = np.concatenate([px.ravel(), c.knob_x])
    fy = np.concatenate([py.ravel(), c.knob_y])
    fv = np.concatenate([pm.ravel(), -km])  # on the upper brick: press up, pull down
    up = np.concatenate([np.repeat(c.upper, 4), c.upper[c.knob_joint]])
    lo = np.concatenate([np.repeat(c.lower, 4), c.lower[c.knob_joint]])
    out = np.zeros((n, 3))
    for brick, sign in ((up, 1.0), (lo, -1.0)):
        m = brick >= 0
        b, v = brick[m], sign * fv[m]
        out[:, 0] += np.bincount(b, weights=v, minlength=n)
        out[:, 1] += np.bincount(b, weights=v * (fy[m] - c.centre[b, 1]), minlength=n)
        out[:, 2] += np.bincount(b, weights=v * (fx[m] - c.centre[b, 0]), minlength=n)
    return out


def residuals(c: Contacts, press: np.ndarray, pull: np.ndarray,
              capacity: float = KNOB_CAPACITY_N) -> np.ndarray:
    """``(n, 3)``: each brick's equilibrium residual (what gravity and the given forces
    leave unbalanced, units of T), measured from the forces themselves."""
    r = -support_forces(c, press, pull)
    r[:, 0] += c.weight / capacity
    return r


def _sub_contacts(c: Contacts, keep: np.ndarray, joints: np.ndarray):
    """The contacts of the bricks ``keep`` (bool ``(n,)``) through the joints ``joints``
    (bool ``(J,)``, both ends kept or the support): ``(sub, bricks, joint_ids, knob_ids)``
    with the kept bricks renumbered in order."""
    bricks = np.flatnonzero(keep)
    new = np.full(c.n_bricks, -1, np.int64)
    new[bricks] = np.arange(len(bricks))
    jid = np.flatnonzero(joints)
    jnew = np.full(c.n_joints, -1, np.int64)
    jnew[jid] = np.arange(len(jid))
    kid = np.flatnonzero(joints[c.knob_joint])
    lower = c.lower[jid]
    sub = Contacts(n_bricks=len(bricks), support=c.support,
                   lower=np.where(lower >= 0, new[np.maximum(lower, 0)], -1),
                   upper=new[c.upper[jid]], rect=c.rect[jid], knobs=c.knobs[jid],
                   knob_joint=jnew[c.knob_joint[kid]], knob_x=c.knob_x[kid],
                   knob_y=c.knob_y[kid], centre=c.centre[bricks], weight=c.weight[bricks])
    return sub, bricks, jid, kid


def _labels(sub: Contacts) -> np.ndarray:
    from scipy.sparse.csgraph import connected_components

    m = sub.lower >= 0
    g = sp.coo_matrix((np.ones(int(m.sum())), (sub.lower[m], sub.upper[m])),
                      shape=(sub.n_bricks, sub.n_bricks))
    return connected_components(g, directed=False)[1].astype(np.int64)


def refute(c: Contacts, seeds: np.ndarray, skip: np.ndarray,
           capacity: float = KNOB_CAPACITY_N, time_limit: float | None = None,
           hops=(1, 2)):
    """Try to prove the layout unstable on small regions around the bricks ``seeds``.

    For each number of ``hops``, the region (``seeds`` and the bricks within that many
    joints, minus ``skip``) splits into clusters; each cluster of at most
    :data:`SIMPLEX_BRICKS` bricks gets the relaxation of the module docstring (HiGHS
    simplex). Returns None when no cluster is refuted (within the time), else a
    :class:`~legocp.physics.lp.ForceSolution` of the whole layout carrying the refuted
    clusters' slack and overload (zero elsewhere; its press and pull are the
    relaxations', on the joints touching those clusters only).
    """
    from scipy.sparse.csgraph import connected_components

    t0 = time.perf_counter()
    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    pair = c.lower >= 0
    lower0 = np.maximum(c.lower, 0)
    adj = sp.coo_matrix((np.ones(int(pair.sum())), (c.lower[pair], c.upper[pair])),
                        shape=(n, n)).tocsr()
    adj = (adj + adj.T).tocsr()
    seed = np.zeros(n, bool)
    seed[seeds] = True
    slack, over = np.zeros((n, 3)), np.zeros(K)
    press, pull = np.zeros((J, 4)), np.zeros(K)
    found = False
    for h in hops:
        region = seed.copy()
        for _ in range(h):
            region |= (adj @ region.astype(np.float64)) > 0
        region &= ~skip
        inner = region[c.upper] & np.where(pair, region[lower0], True) & pair
        g = sp.coo_matrix((np.ones(int(inner.sum())), (c.lower[inner], c.upper[inner])),
                          shape=(n, n))
        _, lab = connected_components(g, directed=False)
        labs = np.unique(lab[region & seed])
        sizes = np.bincount(lab[region], minlength=lab.max() + 1)
        for cl in labs[sizes[labs] <= SIMPLEX_BRICKS]:
            left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
            if left is not None and left <= 0:
                return _pack(found, press, pull, over, slack)
            R = region & (lab == cl)
            touch = R[c.upper] | (pair & R[lower0])
            ends = R.copy()
            ends[c.upper[touch]] = True
            ends[c.lower[touch & pair]] = True
            sub, bricks, jid, kid = _sub_contacts(c, ends, touch)
            free = ~R[bricks]
            sol = solve_forces(sub, _labels(sub), capacity, left, free=free)
            if sol is None:
                continue
            bad = (np.abs(sol.slack).sum(axis=1) > SLACK_TOL) & ~free
            if bad.any() or (sol.over > OVER_TOL).any():
                found = True
                slack[bricks[~free]] = sol.slack[~free]
                press[jid] = sol.press
                pull[kid] = sol.pull
                over[kid] = np.maximum(over[kid], sol.over)
        if found:
            break
    return _pack(found, press, pull, over, slack)


def _pack(found, press, pull, over, slack):
    if not found:
        return None
    return ForceSolution(press=press, pull=pull, over=over, slack=slack, u=np.zeros(1),
                         objective=float("nan"), status="refuted on a neighbourhood")


def polish(c: Contacts, press: np.ndarray, pull: np.ndarray,
           capacity: float = KNOB_CAPACITY_N, rounds: int = 8, hops: int = 3,
           time_limit: float | None = None):
    """Lower the worst joint utilisation of a balanced force distribution, soundly.

    Each round takes the worst joint's two bricks and the bricks within ``hops`` joints
    (fewer hops while that is above :data:`SIMPLEX_BRICKS` bricks) and solves the maximin
    LP there with every joint leaving the region fixed at its current forces (a constant
    load): outside nothing changes, inside the LP balances every brick again, so the
    result is still one balanced distribution of the whole layout (checked again on the
    forces themselves) with every knob within ``T``. Kept only when the worst
    utilisation of the whole layout drops. Returns the new ``(press, pull)``.
    """
    t0 = time.perf_counter()
    n = c.n_bricks
    pair = c.lower >= 0
    lower0 = np.maximum(c.lower, 0)
    adj = sp.coo_matrix((np.ones(int(pair.sum())), (c.lower[pair], c.upper[pair])),
                        shape=(n, n)).tocsr()
    adj = (adj + adj.T).tocsr()
    has = c.knobs > 0
    if not has.any():
        return press, pull

    def worst(k):
        tot = np.bincount(c.knob_joint, weights=k, minlength=c.n_joints)
        u = np.divide(tot, c.knobs, out=np.zeros(c.n_joints), where=has)
        return u

    u = worst(pull)
    tried = set()
    for _ in range(rounds):
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
        order = np.argsort(-u)
        j = next((int(q) for q in order[:8] if int(q) not in tried), None)
        if j is None or u[j] <= 0:
            break
        tried.add(j)
        start = np.zeros(n, bool)
        start[c.upper[j]] = True
        if c.lower[j] >= 0:
            start[c.lower[j]] = True
        region = start
        for _h in range(hops):
            grown = region | ((adj @ region.astype(np.float64)) > 0)
            if grown.sum() > SIMPLEX_BRICKS:
                break
            region = grown
        inner = region[c.upper] & np.where(pair, region[lower0], True)
        touch = region[c.upper] | (pair & region[lower0])
        sub, bricks, jid, kid = _sub_contacts(c, region, inner)
        load = -support_forces(c, press, pull, touch & ~inner)[bricks]
        left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
        sol = solve_forces(sub, _labels(sub), capacity, left, load=load)
        if sol is None or (sol.over > OVER_TOL).any() or \
                (np.abs(sol.slack).sum(axis=1) > SLACK_TOL).any():
            continue
        p2, k2 = press.copy(), pull.copy()
        p2[jid] = np.maximum(sol.press, 0.0)
        k2[kid] = np.clip(sol.pull, 0.0, 1.0)
        near = region.copy()
        near[c.upper[touch]] = True
        near[c.lower[touch & pair]] = True
        if (np.abs(residuals(c, p2, k2, capacity)[near]).sum(axis=1) > SLACK_TOL).any():
            continue
        u2 = worst(k2)
        if u2.max() < u.max() - 1e-9:
            press, pull, u = p2, k2, u2
            tried.clear()
    return press, pull


#: Rounds of :func:`repair`: per round, the joints its region reaches around the failing
#: bricks and the margin (stud cells, None: no limit) of the part under them that it takes
#: in (see :func:`repair_region`). Three joints first: on the four BRICKS high layouts one
#: round then balances everything (with one joint the interior point certified the region
#: infeasible and a second round was needed, 3.4 s against 1.5 s on kitten; a 4-stud
#: margin per cluster left most regions infeasible). The wider later rounds are for small
#: layouts, where the region soon is the whole layout.
REPAIR_HOPS = ((3, None), (1, None), (3, None), (8, None))


@dataclass
class Repair:
    """What :func:`repair` did: the new ``press`` ``(J, 4)`` and ``pull`` ``(K,)`` (units
    of T, within their bounds), ``residual`` ``(n,)`` each brick's L1 equilibrium residual
    measured from them, ``balanced`` (every residual below :data:`SLACK_TOL`), ``rounds``
    LPs solved and ``region`` the bricks of each."""

    press: np.ndarray
    pull: np.ndarray
    residual: np.ndarray
    balanced: bool
    rounds: int
    region: list


def _downward_graph(c: Contacts, d: np.ndarray) -> sp.csr_matrix:
    """``(n + 1, n + 1)`` CSR: an edge from each brick to every brick it touches that is
    nearer the support (smaller ground distance ``d``: the one under it, or the one it
    hangs from); row ``n`` is free for a virtual source."""
    n = c.n_bricks
    pair = c.lower >= 0
    lo, up = c.lower[pair], c.upper[pair]
    dl, du = d[lo], d[up]
    m = np.isfinite(dl) & np.isfinite(du) & (dl != du)
    a = np.where(du > dl, up, lo)[m]
    b = np.where(du > dl, lo, up)[m]
    return sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n + 1, n + 1)).tocsr()


def _shadow(c: Contacts, region: np.ndarray, margin: int) -> np.ndarray:
    """``(n,) bool``: the bricks whose footprint meets the footprint of some brick of
    ``region`` grown by ``margin`` stud cells on every side (in any layer)."""
    lo = np.floor(c.centre).astype(np.int64)  # a cell inside each brick
    # footprints from the joints' rectangles would miss bricks without joints: use the
    # bounding box of each brick's joint rectangles and its centre
    n = c.n_bricks
    x0 = np.full(n, np.inf)
    x1 = np.full(n, -np.inf)
    y0 = np.full(n, np.inf)
    y1 = np.full(n, -np.inf)
    for side in (c.upper, np.maximum(c.lower, 0)):
        m = np.ones(len(side), bool) if side is c.upper else c.lower >= 0
        np.minimum.at(x0, side[m], c.rect[m, 0])
        np.maximum.at(x1, side[m], c.rect[m, 1])
        np.minimum.at(y0, side[m], c.rect[m, 2])
        np.maximum.at(y1, side[m], c.rect[m, 3])
    x0 = np.minimum(x0, lo[:, 0]).astype(np.int64)
    x1 = np.maximum(x1, lo[:, 0] + 1).astype(np.int64)
    y0 = np.minimum(y0, lo[:, 1]).astype(np.int64)
    y1 = np.maximum(y1, lo[:, 1] + 1).astype(np.int64)
    ox, oy = int(x0.min()) - margin, int(y0.min()) - margin
    W, H = int(x1.max()) + margin - ox + 1, int(y1.max()) + margin - oy + 1
    r = np.flatnonzero(region)
    # mark the grown footprints with a 2-D difference array, then prefix sums
    diff = np.zeros((W + 1, H + 1))
    ax, bx = x0[r] - margin - ox, x1[r] + margin - ox
    ay, by = y0[r] - margin - oy, y1[r] + margin - oy
    np.add.at(diff, (ax, ay), 1)
    np.add.at(diff, (bx, ay), -1)
    np.add.at(diff, (ax, by), -1)
    np.add.at(diff, (bx, by), 1)
    marked = (np.cumsum(np.cumsum(diff, 0), 1) > 0).astype(np.int64)
    # any marked cell in a brick's footprint: a 2-D prefix sum of the marks
    P = np.zeros((W + 2, H + 2), np.int64)
    P[1:, 1:] = np.cumsum(np.cumsum(marked, 0), 1)
    X0, X1, Y0, Y1 = x0 - ox, x1 - ox, y0 - oy, y1 - oy
    return (P[X1, Y1] - P[X0, Y1] - P[X1, Y0] + P[X0, Y0]) > 0


def repair_region(c: Contacts, seeds: np.ndarray, hops: int, down: sp.csr_matrix,
                  adj: sp.csr_matrix, margin: int | None = None) -> np.ndarray:
    """``(n,) bool``: the bricks ``seeds``, those within ``hops`` joints of them (the
    bricks above that hand them their loads and their neighbours, which can take some of
    it), and the bricks under all of these down to the support (``down``, see
    :func:`_downward_graph`), only those within ``margin`` stud cells of them in plan
    when ``margin`` is given. The region must reach the support: the net force and torque
    that a region's forces leave unbalanced do not depend on its inner forces when every
    joint crossing its boundary is fixed."""
    from scipy.sparse.csgraph import breadth_first_order

    n = c.n_bricks
    region = np.zeros(n, bool)
    region[seeds] = True
    for _ in range(hops):
        region |= (adj @ region.astype(np.float64)) > 0
    src = np.flatnonzero(region)
    g = down[:n]
    if margin is not None:
        keep = _shadow(c, region, margin)
        g = g @ sp.diags(np.append(keep, False).astype(np.float64))
    g = sp.vstack([g, sp.csr_matrix((np.ones(len(src)), (np.zeros(len(src), np.int64), src)),
                                    shape=(1, n + 1))], format="csr")
    g.eliminate_zeros()
    reach = breadth_first_order(g, n, directed=True, return_predecessors=False)
    region[reach[reach < n]] = True
    return region


def _clusters(seeds: np.ndarray, hops: int, adj: sp.csr_matrix) -> list:
    """The bricks ``seeds`` in groups: two are in one group when they are within ``2 hops``
    joints of each other (their regions would overlap); larger groups first."""
    from scipy.sparse.csgraph import connected_components

    n = adj.shape[0]
    grown = np.zeros(n, bool)
    grown[seeds] = True
    for _ in range(hops):
        grown |= (adj @ grown.astype(np.float64)) > 0
    idx = np.flatnonzero(grown)
    _, lab = connected_components(adj[idx][:, idx], directed=False)
    pos = np.searchsorted(idx, seeds)
    groups = [seeds[lab[pos] == k] for k in np.unique(lab[pos])]
    return sorted(groups, key=len, reverse=True)


def repair(c: Contacts, press: np.ndarray, pull: np.ndarray, d: np.ndarray,
           capacity: float = KNOB_CAPACITY_N, time_limit: float | None = None,
           hops=None, max_bricks: int | None = None, should_stop=None,
           skip: np.ndarray | None = None) -> Repair:
    """Balance a force distribution that leaves some bricks out of equilibrium, soundly.

    Each round takes the bricks whose residual (measured from ``press`` and ``pull``) is
    above :data:`SLACK_TOL` (minus ``skip``: parts in the air, which nothing balances),
    the region of :func:`repair_region` around them (``hops[k]``: the joints and the margin
    of round ``k``, default :data:`REPAIR_HOPS`;
    ``d`` is :func:`legocp.physics.witness.ground_distance`) and solves the feasibility
    LP there (:func:`legocp.physics.lp.solve_feasibility`, interior point) with every joint
    crossing the region's boundary fixed at its current forces (a constant load on the
    brick inside): outside the region nothing changes, so every brick there keeps its
    balance. The LP's press and pull, clipped to their bounds (press ``>= 0``, pull in
    ``[0, 1]`` T), replace the region's inner joints; every brick's residual is measured
    again from the whole distribution and the round is kept only if their sum drops. When
    the region's LP is infeasible (the fixed boundary asks too much) its least-slack answer
    still shrinks the failing set, and the next round starts from it.

    Soundness: the result is balanced only when every measured residual is below
    :data:`SLACK_TOL` with every knob within ``T``: a feasible point of the global force LP
    with zero slack and zero overload, whatever the solver claimed.

    Parameters
    ----------
    max_bricks : int, optional
        No round on a region larger than this (it would cost about as much as the LP of
        the whole layout).
    time_limit : float, optional
        Seconds for all rounds (the interior point method checks it between iterations).

    Examples
    --------
    >>> from legocp.layout import Layout
    >>> from legocp.physics.model import contacts
    >>> from legocp.physics.witness import ground_distance
    >>> lay = Layout.from_bricks((2, 1, 2), [[0, 0, 0, 2, 1], [0, 0, 1, 2, 1]])
    >>> c = contacts(lay, "table")
    >>> r = repair(c, np.zeros((c.n_joints, 4)), np.zeros(len(c.knob_joint)),
    ...            ground_distance(c, lay.bricks[:, 2]))
    >>> r.balanced, r.rounds        # from no forces at all: the tower's LP, once
    (True, 1)
    """
    from .lp import solve_feasibility

    t0 = time.perf_counter()
    hops = REPAIR_HOPS if hops is None else hops
    n = c.n_bricks
    pair = c.lower >= 0
    lower0 = np.maximum(c.lower, 0)
    press = np.maximum(np.asarray(press, float), 0.0)
    pull = np.clip(np.asarray(pull, float), 0.0, 1.0)
    counted = np.ones(n, bool) if skip is None else ~np.asarray(skip, bool)
    res = np.abs(residuals(c, press, pull, capacity)).sum(axis=1)
    res_c = np.where(counted, res, 0.0)
    regions = []
    rounds = 0
    if n and (res_c > SLACK_TOL).any():
        adj = sp.coo_matrix((np.ones(int(pair.sum())), (c.lower[pair], c.upper[pair])),
                            shape=(n, n)).tocsr()
        adj = (adj + adj.T).tocsr()
        down = _downward_graph(c, d)
        # the LP's knobs may pull up to 1 + OVER_TOL of its unit (what the analysis counts
        # as within capacity): in a unit that much smaller than T, they stay within T
        scale = 1.0 / (1.0 + OVER_TOL)
        for hop, margin in hops:
            seeds = np.flatnonzero(res_c > SLACK_TOL)
            if not len(seeds):
                break
            # with a margin, one LP per cluster of failing bricks (joined within the
            # round's hops): the interior point's cost grows faster than the region; without,
            # one LP (every region reaches down to the support: they would overlap)
            for cl in ([seeds] if margin is None else _clusters(seeds, hop, adj)):
                left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
                if (left is not None and left <= 0) or \
                        (should_stop is not None and should_stop()):
                    break
                region = repair_region(c, cl, hop, down, adj, margin) & counted
                if max_bricks is not None and region.sum() > max_bricks:
                    continue
                inner = region[c.upper] & np.where(pair, region[lower0], True)
                touch = region[c.upper] | (pair & region[lower0])
                sub, bricks, jid, kid = _sub_contacts(c, region, inner)
                load = -support_forces(c, press, pull, touch & ~inner)[bricks]
                sol = solve_feasibility(sub, _labels(sub), capacity * scale, left, should_stop,
                                        load=load / scale)
                rounds += 1
                regions.append(bricks)
                if sol is None:
                    continue
                p_new = np.maximum(sol.press, 0.0) * scale
                k_new = np.clip(sol.pull * scale, 0.0, 1.0)
                # the region's bricks are the only ones whose balance moves: compare them
                before = np.abs(residuals(sub, press[jid], pull[kid], capacity) + load).sum()
                after = np.abs(residuals(sub, p_new, k_new, capacity) + load).sum()
                if after < before:
                    press[jid], pull[kid] = p_new, k_new
            res = np.abs(residuals(c, press, pull, capacity)).sum(axis=1)
            res_c = np.where(counted, res, 0.0)
            if time_limit is not None and time.perf_counter() - t0 > time_limit:
                break
    balanced = not (res_c > SLACK_TOL).any() and not (res > SLACK_TOL).any()
    return Repair(press=press, pull=pull, residual=res, balanced=bool(balanced),
                  rounds=rounds, region=regions)
