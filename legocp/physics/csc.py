"""Compressed sparse column matrices in numpy alone: what the force LPs of a small layout need.

``scipy.sparse`` costs about 0.1 CPU s to import (most of it its array API layer) and
``scipy.sparse.linalg`` another 0.08, more than the whole analysis of a few hundred bricks.
The LPs are assembled from COO triplets, stacked, sliced by columns and multiplied by
vectors, and Clarabel and HiGHS read the three CSC arrays directly; that is all this
module does. Only the interior point method of :mod:`legocp.physics.ipm` (SuperLU) needs
scipy's matrices: :meth:`CSC.tocsc` and :meth:`CSC.tocsr` convert, importing scipy then.

The layout of the arrays is scipy's: row indices sorted within each column, duplicates
summed, explicit zeros kept (so a solver that orders the matrix by its structure sees the
same structure as from ``scipy.sparse``).

>>> A = CSC.from_coo([0, 1, 1, 0], [0, 0, 0, 2], [1.0, 2.0, 3.0, 4.0], (2, 3))
>>> A.indptr.tolist(), A.indices.tolist(), A.data.tolist()
([0, 2, 2, 3], [0, 1, 0], [1.0, 5.0, 4.0])
>>> (A @ np.ones(3)).tolist(), A.rmatvec(np.ones(2)).tolist()
([5.0, 5.0], [6.0, 0.0, 4.0])
>>> hstack([A, identity(2)])[:, [0, 4]].toarray().tolist()
[[1.0, 0.0], [5.0, 1.0]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["CSC", "hstack", "vstack", "identity", "zeros"]


class CSC:
    """An ``(m, n)`` matrix as ``data``, ``indices`` (rows) and ``indptr`` (column starts).

    The attributes Clarabel reads from a ``scipy.sparse.csc_matrix`` (``shape``,
    ``indptr``, ``indices``, ``data``, ``has_canonical_format``) are here, so it takes
    one as it is."""

    format = "csc"
    has_canonical_format = True
    has_sorted_indices = True

    def __init__(self, data, indices, indptr, shape):
        self.data = np.asarray(data, dtype=float)
        self.indices = np.asarray(indices, dtype=np.int64)
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.shape = (int(shape[0]), int(shape[1]))

    @classmethod
    def from_coo(cls, rows, cols, vals, shape) -> CSC:
        """The matrix with ``vals`` at ``(rows, cols)``, duplicates summed."""
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        vals = np.asarray(vals, dtype=float)
        order = np.lexsort((rows, cols))
        rows, cols, vals = rows[order], cols[order], vals[order]
        if len(rows):
            first = np.ones(len(rows), bool)
            first[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
            starts = np.flatnonzero(first)
            vals = np.add.reduceat(vals, starts)
            rows, cols = rows[starts], cols[starts]
        indptr = np.zeros(int(shape[1]) + 1, np.int64)
        np.cumsum(np.bincount(cols, minlength=int(shape[1])), out=indptr[1:])
        return cls(vals, rows, indptr, shape)

    @property
    def nnz(self) -> int:
        return len(self.data)

    def column_of_entries(self) -> np.ndarray:
        """The column of every stored entry."""
        return np.repeat(np.arange(self.shape[1]), np.diff(self.indptr))

    def coo(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rows, cols, vals)`` of the stored entries."""
        return self.indices, self.column_of_entries(), self.data

    def __matmul__(self, x) -> np.ndarray:
        """``A @ x`` for a vector ``x``."""
        x = np.asarray(x, dtype=float)
        w = self.data * np.repeat(x, np.diff(self.indptr))
        return np.bincount(self.indices, weights=w, minlength=self.shape[0])

    def __neg__(self) -> CSC:
        return CSC(-self.data, self.indices, self.indptr, self.shape)

    def rmatvec(self, y) -> np.ndarray:
        """``A.T @ y`` for a vector ``y``."""
        w = self.data * np.asarray(y, dtype=float)[self.indices]
        return np.bincount(self.column_of_entries(), weights=w, minlength=self.shape[1])

    def __getitem__(self, key) -> CSC:
        """``A[:, cols]``: the columns ``cols`` (a slice or an index array), in that order."""
        rows, cols = key
        if not (isinstance(rows, slice) and rows == slice(None)):
            raise IndexError("only whole columns can be selected")
        cols = np.arange(self.shape[1])[cols]
        start, stop = self.indptr[cols], self.indptr[cols + 1]
        counts = stop - start
        indptr = np.zeros(len(cols) + 1, np.int64)
        np.cumsum(counts, out=indptr[1:])
        take = np.repeat(start - indptr[:-1], counts) + np.arange(indptr[-1])
        return CSC(self.data[take], self.indices[take], indptr, (self.shape[0], len(cols)))

    def toarray(self) -> np.ndarray:
        out = np.zeros(self.shape)
        np.add.at(out, (self.indices, self.column_of_entries()), self.data)
        return out

    def tocsc(self):
        """The same matrix as a ``scipy.sparse.csc_matrix`` (imports scipy.sparse)."""
        import scipy.sparse as sp

        return sp.csc_matrix((self.data, self.indices, self.indptr), shape=self.shape)

    def tocsr(self):
        """The same matrix as a ``scipy.sparse.csr_matrix`` (imports scipy.sparse)."""
        return self.tocsc().tocsr()


def hstack(blocks) -> CSC:
    """The blocks side by side (equal row counts)."""
    m = blocks[0].shape[0]
    data = np.concatenate([b.data for b in blocks])
    indices = np.concatenate([b.indices for b in blocks])
    offsets = np.cumsum([0] + [b.nnz for b in blocks])
    indptr = np.concatenate([[0]] + [b.indptr[1:] + o for b, o in zip(blocks, offsets)])
    return CSC(data, indices, indptr, (m, sum(b.shape[1] for b in blocks)))


def vstack(blocks) -> CSC:
    """The blocks one under another (equal column counts)."""
    n = blocks[0].shape[1]
    row0 = np.cumsum([0] + [b.shape[0] for b in blocks])
    parts = [b.coo() for b in blocks]
    return CSC.from_coo(np.concatenate([p[0] + r for p, r in zip(parts, row0)]),
                        np.concatenate([p[1] for p in parts]),
                        np.concatenate([p[2] for p in parts]), (int(row0[-1]), n))


def identity(n: int) -> CSC:
    return CSC(np.ones(n), np.arange(n), np.arange(n + 1), (n, n))


def zeros(m: int, n: int) -> CSC:
    return CSC(np.zeros(0), np.zeros(0, np.int64), np.zeros(n + 1, np.int64), (m, n))
