"""A layered LP witness: a sound "stable" certificate with utilisations, level by level.

The bricks are ordered by their distance from the support (:func:`ground_distance`: the
fewest hangs on a path from the support, then the layer). Far to near, level by level
(one level: the bricks at one distance), every brick hands its accumulated load (its
weight plus what the bricks processed before handed it: a vertical force and its two
moments) to its joints towards bricks nearer the support (processed later): bricks under
it (it rests on them), bricks over it (it hangs from them), or the support. At each joint
the force is a press at the four corners of the joint's rectangle (``>= 0``) and a pull
per knob in ``[0, T]``, exactly as in the global force LP (:mod:`legocp.physics.lp`); the
brick on the other side takes the reaction as part of its own load.

Each level is ONE small LP (HiGHS dual simplex, no presolve), block diagonal by brick
but for the guide rows: every brick's force and both torques balance, and the objective
is ``W_SLACK_LEVEL * |slack| + sum_i u_i + EPS_PULL * pull + W_GUIDE * lever`` where
``u_i`` bounds the utilisation of brick ``i``'s joints and ``lever`` is how far each
receiving brick's load sits from the centre of the joints it will hand it on through (a
one-level look-ahead). Where a brick still needs slack, the level is solved again
together with the bricks above joined to it (:data:`UPSTREAM_ROUNDS` rounds): their joints
to this level and below become free again, the rest stays as it was. With ``focused``
only the failing part of the level is solved again, one joint further up each round.

Where the witness leaves bricks unbalanced, :func:`repaired_witness` re-solves them
exactly, with everything under them down to the support and the joints crossing that
region's boundary fixed (:func:`legocp.physics.local.repair`).

Why the witness fails at high resolution (kitten high, 11,309 bricks, 349 T of weight;
experiments/reports/physics/witness/README.md): the failing bricks sit in the legs and
where the body meets them, mostly on 4-8 joints; each hands down a net 3.9 T (median),
up to 190 T. At such loads a load centre a tenth of a stud outside the box of a
brick's onward joints is a torque no knob can hold, and the one-level guide does not see
two levels down. Many are also pulled up, at capacity, by the bricks above, which use them
for force couples.

Soundness: the forces of all levels together are *one* force distribution of the whole
layout in which every joint carries press ``>= 0`` and pulls within ``[0, T]`` (joints
that lead nowhere carry nothing). At the end every brick's residual is measured again
from those forces (:func:`legocp.physics.local.residuals`), not taken from a solver or
from the bookkeeping. When every residual is below :data:`legocp.physics.lp.SLACK_TOL`
the distribution is a feasible point of the global LP with zero slack and zero overload:
the layout is stable, and the witness's worst joint utilisation is an *upper bound* on
the maximin one. It is a loose one: the greedy splits pile lever on lever (kitten low's
default layout: witness 0.50, maximin 0.0165). When some brick needs slack the witness
proves nothing (a greedy split higher up may have handed it a load it cannot carry
although another split would have worked); :func:`legocp.physics.analyze` then asks the
exact LPs (:mod:`legocp.physics.local`, :mod:`legocp.physics.lp`).

Examples
--------
>>> from legocp.layout import Layout
>>> from legocp.physics.model import contacts
>>> tip = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
>>> w = layered_witness(contacts(tip, "plate"), tip.bricks[:, 2])
>>> w.balanced, round(float(w.joint_pull().max()), 3)  # the 1x2-1x8 joint, as the LP
(True, 0.182)
>>> layered_witness(contacts(tip, "table"), tip.bricks[:, 2]).balanced  # proves nothing
False
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .lp import SLACK_TOL
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["Witness", "layered_witness", "repaired_witness", "ground_distance",
           "W_SLACK_LEVEL"]

#: Slack weight in each level's LP. It must beat what a unit of slack could save in
#: utilisation (at most the ratio of the longest lever to the shortest, ~10-20 stud cells);
#: 1e5 leaves a wide margin and keeps HiGHS's tolerances meaningful.
W_SLACK_LEVEL = 1e5
#: Weight of the total pull (per knob, in units of T): among equally good splits, pull no
#: more than needed (what a knob pulls on one brick it pushes on the next).
EPS_PULL = 1.0
#: Penalty per unit of lever (T times stud cells) that a receiving brick's total load has
#: about the centre of the box of the joints it hands its load on through: a one-level
#: look-ahead that steers loads to where the next level can carry them without levers (a
#: guide, never a constraint). Below ``EPS_PULL / 8`` so that a force couple (a pull and
#: a press one brick length apart) never pays for itself. Measured on kitten and armadillo
#: (low, medium): 0.1 leaves 0-21 bricks unbalanced where no guide left 1-46, and a box
#: guide (free inside the box) at weight 10 fewer still, but with knobs at full capacity.
W_GUIDE = 0.1
#: Rounds of re-solving a level's failing bricks together with the bricks above them.
UPSTREAM_ROUNDS = 2
#: Upstream rounds in :func:`repaired_witness` above :data:`FEWER_ROUNDS_BRICKS` bricks,
#: where the exact repair does the rest: at BRICKS high (load 3.5) one round took kitten
#: 4.9 s CPU with the repair, two 6.5 s (armadillo 12.5 s against 15.0 s). Below, the
#: default: at low and medium a second round often balances without a repair, whose
#: interior point forces leave joints near capacity (worst utilisation 0.86-0.99).
REPAIRED_UPSTREAM_ROUNDS = 1
FEWER_ROUNDS_BRICKS = 5000
#: Slack weight (relative to the level's bricks) on the bricks above in those rounds.
W_SLACK_UP = 2.0
#: A brick joins the upward cone of a failure (beyond its direct neighbours) when it hands
#: the cone at least this much force (units of T) through one point.
CONE_FORCE = 1e-3


@dataclass
class Witness:
    """One force distribution of the whole layout, built level by level.

    ``press`` ``(J, 4)`` and ``pull`` ``(K,)`` are in units of T (pull within ``[0, 1]``);
    ``residual`` ``(n,)`` is each brick's L1 equilibrium residual (units of T) measured
    from those forces; ``failing`` the bricks whose residual is above
    :data:`legocp.physics.lp.SLACK_TOL`; ``balanced`` is True when there are none (the
    layout is then stable). ``floating``: bricks of parts that touch no support (never in
    equilibrium). ``timed_out``: the time ran out between two levels (then ``balanced``
    is False and the levels not reached have no forces). ``levels``: LPs solved.
    """

    press: np.ndarray
    pull: np.ndarray
    residual: np.ndarray
    failing: np.ndarray
    floating: np.ndarray
    balanced: bool
    timed_out: bool
    levels: int
    knob_joint: np.ndarray
    n_joints: int
    knobs: np.ndarray
    repair_rounds: int = 0

    def joint_pull(self) -> np.ndarray:
        """``(J,)``: each joint's utilisation, its knobs' total pull over their number."""
        tot = np.bincount(self.knob_joint, weights=self.pull, minlength=self.n_joints)
        return np.divide(tot, self.knobs, out=np.zeros(self.n_joints), where=self.knobs > 0)


def ground_distance(c: Contacts, z: np.ndarray) -> np.ndarray:
    """``(n,) float``: how far each brick is from the support along the joints, the order
    in which the witness processes them (far first); inf where there is no path.

    A shortest path from the support in which stepping up onto a brick costs 1 and
    stepping down to a brick that hangs under another costs more than the model has
    layers: so the distance is ``(layers + 1) * h + z``, ``h`` the fewest hangs on any
    path from the support and ``z`` the brick's layer. A brick that stands on a column
    down to the table is processed before that column whatever detours the joint graph
    has; a brick with nothing under it after the one it hangs from.
    """
    from scipy.sparse.csgraph import shortest_path

    n = c.n_bricks
    z = np.asarray(z, dtype=np.int64) - int(np.min(z)) if n else np.zeros(0, np.int64)
    up_cost = float(z.max(initial=0) + 2)
    pair = np.flatnonzero(c.lower >= 0)
    ground = np.flatnonzero(z == 0)
    lo, up = c.lower[pair], c.upper[pair]
    # node n is the support; edges: support -> ground bricks, lower -> upper (stand on),
    # upper -> lower (hang from)
    a = np.concatenate([np.full(len(ground), n), lo, up])
    b = np.concatenate([ground, up, lo])
    w = np.concatenate([np.ones(len(ground)), np.ones(len(pair)), np.full(len(pair), up_cost)])
    g = sp.coo_matrix((w, (a, b)), shape=(n + 1, n + 1)).tocsr()
    return shortest_path(g, method="D", directed=True, indices=n)[:n]


def _columns(c: Contacts, d: np.ndarray):
    """Every point force the witness may use, as flat arrays sorted by the level of the
    brick that hands its load through it: ``(owner, other, x, y, coef, kind, index)``.
    ``coef`` is the force's sign on the owner's vertical balance (up positive), which is
    also the load (down positive) it puts on ``other`` (-1: the support); ``kind`` 0 press
    (``index`` = 4 * joint + corner) or 1 pull (``index`` = knob)."""
    di = d
    lo_d = np.where(c.lower >= 0, d[np.maximum(c.lower, 0)], -1.0)
    up_d = d[c.upper]
    # every joint towards a brick nearer the support (processed later) may take load
    rests = np.isfinite(up_d) & (lo_d < up_d)  # upper brick rests on lower (or support)
    hangs = np.isfinite(lo_d) & (c.lower >= 0) & (up_d < lo_d)  # lower hangs from upper
    owner = np.where(rests, c.upper, np.maximum(c.lower, 0))
    other = np.where(rests, c.lower, c.upper)
    sign = np.where(rests, 1.0, -1.0)
    used = np.flatnonzero(rests | hangs)
    # press: 4 corners per used joint
    pj = np.repeat(used, 4)
    corner = np.tile(np.arange(4), len(used))
    r = c.rect[pj]
    px = np.where(corner % 2 == 0, r[:, 0], r[:, 1])
    py = np.where(corner < 2, r[:, 2], r[:, 3])
    # pull: every knob of a used joint (knob_joint is sorted, a joint's knobs contiguous)
    ku = np.flatnonzero(np.isin(c.knob_joint, used, assume_unique=False)) \
        if len(c.knob_joint) else np.zeros(0, np.int64)
    kj = c.knob_joint[ku]
    owner_c = np.concatenate([owner[pj], owner[kj]])
    other_c = np.concatenate([other[pj], other[kj]])
    x_c = np.concatenate([px, c.knob_x[ku]])
    y_c = np.concatenate([py, c.knob_y[ku]])
    coef = np.concatenate([sign[pj], -sign[kj]])
    kind = np.concatenate([np.zeros(len(pj), np.int8), np.ones(len(ku), np.int8)])
    index = np.concatenate([4 * pj + corner, ku])
    joint = np.concatenate([pj, kj])
    order = np.argsort(-di[owner_c], kind="stable")  # levels descending
    return (owner_c[order], other_c[order], x_c[order], y_c[order], coef[order],
            kind[order], index[order], joint[order])


def layered_witness(c: Contacts, z: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                    time_limit: float | None = None, should_stop=None,
                    d: np.ndarray | None = None,
                    penalty: np.ndarray | None = None, cap: float = 1.0,
                    rounds: int | None = None, focused: bool = False) -> Witness:
    """Build the layered witness of ``c`` (bricks in layers ``z``) level by level.

    Parameters
    ----------
    c : Contacts
    z : (n,) int
        Each brick's layer; the lowest layer stands on the support.
    capacity : float
        ``T`` in newtons.
    time_limit : float, optional
        Seconds; checked between levels (each level's LP is small).
    should_stop : callable, optional
        Called between levels; True stops the witness as a time-out does (Ctrl-C).
    d : (n,) float, optional
        :func:`ground_distance`, when the caller has it.
    penalty : (n,) float, optional
        Cost per unit of force (press or pull, units of T) handed to each brick: a second
        pass steers loads away from the bricks the first one could not balance.
    cap : float
        The most any knob may pull, as a share of ``T`` (at most 1): a witness found with
        ``cap`` < 1 has every joint's utilisation at most ``cap``, and the greedy
        splits cannot pile lever upon lever.
    rounds : int, optional
        Upstream rounds per level (default :data:`UPSTREAM_ROUNDS`).
    focused : bool
        In the upstream rounds, solve again only the failing bricks, the bricks above
        them (one joint further up each round, along the loads: who hands the ones added
        before some force) and the level's bricks those touch, with slack above costing
        :data:`W_SLACK_UP` times more; else the whole level with the bricks above joined
        to its failing ones. Focused rounds cost less (kitten high: the witness 4.7 s CPU
        against 6.0 s) but balance a little less often on their own (8 of 20 BRICKS medium
        layouts against 11, on table and plate): :func:`repaired_witness` uses them above
        :data:`FEWER_ROUNDS_BRICKS` bricks, where its repair does the rest anyway.

    Notes
    -----
    One loop over the levels of ground distance; within a level, numpy assembly and one
    HiGHS call. Roughly linear in the joints: ~0.01-0.05 s at 300 bricks, ~0.5 s at 2,000.
    """
    t0 = time.perf_counter()
    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    if d is None:
        d = ground_distance(c, z) if n else np.zeros(0)
    press = np.zeros((J, 4))
    pull = np.zeros(K)
    floating = np.flatnonzero(~np.isfinite(d))
    base = dict(knob_joint=c.knob_joint, n_joints=J, knobs=c.knobs, floating=floating)
    grounded = np.isfinite(d)
    if n == 0 or not grounded.any():
        # a part that touches no support: its weight meets no force at all, so every
        # distribution leaves at least the weight unbalanced
        residual = c.weight / capacity
        fail = np.flatnonzero(residual > SLACK_TOL)
        return Witness(press, pull, residual, fail, balanced=not len(fail), timed_out=False,
                       levels=0, **base)
    # levels: the distinct distances, 0 nearest the support
    _, rank = np.unique(np.where(grounded, d, -1.0), return_inverse=True)
    rank = rank.reshape(-1) - (0 if grounded.all() else 1)
    di = np.where(grounded, rank, -1).astype(np.int64)
    # load per pending brick in units of T: F (down), and F times the load point, absolute
    F = np.where(grounded, c.weight / capacity, 0.0)
    Mx = F * c.centre[:, 0]
    My = F * c.centre[:, 1]
    cols = _Columns(*_columns(c, np.where(grounded, di, np.inf)), n=n, di=di)
    cols.cost = (np.zeros(cols.m) if penalty is None else
                 np.where(cols.other >= 0,
                          np.asarray(penalty, float)[np.maximum(cols.other, 0)], 0.0))
    top = int(di.max())
    col_start = np.searchsorted(-cols.level, -np.arange(top + 1), side="left")
    col_end = np.searchsorted(-cols.level, -np.arange(top + 1), side="right")
    brick_order = np.argsort(di, kind="stable")
    brick_start = np.searchsorted(di[brick_order], np.arange(top + 1), side="left")
    brick_end = np.searchsorted(di[brick_order], np.arange(top + 1), side="right")
    solver = _LevelSolver(c, cols, min(float(cap), 1.0))
    nbr = _neighbours(c)
    timed_out = False
    levels = 0
    val = np.zeros(cols.m)  # every column's force, units of T
    resid = np.zeros(n)  # each processed brick's residual in its last LP
    for level in range(top, -1, -1):
        if level < top and ((should_stop is not None and should_stop()) or (
                time_limit is not None and time.perf_counter() - t0 > time_limit)):
            timed_out = True
            break
        B = brick_order[brick_start[level]:brick_end[level]]
        free = np.arange(col_start[level], col_end[level])
        v, res = solver.solve(B, free, _load_rows(c, B, F, Mx, My), F, Mx, My)
        val[free] = v
        levels += 1
        resid[B] = res
        group = B
        inG = np.zeros(n, bool)
        inG[B] = True
        cone = np.zeros(0, np.int64)
        for _ in range(UPSTREAM_ROUNDS if rounds is None else rounds):
            bad = group[resid[group] > SLACK_TOL]
            if not len(bad):
                break
            # a brick this level cannot balance (or one above it that took the slack in
            # an earlier round): solve again the failing bricks together with the bricks
            # above joined to them; their joints to bricks of this level and below are
            # free, those to other processed bricks stay fixed
            # each round reaches one joint further up: the bricks above joined to the
            # failing ones, or to those added before (the upward cone of the failure)
            if not len(cone) or not focused:
                up = np.setdiff1d(_touching(nbr, bad), group)
            else:  # further up only along the loads: who hands force to the cone
                rc = cols.by_other(cone)
                up = np.setdiff1d(cols.owner[rc[val[rc] > CONE_FORCE]], group)
            up = up[di[up] > level]
            if not len(up):
                break
            cone = np.concatenate([cone, up])
            inG[up] = True
            oc = cols.by_owner(up)
            oth = cols.other[oc]
            oc = oc[(oth < 0) | inG[np.maximum(oth, 0)] | (di[np.maximum(oth, 0)] < level)]
            # their old forces on pending bricks come off those bricks' loads
            _hand(cols, oc, -val[oc], F, Mx, My, di, level)
            free = np.concatenate([free, oc])
            group = np.concatenate([group, up])
            # only the part that can change is solved again: the failing bricks, the ones
            # above and the group bricks those touch; every other group brick keeps its
            # forces (its columns stay fixed, so its balance does not move)
            S = (np.union1d(np.union1d(bad, cone), np.intersect1d(_touching(nbr, cone), group))
                 if focused else group)
            inS = np.zeros(n, bool)
            inS[S] = True
            fo, fr = cols.owner[free], cols.other[free]
            sub = free[inS[fo] & ((fr < 0) | inS[np.maximum(fr, 0)] |
                                  (di[np.maximum(fr, 0)] < level))]
            rhs = _fixed_rows(c, cols, S, inS, sub, val, capacity)
            # slack on a brick above costs more than on this level's: moving a residual
            # up onto a brick processed earlier (a hanging 1x1 made to push) gains nothing
            v, res = solver.solve(S, sub, rhs, F, Mx, My,
                                  slack_weight=np.where(di[S] > level, W_SLACK_UP, 1.0)
                                  if focused else None)
            levels += 1
            val[sub] = v
            resid[S] = res
        _hand(cols, free, val[free], F, Mx, My, di, level)
    press.ravel()[cols.index[cols.kind == 0]] = val[cols.kind == 0]
    pull[cols.index[cols.kind == 1]] = val[cols.kind == 1]
    # the verdict rests on the forces themselves: every brick's balance measured again
    from .local import residuals

    residual = np.abs(residuals(c, press, pull, capacity)).sum(axis=1)
    if timed_out:
        residual[di <= level] = np.maximum(residual[di <= level], 1.0)
    fail = np.flatnonzero(residual > SLACK_TOL)
    return Witness(press, pull, residual, fail, balanced=not len(fail) and not timed_out,
                   timed_out=timed_out, levels=levels, **base)


def repaired_witness(c: Contacts, z: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                     time_limit: float | None = None, should_stop=None,
                     max_bricks: int | None = None) -> Witness:
    """The layered witness, then, where it leaves bricks unbalanced, the exact repair of
    :func:`legocp.physics.local.repair` on the failing bricks and what lies under them.

    ``time_limit`` (seconds) is for both: the witness checks it between levels, the repair
    gets what is left. ``max_bricks``: no repair round on a larger region. The result is
    a :class:`Witness` whose ``balanced`` is measured from its forces as always
    (``repair_rounds``: the LPs the repair solved; 0 when the witness balanced alone or
    timed out, or when only parts in the air fail: nothing balances them).

    Examples
    --------
    >>> from legocp.layout import Layout
    >>> from legocp.physics.model import contacts
    >>> lay = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
    >>> repaired_witness(contacts(lay, "table"), lay.bricks[:, 2]).balanced  # it tips
    False
    """
    from .local import repair

    t0 = time.perf_counter()
    d = ground_distance(c, z) if c.n_bricks else np.zeros(0)
    big = c.n_bricks > FEWER_ROUNDS_BRICKS
    w = layered_witness(c, z, capacity, time_limit, should_stop, d=d,
                        rounds=REPAIRED_UPSTREAM_ROUNDS if big else None, focused=big)
    grounded_fail = np.setdiff1d(w.failing, w.floating)
    if w.balanced or w.timed_out or not len(grounded_fail):
        return w
    left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
    skip = np.zeros(c.n_bricks, bool)
    skip[w.floating] = True
    r = repair(c, w.press, w.pull, d, capacity, left, should_stop=should_stop, skip=skip,
               max_bricks=max_bricks)
    fail = np.flatnonzero(r.residual > SLACK_TOL)
    return Witness(r.press, r.pull, r.residual, fail, w.floating, balanced=r.balanced,
                   timed_out=False, levels=w.levels, knob_joint=w.knob_joint,
                   n_joints=w.n_joints, knobs=w.knobs, repair_rounds=r.rounds)


class _Columns:
    """The witness's point forces (see :func:`_columns`), with lookups by brick."""

    def __init__(self, owner, other, x, y, coef, kind, index, joint, n, di):
        self.owner, self.other, self.x, self.y = owner, other, x, y
        self.coef, self.kind, self.index, self.joint = coef, kind, index, joint
        self.m = len(owner)
        self.level = di[owner]
        self._oo = np.argsort(owner, kind="stable")
        self._os = np.searchsorted(owner[self._oo], np.arange(n + 1))
        oth = np.where(other >= 0, other, n)
        self._ro = np.argsort(oth, kind="stable")
        self._rs = np.searchsorted(oth[self._ro], np.arange(n + 1))
        self.cost = np.zeros(self.m)

    def by_owner(self, bricks):
        return self._oo[_ranges(self._os[bricks], self._os[bricks + 1])]

    def by_other(self, bricks):
        return self._ro[_ranges(self._rs[bricks], self._rs[bricks + 1])]


def _ranges(start, stop):
    """The concatenated ``arange(start[i], stop[i])``, without a Python loop."""
    ln = stop - start
    tot = int(ln.sum())
    if tot == 0:
        return np.zeros(0, np.int64)
    off = np.repeat(start - np.concatenate([[0], np.cumsum(ln)[:-1]]), ln)
    return np.arange(tot) + off


def _neighbours(c: Contacts) -> sp.csr_matrix:
    n = c.n_bricks
    m = c.lower >= 0
    a = sp.coo_matrix((np.ones(int(m.sum())), (c.lower[m], c.upper[m])), shape=(n, n))
    return (a + a.T).tocsr()


def _touching(nbr: sp.csr_matrix, bricks: np.ndarray) -> np.ndarray:
    return np.unique(nbr[bricks].indices)


def _load_rows(c, B, F, Mx, My):
    """``(3 |B|)``: the pending loads of bricks ``B`` as balance rows about their centres."""
    rhs = np.empty(3 * len(B))
    rhs[0::3] = F[B]
    rhs[1::3] = Mx[B] - F[B] * c.centre[B, 0]
    rhs[2::3] = My[B] - F[B] * c.centre[B, 1]
    return rhs


def _hand(cols, idx, v, F, Mx, My, di, level):
    """Add the forces ``v`` of columns ``idx`` to the loads of their receivers that are not
    processed yet (below ``level``)."""
    oth = cols.other[idx]
    m = oth >= 0
    m[m] = di[oth[m]] < level
    f = cols.coef[idx][m] * v[m]
    np.add.at(F, oth[m], f)
    np.add.at(Mx, oth[m], f * cols.x[idx][m])
    np.add.at(My, oth[m], f * cols.y[idx][m])


def _fixed_rows(c, cols, group, inG, free, val, capacity):
    """``(3 |group|)``: each group brick's weight plus the fixed forces of the columns
    that are not free (received loads minus the support it already gets), as rows."""
    isfree = np.zeros(cols.m, bool)
    isfree[free] = True
    n = c.n_bricks
    Fg, Xg, Yg = np.zeros(n), np.zeros(n), np.zeros(n)
    Fg[group] = c.weight[group] / capacity
    Xg[group] = Fg[group] * c.centre[group, 0]
    Yg[group] = Fg[group] * c.centre[group, 1]
    rc = cols.by_other(group)
    rc = rc[~isfree[rc]]
    f = cols.coef[rc] * val[rc]
    np.add.at(Fg, cols.other[rc], f)
    np.add.at(Xg, cols.other[rc], f * cols.x[rc])
    np.add.at(Yg, cols.other[rc], f * cols.y[rc])
    oc = cols.by_owner(group)
    oc = oc[~isfree[oc]]
    f = cols.coef[oc] * val[oc]
    np.add.at(Fg, cols.owner[oc], -f)
    np.add.at(Xg, cols.owner[oc], -f * cols.x[oc])
    np.add.at(Yg, cols.owner[oc], -f * cols.y[oc])
    return _load_rows(c, group, Fg, Xg, Yg)


class _LevelSolver:
    """The LP of one level (or of a level with the bricks above it, :func:`layered_witness`):
    one HiGHS instance reused for every call (creating one costs ~1 ms)."""

    def __init__(self, c, cols, cap=1.0):
        import highspy

        from ..highs import quiet_highs

        self.c, self.cols, self.cap = c, cols, cap
        self.hs = highspy
        # the LPs are small and block diagonal: presolve costs more than it saves
        self.h = quiet_highs(solver="simplex", simplex_strategy=1, presolve="off")
        n = c.n_bricks
        self.gpos = np.full(n, -1, np.int64)
        box = np.column_stack([np.full(n, np.inf), np.full(n, -np.inf), np.full(n, np.inf),
                               np.full(n, -np.inf)])
        pc = cols.kind == 0
        np.minimum.at(box[:, 0], cols.owner[pc], cols.x[pc])
        np.maximum.at(box[:, 1], cols.owner[pc], cols.x[pc])
        np.minimum.at(box[:, 2], cols.owner[pc], cols.y[pc])
        np.maximum.at(box[:, 3], cols.owner[pc], cols.y[pc])
        # the centre of each brick's box of the joints it hands its load on through
        # (press corners), as a box of no width: the guide rows of solve() then measure
        # the load's lever about it, in x and in y
        box = np.where(np.isfinite(box), box, 0.0)
        mx, my = (box[:, 0] + box[:, 1]) / 2, (box[:, 2] + box[:, 3]) / 2
        self.box = np.column_stack([mx, mx, my, my])

    def solve(self, B, free, rhs, F, Mx, My, slack_weight=None):
        """The forces of columns ``free`` (clipped to their bounds) that balance the bricks
        ``B`` (rows ``rhs``, see :func:`_load_rows`), and each brick's L1 residual measured
        from them. A column whose receiver is in ``B`` acts on both bricks."""
        c, cols, hs, gpos = self.c, self.cols, self.hs, self.gpos
        nb, m = len(B), len(free)
        gpos[B] = np.arange(nb)
        owner, other = cols.owner[free], cols.other[free]
        x, y, coef, kind, joint = (cols.x[free], cols.y[free], cols.coef[free],
                                   cols.kind[free], cols.joint[free])
        lo = gpos[owner]
        ro = np.where(other >= 0, gpos[np.maximum(other, 0)], -1)
        two = ro >= 0
        cx, cy = c.centre[owner, 0], c.centre[owner, 1]
        rows = [3 * lo, 3 * lo + 1, 3 * lo + 2]
        vals = [coef, coef * (x - cx), coef * (y - cy)]
        t2 = np.flatnonzero(two)
        r2 = ro[t2]
        ox, oy = c.centre[other[t2], 0], c.centre[other[t2], 1]
        rows += [3 * r2, 3 * r2 + 1, 3 * r2 + 2]
        vals += [-coef[t2], -coef[t2] * (x[t2] - ox), -coef[t2] * (y[t2] - oy)]
        cidx = [np.arange(m)] * 3 + [t2] * 3
        A_rows, A_cols, A_vals = np.concatenate(rows), np.concatenate(cidx), np.concatenate(vals)
        # slack: +/- per row
        srow = np.tile(np.arange(3 * nb), 2)
        scol = m + np.arange(6 * nb)
        sval = np.concatenate([np.ones(3 * nb), -np.ones(3 * nb)])
        # utilisation rows: per joint with pulls, sum(pull) - knobs * u_owner <= 0
        pk = np.flatnonzero(kind == 1)
        uj, jrow = np.unique(joint[pk], return_inverse=True)
        R = len(uj)
        u0 = m + 6 * nb
        _, firstpos = np.unique(jrow, return_index=True)
        first = pk[firstpos]
        urow = 3 * nb + np.concatenate([jrow, np.arange(R)])
        ucol = np.concatenate([pk, u0 + lo[first]])
        uval = np.concatenate([np.ones(len(pk)), -c.knobs[uj].astype(float)])
        # guides: each pending receiver's total load should act at the centre of the
        # joints it hands loads on through (x0 F <= Mx <= x1 F with x0 = x1, the same in
        # y), else a penalty
        rec = np.flatnonzero((other >= 0) & ~two)
        rr, ri = np.unique(other[rec], return_inverse=True)
        G = len(rr)
        g0 = 3 * nb + R
        t0 = u0 + nb
        bxr = self.box[rr]
        gx = np.concatenate([x[rec] - bxr[ri, 0], bxr[ri, 1] - x[rec],
                             y[rec] - bxr[ri, 2], bxr[ri, 3] - y[rec]])
        grow = g0 + np.concatenate([4 * ri, 4 * ri + 1, 4 * ri + 2, 4 * ri + 3])
        gcol = np.tile(rec, 4)
        gval = np.tile(coef[rec], 4) * gx
        trow = g0 + np.arange(4 * G)
        tcol = t0 + np.arange(4 * G)
        A = sp.csc_matrix((np.concatenate([A_vals, sval, uval, gval, np.ones(4 * G)]),
                           (np.concatenate([A_rows, srow, urow, grow, trow]),
                            np.concatenate([A_cols, scol, ucol, gcol, tcol]))),
                          shape=(3 * nb + R + 4 * G, t0 + 4 * G))
        glo = np.empty(4 * G)
        glo[0::4] = bxr[:, 0] * F[rr] - Mx[rr]
        glo[1::4] = Mx[rr] - bxr[:, 1] * F[rr]
        glo[2::4] = bxr[:, 2] * F[rr] - My[rr]
        glo[3::4] = My[rr] - bxr[:, 3] * F[rr]
        ncol = t0 + 4 * G
        cost = np.zeros(ncol)
        cost[:m] = cols.cost[free]
        cost[pk] += EPS_PULL
        cost[m:u0] = W_SLACK_LEVEL
        if slack_weight is not None:  # columns m.. are +slack of 3 nb rows, then -slack
            cost[m:u0] *= np.tile(np.repeat(slack_weight, 3), 2)
        cost[u0:t0] = 1.0
        cost[t0:] = W_GUIDE
        upper = np.full(ncol, np.inf)
        upper[pk] = self.cap
        lp = hs.HighsLp()
        lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
        lp.col_cost_ = cost
        lp.col_lower_ = np.zeros(ncol)
        lp.col_upper_ = upper
        lp.row_lower_ = np.concatenate([rhs, np.full(R, -np.inf), glo])
        lp.row_upper_ = np.concatenate([rhs, np.zeros(R), np.full(4 * G, np.inf)])
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        self.h.clearModel()
        self.h.passModel(lp)
        self.h.run()
        if self.h.getModelStatus() == hs.HighsModelStatus.kOptimal:
            v = np.asarray(self.h.getSolution().col_value)[:m]
        else:  # pragma: no cover - the slacks make every level feasible
            v = np.zeros(m)
        # clip to the model's bounds: the balance is measured on these very forces
        v = np.maximum(v, 0.0)
        v[pk] = np.minimum(v[pk], self.cap)
        got = np.bincount(A_rows, weights=A_vals * v[A_cols], minlength=3 * nb)
        res = np.abs(rhs - got).reshape(nb, 3).sum(axis=1)
        gpos[B] = -1
        return v, res
