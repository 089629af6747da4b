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
utilisation, and :attr:`StabilityReport.utilisation_kind` says what it is: ``"exact"``
(the least possible worst utilisation over all force distributions, Luo et al. 2015's
maximin, margin ``1 - max_utilisation``; measured from the returned forces and within
:data:`legocp.physics.maximin.EXACT_GAP` of a certified lower bound), ``"upper-bound"``
(that of one valid distribution: the load-path screen's, ``method="screen"`` on request,
or a maximin answer certified within :data:`legocp.physics.maximin.FIGURE_GAP` only), or
``"not-measured"`` (None: the layout is unstable, undecided, or larger than
:data:`EXACT_BRICKS`, where the decision's own forces sit mid-range and say nothing about
the margin).

The ladder (:data:`LADDER`, tried in order by :func:`analyze`, ``method="auto"``, after
the check that every part touches the support): each step is a method of its own module,
the largest layout it is tried on, and a budget in iterations; the first that decides
answers. A stable answer of up to :data:`EXACT_BRICKS` bricks then gets the exact maximin
figure (:data:`UTILISATION`). Every budget counts work, not seconds, and every solver runs
on one thread, so the same layout gets the same verdict and the same figures on a quiet and
on a loaded machine; ``time_limit`` (wall clock) is there only when a caller asks.

1. ``"lp"`` (:func:`legocp.physics.lp.solve_forces`, HiGHS dual simplex, up to
   :data:`SIMPLEX_BRICKS` bricks): the whole lexicographic LP, which decides and gives the
   exact maximin at once; cubic in the bricks, so only for small layouts.
2. ``"maximin"`` (:func:`legocp.physics.maximin.solve_maximin`, Clarabel, up to
   :data:`EXACT_BRICKS` bricks): decides "stable" with the exact figure, from forces
   measured as standing; it cannot prove a layout unstable, so one it does not find
   standing goes on to the next step. Its matrices are numpy's
   (:mod:`legocp.physics.csc`): a layout that stands is analysed without importing
   ``scipy.sparse``.
3. ``"ipm"`` (:func:`legocp.physics.lp.solve_feasibility`, the interior point method of
   :mod:`legocp.physics.ipm` on the normal equations, factorised by SuperLU on a METIS
   nested dissection order): decides at every size, stable from the measured forces of
   an iterate, unstable from a Farkas certificate measured from its duals.

Why these solvers (measured on the same BRICKS layouts; the README's physics section has
the table and the commands): the decision's CPU seconds, at a load of 8-15 on 2 cores,

=================================  ==================  =================  ==============
to decide "stable", CPU s          ~300 bricks         1,500-2,300        11,000-13,000
=================================  ==================  =================  ==============
own IPM + SuperLU (now)            0.030 (max 0.11)    0.22 (max 0.53)    4.7-24
own IPM + CHOLMOD (cvxopt, GPL)    0.024 (max 0.15)    0.14 (max 0.40)    2.6-12.9
Clarabel, feasibility LP           0.06-0.12           0.86-1.4           92 (kitten)
HiGHS HiPO, feasibility LP         0.15-0.17           1.7-2.1            28 (kitten)
Clarabel, exact maximin LP         0.071 (max 0.14)    1.3 (max 4.0)      not run
=================================  ==================  =================  ==============

(medians over 25 layouts where a maximum is given). Clarabel and HiPO factorise the whole
KKT system, every force column, where the own method factorises the normal matrix of three
rows per brick: past the 1 s target at 2,000 bricks. So the own interior point stays, on
scipy's SuperLU instead of GPL CHOLMOD, and Clarabel does what only an exact LP gives,
the maximin figure.

Measured again on ``--fast`` layouts (25 BRICKS models at low and medium, 6 at high, 2 OP
warm starts; load 6-34 on 2 cores, CPU s; ``experiments/reports/physics/solvers``):

==============================  ================  ===============  =============  =============
CPU s                           183-372 bricks    1,274-2,104      11,067-13,319  24,334-24,599
==============================  ================  ===============  =============  =============
decision, own IPM + SuperLU     0.042 (max 0.12)  0.33 (max 0.68)  3.8-34         26, 45
decided, verdicts equal         25/25, 25/25      25/25, 25/25     6/6            2/2
analysis, certified figure      0.051 (max 0.39)  0.87 (max 1.71)  -              -
the same, tolerances 1e-8       0.085 (max 0.19)  1.22 (max 2.4)   -              -
the same, with refinement       0.11 (max 0.23)   1.81 (max 3.7)   -              -
==============================  ================  ===============  =============  =============

