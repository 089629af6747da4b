"""The exact maximin utilisation of a standing layout: one LP, solved by Clarabel.

For a layout that can stand, the least worst joint utilisation over all force
distributions (Luo et al. 2015's maximin; margin ``1 - u``) is the LP

    minimise  sum of u[k] over the components k
    subject to  every brick in equilibrium (the rows of :func:`legocp.physics.lp.assemble`),
                press >= 0, each knob's pull in [0, 1 + OVER_TOL / 2],
                each joint's pull <= knobs * u[its component],

the maximin LP of :mod:`legocp.physics.lp` without its slack and overload columns (a
layout that needs them is not standing, and the interior point feasibility LP has
already said so). Clarabel (an interior point solver with its own sparse LDL
factorisation, Apache-2.0) solves it in 10-45 iterations; its work is bounded by an
iteration limit (:data:`MAXIMIN_ITERATIONS`), not by the clock, and it runs on one
thread, so the same layout gives the same figure on any load.

Nothing rests on Clarabel's own claims: the forces it returns are clipped to their
bounds and measured (:func:`legocp.physics.lp.measure_forces`), and the answer is kept
only when they balance every brick within :data:`legocp.physics.lp.SLACK_TOL` with no
knob past :data:`legocp.physics.lp.OVER_TOL`. The measured worst utilisation is then
that of a valid force distribution, an upper bound on the maximin; the lower bound is
Lagrange's from Clarabel's duals made dual feasible (:func:`maximin_lower_bound`), so it
holds whatever the solver's accuracy. The answer is ``"exact"`` when the two are within
:data:`EXACT_GAP`, an upper bound when within the caller's ``gap``, else no answer.

Examples
--------
>>> from legocp.layout import Layout
>>> from legocp.physics.model import contacts
>>> lay = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
>>> sol = solve_maximin(contacts(lay, "plate"), np.zeros(2, np.int64))
>>> round(float(sol.u.max()), 3), sol.status.startswith("maximin")
(0.182, True)
>>> solve_maximin(contacts(lay, "table"), np.zeros(2, np.int64)) is None   # it tips over
True
"""

from __future__ import annotations

import numpy as np

from . import csc
from .lp import OVER_TOL, ForceSolution, _height_potential, assemble, measure_forces
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["solve_maximin", "maximin_lower_bound", "MAXIMIN_ITERATIONS", "EXACT_GAP",
           "FIGURE_GAP", "PULL_BOUND", "CLARABEL_SETTINGS"]

#: Clarabel's iteration limit. BRICKS low and medium layouts took 10-14 iterations, one
#: medium layout (armchair, 1,480 bricks) 44; past the limit no figure is reported.
MAXIMIN_ITERATIONS = 60

#: The most the measured worst utilisation may exceed Clarabel's dual bound for the figure
#: to count as exact (units of a joint's capacity: 0.01 %).
EXACT_GAP = 1e-4

#: The widest certified interval an answer may have (units of a joint's capacity): past it
#: no figure is reported; within it, but wider than :data:`EXACT_GAP`, the figure is
#: labelled an upper bound (issue 21 asks the figure within 0.05 of the exact one).
FIGURE_GAP = 0.02

#: The maximin LP's bound on a knob's pull: half the overload tolerance past its
#: capacity, so that the LP's optimum measures as standing.
PULL_BOUND = 1.0 + 0.5 * OVER_TOL

#: Clarabel's settings for the maximin LP (beside one thread and the iteration limit).
#: QDLDL, not "auto" (faer in Clarabel 0.11): on BRICKS medium layouts 1.1-1.5 CPU s
#: against faer's 3.8-5.4 on one thread. No iterative refinement of the KKT solves: on
#: 23 BRICKS medium layouts (--fast solves, 1,270-2,100 bricks) 0.71-1.9 CPU s against
#: 0.98-3.1 with it, about the same iterations and figures within 9e-10. Stopping
#: tolerances looser than Clarabel's 1e-8 (feasibility 1e-6, gap 1e-3, as
#: ``loose6`` of experiments/bench_physics_solvers.py): the figure is measured from the
#: forces and certified by :func:`maximin_lower_bound` whatever they are; on the 25 BRICKS
#: medium layouts 385 iterations against 444 (median CPU 0.885 x), all 25 still certified
#: exact, the figures within 2e-5 of those at 1e-8. Looser still (feasibility 1e-5, gap
#: 2e-2, ``loose5``): 359 iterations, but 13 of 25 only upper bounds.
CLARABEL_SETTINGS = dict(direct_solve_method="qdldl", iterative_refinement_enable=False,
                         tol_feas=1e-6, tol_gap_abs=1e-3, tol_gap_rel=1e-3, tol_ktratio=1e-3)


