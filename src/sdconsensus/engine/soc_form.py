"""The 2 × 2 PSD blocks of a compiled programme as second-order cones, for Clarabel.

A symmetric ``[[a, b], [b, c]]`` is PSD exactly when ``a + c ≥ ‖(a − c, 2b)‖``: the same
set, so the margin problem and its optimum are unchanged.  In Clarabel's triangular vector
``s = (a, √2 b, c)`` (:func:`~sdconsensus.engine.layout.svec_index`) that is ``M s`` in the
second-order cone of dimension 3, with

    M = [[1, 0, 1], [1, 0, −1], [0, √2, 0]].

A second-order cone costs Clarabel a few vector operations per iteration where a PSD
cone costs an eigendecomposition and a Cholesky factorisation: on the lifted family's
programmes (38 blocks of 2 × 2 at the paper's example) a solve took 0.43–0.53 ms instead
of 1.56–1.88 ms, in as many iterations or one fewer, and the derived LMI's 10 % less; the
optimal margins agreed to 1.3e-8 (``benchmarks/bench_cones.py``).  The scale of ``M`` is
immaterial to the cone; Clarabel's equilibration rescales the rows anyway.

The map acts on the rows of ``A`` and ``b`` (``A' = R A``, ``b' = R b``, ``R`` block
diagonal: ``M`` on each 2 × 2 block, the identity elsewhere), so Clarabel's duals ``z'``
of the new rows are those of the old ones through ``z = Rᵀ z'``.  The new nonzero
pattern is fixed with the old one, and the new values are a sparse linear map of the old
values (``T``), so a data update stays one sparse product.
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: the rows of a 2 × 2 block's triangular vector ``(a, √2 b, c)`` in the cone's form
M = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, -1.0], [0.0, np.sqrt(2.0), 0.0]])
#: the cone kind of a 2 × 2 block in this form (the programme's kinds: ``k ≥ 2`` a
#: ``k × k`` PSD block, 1 a nonnegative row, 0 an equality row)
SOC3 = -3


@dataclasses.dataclass(frozen=True)
class SocForm:
    """A compiled pattern's second-order-cone form.

    Attributes
    ----------
    rows, indptr : ndarray
        CSC pattern of ``A' = R A`` (shape unchanged).
    T : scipy.sparse.csr_matrix, shape (nnz', nnz)
        The values of ``A'`` from those of ``A``.
    R, RT : scipy.sparse.csr_matrix, shape (m, m)
        The row map (``b' = R b``) and its transpose (duals ``z = Rᵀ z'``).
    kinds : list of int
        The cone of each row block: as the programme's, with :data:`SOC3` (a
        second-order cone of dimension 3) in place of each 2 × 2 PSD block.
    """

    rows: np.ndarray
    indptr: np.ndarray
    T: object
    R: object
    RT: object
    kinds: list


def soc_form(compiled) -> SocForm | None:
    """The second-order-cone form of a compiled programme.

    Parameters
    ----------
    compiled : dict
        :meth:`~sdconsensus.engine.program.AffineConicProgram.compiled`: the CSC pattern
        (``rows``, ``cols``, ``indptr``, ``shape``) of ``A`` and the cone ``kinds`` of its
        rows.

    Returns
    -------
    SocForm or None
        ``None`` if the programme has no 2 × 2 PSD block.
    """
    from scipy import sparse

    kinds = np.asarray(compiled["kinds"])
    pairs = kinds == 2
    if not pairs.any():
        return None
    m = compiled["shape"][0]
    sizes = np.where(kinds >= 2, kinds * (kinds + 1) // 2, 1)
    starts = np.cumsum(sizes) - sizes
    # R: M on the rows of each 2 × 2 block, the identity on every other row
    mi, mj = np.nonzero(M)
    first = starts[pairs]
    in_pair = np.zeros(m, bool)
    in_pair[(first[:, None] + np.arange(3)).ravel()] = True
    alone = np.flatnonzero(~in_pair)
    ri = np.concatenate([alone, (first[:, None] + mi).ravel()])
    rk = np.concatenate([alone, (first[:, None] + mj).ravel()])
    rw = np.concatenate([np.ones(alone.size), np.tile(M[mi, mj], first.size)])
    R = sparse.csr_matrix((rw, (ri, rk)), shape=(m, m))
    out_kinds = np.where(pairs, SOC3, kinds).tolist()
    # the old entries in CSC order: (row k, column j), value index e; each goes to the
    # rows i with R[i, k] ≠ 0 (column k of R), weighted by R[i, k]
    old_rows, old_cols = np.asarray(compiled["rows"]), np.asarray(compiled["cols"])
    Rc = R.tocsc()
    counts = np.diff(Rc.indptr)[old_rows]
    e = np.repeat(np.arange(old_rows.size), counts)
    at = np.repeat(Rc.indptr[old_rows], counts)
    at += np.arange(e.size) - np.repeat(np.cumsum(counts) - counts, counts)
    new_rows, weights = Rc.indices[at], Rc.data[at]
    new_cols = old_cols[e]
    # the new pattern in CSC order, and each contribution's place in it
    key = new_cols.astype(np.int64) * m + new_rows
    uniq, place = np.unique(key, return_inverse=True)
    rows = (uniq % m).astype(old_rows.dtype)
    cols = uniq // m
    indptr = np.searchsorted(cols, np.arange(len(compiled["indptr"])))
    T = sparse.csr_matrix((weights, (place, e)), shape=(uniq.size, old_rows.size))
    return SocForm(rows, indptr.astype(np.asarray(compiled["indptr"]).dtype), T, R,
                   R.T.tocsr(), out_kinds)
