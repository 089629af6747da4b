"""Static stability: will the layout stand under its own weight, and where does it break?

The force model follows StableLego (Liu, Deng, Wang, Liu, RA-L 2024) in its essentials,
built from first principles (units: newtons, millimetres; g = 9.81 m/s^2; a stud cell is
8 x 8 mm, a brick 9.6 mm high; lever arms are counted in stud cells):

* **Loads**: each brick's weight (BrickLink masses, :data:`legocp.physics.model.MASS_G`)
  at the centre of its footprint.
* **Joints**: two bricks in adjacent layers whose footprints overlap touch over a
  rectangle of shared stud cells. The upper brick can *press* on the lower one anywhere
  in that rectangle (modelled at its four corners, which spans every pressure
  distribution), and each shared knob's clutch can *pull* (hold the bricks together) at
  the knob's centre with at most ``T`` = :data:`KNOB_CAPACITY_N` = 0.98 N per knob.
* **Support**: under the lowest layer. ``table``: it can only push. ``plate``: the layer
  is pressed onto a baseplate whose knobs also hold it down (capacity ``T`` each).
* **Balance**: per brick, vertical force and the two torques about horizontal axes.
  Gravity is the only load, so the horizontal forces and the vertical torque balance with
  zero friction and drag; those equations are exactly satisfied and left out.
* **LP**: any shortfall in a brick's balance is a penalised (L1) slack and any pull
  beyond a knob's capacity a penalised overload, so every structure gets an answer; see
  :mod:`legocp.physics.lp` for the variables, the weights and why the result is
  lexicographic (slack, then overload, then worst utilisation).

A layout is **stable** when every brick's slack is below :data:`SLACK_TOL` (1e-5 T, about
10 micronewtons) and no knob's overload is above :data:`OVER_TOL` (1e-3 T). The
*utilisation* of a joint is its knobs' total pull divided by ``T`` times its number of
knobs; a brick's is the worst of its joints'. ``max_utilisation`` is the worst joint
utilisation of the force distribution that answered: with the maximin LP (``method``
``"lp"``, small layouts) the least possible one (Luo et al. 2015's maximin; margin ``1 -
max_utilisation``); with the layered witness (``"witness"``, the first answer at every
size) that of its distribution, an upper bound on the maximin and often a loose one
(several times it: its greedy level-by-level splits pile lever on lever); with the
interior point feasibility LP (``"ipm"``, larger layouts the witness cannot balance) NaN:
that answer decides stability and names the failing joints and bricks, nothing more.

Which answers, and what it costs (:func:`analyze`, ``method="auto"``): above
:data:`MAXIMIN_BRICKS` bricks the interior point feasibility LP decides first (a stable
iterate measured from its forces, or an instability certificate from its duals; 0.02 s
at 400 bricks, about 1.7 CPU s at 11,300), and on a stable answer up to
:data:`WITNESS_AFTER_IPM_BRICKS` bricks the witness (:mod:`legocp.physics.witness`, one
small LP per level of distance from the support) supplies utilisations, tightened by a
few maximin LPs around its worst joints (:func:`legocp.physics.local.polish`): both
together in at most four times as long again as the decision, or 0.06 s plus 0.1 ms
per brick, whichever is more (:data:`WITNESS_AFTER_IPM`). Up to :data:`MAXIMIN_BRICKS`
the witness first; when the interior point method neither converges nor certifies, the
witness with the exact repair of its failing bricks
(:func:`legocp.physics.witness.repaired_witness`; ``"local"`` when a repair was needed).
When the witness leaves bricks unbalanced it proves nothing: up to
:data:`MAXIMIN_BRICKS` bricks the maximin LP decides; above :data:`REFUTE_BRICKS`
relaxations around the failing bricks may prove the layout unstable
(:func:`legocp.physics.local.refute`); last the simplex LP.

Examples
--------
A 1x2 on the table carrying a 1x8 that overhangs it by seven studs tips over; on a
baseplate the one shared knob holds it (it needs 6 times the 1x8's weight, 0.18 N):

>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
>>> analyze(lay, support="table").stable
False
>>> r = analyze(lay, support="plate")
>>> r.stable, round(r.max_utilisation, 3)
(True, 0.182)
"""