def maximin_lower_bound(c: Contacts, labels: np.ndarray, Af: csc.CSC, b_eq: np.ndarray,
                        y_eq: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """``(C,)``: a lower bound on each component's maximin utilisation from any
    multipliers ``y_eq`` (``(3 n,)``, of the equilibrium rows ``A f = b``) and ``lam``
    (``(R,)``, of the joint rows ``pull_j <= knobs_j u``, one per joint with knobs), by
    Lagrange on the maximin LP (``press >= 0``, ``0 <= pull <= PULL_BOUND``, ``u >= 0``;
    ``Af`` the press and pull columns of the equilibrium rows).

    The multipliers are first made dual feasible, so the bound holds whatever the
    solver's accuracy: ``lam`` clipped at 0 and scaled per component until ``sum knobs_j
    lam_j <= 1`` (the ``u`` terms of the Lagrangian are then >= 0), and ``y`` moved along
    the height potential until every press column has ``a' y <= 0`` (the press terms >= 0;
    :func:`legocp.physics.lp.infeasibility_bound` does the same). Every force
    distribution of the LP then costs at least ``b' y + PULL_BOUND * sum over knobs of
    min(0, lam_j - a_k' y)``; the LP separates by component, so each component's share
    bounds its maximin.

    >>> from legocp.layout import Layout
    >>> from legocp.physics.model import contacts
    >>> lay = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
    >>> c = contacts(lay, "plate")
    >>> sol = solve_maximin(c, np.zeros(2, np.int64))
    >>> float(sol.u.max()) - float(sol.objective) <= EXACT_GAP   # the bound is tight here
    True
    """
    J, K = c.n_joints, len(c.knob_joint)
    n_press = 4 * J
    C = int(labels.max()) + 1
    y = np.asarray(y_eq, dtype=float)
    ay = Af.rmatvec(y)
    delta = max(float(ay[:n_press].max(initial=0.0)), 0.0)
    if delta > 0:
        # with margin for the rounding of the product (see infeasibility_bound)
        delta = delta * (1 + 1e-9) + 1e-12 * (1.0 + float(np.abs(y).max(initial=0.0)))
        y = y - delta * _height_potential(c)
        ay = Af.rmatvec(y)
        if ay[:n_press].max(initial=0.0) > 0:  # pragma: no cover - rounding
            return np.full(C, -np.inf)
    with_knobs = np.flatnonzero(c.knobs > 0)
    lam = np.maximum(np.asarray(lam, dtype=float), 0.0)
    comp = labels[c.upper[with_knobs]]
    total = np.bincount(comp, weights=c.knobs[with_knobs] * lam, minlength=C)
    lam = lam / np.maximum(total, 1.0)[comp]
    lam_joint = np.zeros(J)
    lam_joint[with_knobs] = lam
    pull_term = PULL_BOUND * np.minimum(lam_joint[c.knob_joint] - ay[n_press:n_press + K], 0.0)
    by = np.bincount(np.repeat(labels, 3), weights=b_eq * y, minlength=C)
    return by + np.bincount(labels[c.upper[c.knob_joint]], weights=pull_term, minlength=C)


def solve_maximin(c: Contacts, labels: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                  max_iter: int = MAXIMIN_ITERATIONS,
                  time_limit: float | None = None, gap: float | None = None,
                  settings: dict | None = None,
                  stats: dict | None = None) -> ForceSolution | None:
    """The maximin force distribution of ``c`` (components ``labels``, 0..C-1), or None
    when the layout cannot stand, Clarabel stops at ``max_iter`` iterations (or
    ``time_limit`` seconds, only when given), its forces do not measure as standing, or
    the figure is not certified within ``gap`` (default :data:`FIGURE_GAP`).

    ``u`` of the answer is the measured worst utilisation per component, ``objective``
    the certified lower bound (:func:`maximin_lower_bound` from Clarabel's duals) on the
    sum of the components' maximin utilisations, ``status`` says whether the figure is
    exact (``"maximin, exact"``: the worst measured utilisation within :data:`EXACT_GAP`
    of the bound) or an upper bound within ``gap`` of it. ``settings`` overrides
    Clarabel's (for the experiments: :data:`CLARABEL_SETTINGS` is what it runs with).
    ``stats`` (a dict), when given, gets Clarabel's ``iterations`` and the constraint
    matrix's ``nnz``, whatever the answer (the work done, for :mod:`legocp.budget`)."""
    import clarabel

    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    if n == 0:
        return None
    gap = FIGURE_GAP if gap is None else float(gap)
    cost, A_eq, b_eq, A_ub, _, _ = assemble(c, labels, capacity)
    C = int(labels.max()) + 1
    n_press = 4 * J
    nf = n_press + K
    # press, pull and the components' u; the overload and slack columns are left out
    keep = np.concatenate([np.arange(nf), A_eq.shape[1] - C + np.arange(C)])
    Aeq = A_eq[:, keep]
    Aub = A_ub[:, keep]
    nv = len(keep)
    # the bounds' rows: press, pull and u >= 0, pull <= PULL_BOUND (identity rows; without
    # u >= 0 a component with no knobs to pull, a lone brick on the table, would make the
    # LP unbounded: Clarabel said "DualInfeasible" on such layouts and gave no figure)
    lower = csc.CSC.from_coo(np.arange(nv), np.arange(nv), -np.ones(nv), (nv, nv))
    upper = csc.CSC.from_coo(np.arange(K), n_press + np.arange(K), np.ones(K), (K, nv))
    A = csc.vstack([Aeq, lower, upper, Aub])
    b = np.concatenate([b_eq, np.zeros(nv), np.full(K, PULL_BOUND), np.zeros(Aub.shape[0])])
    q = np.zeros(nv)
    q[nf:] = 1.0
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.max_iter = int(max_iter)
    s.max_threads = 1
    for key, value in {**CLARABEL_SETTINGS, **(settings or {})}.items():
        setattr(s, key, value)
    s.time_limit = float("inf") if time_limit is None else max(float(time_limit), 1e-3)
    cones = [clarabel.ZeroConeT(Aeq.shape[0]), clarabel.NonnegativeConeT(A.shape[0] - Aeq.shape[0])]
    # Clarabel reads the CSC arrays of csc.CSC as of scipy's: scipy is not imported
    r = clarabel.DefaultSolver(csc.zeros(nv, nv), q, A, b, cones, s).solve()
    if stats is not None:
        stats.update(iterations=int(r.iterations), nnz=int(len(A.data)))
    if str(r.status) not in ("Solved", "AlmostSolved"):
        return None
    x = np.asarray(r.x)
    forces = np.concatenate([x[:nf], np.zeros(K)])  # press, pull, no overload yet
    forces, slack, stable = measure_forces(c, A_eq, b_eq, forces)
    if not stable:
        return None
    press, pull, over = forces[:n_press], forces[n_press:nf], forces[nf:]
    joint = np.bincount(c.knob_joint, weights=pull + over, minlength=J)
    util = np.divide(joint, c.knobs, out=np.zeros(J), where=c.knobs > 0)
    u = np.zeros(C)
    np.maximum.at(u, labels[c.upper], util)
    # the measured figure is a valid distribution's, an upper bound on the maximin; the
    # lower bound is Lagrange's from Clarabel's duals (z of A x + s = b, s in the cones:
    # the equilibrium rows' multipliers are -z, the joint rows' z), made dual feasible
    z = np.asarray(r.z)
    lb = maximin_lower_bound(c, labels, A_eq[:, :nf], b_eq, -z[:3 * n],
                             z[A.shape[0] - Aub.shape[0]:])
    width = float(u.max()) - float(lb.max())
    if not width <= gap:
        return None
    exact = width <= EXACT_GAP
    return ForceSolution(press=press.reshape(J, 4), pull=pull + over, over=over, slack=slack,
                         u=u, objective=float(lb.sum()),
                         status=f"maximin, {'exact' if exact else 'upper bound'}, "
                                f"Clarabel {r.iterations} iterations, certified within "
                                f"{max(width, 0.0):.2g}")
