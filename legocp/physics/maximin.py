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
that of a valid force distribution, an upper bound on the maximin, and Clarabel's dual
objective a lower bound; the answer is reported as ``"exact"`` when the two are within
:data:`EXACT_GAP`.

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
from .lp import OVER_TOL, ForceSolution, assemble, measure_forces
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["solve_maximin", "MAXIMIN_ITERATIONS", "EXACT_GAP"]

#: Clarabel's iteration limit. BRICKS low and medium layouts took 10-14 iterations, one
#: medium layout (armchair, 1,480 bricks) 44; past the limit no figure is reported.
MAXIMIN_ITERATIONS = 60

#: The most the measured worst utilisation may exceed Clarabel's dual bound for the figure
#: to count as exact (units of a joint's capacity: 0.01 %).
EXACT_GAP = 1e-4


def solve_maximin(c: Contacts, labels: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                  max_iter: int = MAXIMIN_ITERATIONS,
                  time_limit: float | None = None,
                  stats: dict | None = None) -> ForceSolution | None:
    """The maximin force distribution of ``c`` (components ``labels``, 0..C-1), or None
    when the layout cannot stand, Clarabel stops at ``max_iter`` iterations (or
    ``time_limit`` seconds, only when given) or its forces do not measure as standing.

    ``u`` of the answer is the measured worst utilisation per component, ``objective``
    Clarabel's dual bound on the sum of the components' maximin utilisations, ``status``
    says whether the figure is exact (``"maximin, exact"``) or an upper bound. ``stats``
    (a dict), when given, gets Clarabel's ``iterations`` and the constraint matrix's
    ``nnz``, whatever the answer (the work done, for :mod:`legocp.budget`)."""
    import clarabel

    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    if n == 0:
        return None
    cost, A_eq, b_eq, A_ub, _, _ = assemble(c, labels, capacity)
    C = int(labels.max()) + 1
    n_press = 4 * J
    nf = n_press + K
    # press, pull and the components' u; the overload and slack columns are left out
    keep = np.concatenate([np.arange(nf), A_eq.shape[1] - C + np.arange(C)])
    Aeq = A_eq[:, keep]
    Aub = A_ub[:, keep]
    nv = len(keep)
    # the bounds' rows: -press, -pull >= ... and pull <= ... (identity rows)
    lower = csc.CSC.from_coo(np.arange(nf), np.arange(nf), -np.ones(nf), (nf, nv))
    upper = csc.CSC.from_coo(np.arange(K), n_press + np.arange(K), np.ones(K), (K, nv))
    A = csc.vstack([Aeq, lower, upper, Aub])
    b = np.concatenate([b_eq, np.zeros(nf), np.full(K, 1.0 + 0.5 * OVER_TOL),
                        np.zeros(Aub.shape[0])])
    q = np.zeros(nv)
    q[nf:] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = int(max_iter)
    settings.max_threads = 1
    # QDLDL, not "auto" (faer in Clarabel 0.11): on BRICKS medium layouts 1.1-1.5 CPU s
    # against faer's 3.8-5.4 on one thread
    settings.direct_solve_method = "qdldl"
    # no iterative refinement of the KKT solves: on 23 BRICKS medium layouts (--fast
    # solves, 1,270-2,100 bricks) 0.71-1.9 CPU s against 0.98-3.1 with it, about the same
    # iterations and figures within 9e-10 (the figure is measured from the forces and
    # checked against the dual bound all the same); see experiments/bench_physics_solvers.py
    settings.iterative_refinement_enable = False
    settings.time_limit = float("inf") if time_limit is None else max(float(time_limit), 1e-3)
    cones = [clarabel.ZeroConeT(Aeq.shape[0]), clarabel.NonnegativeConeT(A.shape[0] - Aeq.shape[0])]
    # Clarabel reads the CSC arrays of csc.CSC as of scipy's: scipy is not imported
    r = clarabel.DefaultSolver(csc.zeros(nv, nv), q, A, b, cones, settings).solve()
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
    # the measured figure is a valid distribution's; the dual objective bounds the
    # maximin from below (per component the same LP, so the sums compare)
    dual = float(r.obj_val_dual)
    exact = float(u.sum()) - dual <= EXACT_GAP * max(C, 1)
    return ForceSolution(press=press.reshape(J, 4), pull=pull + over, over=over, slack=slack,
                         u=u, objective=dual,
                         status=f"maximin, {'exact' if exact else 'upper bound'}, "
                                f"Clarabel {r.iterations} iterations")
