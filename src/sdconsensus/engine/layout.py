"""How matrices become vectors: the layout of a family's variables and the PSD triangle.

:class:`Layout` names the decision variables of a family (symmetric matrices, full
matrices, vectors) and packs them into one vector ``x``; :func:`svec_index` is the
order in which a symmetric constraint matrix is stored as a vector (Clarabel's scaled
upper triangle), the form of every PSD block of
:class:`~sdconsensus.engine.program.AffineConicProgram` and of its solvers' data.
"""

from __future__ import annotations

import functools

import numpy as np


class Batch(np.ndarray):
    """A stack of matrices whose ``.T`` transposes each matrix, not the stack.

    Lets a family write its blocks once (``X @ A + A.T @ X``) and have them evaluated
    for every basis vector of the variables in one call.
    """

    @property
    def T(self):
        return np.swapaxes(self, -1, -2)


@functools.lru_cache(maxsize=64)
def svec_index(n):
    """Row and column indices and weights of Clarabel's triangular PSD vector.

    Clarabel stacks the upper triangle column by column and scales the off-diagonal
    entries by √2, so that the vector's inner product is the trace inner product.
    """
    rows, cols = np.tril_indices(n)  # (i ≥ j) row-major == upper triangle column-major
    w = np.where(rows == cols, 1.0, np.sqrt(2.0))
    return cols, rows, w


class Layout:
    """Decision variables of a family, packed into one vector.

    Parameters
    ----------
    spec : list of ``(name, kind, size)``
        ``kind`` is ``"sym"`` (``size × size`` symmetric, its lower triangle stored),
        ``"mat"`` (``size = (rows, cols)``) or ``"vec"`` (``size`` entries).
    """

    def __init__(self, spec):
        self.spec = list(spec)
        self.slices = {}
        start = 0
        for name, kind, size in self.spec:
            n = {"sym": lambda s: s * (s + 1) // 2, "mat": lambda s: s[0] * s[1],
                 "vec": lambda s: s}[kind](size)
            self.slices[name] = (start, start + n, kind, size)
            start += n
        self.size = start

    def unpack(self, x):
        """Variables from ``x`` of shape ``(size,)`` or a batch ``(k, size)``.

        Matrices of a batch come as :class:`Batch` stacks of shape ``(k, ·, ·)``.
        """
        x = np.asarray(x, float)
        batch = x.ndim == 2
        X = x if batch else x[None]
        out = {}
        for name, (a, b, kind, size) in self.slices.items():
            v = X[:, a:b]
            if kind == "sym":
                M = np.zeros((X.shape[0], size, size))
                il = np.tril_indices(size)
                M[:, il[0], il[1]] = v
                M = M + np.swapaxes(np.tril(M, -1), 1, 2)
            elif kind == "mat":
                M = v.reshape(X.shape[0], *size)
            else:
                M = v
            out[name] = (M.view(Batch) if batch and kind != "vec" else M) if batch else M[0]
        return out