from __future__ import annotations

import time

import numpy as np

from ..layout import Layout
from .lp import OVER_TOL, SLACK_TOL, ForceSolution, solve_feasibility, solve_forces
from .model import (CELL_MM, G, KNOB_CAPACITY_N, MASS_G, SUPPORTS, Contacts, brick_weights,
                    contacts)
from .report import StabilityReport, utilisation_ldraw_colors, utilisation_rgb

__all__ = ["analyze", "floating_bricks", "StabilityReport", "Contacts", "contacts",
           "solve_forces", "ForceSolution", "brick_weights", "utilisation_rgb",
           "utilisation_ldraw_colors", "KNOB_CAPACITY_N", "MASS_G", "G", "CELL_MM", "SUPPORTS",
           "SLACK_TOL", "OVER_TOL"]


#: The least LP budget worth trying (the interior point method takes about 0.05 s at 300
#: bricks).
MIN_LP_SECONDS = 0.1

#: Up to this many bricks ``method="auto"`` solves the maximin LP (:func:`solve_forces`,
#: HiGHS dual simplex: cubic in the bricks, about 0.05 s at 100); above, the feasibility LP
#: by the interior point method (:func:`legocp.physics.lp.solve_feasibility`), which
#: decides stability but reports the utilisation of one equilibrium, not the least worst.
MAXIMIN_BRICKS = 100

#: Share of ``time_limit`` the witness may use (the LPs get the rest when it fails).
WITNESS_SHARE = 0.5

#: Share of the time left after the witness that polishing its utilisation may use
#: (:func:`legocp.physics.local.polish`), and never more than the witness took.
POLISH_SHARE = 0.5

#: Share of the time left after the witness that the local refutation may use.
REFUTE_SHARE = 0.3

#: Above this many bricks, when the witness fails, ``method="auto"`` first tries to
#: prove the layout unstable on small neighbourhoods (:func:`legocp.physics.local.refute`)
#: before the interior point LP over everything, which takes 1 s at 2,700 bricks but does
#: not converge in minutes at 24,000 (its sparse LU fills in). Below, the interior point
#: method is cheaper than the refutation's many small LPs.
REFUTE_BRICKS = 5000

#: Up to this many bricks (above :data:`MAXIMIN_BRICKS`) ``method="auto"`` decides with the
#: interior point LP first and asks the witness only for utilisations afterwards. Since
#: the interior point method factorises with CHOLMOD on a nested dissection ordering and
#: stops at the first measurably stable iterate, it is the faster at every size measured
#: (CPU seconds, load 3-4: BRICKS low 0.03-0.06 against the witness's 0.06-0.09; medium
#: 0.25-0.4 against 0.4-0.8; high, 11,300 bricks, 2.4-3.4 against 7.6, where the witness
#: also leaves bricks unbalanced), and it decides "unstable" too (a certificate from its
#: duals), which the witness cannot. Above, the witness first (kept as a bound should a
#: layout ever be too large for one factorisation).
IPM_FIRST_BRICKS = 200_000

#: After a stable interior point answer the witness, which supplies the utilisations (the
#: interior point's are not a margin), and its polishing together may take this many times
#: as long as the interior point method took, or :data:`WITNESS_MIN_SECONDS` plus
#: :data:`WITNESS_SECONDS_PER_BRICK` per brick, whichever is more (never more than the
#: time left); the polish at most half as long as the witness took. The rule (third
#: session) bounds the whole answer by the decision plus that share: at 300 bricks
#: (decision 0.02 s, witness 0.03-0.045 CPU s, which does not shrink much below 200
#: bricks, and more in wall-clock seconds on a loaded machine: the budgets are wall
#: clock) 0.09 s for the utilisations, of which the witness and polish use about 0.06:
#: 0.07-0.09 CPU s in all (target 0.1 s); at BRICKS medium (decision 0.1-0.2 s)
#: 0.4-0.8 s, where the witness balances in time on some layouts (it needs 0.4-0.9 s;
#: with 3 times, 9 of 50 medium rows kept utilisations against 20 before the decision got
#: cheaper).
#: Previously 3 times for the witness alone, as long again for the polish, and at least
#: 0.25 s: 0.10-0.11 CPU s at 300 bricks.
WITNESS_AFTER_IPM = 4.0

