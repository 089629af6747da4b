"""The maximin LP and the decision on saved layouts: one solver or setting against another.

Each layout file (``legocp solve MODEL_RES_fill.npy --fast --no-physics --out X.json``) is
read once; every variant then solves the same LP of it on the table and prints one
tab-separated row: layout, bricks, variant, CPU seconds (``time.process_time``), wall
seconds, whether the returned forces measure as standing, the measured worst
utilisation (the figure), the solver's own message and the load average. The figure is
read from the forces as :mod:`legocp.physics.maximin` reads it, so two variants' rows
compare.

    .venv/bin/python experiments/bench_physics_solvers.py --variants now,refine,faer \\
        --layouts A.json,B.json

Variants of the maximin LP (:func:`legocp.physics.maximin.solve_maximin`'s LP): ``now``
(that function as it is), ``refine`` (Clarabel, QDLDL, with iterative refinement, the
earlier setting), ``faer`` (Clarabel's faer back end, one thread), ``ipx`` (HiGHS's
interior point, no crossover), ``simplex`` (HiGHS dual simplex), ``pdlp`` (HiGHS's
first-order method), ``gap6`` and ``gap5`` (Clarabel as now, with its gap tolerances at 1e-6 or 1e-5
instead of 1e-8), ``corners`` (Clarabel on a smaller LP: a joint's pull only at its
corner knobs, no per-knob capacity rows; exact when no corner knob measures past its
capacity); ``tight``, ``loose6`` and ``loose5`` (``now`` with Clarabel's stopping
tolerances at its defaults, 1e-8, or loosened, :data:`LOOSE`: the figure certified by the
module's bound all the same, exact within 1e-4 or an upper bound within 0.02; ``loose6``
is ``now``). ``decide`` is the decision alone (``analyze(method="ipm")``), for the
decision's row of the comparison; ``decide-centred`` and ``decide-projected`` the
interior point alone from the centred start (the default) and from the projected one
(``solve_feasibility(start=...)``; the status names the iterations).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import parser  # noqa: E402

from legocp.graphs import components  # noqa: E402
from legocp.layout import read_layout  # noqa: E402
from legocp.physics import analyze  # noqa: E402
from legocp.physics.lp import (OVER_TOL, SLACK_TOL, assemble, measure_forces,  # noqa: E402
                               solve_feasibility)
from legocp.physics.maximin import solve_maximin  # noqa: E402
from legocp.physics.model import contacts  # noqa: E402


def _parts(c, labels):
    """The maximin LP's pieces: the full equilibrium rows (to measure), and the press,
    pull and u columns of the equilibrium and joint rows."""
    J, K = c.n_joints, len(c.knob_joint)
    _, A_eq, b_eq, A_ub, _, _ = assemble(c, labels)
    C = int(labels.max()) + 1
    nf = 4 * J + K
    keep = np.concatenate([np.arange(nf), A_eq.shape[1] - C + np.arange(C)])
    return A_eq, b_eq, A_eq.tocsc()[:, keep], A_ub.tocsc()[:, keep], nf, K, C


def _figure(c, labels, A_eq, b_eq, x, nf, K, C):
    """``(stands, figure)`` of press and pull ``x[:nf]``, as the maximin module measures."""
    forces, _, stands = measure_forces(c, A_eq, b_eq, np.concatenate([x[:nf], np.zeros(K)]))
    n_press = 4 * c.n_joints
    joint = np.bincount(c.knob_joint, weights=forces[n_press:nf] + forces[nf:],
                        minlength=c.n_joints)
    util = np.divide(joint, c.knobs, out=np.zeros(c.n_joints), where=c.knobs > 0)
    u = np.zeros(C)
    np.maximum.at(u, labels[c.upper], util)
    return stands, float(u.max())


def corner_knobs(c) -> np.ndarray:
    """``(K,) bool``: the knobs at a corner of their joint's rectangle of knobs (the
    knobs' positions are convex combinations of these, so without per-knob capacities
    pulls there give every wrench the joint's knobs give)."""
    kj, J = c.knob_joint, c.n_joints
    lo_x, hi_x = np.full(J, np.inf), np.full(J, -np.inf)
    lo_y, hi_y = np.full(J, np.inf), np.full(J, -np.inf)
    np.minimum.at(lo_x, kj, c.knob_x)
    np.maximum.at(hi_x, kj, c.knob_x)
    np.minimum.at(lo_y, kj, c.knob_y)
    np.maximum.at(hi_y, kj, c.knob_y)
    return (((c.knob_x == lo_x[kj]) | (c.knob_x == hi_x[kj]))
            & ((c.knob_y == lo_y[kj]) | (c.knob_y == hi_y[kj])))


def clarabel_lp(c, labels, corners=False, **settings):
    import clarabel

    A_full, b_eq, Aeq, Aub, nf, K, C = _parts(c, labels)
    n_press = 4 * c.n_joints
    sel = corner_knobs(c) if corners else np.ones(K, bool)
    keep = np.concatenate([np.arange(n_press), n_press + np.flatnonzero(sel), nf + np.arange(C)])
    Aeq, Aub = Aeq[:, keep], Aub[:, keep]
    nv, nf2 = len(keep), n_press + int(sel.sum())
    eye = sp.identity(nv, format="csc")
    caps = [] if corners else [eye[n_press:nf2]]
    A = sp.vstack([Aeq, -eye[:nf2], *caps, Aub], format="csc")
    b = np.concatenate([b_eq, np.zeros(nf2), np.full(nf2 - n_press if not corners else 0,
                                                     1.0 + 0.5 * OVER_TOL),
                        np.zeros(Aub.shape[0])])
    q = np.zeros(nv)
    q[nf2:] = 1.0
    s = clarabel.DefaultSettings()
    s.verbose, s.max_iter, s.max_threads, s.direct_solve_method = False, 60, 1, "qdldl"
    for key, value in settings.items():
        setattr(s, key, value)
    cones = [clarabel.ZeroConeT(Aeq.shape[0]),
             clarabel.NonnegativeConeT(A.shape[0] - Aeq.shape[0])]
    r = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, A, b, cones, s).solve()
    x = np.zeros(nf + C)
    xr = np.asarray(r.x)
    x[:n_press] = xr[:n_press]
    x[n_press + np.flatnonzero(sel)] = xr[n_press:nf2]
    return (*_figure(c, labels, A_full, b_eq, x, nf, K, C),
            f"{r.status}, {r.iterations} iterations, dual {r.obj_val_dual:.9g}")


