"""The affine conic programme of a family: its data, their assembly, and its solve.

A family's decision variables are named by a :class:`~sdconsensus.engine.layout.Layout`
and packed into one vector ``x``.  :class:`AffineConicProgram` assembles, once, the
margin problem

    maximise t  subject to  M_k(x; p) − t·s_k·I ⪰ 0  (every block k),
                            n(x) = 1,  t ≤ 1,

where each block ``M_k`` is linear in ``x`` and affine in a parameter vector ``p`` (α,
λ, λ², contraction factors: whatever the family needs).  The data are stored as
``D(p) = D_0 + Σ_i p_i D_i``, so each solve only fills in numbers; the solvers that
receive them are the adapters of :mod:`sdconsensus.engine.backends` (this module holds
the problem, that one the solvers, in the manner of cvxpy's problem data and solver
interfaces).
"""

from __future__ import annotations

import numpy as np

from sdconsensus.engine import backends
from sdconsensus.engine.backends import DEFAULT_FALLBACK
from sdconsensus.engine.layout import svec_index
from sdconsensus.settings import CertificationSettings


class AffineConicProgram:
    """The margin problem of a family, assembled once as an affine function of ``p``.

    Parameters
    ----------
    layout : Layout
    blocks : callable ``(V, p) -> list of arrays``
        The family's constraints for a batch ``V`` of variables (from
        :meth:`Layout.unpack`) at parameters ``p`` (1-d array): a ``(k, n, n)`` stack is
        a symmetric matrix required ``⪰ t·scale·I``, a ``(k, n)`` stack is ``n`` scalar
        rows each required ``≥ t·scale`` (a linear programme's rows).  They must be
        linear in the variables and affine in ``p``; this is checked once at assembly
        on a random point.  Alternatively pass ``affine``.
    n_params : int
    normalisation : callable ``V -> (k,) array``
        Linear function of the variables fixed to 1.  As an equality (not ``≤ 1``) it
        keeps the optimal margin ``t*`` informative on both sides of the feasibility
        boundary: ``t* < 0`` where the blocks cannot all be made positive definite.
    scales : sequence, optional
        Margin scale per block (a number, or one per row of a row block; default 1).
    affine : list of dict, optional
        The blocks given directly by their coefficients, each
        ``{"kind": "psd" | "rows", "size": n, "C0": (rows, nvar + 1),
        "Cp": {i: (rows, nvar + 1)}}`` with rows in Clarabel's triangular order for a
        PSD block (last column the part that multiplies no variable); for a family
        whose data are known in closed form, this skips evaluating ``blocks``.
    exclusive : sequence of int, optional
        Parameters no two of which enter the same block (a grid point's own weight):
        their coefficients come from two evaluations of ``blocks`` in all, not one each.
        The check at assembly refuses a wrong declaration.
    backend : {"clarabel", "cvxpy"}
    solver : str
        cvxpy solver of the ``cvxpy`` backend.
    fallback : sequence of str
        Tried in order when a solve fails: ``"clarabel-noeq"`` (Clarabel without
        equilibration) or a cvxpy solver name such as ``"SCS"``.
    tol : float
        Clarabel's feasibility and gap tolerances.
    options : dict, optional
        Settings of the engine's own Clarabel solver (``"clarabel"`` and
        ``"clarabel-noeq"``; not the ``cvxpy`` backend's or SCS) beyond
        :data:`~sdconsensus.engine.backends.CLARABEL_OPTIONS` and ``tol``, for example
        :data:`~sdconsensus.engine.backends.LARGE_PROGRAMME_OPTIONS`; kept read-only, a
        name that is no Clarabel setting refused (``ValueError``).
    """

    def __init__(self, layout, blocks=None, n_params=0, normalisation=None, scales=None,
                 backend="clarabel", solver="CLARABEL", fallback=DEFAULT_FALLBACK, tol=1e-7,
                 affine=None, exclusive=(), options=None):
        if backend not in CertificationSettings.BACKENDS:
            raise ValueError(f"backend must be 'clarabel' or 'cvxpy', got {backend!r}")
        self.layout = layout
        self.n_params = int(n_params)
        self.backend = backend
        self.solver = solver
        self.fallback = tuple(fallback or ())
        self.tol = tol
        self.options = backends.clarabel_options(options)
        nvar = self.nvar = layout.size
        basis = layout.unpack(np.vstack([np.zeros(nvar), np.eye(nvar)]))
        self.blocks = (affine if affine is not None
                       else self._from_callable(blocks, basis, exclusive))
        n = len(self.blocks)
        if scales is None:
            scales = [1.0] * n
        if len(scales) != n:
            raise ValueError("one margin scale per block")
        for blk, sc in zip(self.blocks, scales, strict=True):
            blk["scale"] = sc
            blk["rows"] = blk["C0"].shape[0]
        self._shared = [j for j, b in enumerate(self.blocks) if not b["Cp"]]
        self._varying = [j for j, b in enumerate(self.blocks) if b["Cp"]]
        norm = np.asarray(normalisation(basis), float)
        #: coefficients of ``n`` on ``z = (x, t)`` (last entry 0) and its right-hand
        #: side: the normalisation reads ``normalisation_row[:-1] @ x = normalisation_rhs``
        self.normalisation_row = np.concatenate([norm[1:] - norm[0], [0.0]])  # n(x) = 1 − n(0)
        self.normalisation_rhs = 1.0 - float(norm[0])
        if affine is None:
            self._check_affine(blocks)
        self._compiled = {}
        self._solvers = {}
        self._cvx = {}

    def _from_callable(self, blocks, basis, exclusive=()):
        """Coefficients of each block from evaluations at p = 0 and the unit vectors;
        the ``exclusive`` parameters all at once, at weights 1 and then ``2 + i`` (the
        ratio of a block's two changes names its parameter ``i``)."""

        def rows(p):
            out = []
            for M in blocks(basis, np.asarray(p, float)):
                M = np.asarray(M, float)
                if M.ndim == 3:
                    ci, cj, w = svec_index(M.shape[-1])
                    vals = (0.5 * (M + np.swapaxes(M, 1, 2)))[:, ci, cj] * w
                    kind, size = "psd", M.shape[-1]
                else:
                    vals, kind, size = M, "rows", M.shape[-1]
                # (nvar + 1, rows) -> (rows, nvar + 1): variables' columns, then constant
                out.append((kind, size, np.concatenate([vals[1:] - vals[:1], vals[:1]]).T))
            return out

        base = rows(np.zeros(self.n_params))
        out = [{"kind": k, "size": s, "C0": C, "Cp": {}} for k, s, C in base]
        exclusive = sorted({int(i) for i in exclusive})
        for i, e in enumerate(np.eye(self.n_params)):
            if i in exclusive:
                continue
            for blk, (_, _, C) in zip(out, rows(e), strict=True):
                D = C - blk["C0"]
                if np.any(D):
                    blk["Cp"][i] = D
        if exclusive:
            ones, tags = np.zeros(self.n_params), np.zeros(self.n_params)
            ones[exclusive] = 1.0
            tags[exclusive] = 2.0 + np.asarray(exclusive, float)
            for blk, (_, _, C1), (_, _, C2) in zip(out, rows(ones), rows(tags), strict=True):
                D = C1 - blk["C0"]
                if not np.any(D):
                    continue
                k = np.unravel_index(np.argmax(np.abs(D)), D.shape)
                i = int(round((C2 - blk["C0"])[k] / D[k])) - 2
                # one parameter: the second change is (2 + i) times the first, entrywise
                if (i not in exclusive or np.abs(C2 - blk["C0"] - (2 + i) * D).max()
                        > 1e-9 * (2 + i) * np.abs(D).max()):
                    raise ValueError("exclusive: a block depends on several of these "
                                     "parameters, or on none of them")
                blk["Cp"][i] = D  # the per-parameter loop skipped i: its only change
        return out

    def _check_affine(self, blocks):
        """The blocks must be affine in p and linear in x: compare with the assembly."""
        rng = np.random.default_rng(0)
        x = rng.standard_normal(self.nvar)
        p = rng.standard_normal(self.n_params)
        direct = [np.asarray(M)[0] for M in blocks(self.layout.unpack(x[None]), p)]
        for blk, M in zip(self.blocks, direct, strict=True):
            if blk["kind"] == "psd":
                ci, cj, w = svec_index(blk["size"])
                want = (0.5 * (M + M.T))[ci, cj] * w
            else:
                want = M
            got = self._block_rows(blk, p) @ np.concatenate([x, [1.0]])
            if np.abs(got - want).max() > 1e-8 * (1.0 + np.abs(want).max()):
                raise ValueError("a block is not affine in the parameters or not linear "
                                 "in the variables")

    @staticmethod
    def _block_rows(blk, p):
        """Rows of a block at p: (rows, nvar + 1), last column the constant."""
        G = blk["C0"].copy()
        for i, C in blk["Cp"].items():
            G += p[i] * C
        return G

    @staticmethod
    def margin_column(blk):
        """How the margin t enters a block's rows (−t·scale on a PSD block's diagonal).

        Returns
        -------
        ndarray, shape (rows,)
            The coefficient of ``t`` in each row of ``blk``: ``scale`` on the diagonal
            entries of a PSD block's triangular vector (0 off it), ``scale`` on every
            row of a row block.
        """
        if blk["kind"] == "psd":
            ci, cj, _ = svec_index(blk["size"])
            return np.where(ci == cj, 1.0, 0.0) * blk["scale"]
        return np.broadcast_to(np.asarray(blk["scale"], float), (blk["rows"],)).copy()

    @staticmethod
    def _cone_kinds(blk):
        return [blk["size"]] if blk["kind"] == "psd" else [1] * blk["rows"]

    # -- assembly ---------------------------------------------------------------
    def block_order(self, n_points):
        """Blocks in stacked order: the shared ones, then the varying ones per point.

        Returns
        -------
        list of ``(j, k)``
            Index ``j`` into :attr:`blocks` and the point ``k`` whose parameters it
            takes (``None`` for a block that does not depend on ``p``, stacked once).
        """
        out = [(j, None) for j in self._shared]
        for k in range(n_points):
            out += [(j, k) for j in self._varying]
        return out

    def conic_data(self, points):
        """Clarabel data ``(A, b)`` and cone kinds for the margin problem at ``points``.

        Variables ``z = (x, t)``; each block gives ``s = b − A z`` in its cone with
        ``s = svec(M(x) − t·scale·I)`` (a PSD block) or ``s = rows(x) − t·scale`` (rows);
        then ``n(x) = 1`` and ``t ≤ 1``.
        """
        rows_A, rows_b, kinds = [], [], []
        for j, k in self.block_order(len(points)):
            blk = self.blocks[j]
            G = self._block_rows(blk, points[0] if k is None else points[k])
            rows_A.append(np.concatenate([-G[:, :-1], self.margin_column(blk)[:, None]], axis=1))
            rows_b.append(G[:, -1])
            kinds += self._cone_kinds(blk)
        rows_A.append(np.concatenate([self.normalisation_row[:-1], [0.0]])[None])
        rows_b.append(np.array([self.normalisation_rhs]))
        rows_A.append(np.concatenate([np.zeros(self.nvar), [1.0]])[None])
        rows_b.append(np.array([1.0]))
        return np.vstack(rows_A), np.concatenate(rows_b), kinds + [0, 1]

    def compiled(self, n_points):
        """CSC pattern and affine value maps for ``n_points`` points.

        The data are affine in each point's ``p``: the nonzero values are
        ``v_0 + Σ_k Σ_i p_{k,i} V_{k,i}`` and likewise the right-hand side, so a solve is
        one sparse matrix-vector product away.  An entry that vanishes at ``p = 0`` and
        for every parameter's coefficient vanishes everywhere; the union of those
        supports is the fixed structural pattern (Clarabel's data update needs one).
        """
        if n_points in self._compiled:
            return self._compiled[n_points]
        from scipy import sparse

        zero = [np.zeros(self.n_params)] * n_points
        A0, b0, kinds = self.conic_data(zero)
        mask = A0 != 0
        offsets, row = [], 0
        for j, _ in self.block_order(n_points):
            blk = self.blocks[j]
            offsets.append(row)
            for C in blk["Cp"].values():
                mask[row:row + blk["rows"], :-1] |= C[:, :-1] != 0
            row += blk["rows"]
        cols, rows = np.nonzero(mask.T)  # column-major order = CSC order
        indptr = np.concatenate([[0], np.cumsum(mask.sum(axis=0))])
        position = np.full(mask.shape, -1)
        position[rows, cols] = np.arange(rows.size)
        vr, vc, vv, br, bc, bv = [], [], [], [], [], []
        for (j, k), off in zip(self.block_order(n_points), offsets, strict=True):
            if k is None:
                continue
            for i, C in self.blocks[j]["Cp"].items():
                rr, cc = np.nonzero(C[:, :-1])
                vr.append(np.full(rr.size, k * self.n_params + i))
                vc.append(position[off + rr, cc])
                vv.append(-C[rr, cc])
                nzb = np.flatnonzero(C[:, -1])
                br.append(np.full(nzb.size, k * self.n_params + i))
                bc.append(off + nzb)
                bv.append(C[nzb, -1])
        shape_v = (n_points * self.n_params, rows.size)
        shape_b = (n_points * self.n_params, b0.size)

        def mat(r, c, v, shape):
            if not r:
                return sparse.csr_matrix(shape)
            return sparse.csr_matrix((np.concatenate(v), (np.concatenate(r), np.concatenate(c))),
                                     shape=shape)

        V, Bv = mat(vr, vc, vv, shape_v), mat(br, bc, bv, shape_b)
        # the transposes kept as well: a solve takes both products, and transposing a
        # sparse matrix at every solve cost as much as the products themselves
        out = dict(rows=rows, cols=cols, indptr=indptr, shape=mask.shape, v0=A0[rows, cols],
                   V=V, b0=b0, Bv=Bv, VT=V.T.tocsr(), BvT=Bv.T.tocsr(), kinds=kinds)
        self._compiled[n_points] = out
        return out

    def data(self, points):
        """Nonzero values of ``A`` (in the compiled pattern) and ``b`` at ``points``."""
        c = self.compiled(len(points))
        P = np.asarray(points, float).reshape(-1)
        return c["v0"] + c["VT"] @ P, c["b0"] + c["BvT"] @ P

    def block_values(self, x, p):
        """The value of every block at variables ``x`` and parameters ``p``.

        A family that re-checks a solver's answer on the programme's own data (the
        polar family's linear programme) reads its margins from here.

        Parameters
        ----------
        x : array_like, shape (nvar,)
            The packed variables (a :class:`Layout` vector, without the margin ``t``).
        p : array_like, shape (n_params,)
            One parameter point.

        Returns
        -------
        list of ndarray
            One per block of :attr:`blocks`, in that order: a row block's rows, shape
            ``(rows,)``, or a PSD block's matrix as Clarabel's triangular vector (see
            :func:`svec_index`), without the margin term ``−t·scale``.
        """
        z = np.concatenate([np.asarray(x, float), [1.0]])
        return [self._block_rows(blk, p) @ z for blk in self.blocks]

    # -- solving ----------------------------------------------------------------
    def solve(self, points):
        """Maximise the margin at one or several parameter points (shared variables).

        The primary backend is tried first, then each solver of ``fallback``
        (:func:`backends.solve_along`).

        Returns
        -------
        Solution
            ``x`` and ``t`` are ``None`` unless a solver reported success.  Exceptions
            inside a solver are caught and reported as a failed status.
        """
        points = [np.asarray(p, float) for p in points]

        def attempt(which):
            if which.startswith("cvxpy:"):
                return self._solve_cvxpy(points, which[6:])
            if which == "dense-lp":
                return self._solve_dense_lp(points)
            return self._solve_clarabel(points, equilibrate=which == "clarabel")

        chain = backends.solver_chain(self.backend, self.solver, self.fallback)
        if self.backend == "clarabel" and self.is_linear:
            # a linear programme of a few dozen variables: the dense interior-point
            # method first, several times faster than Clarabel's sparse factorisations
            chain = ["dense-lp"] + chain
        return backends.solve_along(chain, attempt)

    @property
    def is_linear(self) -> bool:
        """True when every block is a row block (a linear programme)."""
        return all(blk["kind"] == "rows" for blk in self.blocks)

    # one method per solver, so that a test can replace one of them on an instance
    def _solve_clarabel(self, points, equilibrate=True):
        return backends.solve_clarabel(self, points, equilibrate, self._solvers)

    def _solve_dense_lp(self, points):
        return backends.solve_dense_lp(self, points)

    def _solve_cvxpy(self, points, solver):
        return backends.solve_cvxpy(self, points, solver, self._cvx)
