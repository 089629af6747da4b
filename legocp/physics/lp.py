"""The force LP: assembled with numpy as one sparse matrix, solved by HiGHS.

Forces are in units of the knob capacity T and lever arms in stud cells (8 mm), so every
coefficient is of order one. Variables, in this order:

* ``press`` (4 per joint, >= 0): the upper brick pushing down on the lower one (or on the
  support) at the four corners of the joint's rectangle. Any pressure spread over the
  rectangle is a non-negative combination of its corners, so four points lose nothing.
* ``pull`` (1 per knob, in [0, 1]) and ``over`` (1 per knob, >= 0): the knob's clutch
  holding the upper brick down onto the lower one (a baseplate holding a bottom brick
  down), at the knob's centre; ``pull + over`` is the knob's force, ``over`` the part
  beyond its capacity.
* ``slack`` (3 per brick, free, as two non-negative parts): what is missing from the
  brick's equilibrium.
* ``u`` (1 per connected component): bounds every joint's utilisation in it.

Rows: per brick, vertical force and the two torques about horizontal axes through its
centre (gravity acts at the centre, so it appears in the force row only); per joint with
knobs, ``sum(pull + over) <= knobs * u``.

Only gravity loads the model, so horizontal forces and the torque about the vertical axis
balance with zero friction and drag: those three rows per brick are identically satisfied
and left out (exactly, not as an approximation).

The objective is lexicographic by weights: ``W_SLACK * |slack| + W_OVER * over + u +
EPS * pull``. Hence a layout that can stand gets zero slack and zero overload up to
``1 / W_SLACK`` and ``1 / W_OVER`` (the most that trading them for a lower ``u <= 1`` can
pay), well inside the tolerances :data:`SLACK_TOL` and :data:`OVER_TOL`; and ``u`` is then
the smallest possible worst utilisation over all force distributions (Luo et al. 2015's
maximin, margin ``1 - u``). The components' blocks share no rows or columns, so the one
LP is the per-component LPs side by side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..highs import quiet_highs
from . import csc
from .model import KNOB_CAPACITY_N, Contacts

__all__ = ["W_SLACK", "W_OVER", "EPS", "SLACK_TOL", "OVER_TOL", "ForceSolution", "solve_forces",
           "solve_feasibility", "assemble", "W_SLACK_FEAS", "brick_ordering",
           "infeasibility_bound", "measure_forces"]

#: Slack weight of the feasibility LP (:func:`solve_feasibility`): a brick out of
#: equilibrium by 1 T costs as much as 1000 T of overload; any weight > 0 decides
#: stability (the optimum is 0 exactly when the layout can stand), and a moderate one keeps
#: the interior point method well conditioned.
W_SLACK_FEAS = 1e3

W_SLACK = 1e6
W_OVER = 1e4
EPS = 1e-3
#: Equilibrium residual (in units of T, per brick, L1 over its three rows) below which a
#: brick counts as in equilibrium: 1e-5 T is about 10 micronewtons, 1/400 of a 1x1's weight.
SLACK_TOL = 1e-5
#: Overload (in units of T) below which a knob counts as within capacity.
OVER_TOL = 1e-3


@dataclass
class ForceSolution:
    """The LP's answer. ``press`` ``(J, 4)``, ``pull`` ``(K,)`` (the knob force, overload
    included), ``over`` ``(K,)``, ``slack`` ``(n, 3)`` and ``u`` ``(components,)`` are in
    units of T; ``objective`` is the LP's optimum; ``status`` HiGHS's message."""

    press: np.ndarray
    pull: np.ndarray
    over: np.ndarray
    slack: np.ndarray
    u: np.ndarray
    objective: float
    status: str


def assemble(c: Contacts, labels: np.ndarray, capacity: float = KNOB_CAPACITY_N):
    """The LP of :mod:`legocp.physics.lp` for contacts ``c``: ``(cost, A_eq, b_eq, A_ub,
    b_ub, bounds)`` in the form of ``scipy.optimize.linprog``, the matrices as
    :class:`legocp.physics.csc.CSC` (numpy only; ``.tocsc()`` gives scipy's). ``labels``
    is the component of each brick (0..C-1).

    Notes
    -----
    Built as one COO matrix from concatenated index arrays: no loop over bricks or knobs.
    """
    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    C = int(labels.max()) + 1 if n else 0
    # press: corners (x0,y0) (x1,y0) (x0,y1) (x1,y1) of every joint
    px = c.rect[:, [0, 1, 0, 1]].ravel()
    py = c.rect[:, [2, 2, 3, 3]].ravel()
    p_low = np.repeat(c.lower, 4)
    p_up = np.repeat(c.upper, 4)
    n_press = 4 * J
    # one "point force" list for press (sign +1 on the upper brick) and pull (sign -1)
    fx = np.concatenate([px, c.knob_x])
    fy = np.concatenate([py, c.knob_y])
    f_low = np.concatenate([p_low, c.lower[c.knob_joint]])
    f_up = np.concatenate([p_up, c.upper[c.knob_joint]])
    f_sign = np.concatenate([np.ones(n_press), -np.ones(K)])
    f_col = np.arange(n_press + K)
    rows, cols, vals = [], [], []

    def put(brick, col, sign, x, y):
        cx, cy = c.centre[brick, 0], c.centre[brick, 1]
        rows.append(np.concatenate([3 * brick, 3 * brick + 1, 3 * brick + 2]))
        cols.append(np.tile(col, 3))
        vals.append(np.concatenate([sign, sign * (y - cy), sign * (x - cx)]))

    put(f_up, f_col, f_sign, fx, fy)
    m = f_low >= 0
    put(f_low[m], f_col[m], -f_sign[m], fx[m], fy[m])
    # over: the same point forces as pull, in their own columns
    kcols = n_press + np.arange(K)
    over_cols = n_press + K + np.arange(K)
    A = csc.CSC.from_coo(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals),
                         (3 * n, n_press + K))
    A_over = A[:, kcols]
    s0 = n_press + 2 * K
    eye = csc.identity(3 * n)
    A_eq = csc.hstack([A, A_over, eye, -eye, csc.zeros(3 * n, C)])
    b_eq = np.zeros(3 * n)
    b_eq[0::3] = c.weight / capacity
    # joint capacity rows: sum of its knobs' pull + over <= knobs * u[component]
    with_knobs = np.flatnonzero(c.knobs > 0)
    row_of = np.full(J, -1, np.int64)
    row_of[with_knobs] = np.arange(len(with_knobs))
    kr = row_of[c.knob_joint]
    R = len(with_knobs)
    u_col = s0 + 6 * n + labels[c.upper[with_knobs]]
    A_ub = csc.CSC.from_coo(np.concatenate([kr, kr, np.arange(R)]),
                            np.concatenate([kcols, over_cols, u_col]),
                            np.concatenate([np.ones(2 * K), -c.knobs[with_knobs].astype(float)]),
                            (R, s0 + 6 * n + C))
    b_ub = np.zeros(R)
    cost = np.zeros(s0 + 6 * n + C)
    cost[kcols] = EPS / max(K, 1)
    cost[over_cols] = W_OVER
    cost[s0:s0 + 6 * n] = W_SLACK
    cost[s0 + 6 * n:] = 1.0
    upper = np.full(len(cost), np.inf)
    upper[kcols] = 1.0
    bounds = np.column_stack([np.zeros(len(cost)), upper])
    return cost, A_eq, b_eq, A_ub, b_ub, bounds


#: Above this many bricks :func:`solve_feasibility` orders the normal matrix by METIS's
#: nested dissection (:func:`brick_ordering`), below by SuperLU's own minimum degree. With
#: SuperLU nested dissection pays from BRICKS medium on (CPU s of the decision, load 11-12:
#: david medium 0.33 against 0.38, bunny medium 0.23 against 0.26, buddha high, 11,086
#: bricks, 5.5 against 13.2); at low the two are equal (0.02-0.03 s).
METIS_BRICKS = 1000


def measure_forces(c: Contacts, A_eq, b_eq: np.ndarray, x: np.ndarray):
    """``(forces, slack, stable)``: the press, pull and overload columns of ``x`` (the
    first ``4 J + 2 K`` of :func:`assemble`'s) as they are: press >= 0; each knob's force
    ``f = pull + over`` >= 0 split into ``min(f, 1)`` and the overload beyond; ``slack``
    ``(n, 3)`` what they leave unbalanced (``b_eq - A_eq x``); ``stable`` when every brick
    balances within :data:`SLACK_TOL` and no knob is past :data:`OVER_TOL`. Every verdict
    and figure is read from these, never from a solver's own claims."""
    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    n_press = 4 * J
    s0 = n_press + 2 * K
    x = np.maximum(np.asarray(x, dtype=float)[:s0], 0.0)
    f = x[n_press:n_press + K] + x[n_press + K:s0]
    x[n_press:n_press + K] = np.minimum(f, 1.0)
    x[n_press + K:s0] = f - x[n_press:n_press + K]
    A = A_eq if A_eq.shape[1] == s0 else A_eq[:, :s0]
    slack = (b_eq - A @ x).reshape(n, 3)
    stable = bool((np.abs(slack).sum(axis=1) <= SLACK_TOL).all()
                  and (x[n_press + K:s0] <= OVER_TOL).all())
    return x, slack, stable


def solve_forces(c: Contacts, labels: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                 time_limit: float | None = None,
                 iteration_limit: int | None = None,
                 stats: dict | None = None) -> ForceSolution | None:
    """Solve the force LP of ``c`` with HiGHS (dual simplex, through ``highspy``: it
    imports in 0.05 s, scipy.optimize in 0.3 to 1 s, which would dominate small analyses).

    Returns None when ``iteration_limit`` (simplex iterations) or ``time_limit`` (seconds,
    only when given) runs out first. ``stats`` (a dict), when given, gets HiGHS's simplex
    ``iterations`` and the matrix's ``nnz`` (the work done, for :mod:`legocp.budget`)."""
    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    cost, A_eq, b_eq, A_ub, b_ub, bounds = assemble(c, labels, capacity)
    x, fun, status = _highspy(cost, A_eq, b_eq, A_ub, b_ub, bounds, time_limit,
                              iteration_limit, stats)
    if x is None:
        return None
    n_press = 4 * J
    s0 = n_press + 2 * K
    over = x[n_press + K:s0]
    slack = (x[s0:s0 + 3 * n] - x[s0 + 3 * n:s0 + 6 * n]).reshape(n, 3)
    return ForceSolution(press=x[:n_press].reshape(J, 4), pull=x[n_press:n_press + K] + over,
                         over=over, slack=slack, u=x[s0 + 6 * n:], objective=fun,
                         status=status)


def solve_feasibility(c: Contacts, labels: np.ndarray, capacity: float = KNOB_CAPACITY_N,
                      time_limit: float | None = None, should_stop=None,
                      ordering: str = "size", early: bool = True,
                      max_iter: int = 200, stats: dict | None = None,
                      start: str = "centred") -> ForceSolution | None:
    """Stage one of the analysis: ``min W_SLACK_FEAS * |slack| + over``
    with every knob's pull in ``[0, T]`` and no worst-utilisation variable ``u``, by the
    interior point method of :mod:`legocp.physics.ipm` (``max_iter`` iterations at most;
    ``time_limit`` seconds only when given).

    Its optimum is 0 exactly when the layout can stand, so it decides stability; its force
    distribution is *one* equilibrium, near the centre of the optimal set (pulls mid-range),
    so its utilisations say nothing about the margin: :func:`legocp.physics.analyze`
    reports them as not measured; :mod:`legocp.physics.maximin` finds the least worst one.
    ``slack`` is measured from the returned press and pull themselves
    (:func:`measure_forces`), so a "stable" verdict never rests on the solver's
    tolerances. ``u`` is NaN.

    An "unstable" verdict rests on a certificate measured from the duals ``y`` (Farkas'
    lemma, :func:`infeasibility_bound`): a positive bound proves that no force
    distribution balances every brick within :data:`SLACK_TOL` with every knob within
    ``1 + OVER_TOL`` of its capacity, whatever the solver's tolerances; the returned forces
    (then near optimal: the iterate's objective within 1e-3 of the dual objective, or the
    dual objective stalled) name the failing bricks and joints. Without a certificate, an
    unconverged run returns None; a converged run whose measured forces fail is reported
    unstable (the optimum is past the tolerances up to the gap 1e-6).

    ``ordering`` is the elimination order of the normal matrix: ``"metis"`` (nested
    dissection of the brick graph, :func:`brick_ordering`), ``"auto"`` (SuperLU's minimum
    degree) or ``"size"``: METIS above :data:`METIS_BRICKS` bricks, minimum degree up to
    them. ``start`` is the interior point's starting point
    (:data:`legocp.physics.ipm.STARTS`). With ``early``, the method stops at the first
    iterate whose measured forces already balance every brick within :data:`SLACK_TOL`
    with no knob past its capacity (stable, measured exactly as the final answer is;
    typically a few iterations before the tolerances), or whose duals certify "unstable"
    with the forces near optimal.

    Returns None when the iterations (or the time) run out or the method neither converges
    nor certifies.
    """
    from .ipm import interior_point  # imports scipy.sparse and its SuperLU

    n, J, K = c.n_bricks, c.n_joints, len(c.knob_joint)
    cost, A_eq, b_eq, _, _, bounds = assemble(c, labels, capacity)
    C = int(labels.max()) + 1 if n else 0
    nc = A_eq.shape[1] - C
    A_eq = A_eq[:, :nc].tocsr()
    cost = cost[:nc].copy()
    n_press = 4 * J
    s0 = n_press + 2 * K
    # no cost on the pulls: with any (1e-3 per knob, or the maximin LP's EPS / K) the
    # method stalls on thousands of knobs (the primal residual grows past the tolerances);
    # without, it converges in 13-25 iterations, but its pulls sit near the middle of
    # their range, so the distribution's utilisations mean nothing and are not reported
    cost[n_press:n_press + K] = 0.0
    cost[n_press + K:s0] = 1.0
    cost[s0:] = W_SLACK_FEAS
    A_forces = A_eq[:, :s0].tocsr()
    A_forces_t = A_forces.T.tocsr()
    height = _height_potential(c)

    def measure(x):
        xm, slack, stable = measure_forces(c, A_forces, b_eq, x)
        return xm, slack, stable

    state = dict(bound=-np.inf, dual=np.nan)
    if ordering == "size":
        ordering = "metis" if n > METIS_BRICKS else "auto"
    order = brick_ordering(c) if ordering == "metis" else None

    def judge(x, y):
        xm, slack, stable = measure(x)
        if stable:
            return True
        bound, dual = infeasibility_bound(A_forces_t, b_eq, y, n_press, height)
        state["bound"] = max(state["bound"], bound)
        if bound <= 0:
            return False
        # certified unstable; stop once the iterate is near optimal: its objective within
        # 1e-3 of the dual one, or the dual objective no longer moving (the method's own
        # test asks 1e-6 and a primal residual below 1e-6, which stalls near 3e-6 to 2e-5
        # on such layouts; the slack columns absorb it, and the measured forces are what
        # is reported)
        pobj = float(np.multiply(cost, x).sum())  # no BLAS dot: see ipm._dot
        stalled = abs(dual - state["dual"]) <= 1e-7 * (1.0 + abs(dual))
        state["dual"] = dual
        return stalled or abs(pobj - dual) <= 1e-3 * (1.0 + abs(pobj))

    def project(x, k):
        """The interior point method's projected point (slacks 0; round ``k``): stable as
        measured (True), or put back within the bounds (press >= 0, each knob's force
        within [0, 1]) with the clipped columns to hold for another projection, or False
        when the rounds stopped paying."""
        xm, slack, stable = measure(x)
        if stable:
            return True
        # round 0, the plain projection, balances but crosses the bounds; after the first
        # clipping the worst imbalance must be below 0.01 T and each further round must
        # cut it tenfold, else the next iteration is the cheaper way (kitten high: 3e-3,
        # 6e-5, 2e-6, stable a factorisation early; from 0.5-1.6 T the rounds crawled)
        worst = float(np.abs(slack).sum(axis=1).max(initial=0.0))
        last, state["proj"] = state.get("proj"), worst
        if (k == 1 and worst > 0.01) or (k >= 2 and worst > 0.1 * last):
            return False
        f = x[n_press:n_press + K] + x[n_press + K:s0]
        if k == 0 and (f.max(initial=0.0) > 1.1 or x[:n_press].min(initial=0.0) < -0.1):
            # the plain projection crossed the bounds by more than 0.1 T: the clipped
            # rounds did not recover from that in the runs measured (0.36-0.63 T over)
            return False
        x2 = x.copy()
        x2[:n_press] = xm[:n_press]
        x2[n_press:n_press + K] = np.clip(f, 0.0, 1.0)
        x2[n_press + K:s0] = 0.0
        hold = np.zeros(len(x), bool)
        hold[:n_press] = x[:n_press] < 0
        out = (f > 1.0) | (f < 0.0)
        hold[n_press:n_press + K] = out
        hold[n_press + K:s0] = out
        return x2, hold

    # the overload columns repeat the pulls, the negative slacks the positive ones (up to
    # sign): the normal matrix is formed from the others only
    twins = np.arange(nc)
    twins[n_press + K:s0] -= K
    twins[s0 + 3 * n:s0 + 6 * n] -= 3 * n
    # gap 1e-6 relative: ample to tell an optimum of 0 from one past the tolerances, and
    # reached before rounding error grows (the primal residual rises again after it)
    r = interior_point(cost, A_eq, b_eq, bounds[:nc, 1], tol=1e-6, primal_tol=1e-6,
                       max_iter=max_iter, time_limit=time_limit, should_stop=should_stop,
                       ordering=order, certify=judge if early else None, twins=twins,
                       accept=project if early else None, movable=np.arange(nc) < s0,
                       start=start)
    if stats is not None:  # the work done, whatever the answer (legocp.budget)
        stats.update(iterations=int(r.iterations))
    if r.timed_out and not state["bound"] > 0:
        return None
    x, slack, stable = measure(r.x)
    proved = not stable and state["bound"] > 0
    if not early and not stable:
        proved = infeasibility_bound(A_forces_t, b_eq, r.y, n_press, height)[0] > 0
    if not r.converged and not stable and not proved:
        return None
    how = ("" if r.converged else " (stable before convergence)" if stable and r.certified
           else " (not converged)")
    if proved:
        how += f", unstable certified (bound {state['bound']:.3g})"
    over = x[n_press + K:s0]
    return ForceSolution(press=x[:n_press].reshape(J, 4), pull=x[n_press:n_press + K] + over,
                         over=over, slack=slack, u=np.full(C, np.nan), objective=r.objective,
                         status=f"interior point, {r.iterations} iterations{how}")


def _height_potential(c: Contacts) -> np.ndarray:
    """``(3 n,)``: each brick's layer above the support (1 for the lowest) on its force
    row, 0 on its torque rows. Every press column of the force LP has exactly 1 against it
    (the upper brick one layer above the lower one, or the lowest layer above the support)
    and every pull column -1: the direction :func:`infeasibility_bound` moves the duals
    along to make them exactly dual feasible."""
    n = c.n_bricks
    h = np.zeros(3 * n)
    if not n:
        return h
    if c.layer is not None:
        h[0::3] = np.asarray(c.layer, dtype=float) + 1.0
        return h
    # no layers given: propagate them along the joints (one layer per pass); a part that
    # touches no support gets an arbitrary offset (only differences matter there)
    z = np.full(n, np.nan)
    z[c.upper[c.lower < 0]] = 1.0
    lo = c.lower >= 0
    lower, upper = c.lower[lo], c.upper[lo]
    for _ in range(2 * n + 1):
        up = np.isfinite(z[lower]) & ~np.isfinite(z[upper])
        down = ~np.isfinite(z[lower]) & np.isfinite(z[upper])
        if up.any() or down.any():
            z[upper[up]] = z[lower[up]] + 1.0
            z[lower[down]] = z[upper[down]] - 1.0
        elif np.isnan(z).any():
            z[np.flatnonzero(np.isnan(z))[0]] = 0.0
        else:
            break
    h[0::3] = z
    return h


def infeasibility_bound(A_forces_t, b: np.ndarray, y: np.ndarray,
                        n_press: int, height: np.ndarray) -> tuple[float, float]:
    """``(bound, dual)`` from equality duals ``y`` of the feasibility LP.

    ``bound > 0`` proves (Farkas' lemma) that no forces (press >= 0, knob forces in
    ``[0, 1 + OVER_TOL]``) balance every brick within :data:`SLACK_TOL` (L1 per brick):
    for any such forces ``A x = b - s``, so ``y' b = y' A x + y' s`` where ``y' A x <= (1 +
    OVER_TOL) sum(max(a_k y', 0))`` over the knob columns once ``a_j y' <= 0`` on every
    press column, and ``y' s <= SLACK_TOL sum over bricks of max |y'|``. ``y' = y - delta
    h`` with ``h`` the height potential (:func:`_height_potential`: ``a_j h = 1`` on every
    press column) and ``delta`` the largest violation, so the press condition holds
    exactly, whatever the solver's accuracy. ``dual`` is ``b y - sum(max(a_k y, 0))``, the
    LP's dual objective at ``y`` (near the optimum; not a proof of anything).

    ``A_forces_t`` is the transpose of the press and knob columns (press first, then pull,
    then overload: overload columns equal the pull ones and are skipped).
    """
    ay = A_forces_t @ y
    K = (len(ay) - n_press) // 2
    by = float(np.multiply(b, y).sum())  # no BLAS dot: see legocp.physics.ipm._dot
    dual = by - float(np.maximum(ay[n_press:n_press + K], 0.0).sum())
    delta = max(float(ay[:n_press].max(initial=0.0)), 0.0)
    if delta > 0:
        # with margin for the rounding of this product (entries of A are lever arms of a
        # few cells: its rounding is below 1e-12 of the largest |y|)
        delta = delta * (1 + 1e-9) + 1e-12 * (1.0 + float(np.abs(y).max(initial=0.0)))
        y = y - delta * height
        ay = A_forces_t @ y
        if ay[:n_press].max(initial=0.0) > 0:  # pragma: no cover - rounding
            return -np.inf, dual
    yb = np.abs(y).reshape(-1, 3).max(axis=1)
    bound = (float(np.multiply(b, y).sum()) - SLACK_TOL * float(yb.sum())
             - (1.0 + OVER_TOL) * float(np.maximum(ay[n_press:n_press + K], 0.0).sum()))
    return bound, dual


def brick_ordering(c: Contacts) -> np.ndarray | None:
    """The elimination order of the force LP's normal matrix: METIS's nested dissection
    (``pymetis``) of the brick graph (bricks joined when they touch), each brick's three
    equilibrium rows kept together. The normal matrix couples exactly the rows of touching
    bricks, so ordering the 3x3 blocks orders it, on a graph a ninth of the size (0.07 s at
    11,000 bricks; the Cholesky factor has 3 times fewer nonzeros than with minimum degree
    on the rows). None without pymetis or for tiny layouts (the back end's own order).

    >>> from legocp.layout import Layout
    >>> from legocp.physics.model import contacts
    >>> lay = Layout.from_bricks((2, 1, 3), [[0, 0, 0, 2, 1], [0, 0, 1, 2, 1], [0, 0, 2, 2, 1]])
    >>> sorted(brick_ordering(contacts(lay)).tolist()) == list(range(9))
    True
    """
    n = c.n_bricks
    if n < 3:
        return None if n == 0 else np.arange(3 * n)
    try:
        import pymetis
    except ImportError:  # pragma: no cover - pymetis is a dependency
        return None
    import scipy.sparse as sp  # only on the interior point's route, which imports it anyway

    m = c.lower >= 0
    G = sp.coo_matrix((np.ones(int(m.sum())), (c.lower[m], c.upper[m])), shape=(n, n)).tocsr()
    G = (G + G.T).tocsr()
    G.setdiag(0)
    G.eliminate_zeros()
    G.sort_indices()
    if hasattr(pymetis, "CSRAdjacency"):
        perm, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(G.indptr.astype(np.int64),
                                                                 G.indices.astype(np.int64)))
    else:  # pragma: no cover - pymetis before 2025
        perm, _ = pymetis.nested_dissection(xadj=G.indptr, adjncy=G.indices)
    perm = np.asarray(perm, dtype=np.int64)
    return (3 * perm[:, None] + np.arange(3)).ravel()


def _highspy(cost, A_eq, b_eq, A_ub, b_ub, bounds, time_limit, iteration_limit,
             stats=None):
    """``(x, objective, status)`` from HiGHS's own Python interface; x None when a limit
    ran out."""
    import highspy

    A = csc.vstack([A_eq, A_ub])
    # dual simplex, as linprog's highs-ds
    h = quiet_highs(solver="simplex", simplex_strategy=1)
    if time_limit is not None:
        h.setOptionValue("time_limit", float(max(time_limit, 1e-3)))
    if iteration_limit is not None:
        h.setOptionValue("simplex_iteration_limit", int(iteration_limit))
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_cost_ = cost
    lp.col_lower_, lp.col_upper_ = bounds[:, 0], bounds[:, 1]
    lp.row_lower_ = np.concatenate([b_eq, np.full(len(b_ub), -np.inf)])
    lp.row_upper_ = np.concatenate([b_eq, b_ub])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr
    lp.a_matrix_.index_ = A.indices
    lp.a_matrix_.value_ = A.data
    h.passModel(lp)
    h.run()
    if stats is not None:
        stats.update(iterations=int(h.getInfo().simplex_iteration_count),
                     nnz=int(len(A.data)))
    status = h.getModelStatus()
    text = h.modelStatusToString(status)
    if status != highspy.HighsModelStatus.kOptimal:
        if status in (highspy.HighsModelStatus.kTimeLimit,
                      highspy.HighsModelStatus.kIterationLimit):
            return None, float("nan"), text
        raise RuntimeError(f"the force LP failed: {text}")  # pragma: no cover
    x = np.asarray(h.getSolution().col_value)
    return x, float(h.getInfo().objective_function_value), text
