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
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from .lp import OVER_TOL, SLACK_TOL, ForceSolution, solve_forces
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["residuals", "support_forces", "refute", "polish", "SIMPLEX_BRICKS"]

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
