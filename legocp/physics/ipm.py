"""A primal-dual interior point method for the force LP, on the normal equations.

Why not HiGHS's simplex: the force LP is highly degenerate (a pressure can move between a
joint's four corners at no cost), and dual simplex needs about ten iterations per brick,
each costing time linear in the size: cubic overall (0.35 s at 300 bricks, about 100 s at
2,700). HiGHS's interior point code (IPX) solves its linear systems by preconditioned
conjugate gradients, which converge slowly here (22 s at 2,700 bricks). But the
equilibrium rows couple only bricks that touch, so the normal matrix ``A D A^T`` (three
rows per brick) is as sparse as the attachment graph and its sparse LU factor (SuperLU,
minimum degree ordering on ``A + A^T``, no pivoting: the matrix is symmetric positive
definite) stays small: 0.07 s at 2,700 bricks. Mehrotra's predictor-corrector then needs
15-30 factorisations whatever the size.

The problem solved is ``min c x`` subject to ``A x = b``, ``0 <= x``, ``x[i] <= upper[i]``
where ``upper`` is finite. The result is an approximate optimum (relative residuals and
gap below ``tol``); :func:`legocp.physics.lp.solve_forces` measures what the answer means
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
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

__all__ = ["IPMResult", "interior_point", "Interrupted"]


class Interrupted(Exception):
    """The ``should_stop`` callback asked the solver to stop."""


@dataclass
class IPMResult:
    """``x`` the primal point, ``y`` the equality duals, ``objective`` ``c x``,
    ``iterations``, ``converged`` (residuals and gap within tolerance) and ``timed_out``."""

    x: np.ndarray
    y: np.ndarray
    objective: float
    iterations: int
    converged: bool
    timed_out: bool


def interior_point(c: np.ndarray, A: sp.spmatrix, b: np.ndarray, upper: np.ndarray,
                   tol: float = 1e-9, primal_tol: float = 1e-7, max_iter: int = 100, time_limit: float | None = None,
                   should_stop=None) -> IPMResult:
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
    """
    t0 = time.perf_counter()
    A = sp.csr_matrix(A, dtype=float)
    At = A.T.tocsr()
    m, n = A.shape
    U = np.flatnonzero(np.isfinite(upper))
    u = upper[U]
    # start: every variable at 1 (bounded ones at the middle of their range), the reduced
    # costs z near c (a start with z = 1 against costs of 1000 crawls: tiny steps)
    x = np.ones(n)
    x[U] = 0.5 * u
    w = u - x[U]
    z = np.maximum(c, 0.0) + 1.0
    s = np.maximum(-c[U], 0.0) + 1.0
    y = np.zeros(m)
    bn, cn = 1.0 + np.abs(b).max(initial=0.0), 1.0 + np.abs(c).max(initial=0.0)
    converged = timed_out = False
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
        mu = (x @ z + w @ s) / (n + len(U))
        pobj, dobj = c @ x, b @ y - u @ s
        # the primal residual stalls near 1e-8 (the normal equations square the
        # condition number), hence its own looser tolerance; mu underflowing means stalled
        if (np.abs(rb).max(initial=0) <= primal_tol * bn
                and np.abs(ru).max(initial=0) <= primal_tol * bn
                and np.abs(rc).max(initial=0) <= tol * cn
                and abs(pobj - dobj) <= tol * (1.0 + abs(pobj))):
            converged = True
            break
        if mu < 1e-30:
            break
        d_inv = z / x
        d_inv[U] += s / w
        theta = 1.0 / d_inv
        M = (A @ sp.diags(theta) @ At).tocsc()
        M = M + sp.identity(m, format="csc") * (1e-12 * M.diagonal().max(initial=1.0))
        lu = sla.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options=dict(SymmetricMode=True))

        def solve(rhs, lu=lu, M=M):
            # two steps of iterative refinement: late iterations make M ill-conditioned
            # and the plain solve's error would show up as a growing primal residual
            v = lu.solve(rhs)
            for _ in range(2):
                v += lu.solve(rhs - M @ v)
            return v

        def direction(r_xz, r_ws):
            g = -rc + r_xz / x
            g[U] -= (r_ws - s * ru) / w
            dy = solve(rb - A @ (theta * g))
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
        mu_aff = ((x + ap * dx) @ (z + ad * dz) + (w + ap * dw) @ (s + ad * ds)) / (n + len(U))
        sigma = (mu_aff / mu) ** 3
        dx, dy, dz, dw, ds = direction(sigma * mu - x * z - dx * dz,
                                       sigma * mu - w * s - dw * ds)
        ap = 0.995 * min(step(x, dx), step(w, dw))
        ad = 0.995 * min(step(z, dz), step(s, ds))
        x += ap * dx
        w += ap * dw
        y += ad * dy
        z += ad * dz
        s += ad * ds
    return IPMResult(x=x, y=y, objective=float(c @ x), iterations=it, converged=converged,
                     timed_out=timed_out)