def highs_lp(c, labels, **options):
    import highspy

    from legocp.highs import quiet_highs

    A_full, b_eq, Aeq, Aub, nf, K, C = _parts(c, labels)
    n_press, nv = 4 * c.n_joints, Aeq.shape[1]
    A = sp.vstack([Aeq, Aub], format="csc")
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = nv, A.shape[0]
    lp.col_cost_ = np.concatenate([np.zeros(nf), np.ones(C)])
    lp.col_lower_ = np.zeros(nv)
    up = np.full(nv, np.inf)
    up[n_press:nf] = 1.0 + 0.5 * OVER_TOL
    lp.col_upper_ = up
    lp.row_lower_ = np.concatenate([b_eq, np.full(Aub.shape[0], -np.inf)])
    lp.row_upper_ = np.concatenate([b_eq, np.zeros(Aub.shape[0])])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    h = quiet_highs(**options)
    h.passModel(lp)
    h.run()
    info = h.getInfo()
    x = np.asarray(h.getSolution().col_value)
    return (*_figure(c, labels, A_full, b_eq, x, nf, K, C),
            f"{h.modelStatusToString(h.getModelStatus())}, {info.ipm_iteration_count} ipm "
            f"and {info.simplex_iteration_count} simplex iterations")


def _now(c, labels, **settings):
    sol = solve_maximin(c, labels, settings=settings)
    return (sol is not None, None if sol is None else float(sol.u.max()),
            "None" if sol is None else sol.status)


#: Clarabel's stopping tolerances: its own (``tight``, the module's before) and loosened;
#: the figure is certified all the same (the measured forces' worst utilisation against
#: the Lagrange bound from the duals). ``loose6`` is the module's now.
LOOSE = {"tight": dict(tol_feas=1e-8, tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_ktratio=1e-6),
         "loose6": dict(tol_feas=1e-6, tol_gap_abs=1e-3, tol_gap_rel=1e-3, tol_ktratio=1e-3),
         "loose5": dict(tol_feas=1e-5, tol_gap_abs=2e-2, tol_gap_rel=2e-2, tol_ktratio=1e-2)}


VARIANTS = {
    "now": _now,
    "refine": lambda c, lab: clarabel_lp(c, lab, iterative_refinement_enable=True),
    "faer": lambda c, lab: clarabel_lp(c, lab, direct_solve_method="faer",
                                       iterative_refinement_enable=False),
    "corners": lambda c, lab: clarabel_lp(c, lab, corners=True,
                                          iterative_refinement_enable=False),
    "gap6": lambda c, lab: clarabel_lp(c, lab, iterative_refinement_enable=False,
                                       tol_gap_abs=1e-6, tol_gap_rel=1e-6),
    "gap5": lambda c, lab: clarabel_lp(c, lab, iterative_refinement_enable=False,
                                       tol_gap_abs=1e-5, tol_gap_rel=1e-5),
    **{name: (lambda c, lab, kw=kw: _now(c, lab, **kw)) for name, kw in LOOSE.items()},
    "ipx": lambda c, lab: highs_lp(c, lab, solver="ipm", run_crossover="off"),
    "simplex": lambda c, lab: highs_lp(c, lab, solver="simplex", simplex_strategy=1),
    "pdlp": lambda c, lab: highs_lp(c, lab, solver="pdlp"),
}


def main(argv=None) -> None:
    ap = parser(__doc__, data=False)
    ap.add_argument("--layouts", required=True, help="comma separated layout files")
    ap.add_argument("--variants", default="now,refine",
                    help=f"comma separated, from decide,decide-centred,decide-projected,"
                         f"{','.join(VARIANTS)} "
                         "(default: now,refine)")
    args = ap.parse_args(argv)
    for path in args.layouts.split(","):
        layout = read_layout(path)[0]
        c = contacts(layout, "table")
        labels = components(layout)[1].astype(np.int64)
        for name in args.variants.split(","):
            t0, w0 = time.process_time(), time.perf_counter()
            if name == "decide":
                r = analyze(layout, "table", method="ipm")
                stands, figure, msg = r.stable, None, r.method
            elif name in ("decide-centred", "decide-projected"):
                sol = solve_feasibility(c, labels, start=name.split("-")[1])
                stands = None if sol is None else bool(
                    (np.abs(sol.slack).sum(axis=1) <= SLACK_TOL).all()
                    and (sol.over <= OVER_TOL).all())
                figure, msg = None, "None" if sol is None else sol.status
            else:
                stands, figure, msg = VARIANTS[name](c, labels)
            print("\t".join(map(str, [Path(path).stem, c.n_bricks, name,
                                      round(time.process_time() - t0, 3),
                                      round(time.perf_counter() - w0, 3), stands, figure, msg,
                                      round(os.getloadavg()[0], 1)])), flush=True)


if __name__ == "__main__":
    main()
