"""One certification engine: the largest α at which an affine conic program is feasible.

Every certificate family of the project (:mod:`sdconsensus.families.lmi`,
:mod:`sdconsensus.families.lifted`, :mod:`sdconsensus.families.polar`) is a
*formulation* on this core:

* :class:`Layout` names the decision variables (symmetric matrices, full matrices,
  vectors) and maps them to one vector ``x``;
* :class:`AffineConicProgram` assembles, once, the margin problem

      maximise t  subject to  M_k(x; p) − t·s_k·I ⪰ 0  (every block k),
                              n(x) = 1,  t ≤ 1,

  where each block ``M_k`` is linear in ``x`` and affine in a parameter vector ``p``
  (α, λ, λ², contraction factors: whatever the family needs).  The data are stored
  as ``D(p) = D_0 + Σ_i p_i D_i`` and each solve only fills in numbers: Clarabel's
  own API with the solver object kept and updated (``backend="clarabel"``), or a cvxpy
  model with parameters (DPP, ``backend="cvxpy"``).  A solve that fails is retried
  along a fallback chain (by default Clarabel without equilibration, then SCS through
  cvxpy); whatever any solver returns is re-checked by the family, so a fallback can
  only turn a failure into a certificate that passes the same check;
* :func:`max_alpha` is the one search for the largest certified α: a bracket
  ``[lo, hi]`` with a re-checked certificate at ``lo`` and none at ``hi``, narrowed by
  regula falsi on the solver's margin ``t*(α)`` (Illinois variant, bisection when the
  margin is unknown) until ``hi − lo ≤ tol``.

A family subclasses :class:`ConicFamily` and provides its blocks, how to unpack a
solution and how to re-check it; the search, the solver protocol and the failure
accounting are the same for all.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import logging
import os
import sys
import warnings

import numpy as np

log = logging.getLogger(__name__)

#: default minimum margin ``t`` that counts as strictly feasible
DEFAULT_MARGIN = 1e-7
#: default solver chain after the primary backend: Clarabel without equilibration, SCS
DEFAULT_FALLBACK = ("clarabel-noeq", "SCS")
#: options of a fallback solver: a first-order solver on an ill-conditioned problem
#: (huge gains) would otherwise iterate for minutes before giving up; a bounded
#: attempt that fails is "not certified", as any failure is
FALLBACK_OPTIONS = {"SCS": {"max_iters": 4000, "time_limit_secs": 2.0}}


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


@dataclasses.dataclass
class Solution:
    """What one solve returned: status, variables (or None) and the margin ``t``."""

    status: str
    x: np.ndarray | None
    t: float | None
    solver: str
    #: dt*/dp per point and parameter (from the duals), where the solver gives them
    grad: np.ndarray | None = None


def _merge_cones(kinds):
    """Clarabel cones for rows of the given kinds.

    A kind ``k ≥ 2`` is a ``k × k`` PSD block, ``1`` one nonnegative row, ``0`` one
    equality row; runs of 1s and of 0s are merged into one cone.
    """
    import clarabel

    cones = []
    for k in kinds:
        if k in (0, 1) and cones and cones[-1][0] == k:
            cones[-1][1] += 1
        else:
            cones.append([k, 1])
    out = []
    for k, n in cones:
        if k == 0:
            out.append(clarabel.ZeroConeT(n))
        elif k == 1:
            out.append(clarabel.NonnegativeConeT(n))
        else:
            out.extend([clarabel.PSDTriangleConeT(k)] * n)
    return out


@contextlib.contextmanager
def quiet_stdout():
    """Route anything a solver's C code prints to file descriptor 1 to stderr's log.

    Some solvers write diagnostics straight to the process's standard output, which
    would corrupt machine-readable output (``--json``); they go to the debug log.
    """
    fd = 1  # the process's standard output, whatever sys.stdout is now
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    try:
        saved = os.dup(fd)
    except OSError:  # no standard output at all
        yield
        return
    import tempfile

    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield
        finally:
            with contextlib.suppress(Exception):
                sys.stdout.flush()
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode(errors="replace").strip()
            if text:
                log.debug("solver output: %s", text[:2000])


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
    backend : {"clarabel", "cvxpy"}
    solver : str
        cvxpy solver of the ``cvxpy`` backend.
    fallback : sequence of str
        Tried in order when a solve fails: ``"clarabel-noeq"`` (Clarabel without
        equilibration) or a cvxpy solver name such as ``"SCS"``.
    tol : float
        Clarabel's feasibility and gap tolerances.
    """

    def __init__(self, layout, blocks=None, n_params=0, normalisation=None, scales=None,
                 backend="clarabel", solver="CLARABEL", fallback=DEFAULT_FALLBACK, tol=1e-7,
                 affine=None):
        if backend not in ("clarabel", "cvxpy"):
            raise ValueError(f"backend must be 'clarabel' or 'cvxpy', got {backend!r}")
        self.layout = layout
        self.n_params = int(n_params)
        self.backend = backend
        self.solver = solver
        self.fallback = tuple(fallback or ())
        self.tol = tol
        nvar = self.nvar = layout.size
        basis = layout.unpack(np.vstack([np.zeros(nvar), np.eye(nvar)]))
        self.blocks = affine if affine is not None else self._from_callable(blocks, basis)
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
        self._norm = np.concatenate([norm[1:] - norm[0], [0.0]])  # n(x) = 1 − n(0)
        self._norm_rhs = 1.0 - float(norm[0])
        if affine is None:
            self._check_affine(blocks)
        self._compiled = {}
        self._solvers = {}
        self._cvx = {}

    def _from_callable(self, blocks, basis):
        """Coefficients of each block from evaluations at p = 0 and the unit vectors."""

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
        for i, e in enumerate(np.eye(self.n_params)):
            for blk, (_, _, C) in zip(out, rows(e), strict=True):
                D = C - blk["C0"]
                if np.any(D):
                    blk["Cp"][i] = D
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
    def _t_column(blk):
        """How the margin t enters a block's rows (−t·scale on a PSD block's diagonal)."""
        if blk["kind"] == "psd":
            ci, cj, _ = svec_index(blk["size"])
            return np.where(ci == cj, 1.0, 0.0) * blk["scale"]
        return np.broadcast_to(np.asarray(blk["scale"], float), (blk["rows"],)).copy()

    @staticmethod
    def _cone_kinds(blk):
        return [blk["size"]] if blk["kind"] == "psd" else [1] * blk["rows"]

    # -- assembly ---------------------------------------------------------------
    def _layout(self, n_points):
        """Blocks in stacked order: the shared ones, then the varying ones per point."""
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
        for j, k in self._layout(len(points)):
            blk = self.blocks[j]
            G = self._block_rows(blk, points[0] if k is None else points[k])
            rows_A.append(np.concatenate([-G[:, :-1], self._t_column(blk)[:, None]], axis=1))
            rows_b.append(G[:, -1])
            kinds += self._cone_kinds(blk)
        rows_A.append(np.concatenate([self._norm[:-1], [0.0]])[None])
        rows_b.append(np.array([self._norm_rhs]))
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
        for j, _ in self._layout(n_points):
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
        for (j, k), off in zip(self._layout(n_points), offsets, strict=True):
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

        out = dict(rows=rows, cols=cols, indptr=indptr, shape=mask.shape, v0=A0[rows, cols],
                   V=mat(vr, vc, vv, shape_v), b0=b0, Bv=mat(br, bc, bv, shape_b), kinds=kinds)
        self._compiled[n_points] = out
        return out

    def data(self, points):
        """Nonzero values of ``A`` (in the compiled pattern) and ``b`` at ``points``."""
        c = self.compiled(len(points))
        P = np.asarray(points, float).reshape(-1)
        return c["v0"] + c["V"].T @ P, c["b0"] + c["Bv"].T @ P

    # -- solving ----------------------------------------------------------------
    def solve(self, points):
        """Maximise the margin at one or several parameter points (shared variables).

        Returns
        -------
        Solution
            ``x`` and ``t`` are ``None`` unless a solver reported success.  Exceptions
            inside a solver are caught and reported as a failed status.
        """
        points = [np.asarray(p, float) for p in points]
        chain = [self.backend if self.backend == "clarabel" else f"cvxpy:{self.solver}"]
        chain += [f if f == "clarabel-noeq" else f"cvxpy:{f}" for f in self.fallback]
        statuses = []
        for which in chain:
            try:
                if which.startswith("cvxpy:"):
                    with quiet_stdout():  # SCS's C code prints to the process's stdout
                        sol = self._solve_cvxpy(points, which[6:])
                else:
                    sol = self._solve_clarabel(points, equilibrate=which == "clarabel")
            except Exception as exc:  # a solver crash is "not certified", never a pass
                sol = Solution(f"error: {type(exc).__name__}: {exc}", None, None, which)
            if sol.x is not None:
                if statuses:
                    sol.status = "; ".join(statuses + [f"{which}: {sol.status}"])
                return sol
            statuses.append(f"{which}: {sol.status}")
        return Solution("; ".join(statuses), None, None, chain[-1])

    def _solve_clarabel(self, points, equilibrate=True):
        import clarabel
        from scipy import sparse

        c = self.compiled(len(points))
        vals, b = self.data(points)
        key = (len(points), equilibrate)
        solver = self._solvers.get(key)
        if solver is None:
            st = clarabel.DefaultSettings()
            st.verbose = False
            st.presolve_enable = False
            st.input_sparse_dropzeros = False
            st.chordal_decomposition_enable = False
            st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = self.tol
            st.equilibrate_enable = equilibrate
            q = np.zeros(self.nvar + 1)
            q[-1] = -1.0
            Amat = sparse.csc_matrix((vals, c["rows"], c["indptr"]), shape=c["shape"])
            solver = clarabel.DefaultSolver(sparse.csc_matrix((self.nvar + 1,) * 2), q, Amat, b,
                                            _merge_cones(c["kinds"]), st)
            self._solvers[key] = solver
        else:
            solver.update(A=vals, b=b)
        sol = solver.solve()
        status = str(sol.status)
        if status != "Solved":
            return Solution(status, None, None, "clarabel")
        z = np.asarray(sol.x)
        # sensitivity of the optimum: d(−t*)/dθ = yᵀ(dA/dθ z − db/dθ), y the duals
        y = np.asarray(sol.z)
        w = y[c["rows"]] * z[c["cols"]]
        grad = (c["Bv"] @ y - c["V"] @ w).reshape(len(points), self.n_params)
        return Solution("optimal", z[:-1], float(z[-1]), "clarabel", grad)

    def _solve_cvxpy(self, points, solver):
        cp = _cvxpy()
        n = len(points)
        model = self._cvx.get(n)
        if model is None:
            model = self._cvx[n] = self._build_cvxpy(n)
        prob, params, z = model
        for par, p in zip(params, points, strict=True):
            par.value = p
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver=solver, **FALLBACK_OPTIONS.get(solver, {}))
        if prob.status != cp.OPTIMAL or z.value is None:
            return Solution(str(prob.status), None, None, f"cvxpy:{solver}")
        return Solution("optimal", np.asarray(z.value[:-1]), float(z.value[-1]),
                        f"cvxpy:{solver}")

    def _build_cvxpy(self, n_points):
        """The same margin problem as a cvxpy model with one parameter vector per point."""
        cp = _cvxpy()
        z = cp.Variable(self.nvar + 1, name="z")
        params = [cp.Parameter(self.n_params, name=f"p{i}") for i in range(n_points)]
        cons = []

        def block_expr(blk, par):
            G0 = blk["C0"]
            expr = G0[:, :-1] @ z[:-1] + G0[:, -1]
            for i, C in blk["Cp"].items():
                expr = expr + par[i] * (C[:, :-1] @ z[:-1] + C[:, -1])
            return expr

        def constraint(blk, expr):
            if blk["kind"] == "rows":
                return expr - self._t_column(blk) * z[-1] >= 0
            k = blk["size"]
            ci, cj, w = svec_index(k)
            U = np.zeros((k * k, ci.size))
            for r, (a, b, ww) in enumerate(zip(ci, cj, w, strict=True)):
                U[a * k + b, r] = 1.0 / ww
                U[b * k + a, r] = 1.0 / ww
            M = cp.reshape(U @ expr, (k, k), order="C")
            M = 0.5 * (M + M.T)
            return M - blk["scale"] * z[-1] * np.eye(k) >> 0

        for j, k in self._layout(n_points):
            blk = self.blocks[j]
            cons.append(constraint(blk, block_expr(blk, params[0] if k is None else params[k])))
        cons += [self._norm[:-1] @ z[:-1] == self._norm_rhs, z[-1] <= 1]
        prob = cp.Problem(cp.Maximize(z[-1]), cons)
        return prob, params, z