(medians, maxima in brackets; above 3,000 bricks the decision's code is unchanged, so are
its verdicts). The maximin LP alone on kitten medium (1,510 bricks): Clarabel QDLDL
0.68-0.95 without iterative refinement, 1.0-1.2 with (the figures agree within 9e-10 on
23 medium layouts); Clarabel faer 0.95 (bunny_alessia medium: 3.0, QDLDL 0.85); HiGHS IPX
7.1, simplex 25, PDLP 28; a smaller LP with each joint's pull only at its corner knobs
(the same optimum while no knob is past its capacity) 0.72, within the noise of the full
one; looser gap tolerances (1e-6, 1e-5) save at most one iteration. So Clarabel on QDLDL
stays, without refinement; at 11,406 bricks (kitten high) faer had no answer after 51 CPU
s. Since, the figure is certified by a Lagrange bound from Clarabel's duals
(:func:`legocp.physics.maximin.maximin_lower_bound`), so Clarabel stops at feasibility
1e-6 and gap 1e-3: on the 25 medium layouts 385 iterations against 444, all still exact
(``experiments/reports/physics/certified``; that row's load 18.6-19.4). The maximin LP by
the own interior point (one ``u`` per brick, tied along a spanning forest so the normal
matrix follows the brick graph) was right but 8.7 CPU s on kitten medium against
Clarabel's 1.0: its joint rows more than double a brick's rows, and the factor grows with
the square (1.63 M entries against the decision's 0.25 M). At 13,000 bricks (armadillo
high) the decision's 34 CPU s are 24 iterations of a SuperLU factorisation of 1.1-1.6 s
(5.2 M entries in L, 2.6 GFLOP as a Cholesky): the README's physics section has the
profile, and why 10 s there needs a faster factorisation as well as fewer iterations.

Examples
--------
A 1x2 on the table carrying a 1x8 that overhangs it by seven studs tips over; on a
baseplate the one shared knob holds it (it needs 6 times the 1x8's weight, 0.18 N):

>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
>>> analyze(lay, support="table").stable
False
>>> r = analyze(lay, support="plate")
>>> r.stable, round(r.max_utilisation, 3), r.utilisation_kind
(True, 0.182, 'exact')
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..layout import Layout
from .lp import OVER_TOL, SLACK_TOL, ForceSolution, solve_feasibility, solve_forces
from .model import (CELL_MM, G, KNOB_CAPACITY_N, MASS_G, SUPPORTS, Contacts, brick_weights,
                    contacts)
from .report import StabilityReport, utilisation_ldraw_colors, utilisation_rgb

__all__ = ["analyze", "floating_bricks", "StabilityReport", "Contacts", "contacts",
           "solve_forces", "ForceSolution", "brick_weights", "utilisation_rgb",
           "utilisation_ldraw_colors", "KNOB_CAPACITY_N", "MASS_G", "G", "CELL_MM", "SUPPORTS",
           "SLACK_TOL", "OVER_TOL", "LADDER", "UTILISATION", "Step"]

#: Up to this many bricks the simplex LP answers first (HiGHS dual simplex: cubic in the
#: bricks, about 0.05 s at 100).
SIMPLEX_BRICKS = 100

#: HiGHS's simplex iteration limit for the ``"lp"`` step (a random 71-brick layout took 202
#: iterations: the limit only bounds the work, it is not expected to bind).
SIMPLEX_ITERATIONS = 200_000

#: The interior point method's iteration limit. BRICKS layouts measured decided in 3-26
#: iterations, but for one: cactus high (a default solve, 12,908 bricks), where the method
#: crawls and first certifies "unstable" between iterations 120 and 150 (the default
#: analysis: 168 CPU s at a load of 2.7). A bound on work, not expected to bind.
IPM_ITERATIONS = 200

#: Up to this many bricks a stable answer gets the exact maximin figure (Clarabel; BRICKS
#: medium layouts have 1,200-2,400 bricks).
EXACT_BRICKS = 3000

#: Kept for callers of the earlier ladder: the simplex LP's size limit.
MAXIMIN_BRICKS = SIMPLEX_BRICKS


@dataclass(frozen=True)
class Step:
    """One method of the analysis: the ``method`` name its answers carry, the largest
    layout it is tried on (None: any) and how it is run: ``run(c, labels, capacity,
    time_limit, should_stop)`` returns a :class:`ForceSolution` or None (not decided)."""

    method: str
    max_bricks: int | None
    run: Callable


def _simplex(c, labels, capacity, time_limit, should_stop, stats=None):
    return solve_forces(c, labels, capacity, time_limit, iteration_limit=SIMPLEX_ITERATIONS,
                        stats=stats)


def _interior_point(c, labels, capacity, time_limit, should_stop, stats=None):
    return solve_feasibility(c, labels, capacity, time_limit, should_stop,
                             max_iter=IPM_ITERATIONS, stats=stats)


def _maximin(c, labels, capacity, time_limit, should_stop, stats=None):
    from .maximin import solve_maximin

    return solve_maximin(c, labels, capacity, time_limit=time_limit, stats=stats)


#: The decision ladder of ``method="auto"``, in order. The exact maximin comes before the
#: interior point up to its size limit: a standing layout's analysis needs its figure
#: anyway, and without the interior point's SuperLU neither scipy.sparse nor
#: scipy.sparse.linalg is imported; a layout it does not find standing (it cannot prove
#: one unstable) goes on to the interior point, whose verdict is then today's.
LADDER = (Step("lp", SIMPLEX_BRICKS, _simplex),
          Step("maximin", EXACT_BRICKS, _maximin),
          Step("ipm", None, _interior_point))

#: What measures the utilisations of a stable answer that has none.
UTILISATION = Step("maximin", EXACT_BRICKS, _maximin)

_METHODS = {"lp": (Step("lp", None, _simplex),),
            "ipm": (Step("ipm", None, _interior_point),),
            "maximin": (Step("maximin", None, _maximin),)}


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
        ``"auto"``: the steps of :data:`LADDER` in order, then :data:`UTILISATION` on a
        stable answer without a figure; ``"lp"``, ``"ipm"`` or ``"maximin"``: that step
        alone, at any size (``"ipm"`` measures no utilisation); ``"screen"``: the older
        one-load-path screen (:mod:`legocp.physics.screen`), its figure an upper bound,
        and when it finds no load path as ``"auto"``.
    time_limit : float, optional
        Wall-clock seconds for the whole analysis, only when asked for (the default
        budgets count iterations): each step gets what is left; when they run out the
        report is undecided (``stable`` None, ``method`` ``"lp-timeout"``).
    should_stop : callable, optional
        Polled between the interior point iterations; True raises
        :class:`legocp.physics.ipm.Interrupted` (Ctrl-C raises between them anyway).

    Returns
    -------
    StabilityReport
        ``method`` says which step decided (``"lp"``, ``"ipm"``, ``"maximin"``,
        ``"screen"``) or ``"floating"`` (some part touches no support, so the layout cannot
        stand: its bricks are the failing ones, their slack their weight; the rest is not
        analysed); ``"undecided"`` when no step decided within its budget. ``steps``
        lists the work of every step that ran (:attr:`StabilityReport.steps`).
    """
    steps: list[dict] = []
    rep = _analyze(layout, support, capacity, method, time_limit, should_stop, steps)
    rep.steps = steps
    return rep


def _analyze(layout, support, capacity, method, time_limit, should_stop, steps):
    """:func:`analyze`, appending to ``steps`` one dict per step run: ``method``,
    ``bricks``, ``knobs`` and what the solver counted (``iterations``, ``nnz``)."""
    from ..graphs import components

    t0 = time.perf_counter()
    if capacity <= 0:
        raise ValueError(f"knob capacity must be positive, got {capacity}")
    if method not in ("auto", *_METHODS, "screen"):
        raise ValueError(f"unknown method {method!r}; choose from "
                         f"{['auto', *_METHODS, 'screen']}")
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
            return _report(c, sol, capacity, "screen", t0, "upper-bound")
        method = "auto"
    if method == "auto" and n:
        floating = floating_bricks(layout, c)
        if len(floating):
            # a part that touches no support cannot balance its own weight: unstable,
            # whatever the rest (no LP needed, and the interior point would take long)
            slack = np.zeros((n, 3))
            slack[floating, 0] = c.weight[floating] / capacity
            K = len(c.knob_joint)
            sol = ForceSolution(press=np.zeros((c.n_joints, 4)), pull=np.zeros(K),
                                over=np.zeros(K), slack=slack, u=np.zeros(1), objective=0.0,
                                status="a part touches no support")
            return _report(c, sol, capacity, "floating", t0, "not-measured")
    _, labels = components(layout)
    labels = labels.astype(np.int64)
    decided = None
    tried = set()
    for step in LADDER if method == "auto" else _METHODS[method]:
        if step.max_bricks is not None and n > step.max_bricks:
            continue
        if left() is not None and left() <= 0:
            break
        sol = step.run(c, labels, capacity, left(), should_stop,
                       **_counted(step, steps, n, len(c.knob_joint)))
        tried.add(step.run)
        if sol is not None:
            decided = step, sol
            break
    if decided is None:
        return _undecided(c, time.perf_counter() - t0,
                          "lp-timeout" if left() is not None and left() <= 0 else "undecided")
    step, sol = decided
    kind = _kind(step.method, sol)
    # (the maximin already tried in the ladder would not measure the figure now either)
    if (method == "auto" and kind == "not-measured" and _stands(sol)
            and UTILISATION.run not in tried
            and n <= UTILISATION.max_bricks and (left() is None or left() > 0)):
        exact = UTILISATION.run(c, labels, capacity, left(), should_stop,
                                **_counted(UTILISATION, steps, n, len(c.knob_joint)))
        if exact is not None:
            # the decision stays the decision's; the forces (and figure) the maximin's
            return _report(c, exact, capacity, step.method, t0, _kind("maximin", exact))
    return _report(c, sol, capacity, step.method, t0, kind)


def _counted(step: Step, steps: list, n: int, knobs: int) -> dict:
    """Record that ``step`` runs (in ``steps``) and, for legocp's own methods, the keyword
    that makes it count its work there (a caller's own ``Step.run`` keeps the five
    arguments)."""
    steps.append({"method": step.method, "bricks": n, "knobs": knobs})
    return {"stats": steps[-1]} if step.run in (_simplex, _interior_point, _maximin) else {}


def _stands(sol: ForceSolution) -> bool:
    return bool((np.abs(sol.slack).sum(axis=1) <= SLACK_TOL).all()
                and (sol.over <= OVER_TOL).all())


def _kind(method: str, sol: ForceSolution) -> str:
    """What the figure of ``method``'s answer ``sol`` is: the simplex LP's and the
    maximin's are exact on a standing layout; nothing else is measured."""
    if not _stands(sol):
        return "not-measured"
    if method == "lp":
        return "exact"
    if method == "maximin":
        return "exact" if sol.status.startswith("maximin, exact") else "upper-bound"
    return "not-measured"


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


def _report(c: Contacts, sol: ForceSolution, capacity: float, method: str, t0: float,
            kind: str) -> StabilityReport:
    """The report of ``sol``, which ``method`` found; ``kind`` is what its utilisations
    are (see :attr:`StabilityReport.utilisation_kind`): when ``"not-measured"`` they are
    NaN (the summary says None) and only the failing sets and overloads stand."""
    n, J = c.n_bricks, c.n_joints
    pull = np.bincount(c.knob_joint, weights=sol.pull, minlength=J)
    over = np.bincount(c.knob_joint, weights=sol.over, minlength=J)
    util = np.divide(pull, c.knobs, out=np.zeros(J), where=c.knobs > 0)
    brick_util = np.zeros(n)
    np.maximum.at(brick_util, c.upper, util)
    m = c.lower >= 0
    np.maximum.at(brick_util, c.lower[m], util[m])
    slack = np.abs(sol.slack).sum(axis=1) if n else np.zeros(0)
    failing_joints = np.unique(c.knob_joint[sol.over > OVER_TOL])
    failing_bricks = np.flatnonzero(slack > SLACK_TOL)
    worst = float(util.max()) if J and c.knobs.any() else 0.0
    if kind == "not-measured":
        util = np.full(J, np.nan)
        brick_util = np.full(n, np.nan)
        worst = float("nan")
    return StabilityReport(
        stable=not len(failing_joints) and not len(failing_bricks), support=c.support,
        method=method, max_utilisation=worst, margin=1.0 - worst, joint_lower=c.lower,
        joint_upper=c.upper, joint_knobs=c.knobs, joint_utilisation=util,
        joint_overload=over * capacity, brick_utilisation=brick_util,
        brick_slack=slack * capacity, failing_joints=failing_joints,
        failing_bricks=failing_bricks, seconds=time.perf_counter() - t0,
        utilisation_kind=kind)


def _undecided(c: Contacts, seconds: float, method: str) -> StabilityReport:
    none = np.zeros(0, np.int64)
    return StabilityReport(
        stable=None, support=c.support, method=method, max_utilisation=float("nan"),
        margin=float("nan"), joint_lower=c.lower, joint_upper=c.upper, joint_knobs=c.knobs,
        joint_utilisation=np.full(c.n_joints, np.nan), joint_overload=np.zeros(c.n_joints),
        brick_utilisation=np.full(c.n_bricks, np.nan), brick_slack=np.zeros(c.n_bricks),
        failing_joints=none, failing_bricks=none, seconds=seconds,
        utilisation_kind="not-measured")
