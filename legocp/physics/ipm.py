"""A primal-dual interior point method for the force LP, on the normal equations.

Why not HiGHS's simplex: the force LP is highly degenerate (a pressure can move between a
joint's four corners at no cost), and dual simplex needs about ten iterations per brick,
each costing time linear in the size: cubic overall (0.35 s at 300 bricks, about 100 s at
2,700). HiGHS's interior point code (IPX) solves its linear systems by preconditioned
conjugate gradients, which converge slowly here (22 s at 2,700 bricks). But the
equilibrium rows couple only bricks that touch, so the normal matrix ``A D A^T`` (three
rows per brick) is as sparse as the attachment graph, and Mehrotra's predictor-corrector
needs 10-30 factorisations of it whatever the size.

How it is factorised (:class:`NormalSolver`): the pattern of ``A D A^T`` is the same in
every iteration, so its fill-reducing ordering is computed once per LP (for the force LP
above a few thousand bricks, nested dissection of the brick graph,
:func:`legocp.physics.lp.brick_ordering`; else SuperLU's minimum degree) and each
iteration factorises numerically: SuperLU (scipy, BSD), in symmetric mode without
pivoting (the matrix is symmetric positive definite), on one thread. CHOLMOD's supernodal
Cholesky (through cvxopt) was 2-2.5 times faster at 11,000-25,000 bricks, but cvxopt is
GPL; a library interior point method (Clarabel, HiGHS's IPX and HiPO) factorises the
whole KKT system instead of the normal matrix, and was slower still (the comparison is in
:mod:`legocp.physics`).

The problem solved is ``min c x`` subject to ``A x = b``, ``0 <= x``, ``x[i] <= upper[i]``
where ``upper`` is finite. The result is an approximate optimum (relative residuals and
gap below ``tol``), or, with ``certify``, the first iterate the caller's own measurement
accepts; :func:`legocp.physics.lp.solve_feasibility` measures what the answer means
(equilibrium residuals, overloads) from ``x`` itself, so nothing rests on the solver's
own claims.

Examples
--------
>>> import numpy as np, scipy.sparse as sp
>>> A = sp.csr_matrix(np.array([[1.0, 1.0, 1.0]]))
>>> r = interior_point(np.array([1.0, 2.0, 0.0]), A, np.array([2.0]),
...                    np.array([np.inf, np.inf, 1.5]))
>>> r.x.round(6).tolist(), r.converged
([0.5, 0.0, 1.5], True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

__all__ = ["IPMResult", "interior_point", "Interrupted", "NormalSolver"]

#: The starting points of :func:`interior_point` (see its ``start``).
STARTS = ("centred", "ones", "projected")

#: How close to a bound the ``"projected"`` start may come: this share of the centred
#: start's distance (0.1 and 0.01 took 18 and 19 iterations on armadillo high).
PROJECTED_FLOOR = 0.1

#: Rounds of :func:`interior_point`'s projection (``accept``) per iteration: project,
#: clip to the caller's bounds, hold the clipped, project again.
PROJECTION_ROUNDS = 6


class Interrupted(Exception):
    """The ``should_stop`` callback asked the solver to stop."""


@dataclass
class IPMResult:
    """``x`` the primal point, ``y`` the equality duals, ``objective`` ``c x``,
    ``iterations``, ``converged`` (residuals and gap within tolerance), ``certified``
    (stopped because ``certify`` accepted ``x``), ``timed_out``, and ``seconds``: where the
    time went (``order``, ``form``, ``factor``, ``solve``, ``total``)."""

    x: np.ndarray
    y: np.ndarray
    objective: float
    iterations: int
    converged: bool
    timed_out: bool
    certified: bool = False
    backend: str = ""
    seconds: dict = field(default_factory=dict)


class NormalSolver:
    """Solves ``(A diag(theta) A^T + delta I) v = r`` for a fixed ``A`` and changing
    ``theta``: the pattern, its ordering and the symbolic factorisation once, then one
    numeric factorisation per :meth:`factor`.

    ``A`` is ``(m, n)`` CSR with its rows already in the elimination order wanted (the
    caller permutes them), unless ``ordered`` is False: then SuperLU orders (minimum degree
    on ``A + A^T``, every factorisation).

    >>> import numpy as np, scipy.sparse as sp
    >>> A = sp.csr_matrix(np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0]]))
    >>> ns = NormalSolver(A)
    >>> ns.factor(np.array([1.0, 1.0, 1.0]))
    >>> (ns.solve(np.array([5.0, 2.0])).round(6) + 0.0).tolist()   # [[5, 2], [2, 2]] v = r
    [1.0, 0.0]
    """

    def __init__(self, A: sp.csr_matrix, ordered: bool = True,
                 twins: np.ndarray | None = None):
        self.A = A
        self.At = A.T.tocsr()
        self.m = m = A.shape[0]
        # twins: column j equals column twins[j] up to sign, so both add the same
        # a a^T to the matrix: it is formed from the distinct columns only, their theta
        # summed (the force LP's overloads repeat its pulls and its negative slacks the
        # positive ones: a third fewer columns, kitten medium 52,741 -> 33,950)
        self._tw = None
        self.Af = A
        if twins is not None:
            twins = np.asarray(twins, dtype=np.int64)
            reps = np.flatnonzero(twins == np.arange(len(twins)))
            where = np.full(len(twins), -1, np.int64)
            where[reps] = np.arange(len(reps))
            self._tw = where[twins]
            if (self._tw < 0).any():
                raise ValueError("twins must point at columns that are their own twin")
            self._nr = len(reps)
            self.Af = self.At[reps].T.tocsr()
        # the structural pattern: |A| |A|^T has no cancellations, A D A^T may have some
        # (a brick's force and torque rows at a symmetric start), which scipy would drop
        absA = abs(self.Af)
        P = (absA @ absA.T).tocsr()
        P.sort_indices()
        self.indptr, self.indices = P.indptr, P.indices
        rows = np.repeat(np.arange(m), np.diff(P.indptr))
        self.keys = rows.astype(np.int64) * m + P.indices
        # CSR upper triangle, row-major = CSC lower triangle, column-major
        self.upper = np.flatnonzero(P.indices >= rows)
        self.diag = np.flatnonzero(P.indices == rows)
        self.lower_diag = np.searchsorted(self.upper, self.diag)
        self.backend = "superlu"
        self._lu = self._M = self._scaled = None
        self.form_seconds = 0.0  # of factor(): forming A diag(theta) A^T
        self._permc = "NATURAL" if ordered else "MMD_AT_PLUS_A"

    def values(self, theta: np.ndarray) -> np.ndarray:
        """The entries of ``A diag(theta) A^T`` on the fixed pattern (CSR order)."""
        if self._tw is not None:
            theta = np.bincount(self._tw, weights=theta, minlength=self._nr)
        if self._scaled is None:
            self._scaled = self.Af.copy()  # its data rewritten in place from then on
            self._Aft = self.At if self._tw is None else self.Af.T.tocsr()
        np.multiply(self.Af.data, theta[self.Af.indices], out=self._scaled.data)
        M = (self._scaled @ self._Aft).tocsr()
        M.sort_indices()
        if M.nnz == len(self.keys):  # no cancellation: the same pattern
            return M.data
        rows = np.repeat(np.arange(self.m), np.diff(M.indptr))
        out = np.zeros(len(self.keys))
        out[np.searchsorted(self.keys, rows.astype(np.int64) * self.m + M.indices)] = M.data
        return out

    def factor(self, theta: np.ndarray, rel_delta: float = 1e-12) -> None:
        """Factorise ``A diag(theta) A^T + E``, ``E`` diagonal: ``rel_delta`` times each
        row's own diagonal entry. :meth:`solve` refines against the matrix without ``E``,
        so the regularisation costs accuracy only in directions where the matrix is
        singular anyway. Why per row: late iterations spread the diagonal over 20 orders
        of magnitude; one ``delta`` relative to the largest entry swamped the rows of
        bricks whose columns all sit at their bounds, and the primal residual stalled at
        5e-3 (armadillo high, 13,040 bricks, stable: never measurably so in 60
        iterations)."""
        t0 = time.perf_counter()
        vals = self.values(theta)
        self.form_seconds += time.perf_counter() - t0
        self._M = sp.csr_matrix((vals, self.indices, self.indptr), shape=(self.m, self.m))
        diag = vals[self.diag]
        tiny = 1e-300 + 1e-30 * float(diag.max(initial=0.0))
        # a row without any weight (every column at theta 0) gets 1: its solution is then
        # 0, as it should be, instead of a breakdown
        reg = np.where(diag > 0, rel_delta * diag, 1.0) + tiny
        M = self._M + sp.diags(reg, format="csr")
        self._lu = sla.splu(M.tocsc(), permc_spec=self._permc, diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True))

    def _solve1(self, r: np.ndarray) -> np.ndarray:
        return self._lu.solve(r)

    def solve(self, r: np.ndarray, refine: int = 2, rtol: float = 1e-10) -> np.ndarray:
        """``M^-1 r`` with up to ``refine`` steps of iterative refinement: late iterations
        make ``M`` ill-conditioned and the plain solve's error would show up as a growing
        primal residual. A step is taken only while the residual is above ``rtol`` times
        ``r`` (max norms; an error of 1e-10 is far below the primal tolerance, 1e-6 to
        1e-7): early iterations are well conditioned, one solve is accurate there, and a
        step costs a solve (the previous code always took two: kitten medium, 1,513 bricks,
        24 solves in 5 iterations, now 12)."""
        v = self._solve1(r)
        scale = rtol * float(np.abs(r).max(initial=0.0))
        for _ in range(refine):
            res = r - self._M @ v
            if float(np.abs(res).max(initial=0.0)) <= scale:
                break
            v += self._solve1(res)
        return v


def interior_point(c: np.ndarray, A: sp.spmatrix, b: np.ndarray, upper: np.ndarray,
                   tol: float = 1e-9, primal_tol: float = 1e-7, max_iter: int = 100,
                   time_limit: float | None = None, should_stop=None,
                   ordering: np.ndarray | None = None, certify=None,
                   trace: list | None = None,
                   start: str = "centred", twins: np.ndarray | None = None,
                   accept=None, movable: np.ndarray | None = None) -> IPMResult:
    """Mehrotra's predictor-corrector on ``min c x, A x = b, 0 <= x <= upper``.

    Parameters
    ----------
    c, b : ndarray
    A : sparse matrix, ``(m, n)``, full row rank
    upper : ndarray, ``(n,)``; ``inf`` where unbounded
    tol : float
        Relative dual residual and relative gap to stop at.
    primal_tol : float
        Relative primal residual to stop at.
    time_limit : float, optional
        Seconds; past them the current point is returned with ``timed_out``.
    should_stop : callable, optional
        Called once an iteration; when it returns True, :class:`Interrupted` is raised
        (signal handlers run between iterations, so Ctrl-C stops within one of them).
    ordering : ndarray, optional
        ``(m,)``, a permutation of the rows: the elimination order of the normal matrix
        (fill-reducing: nested dissection of the structure's graph). Default: the
        SuperLU's minimum degree.
    certify : callable, optional
        ``certify(x, y) -> bool``, asked once an iteration before the factorisation, with
        the current primal point and equality duals: True stops with ``certified`` (the
        caller has measured that ``x`` or ``y`` already answers its question; the solver
        claims nothing about them).
    trace : list, optional
        When given, one dict per iteration is appended (residuals, ``mu``, objectives,
        step lengths): for profiling and tests.
    start : str
        The starting point: ``"centred"`` or ``"ones"`` (see the code's comment), or
        ``"projected"``: the centred one moved onto ``A x = b`` by one weighted projection
        (one more factorisation), kept inside the bounds; not the default: measured on
        one high layout only (armadillo high, 18 iterations instead of 24).
    twins : ndarray, optional
        ``(n,)``: column ``j`` of ``A`` equals column ``twins[j]`` up to sign (which is
        its own twin); see :class:`NormalSolver`. Only the normal matrix's forming uses it.
    accept, movable : callable and ndarray, optional
        ``accept(x, k)`` is asked once an iteration, after the factorisation, with the
        projection of the current ``x`` onto ``A x = b`` that moves only the columns
        where ``movable`` ``(n,) bool`` is True (the others set to 0), weighted by the
        iteration's ``theta``: True stops with ``certified`` and that point as ``x``;
        False goes on; a pair ``(x2, hold)`` (the point put back within the caller's
        bounds, and the columns it clipped) is projected again from ``x2`` with the held
        columns fixed (``k`` counts the rounds), up to :data:`PROJECTION_ROUNDS` times.
        For the force LP: the
        forces moved to balance every brick with the slacks at 0, a stable verdict one
        factorisation or more before the iterate itself is one.
    """
    if start not in STARTS:
        raise ValueError(f"unknown start {start!r}; choose from {list(STARTS)}")
    t0 = time.perf_counter()
    secs = dict(order=0.0, form=0.0, factor=0.0, solve=0.0)
    A = sp.csr_matrix(A, dtype=float)
    m, n = A.shape
    b = np.asarray(b, dtype=float)
    if n == 0:  # nothing to choose (an empty layout): feasible exactly when b is 0
        return IPMResult(x=np.zeros(0), y=np.zeros(m), objective=0.0, iterations=0,
                         converged=not np.any(b), timed_out=False, backend="superlu")
    if ordering is not None:
        ordering = np.asarray(ordering, dtype=np.int64)
        A, b = A[ordering], b[ordering]
    ns = NormalSolver(A, ordered=ordering is not None, twins=twins)
    At = ns.At
    secs["order"] = time.perf_counter() - t0
    U = np.flatnonzero(np.isfinite(upper))
    u = upper[U]
    # start: bounded variables at the middle of their range, the reduced costs z near c
    # (a start with z = 1 against costs of 1000 crawls: tiny steps), and the unbounded
    # variables at 1 ("ones") or at 1 / z ("centred": every product x z at 1, so a slack
    # of cost 1000 starts at 1e-3; 5-6 iterations instead of 8-10 on BRICKS medium)
    x = np.ones(n)
    x[U] = 0.5 * u
    w = u - x[U]
    z = np.maximum(c, 0.0) + 1.0
    s = np.maximum(-c[U], 0.0) + 1.0
    y = np.zeros(m)
    if start in ("centred", "projected"):
        unbounded = np.ones(n, bool)
        unbounded[U] = False
        x[unbounded] = 1.0 / z[unbounded]
    if start == "projected":
        # the centred start moved once onto A x = b (weighted by its own theta: one more
        # factorisation), kept at least PROJECTED_FLOOR of the centred point from every
        # bound: armadillo high (13,319 bricks) decided in 18 iterations instead of 24
        theta0 = x / z
        theta0[U] = 1.0 / (z[U] / x[U] + s / w)
        t1 = time.perf_counter()
        ns.factor(theta0)
        secs["factor"] += time.perf_counter() - t1
        xp = x + theta0 * (At @ ns.solve(b - A @ x))
        x = np.maximum(xp, PROJECTED_FLOOR * x)
        x[U] = np.minimum(x[U], u - PROJECTED_FLOOR * w)
        w = u - x[U]
    bn, cn = 1.0 + np.abs(b).max(initial=0.0), 1.0 + np.abs(c).max(initial=0.0)
    converged = timed_out = certified = False
    it = 0
    for it in range(1, max_iter + 1):
        if should_stop is not None and should_stop():
            raise Interrupted
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            timed_out = True
            break
        rb = b - A @ x
        ru = u - x[U] - w
        rc = c - At @ y - z
        rc[U] += s
        mu = (_dot(x, z) + _dot(w, s)) / (n + len(U))
        pobj, dobj = _dot(c, x), _dot(b, y) - _dot(u, s)
        # the primal residual stalls near 1e-8 (the normal equations square the
        # condition number), hence its own looser tolerance; mu underflowing means stalled
        if (np.abs(rb).max(initial=0) <= primal_tol * bn
                and np.abs(ru).max(initial=0) <= primal_tol * bn
                and np.abs(rc).max(initial=0) <= tol * cn
                and abs(pobj - dobj) <= tol * (1.0 + abs(pobj))):
            converged = True
            break
        if trace is not None:
            trace.append(dict(it=it, rb=float(np.abs(rb).max(initial=0) / bn),
                              rc=float(np.abs(rc).max(initial=0) / cn), mu=float(mu),
                              pobj=float(pobj), dobj=float(dobj)))
        if certify is not None and certify(x, _unpermute(y, ordering)):
            certified = True
            break
        if mu < 1e-30:
            break
        d_inv = z / x
        d_inv[U] += s / w
        theta = 1.0 / d_inv
        t1 = time.perf_counter()
        ns.factor(theta)
        secs["factor"] += time.perf_counter() - t1
        if accept is not None:
            # the projection of x onto A x = b through the movable columns, weighted by
            # theta (one solve with the factor just made): near the end the iterate is
            # often a step or two from an accepted one, and this is one solve, not a
            # factorisation; accept() measures it (the solver claims nothing about it)
            t2 = time.perf_counter()
            xp = np.where(movable, x, 0.0)
            tp = np.where(movable, theta, 0.0)
            ok = False
            for k in range(PROJECTION_ROUNDS):
                v = ns.solve(b - A @ xp)
                xp += tp * (At @ v)
                got = accept(xp, k)
                if got is True or got is False:
                    ok = got
                    break
                # the caller's clipped point and the columns to hold: the imbalance the
                # clipping leaves is projected again with the same factor (not exactly,
                # the factor still counts the held columns; measured all the same)
                xp, hold = got
                xp = np.array(xp, dtype=float)
                tp[hold] = 0.0
            secs["solve"] += time.perf_counter() - t2
            if ok:
                x = xp
                certified = True
                break

        def direction(r_xz, r_ws):
            g = -rc + r_xz / x
            g[U] -= (r_ws - s * ru) / w
            t2 = time.perf_counter()
            dy = ns.solve(rb - A @ (theta * g))
            secs["solve"] += time.perf_counter() - t2
            dx = theta * (At @ dy + g)
            dz = (r_xz - z * dx) / x
            dw = ru - dx[U]
            ds = (r_ws - s * dw) / w
            return dx, dy, dz, dw, ds

        def step(v, dv):
            neg = dv < 0
            return min(1.0, float(np.min(-v[neg] / dv[neg]))) if neg.any() else 1.0

        dx, dy, dz, dw, ds = direction(-x * z, -w * s)
        ap = min(step(x, dx), step(w, dw))
        ad = min(step(z, dz), step(s, ds))
        mu_aff = (_dot(x + ap * dx, z + ad * dz) + _dot(w + ap * dw, s + ad * ds)) / (n + len(U))
        sigma = (mu_aff / mu) ** 3
        ap_aff, ad_aff = ap, ad
        dx, dy, dz, dw, ds = direction(sigma * mu - x * z - dx * dz,
                                       sigma * mu - w * s - dw * ds)
        ap = 0.995 * min(step(x, dx), step(w, dw))
        ad = 0.995 * min(step(z, dz), step(s, ds))
        if trace is not None:
            neg = dx < 0
            block = int(np.flatnonzero(neg)[np.argmin(-x[neg] / dx[neg])]) if neg.any() else -1
            trace[-1].update(ap=ap, ad=ad, sigma=float(sigma), block=block, ap_aff=ap_aff,
                             ad_aff=ad_aff)
        x += ap * dx
        w += ap * dw
        y += ad * dy
        z += ad * dz
        s += ad * ds
    y_out = _unpermute(y, ordering)
    secs["form"] = ns.form_seconds
    secs["factor"] -= ns.form_seconds
    secs["total"] = time.perf_counter() - t0
    return IPMResult(x=x, y=y_out, objective=_dot(c, x), iterations=it, converged=converged,
                     timed_out=timed_out, certified=certified, backend=ns.backend,
                     seconds=secs)


def _unpermute(y: np.ndarray, ordering: np.ndarray | None) -> np.ndarray:
    """``y`` (in the elimination order) back in the caller's row order."""
    if ordering is None:
        return y
    out = np.empty(len(y))
    out[ordering] = y
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """``a @ b`` without BLAS: numpy's multi-threaded ``ddot`` on vectors of 10^5-10^6
    entries wakes its threads for every call, which on a loaded 2-core machine cost twice
    the CPU time of the whole method (kitten medium: 1.1 s against 0.5 s)."""
    return float(np.multiply(a, b).sum())