#: See :data:`WITNESS_AFTER_IPM`.
WITNESS_MIN_SECONDS = 0.06

#: See :data:`WITNESS_AFTER_IPM`.
WITNESS_SECONDS_PER_BRICK = 1e-4

#: Above this many bricks the witness is not asked after a stable interior point answer:
#: at BRICKS high (11,300 bricks) it took 7.6 s against the interior point's 3 s and left
#: 63 bricks unbalanced (no utilisations for it to add).
WITNESS_AFTER_IPM_BRICKS = 5000

def analyze(layout: Layout, support: str = "table", capacity: float = KNOB_CAPACITY_N,
            method: str = "auto", time_limit: float | None = None,
            should_stop=None) -> StabilityReport:
    """The static stability of ``layout`` on ``support`` (``"table"`` or ``"plate"``).

    Parameters
    ----------
    layout : Layout
    support : str
        What the lowest layer stands on.
    capacity : float
        ``T``, the pull one knob holds, in newtons.
    method : str
        ``"auto"``: above :data:`MAXIMIN_BRICKS` and up to :data:`IPM_FIRST_BRICKS`
        bricks, the interior point LP decides first and the witness (when it balances in
        the time left, at most :data:`WITNESS_AFTER_IPM` times the interior point's
        time, up to :data:`WITNESS_AFTER_IPM_BRICKS` bricks) supplies the utilisations
        of a stable answer; otherwise the layered LP witness
        (:mod:`legocp.physics.witness`) first (when the interior point method neither
        converges nor certifies, with the exact repair of its failing bricks); when it
        leaves bricks unbalanced, the maximin LP up to :data:`MAXIMIN_BRICKS` bricks;
        above them, from :data:`REFUTE_BRICKS` on, relaxation LPs on the failing bricks'
        neighbourhoods that can prove it unstable (:mod:`legocp.physics.local`), and when
        those do not decide, the feasibility LP by interior point over everything (then
        the simplex LP if that does not converge). ``"lp"``: the maximin LP always (HiGHS simplex); ``"ipm"``: the
        feasibility LP always; ``"screen"``: the older one-load-path screen
        (:mod:`legocp.physics.screen`) and then as ``"auto"``.
    time_limit : float, optional
        Seconds for the whole analysis: the witness gets :data:`WITNESS_SHARE` of them
        (checked between its levels), the LPs what is left (an interior point iteration
        or a HiGHS run is not cut); when they run out the report is undecided (``stable``
        None, ``method`` ``"lp-timeout"``). Below :data:`MIN_LP_SECONDS` only the witness
        is tried, with all of them (``"lp-skipped"`` when it does not answer).
    should_stop : callable, optional
        Polled between the witness's levels and the interior point iterations; True
        raises :class:`legocp.physics.ipm.Interrupted` (Ctrl-C raises between them anyway).

    Returns
    -------
    StabilityReport
        ``method`` says which answered: ``"witness"`` (stable: a sound certificate whose
        ``max_utilisation`` is an upper bound on the maximin one, often a loose one even
        after :func:`legocp.physics.local.polish`; or unstable because a part touches no
        support), ``"local"`` (the witness repaired, or the instability
        proved, on a neighbourhood of its failing bricks; utilisations as for the
        witness, see :mod:`legocp.physics.local`), ``"lp"`` (the maximin LP: exact
        utilisations), ``"ipm"`` (utilisations not computed: NaN), ``"screen"``,
        ``"floating"`` (``method="auto"``, before any LP: some part touches no support,
        so the layout cannot stand; its bricks are the failing ones, their slack their
        weight; the rest is not analysed and no utilisation is reported).

    Notes
    -----
    The witness is one small block-diagonal LP per level of distance from the support
    (about 0.01-0.05 s at 300 bricks, 0.15 s at 2,700). The maximin LP is one sparse LP
    (the components' LPs side by side), HiGHS dual simplex, with about 4 columns per joint
    and 2 per knob, 3 rows per brick: it takes seconds at a few hundred bricks.
    """
    from ..graphs import components
    from .ipm import Interrupted

    t0 = time.perf_counter()
    if capacity <= 0:
        raise ValueError(f"knob capacity must be positive, got {capacity}")
    if method not in ("auto", "lp", "ipm", "screen"):
        raise ValueError(f"unknown method {method!r}; choose 'auto', 'lp', 'ipm' or 'screen'")
    c = contacts(layout, support)
    n = c.n_bricks

    def left():
        return None if time_limit is None else time_limit - (time.perf_counter() - t0)

    if method == "screen" and n:
        from .screen import load_path

        joint_pull = load_path(c, layout.bricks[:, 2], capacity)
        if joint_pull is not None:
            # the screen's pull per joint, put on the joint's first knob for the report
            K = len(c.knob_joint)
            knob_pull = np.zeros(K)
            has = np.flatnonzero(c.knobs > 0)
            knob_pull[np.searchsorted(c.knob_joint, has)] = joint_pull[has] / capacity
            sol = ForceSolution(press=np.zeros((c.n_joints, 4)), pull=knob_pull,
                                over=np.zeros(K), slack=np.zeros((n, 3)), u=np.zeros(1),
                                objective=0.0, status="load-path screen")
            return _report(c, sol, capacity, "screen", time.perf_counter() - t0)
        method = "auto"
    ipm_tried = False
    if method == "auto" and n:
        floating = floating_bricks(layout, c)
        if len(floating):
            # a part that touches no support cannot balance its own weight: unstable,
            # whatever the rest (the interior point took 30 s without deciding an OP
            # warm start of armadillo high, 25,601 bricks, with such a part)
            slack = np.zeros((n, 3))
            slack[floating, 0] = c.weight[floating] / capacity
            K = len(c.knob_joint)
            sol = ForceSolution(press=np.zeros((c.n_joints, 4)), pull=np.zeros(K),
                                over=np.zeros(K), slack=slack, u=np.zeros(1), objective=0.0,
                                status="a part touches no support")
            return _report(c, sol, capacity, "floating", time.perf_counter() - t0)
    if method == "auto" and MAXIMIN_BRICKS < n <= IPM_FIRST_BRICKS:
        first = _ipm_first(layout, c, capacity, t0, left, should_stop)
        if first is not None:
            return first
        ipm_tried = True  # neither converged nor certified: not again below
        if left() is not None and left() <= 0:
            return _undecided(c, time.perf_counter() - t0, "lp-timeout")
    if method == "auto" and n:
        from .local import refute, residuals
        from .witness import layered_witness, repaired_witness

        # with a budget the LPs need, the witness gets a share of it: when it runs out the
        # interior point LP still has the rest (at low resolution it is as fast)
        tiny = time_limit is not None and time_limit < MIN_LP_SECONDS
        wbudget = (None if time_limit is None else
                   time_limit if tiny else WITNESS_SHARE * time_limit)
        if ipm_tried:
            # the interior point method did not answer: the witness with the exact repair
            # of its failing bricks (legocp.physics.witness.repaired_witness) is the
            # cheapest sound "stable" left (method "local" when a repair was needed)
            w = repaired_witness(c, layout.bricks[:, 2], capacity,
                                 None if left() is None else WITNESS_SHARE * left(),
                                 should_stop)
        else:
            w = layered_witness(c, layout.bricks[:, 2], capacity, wbudget, should_stop)
        grounded_fail = np.setdiff1d(w.failing, w.floating)
        if w.timed_out:
            grounded_fail = np.zeros(0, np.int64)
        elif not len(grounded_fail):
            # balanced, but for parts that touch no support (unstable whatever the rest);
            # a few exact LPs around the worst joints tighten the witness's utilisation
            press, pull = w.press, w.pull
            if not len(w.floating):
                from .local import polish

                # at most as long again as the witness took
                spent = time.perf_counter() - t0
                budget = spent if left() is None else min(spent, POLISH_SHARE * left())
                press, pull = polish(c, press, pull, capacity, time_limit=max(budget, 0.0))
            repaired = w.repair_rounds > 0
            sol = ForceSolution(press=press, pull=pull, over=np.zeros(len(pull)),
                                slack=residuals(c, press, pull, capacity),
                                u=np.zeros(1), objective=0.0,
                                status=f"layered witness, {w.repair_rounds} repair rounds"
                                if repaired else "layered witness")
            return _report(c, sol, capacity, "local" if repaired else "witness",
                           time.perf_counter() - t0)
        if n > REFUTE_BRICKS and len(grounded_fail):
            skip = np.zeros(n, bool)
            skip[w.floating] = True
            sol = refute(c, grounded_fail, skip, capacity,
                         None if left() is None else min(left(), REFUTE_SHARE * left()))
            if sol is not None:
                if len(w.floating):  # the parts in the air fail by their whole weight
                    sol.slack[w.floating, 0] = c.weight[w.floating] / capacity
                return _report(c, sol, capacity, "local", time.perf_counter() - t0)
    if time_limit is not None and time_limit < MIN_LP_SECONDS:
        return _undecided(c, time.perf_counter() - t0, "lp-skipped")
    if left() is not None and left() <= 0:
        return _undecided(c, time.perf_counter() - t0, "lp-timeout")
    _, labels = components(layout)
    labels = labels.astype(np.int64)
    if method == "ipm" or (method == "auto" and n > MAXIMIN_BRICKS and not ipm_tried):
        try:
            sol = solve_feasibility(c, labels, capacity, left(), should_stop)
        except Interrupted:
            raise
        if sol is not None:
            return _report(c, sol, capacity, "ipm", time.perf_counter() - t0)
        # not converged on an unstable-looking layout: the simplex LP, in what time is left
        if left() is not None and left() <= 0:
            return _undecided(c, time.perf_counter() - t0, "lp-timeout")
    sol = solve_forces(c, labels, capacity, left())
    if sol is None:
        return _undecided(c, time.perf_counter() - t0, "lp-timeout")
    return _report(c, sol, capacity, "lp", time.perf_counter() - t0)