def _cvxpy():
    import cvxpy as cp  # imported only when a cvxpy backend or fallback is used

    return cp


# -- results -------------------------------------------------------------------
@dataclasses.dataclass
class ModeCertificate:
    """Result of the search for one mode (or one parameter point of a system)."""

    lam: float | list
    alpha: float | None  # None: not even α = 0 could be certified
    certificate: object | None
    n_solves: int
    solver_failures: int
    #: every accepted ``(α, certificate)`` of the search, in the order found
    accepted: list = dataclasses.field(default_factory=list, repr=False)


@dataclasses.dataclass
class Test:
    """Outcome of one feasibility test at α."""

    certificate: object | None  # re-checked certificate, or None
    margin: float | None  # the solver's optimal margin t*(α), None if it failed
    failed: bool  # a solver failure or a failed re-check (counted, never a pass)
    slope: float | None = None  # dt*/dα from the solver's duals, where known


#: the finest tolerance of :func:`max_alpha`, in float spacings of its bracket
TOL_SPACINGS = 64


def max_alpha(test, hi, tol, *, lo=0.0, margin=DEFAULT_MARGIN, probe=True, lam=None):
    """Largest certified α in ``[lo, hi)``.

    The bracket ``[lo, hi]`` has a re-checked certificate at ``lo`` and none at
    ``hi``.  On the feasible side the solver's optimal margin ``t*(α)`` and its slope
    (from the duals) are known, and the next point is the root of
    ``t*(α) = margin`` under the model ``t* − margin ≈ C (r − α)^k``: one point gives
    Newton's step (k = 1), two give k as well, which covers a margin that bends either
    way.  (Beyond the boundary ``t*`` is flat and says little, so only ``hi`` is kept
    from there.)  Once the estimate is within a few tolerances of ``lo`` the point is
    pushed half a tolerance beyond it so that the bracket closes; where no estimate
    is usable, or it lies beyond ``hi``, the bracket is halved.  No point is closer
    than ``0.45·tol`` to an end, so every step shrinks the bracket; the loop ends when
    ``hi − lo ≤ tol``.

    Parameters
    ----------
    test : callable ``alpha -> Test``
    hi : float
        Top of the bracket; nothing at or above it is tried.
    tol : float
        The search stops when ``hi − lo ≤ tol``.  A tolerance below
        :data:`TOL_SPACINGS` float spacings of the bracket could never be met (the
        bracket stops shrinking there): it is raised to that floor.
    lo : float
        Bottom of the bracket, tried right after the probe.
    margin : float
        The margin a feasible solve must exceed.
    probe : bool
        Try ``hi − tol/2`` first, so that a mode certified up to the cap costs one solve.

    Returns
    -------
    ModeCertificate
        ``alpha`` is the largest α at which a certificate was accepted, so the result
        is conservative even where feasibility is not monotone in α.  If the bottom of
        the bracket is infeasible (not a solver failure), nothing is certified.
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol: {tol!r} must be a finite number > 0")
    if not np.isfinite(hi) or not hi > lo:
        hi = lo
    tol = max(float(tol), TOL_SPACINGS * np.spacing(max(abs(lo), abs(hi), 1.0)))
    solves = failures = 0
    accepted = []

    def attempt(alpha):
        nonlocal solves, failures
        r = test(alpha)
        solves += 1
        failures += bool(r.failed)
        if r.certificate is not None:
            accepted.append((float(alpha), r.certificate))
        return r

    def result():
        if not accepted:
            return ModeCertificate(lam, None, None, solves, failures, accepted)
        a, c = max(accepted, key=lambda ac: ac[0])
        return ModeCertificate(lam, a, c, solves, failures, accepted)

    if probe and hi - 0.5 * tol > lo:
        x = hi - 0.5 * tol
        if attempt(x).certificate is not None:
            return result()
        hi = x
    r = attempt(lo)
    if r.certificate is None and not r.failed:
        return result()  # infeasible at the bottom of the bracket: nothing to search
    have_lo = r.certificate is not None
    # feasible points with a usable slope: (α, (t* − margin) / |dt*/dα|)
    steps = []

    def remember(alpha, r):
        if (r.certificate is not None and r.margin is not None and r.slope is not None
                and np.isfinite(r.slope) and r.slope < 0):
            steps.append((alpha, (r.margin - margin) / -r.slope))

    remember(lo, r)
    while hi - lo > tol:
        x = None
        if have_lo and steps and steps[-1][0] == lo:
            a2, d2 = steps[-1]
            k = 1.0
            if len(steps) > 1:
                a1, d1 = steps[-2]
                if d1 > d2 > 0 and a2 > a1:
                    k_fit = (a2 - a1) / (d1 - d2)
                    # a margin that bends upwards (k < 1) or vanishes like a power
                    # (k > 1); a fit close to 1 is noise, and Newton's step is safer
                    if k_fit < 1.0 or k_fit > 1.3:
                        k = min(max(k_fit, 0.5), 4.0)
            est = lo + k * d2
            if np.isfinite(est):
                if est - lo < 3 * tol:
                    # close: aim just past the root, or just below hi, to close the bracket
                    est = est + 0.5 * tol
                    if est > hi - 0.45 * tol:
                        est = hi - 0.95 * tol
                if lo < est < hi:
                    x = est
        if x is None:
            x = 0.5 * (lo + hi)
        x = min(max(x, lo + 0.45 * tol), hi - 0.45 * tol)
        if not lo < x < hi:
            break
        r = attempt(x)
        if r.certificate is not None:
            lo, have_lo = x, True
            remember(x, r)
        else:
            hi = x
    return result()


class ConicFamily:
    """Base of every certificate family: a formulation on :class:`AffineConicProgram`.

    A subclass sets ``name`` and ``valid`` (whether its method has a proof), builds
    ``self.program`` in ``__init__`` and implements :meth:`points` (the parameter
    vectors of a mode or vertex list at α), :meth:`accept` (unpack and re-check a
    solution) and :meth:`cap` (the top of the α bracket); :meth:`finalize` may
    replace the search's answer by what a verification of its candidates proves.
    ``max_alpha``, ``feasible`` and the failure accounting come from here.
    """

    name = "?"
    #: True when the family's certificate implies the decay rate (a proof exists)
    valid = False
    #: True when one certificate can cover several (λ, μ) vertices (spectral intervals)
    supports_vertices = False
    #: options of :func:`sdconsensus.families.make` the family's constructor takes
    OPTIONS = ()

    def __init__(self, margin=DEFAULT_MARGIN):
        self.margin = float(margin)

    # the family's part ----------------------------------------------------------
    def points(self, lam, alpha):  # pragma: no cover - abstract
        raise NotImplementedError

    def accept(self, lam, alpha, solution):  # pragma: no cover - abstract
        """A re-checked certificate from a solver's solution, or None."""
        raise NotImplementedError

    def cap(self, lam):  # pragma: no cover - abstract
        raise NotImplementedError

    def finalize(self, lam, result):
        """The search's result as reported (a family that verifies its candidates
        afterwards replaces ``alpha`` and ``certificate`` here)."""
        return result

    def program_for(self, lam):
        """The compiled programme that certifies mode ``lam`` (one for all, by default)."""
        return self.program

    # the common part ------------------------------------------------------------
    def test(self, lam, alpha) -> Test:
        """One feasibility test at ``(λ, α)``: solve, then re-check what came back."""
        pts = self.points(lam, alpha)
        if pts is None:  # α outside what the formulation can express
            return Test(None, None, False)
        sol = self.program_for(lam).solve(pts)
        if sol.x is None:
            return Test(None, None, True)
        if not sol.t > self.margin:
            return Test(None, sol.t, False)
        cert = self.accept(lam, alpha, sol)
        if cert is None:
            return Test(None, sol.t, True)
        return Test(cert, sol.t, False, self._slope(lam, alpha, pts, sol))

    def _slope(self, lam, alpha, pts, sol):
        """dt*/dα from the solver's sensitivities dt*/dp and dp/dα (finite difference)."""
        if sol.grad is None:
            return None
        eps = 1e-6 * max(1.0, abs(alpha))
        other = self.points(lam, alpha - eps) if alpha - eps >= 0 else None
        if other is None:
            other, eps = self.points(lam, alpha + eps), -eps
        if other is None:
            return None
        dp = (np.asarray(pts, float) - np.asarray(other, float)) / eps
        return float(np.sum(sol.grad * dp))

    def feasible(self, lam, alpha):
        """A certificate that proves rate α at λ, as reported (verified), or None.

        None means infeasible, a solver failure, a failed re-check, or (for a family
        that verifies its candidates) a verification below α.
        """
        r = self.test(lam, alpha)
        if r.certificate is None:
            return None
        res = self.finalize(lam, ModeCertificate(_lam_value(lam), float(alpha), r.certificate,
                                                 1, int(r.failed), [(float(alpha), r.certificate)]))
        return res.certificate if res.alpha is not None and res.alpha >= alpha else None

    def max_alpha(self, lam, tol=1e-4, alpha_max=None) -> ModeCertificate:
        """Largest certified α of mode λ (a scalar, or a vertex list if supported)."""
        hi = self.cap(lam)
        if alpha_max is not None:
            hi = min(hi, alpha_max)
        res = max_alpha(lambda a: self.test(lam, a), hi, tol, margin=self.margin,
                        lam=_lam_value(lam))
        return self.finalize(lam, res)


def _lam_value(lam):
    return float(lam) if np.ndim(lam) == 0 else [tuple(map(float, v)) for v in lam]
