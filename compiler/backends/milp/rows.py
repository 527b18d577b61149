"""Sparse matrices by rows (CSR arrays), as HiGHS takes them: the MILP's and the time-bound LPs' rows.

The encoders build their rows as column -> coefficient dictionaries; HiGHS reads a matrix as the
three arrays of the compressed sparse row form (start, index, value). `Rows` is that form and the
few operations the compiler needs (stacking, scaling, one more entry per row), in numpy, so that the
default path (encode, time bounds, HiGHS) never imports a sparse-matrix library: `import
scipy.sparse` costs about 0.2 s at every start. `scipy()` gives the same matrix to the paths that need
scipy (cvxpy's solvers, the elastic model, explanations); `Rows.of` takes either form.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np


@dataclass(frozen=True, eq=False)
class Rows:
    indptr: np.ndarray  # row i's entries are indices[indptr[i]:indptr[i + 1]], in increasing column order
    indices: np.ndarray
    data: np.ndarray
    shape: tuple[int, int]

    @property
    def nnz(self) -> int:
        return int(self.indptr[-1])

    @staticmethod
    def of_dicts(rows: list[dict[int, float]], ncols: int) -> Rows:
        """The rows (column -> coefficient) as a matrix: each row's entries sorted by column."""
        lengths = [len(r) for r in rows]
        nnz = sum(lengths)
        index = np.int32 if max(nnz, ncols) < 2 ** 31 else np.int64
        indptr = np.zeros(len(rows) + 1, dtype=index)
        np.cumsum(lengths, out=indptr[1:])
        indices = np.fromiter(chain.from_iterable(rows), dtype=index, count=nnz)
        data = np.fromiter(chain.from_iterable(r.values() for r in rows), dtype=float, count=nnz)
        if nnz:  # sort within rows: by (row, column), one stable sort of all entries
            row_of = np.repeat(np.arange(len(rows)), lengths)
            order = np.lexsort((indices, row_of))
            indices, data = indices[order], data[order]
        return Rows(indptr, indices, data, (len(rows), ncols))

    @staticmethod
    def of(matrix) -> Rows:
        """A Rows as it is, or a scipy sparse matrix as Rows."""
        if isinstance(matrix, Rows):
            return matrix
        m = matrix.tocsr()
        m.sort_indices()
        return Rows(m.indptr, m.indices, m.data, m.shape)

    @staticmethod
    def empty(ncols: int) -> Rows:
        return Rows(np.zeros(1, dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0), (0, ncols))

    @staticmethod
    def stack(blocks: list[Rows], ncols: int | None = None) -> Rows:
        """The blocks' rows one after the other (`ncols`: the widest block's, unless given)."""
        ncols = max((b.shape[1] for b in blocks), default=0) if ncols is None else ncols
        if not blocks:
            return Rows.empty(ncols)
        starts, offset = [np.zeros(1, dtype=np.int64)], 0
        for b in blocks:
            starts.append(np.asarray(b.indptr[1:], dtype=np.int64) + offset)
            offset += b.nnz
        index = np.int32 if max(offset, ncols) < 2 ** 31 else np.int64
        indptr = np.concatenate(starts).astype(index)
        indices = np.concatenate([np.asarray(b.indices, dtype=index) for b in blocks])
        data = np.concatenate([np.asarray(b.data, dtype=float) for b in blocks])
        return Rows(indptr, indices, data, (len(indptr) - 1, ncols))

    def widened(self, ncols: int) -> Rows:
        """The same rows in a matrix of `ncols` columns (the new ones empty)."""
        return Rows(self.indptr, self.indices, self.data, (self.shape[0], ncols))

    def scaled(self, factor: float) -> Rows:
        return Rows(self.indptr, self.indices, factor * self.data, self.shape)

    def with_entry_per_row(self, cols, values, ncols: int) -> Rows:
        """Each row i with one more entry, (cols[i], values[i]), at its end (cols[i] past its other
        columns), in a matrix of `ncols` columns."""
        m = self.shape[0]
        indptr = np.asarray(self.indptr, dtype=np.int64) + np.arange(m + 1)
        last = indptr[1:] - 1
        kept = np.ones(int(indptr[-1]), dtype=bool)
        kept[last] = False
        indices = np.empty(int(indptr[-1]), dtype=np.int64)
        data = np.empty(int(indptr[-1]))
        indices[kept], data[kept] = self.indices, self.data
        indices[last], data[last] = cols, values
        index = np.int32 if max(len(indices), ncols) < 2 ** 31 else np.int64
        return Rows(indptr.astype(index), indices.astype(index), data, (m, ncols))

    def scipy(self):
        """The same matrix as a scipy CSR matrix (imports scipy.sparse)."""
        import scipy.sparse as sp
        return sp.csr_matrix((self.data, self.indices, self.indptr), shape=self.shape)