def floating_bricks(layout: Layout, c: Contacts | None = None) -> np.ndarray:
    """The bricks of the parts of ``layout`` that touch no support (sorted indices): their
    weight has nothing to rest on, so the layout cannot stand.

    >>> lay = Layout.from_bricks((4, 2, 3), [[0, 0, 0, 2, 2], [0, 0, 2, 2, 2]])
    >>> floating_bricks(lay).tolist()
    [1]
    """
    from ..graphs import components

    c = contacts(layout) if c is None else c
    if not c.n_bricks:
        return np.zeros(0, np.int64)
    _, labels = components(layout)
    grounded = np.zeros(int(labels.max()) + 1, bool)
    grounded[labels[c.upper[c.lower < 0]]] = True
    return np.flatnonzero(~grounded[labels])


def _ipm_first(layout: Layout, c: Contacts, capacity: float, t0: float, left, should_stop):
    """:func:`analyze`'s order above :data:`MAXIMIN_BRICKS`: the interior point LP decides;
    on a stable answer up to :data:`WITNESS_AFTER_IPM_BRICKS` bricks the witness, in the
    time left and at most :data:`WITNESS_AFTER_IPM` times the interior point's time,
    supplies utilisations (an upper bound on the maximin
    ones, as always with the witness). None when the interior point method neither
    converges nor certifies (the usual order then runs, without it)."""
    from ..graphs import components
    from .local import polish, residuals
    from .witness import layered_witness

    _, labels = components(layout)
    sol = solve_feasibility(c, labels.astype(np.int64), capacity, left(), should_stop)
    if sol is None:
        return None
    decided = _report(c, sol, capacity, "ipm", time.perf_counter() - t0)
    rest = left()
    if (not decided.stable or (rest is not None and rest <= 0)
            or c.n_bricks > WITNESS_AFTER_IPM_BRICKS):
        return decided
    t1 = time.perf_counter()
    share = max(WITNESS_AFTER_IPM * (t1 - t0),
                WITNESS_MIN_SECONDS + WITNESS_SECONDS_PER_BRICK * c.n_bricks)
    if rest is not None:
        share = min(rest, share)
    w = layered_witness(c, layout.bricks[:, 2], capacity, share, should_stop)
    if w.timed_out or len(w.failing):
        decided.seconds = time.perf_counter() - t0  # the witness's time counts too
        return decided
    # as in analyze: exact LPs around the worst joints tighten the witness's utilisation,
    # for at most half as long as the witness took, within the same share
    spent = time.perf_counter() - t1
    budget = min(0.5 * spent, share - spent)
    press, pull = polish(c, w.press, w.pull, capacity, time_limit=max(budget, 0.0))
    sol = ForceSolution(press=press, pull=pull, over=np.zeros(len(pull)),
                        slack=residuals(c, press, pull, capacity), u=np.zeros(1),
                        objective=0.0, status="layered witness after the interior point")
    return _report(c, sol, capacity, "witness", time.perf_counter() - t0)


def _report(c: Contacts, sol: ForceSolution, capacity: float, method: str,
            seconds0: float) -> StabilityReport:
    t0 = time.perf_counter()
    n, J = c.n_bricks, c.n_joints
    pull = np.bincount(c.knob_joint, weights=sol.pull, minlength=J)
    over = np.bincount(c.knob_joint, weights=sol.over, minlength=J)
    util = np.divide(pull, c.knobs, out=np.zeros(J), where=c.knobs > 0)
    brick_util = np.zeros(n)
    np.maximum.at(brick_util, c.upper, util)
    m = c.lower >= 0
    np.maximum.at(brick_util, c.lower[m], util[m])
    slack = np.abs(sol.slack).sum(axis=1) if n else np.zeros(0)
    knob_over = sol.over > OVER_TOL
    failing_joints = np.unique(c.knob_joint[knob_over])
    failing_bricks = np.flatnonzero(slack > SLACK_TOL)
    worst = float(util.max()) if J and c.knobs.any() else 0.0
    if method in ("ipm", "floating"):
        # the interior point's pulls sit mid-range: its utilisations are not a margin;
        # reported unknown, as for an undecided layout (the failing sets stay exact);
        # "floating" computes no forces at all
        util = np.full(J, np.nan)
        brick_util = np.zeros(n)
        worst = float("nan")
    return StabilityReport(
        stable=not len(failing_joints) and not len(failing_bricks), support=c.support,
        method=method, max_utilisation=worst, margin=1.0 - worst, joint_lower=c.lower,
        joint_upper=c.upper, joint_knobs=c.knobs, joint_utilisation=util,
        joint_overload=over * capacity, brick_utilisation=brick_util,
        brick_slack=slack * capacity, failing_joints=failing_joints,
        failing_bricks=failing_bricks, seconds=seconds0 + time.perf_counter() - t0)


def _undecided(c: Contacts, seconds: float, method: str) -> StabilityReport:
    none = np.zeros(0, np.int64)
    return StabilityReport(
        stable=None, support=c.support, method=method, max_utilisation=float("nan"),
        margin=float("nan"), joint_lower=c.lower, joint_upper=c.upper, joint_knobs=c.knobs,
        joint_utilisation=np.full(c.n_joints, np.nan), joint_overload=np.zeros(c.n_joints),
        brick_utilisation=np.zeros(c.n_bricks), brick_slack=np.zeros(c.n_bricks),
        failing_joints=none, failing_bricks=none, seconds=seconds)
