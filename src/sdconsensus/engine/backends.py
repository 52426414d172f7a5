"""The solvers of the engine: Clarabel and cvxpy adapters, the fallback chain, stdout.

An :class:`~sdconsensus.engine.program.AffineConicProgram` holds the data of its margin
problem; the adapters here hand them to a solver and return a :class:`Solution`:

* Clarabel through its own API (``backend="clarabel"``): the solver object is built
  once per number of points and kept, and each solve only updates the numbers of
  ``A`` and ``b`` (their sparsity pattern is fixed by the programme's compilation);
* cvxpy with parameters (DPP, ``backend="cvxpy"``), one model per number of points.

A solve that fails is retried along a fallback chain (by default Clarabel without
equilibration, then SCS through cvxpy).  Whatever any solver returns is re-checked by
the family, so a fallback can only turn a failure into a certificate that passes the
same check.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import sys
import warnings

import numpy as np

from sdconsensus.engine.layout import svec_index
from sdconsensus.engine.soc_form import SOC3, soc_form

log = logging.getLogger(__name__)

#: default solver chain after the primary backend: Clarabel without equilibration, SCS
DEFAULT_FALLBACK = ("clarabel-noeq", "SCS")
#: Clarabel's factorisation: faer's supernodal one on one thread.  The default ("auto",
#: as many threads as cores) took 1.4–2.5 times as long on the asynchronous certificates
#: on two cores, where the pipeline already runs one job per core; QDLDL as long on the
#: clock-dependent one and 4 times as long on the forward-weighted one
CLARABEL_OPTIONS = {"direct_solve_method": "faer", "max_threads": 1}
#: Clarabel's options added for the large programmes (the asynchronous certificates:
#: thousands of variables, margins of 1e-7 to 1e-5): no iterative refinement of the linear
#: solves.  On the clock-dependent certificate of the paper's example it took 40 % of a
#: solve (a refinement of up to ten steps in each of the interior-point method's solves;
#: three or four iterations more without it), and at the four ``h_min`` of the default
#: configuration the same 14 solves certified 0.02222, 0.04410, 0.07959 and 0.15141 1/s in
#: 26 s against 0.02233, 0.04405, 0.07921 and 0.15141 in 43 s (run alone); the
#: forward-weighted one 0.1729482 in 4 solves either way, 11 s against 15 s.  The fallback
#: "clarabel-noeq" runs without it too.  Every certificate is re-checked without the
#: solver, so this moves what the search finds, never what counts.  The tiny programmes
#: keep the refinement: without it the pipeline's certificates moved (within their
#: tolerances) for no measured gain.
LARGE_PROGRAMME_OPTIONS = {"iterative_refinement_enable": False}
#: Clarabel gets each 2 × 2 PSD block as the second-order cone it is
#: (:mod:`sdconsensus.engine.soc_form`): the same problem, the lifted family's solved
#: about 3.5 times as fast
SECOND_ORDER_CONES = True
#: options of a fallback solver: a first-order solver on an ill-conditioned problem
#: (huge gains) would otherwise iterate for minutes before giving up; a bounded
#: attempt that fails is "not certified", as any failure is (Clarabel through cvxpy
#: as through its own API)
FALLBACK_OPTIONS = {"SCS": {"max_iters": 4000, "time_limit_secs": 2.0},
                    "CLARABEL": CLARABEL_OPTIONS}


@dataclasses.dataclass
class Solution:
    """What one solve returned: status, variables (or None) and the margin ``t``."""

    status: str
    x: np.ndarray | None
    t: float | None
    solver: str
    #: dt*/dp per point and parameter (from the duals), where the solver gives them
    grad: np.ndarray | None = None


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


# -- the fallback chain -------------------------------------------------------------
def solver_chain(backend, solver, fallback):
    """The solvers a solve tries, in order: the primary backend, then ``fallback``.

    Parameters
    ----------
    backend : {"clarabel", "cvxpy"}
    solver : str
        cvxpy solver of the ``cvxpy`` backend.
    fallback : sequence of str
        ``"clarabel-noeq"`` (Clarabel without equilibration) or cvxpy solver names.

    Returns
    -------
    list of str
        ``"clarabel"``, ``"clarabel-noeq"`` or ``"cvxpy:<solver>"``.
    """
    chain = [backend if backend == "clarabel" else f"cvxpy:{solver}"]
    chain += [f if f == "clarabel-noeq" else f"cvxpy:{f}" for f in fallback]
    return chain


def solve_along(chain, attempt):
    """The first solution of ``chain`` that a solver reports as a success.

    Parameters
    ----------
    chain : list of str
        From :func:`solver_chain`.
    attempt : callable ``str -> Solution``
        One solve with the named solver.  What a cvxpy solver prints to the process's
        standard output is routed to the debug log (:func:`quiet_stdout`).

    Returns
    -------
    Solution
        The first with ``x`` set, its status prefixed by the failures before it; or,
        if every solver failed, one with ``x = None`` and every status.  An exception
        inside a solver is caught and reported as a failed status.
    """
    statuses = []
    for which in chain:
        try:
            if which.startswith("cvxpy:"):
                with quiet_stdout():  # SCS's C code prints to the process's stdout
                    sol = attempt(which)
            else:
                sol = attempt(which)
        except Exception as exc:  # a solver crash is "not certified", never a pass
            sol = Solution(f"error: {type(exc).__name__}: {exc}", None, None, which)
        if sol.x is not None:
            if statuses:
                sol.status = "; ".join(statuses + [f"{which}: {sol.status}"])
            return sol
        statuses.append(f"{which}: {sol.status}")
    return Solution("; ".join(statuses), None, None, chain[-1])


# -- Clarabel -----------------------------------------------------------------------
def clarabel_options(options):
    """``options`` (a mapping of Clarabel setting names to values, or None) as a read-only
    mapping, each name checked against ``clarabel.DefaultSettings``: a misspelt one would
    otherwise fail every solve at its first use and hand each one to the fallback.

    Raises
    ------
    ValueError
        For a name that is no Clarabel setting.
    """
    import types

    out = dict(options or {})
    if out:
        import clarabel

        known = clarabel.DefaultSettings()
        unknown = sorted(k for k in out if not hasattr(known, k))
        if unknown:
            raise ValueError(f"options: {', '.join(map(repr, unknown))}: no Clarabel setting")
    return types.MappingProxyType(out)


def solve_clarabel(program, points, equilibrate, solvers):
    """One Clarabel solve of ``program``'s margin problem at ``points``.

    Parameters
    ----------
    program : AffineConicProgram
        Its compiled pattern and values (:meth:`~AffineConicProgram.compiled`,
        :meth:`~AffineConicProgram.data`) are Clarabel's ``A`` and ``b``.
    points : list of ndarray, each shape (n_params,)
    equilibrate : bool
        Clarabel's equilibration (off: the ``"clarabel-noeq"`` fallback).
    solvers : dict
        The solver objects kept between solves, keyed by ``(len(points), equilibrate,
        second-order form)``; a kept one only has its data updated.  A new one gets
        :data:`CLARABEL_OPTIONS`, then ``program.options`` (fixed when the programme is
        built), then the programme's tolerance.

    Returns
    -------
    Solution
        With the sensitivities ``dt*/dp`` from the duals (``grad``, shape
        ``(len(points), n_params)``) when solved.
    """
    import clarabel
    from scipy import sparse

    c = program.compiled(len(points))
    vals, b = program.data(points)
    if SECOND_ORDER_CONES and "soc" not in c:
        # kept with the compiled pattern it is derived from (None: no 2 × 2 block)
        c["soc"] = soc_form(c)
    soc = c.get("soc") if SECOND_ORDER_CONES else None
    if soc is None:
        pattern, kinds = (c["rows"], c["indptr"]), c["kinds"]
    else:
        pattern, kinds = (soc.rows, soc.indptr), soc.kinds
        vals, b = soc.T @ vals, soc.R @ b
    key = (len(points), equilibrate, soc is not None)
    solver = solvers.get(key)
    if solver is None:
        st = clarabel.DefaultSettings()
        st.verbose = False
        st.presolve_enable = False
        st.input_sparse_dropzeros = False
        st.chordal_decomposition_enable = False
        for option, value in {**CLARABEL_OPTIONS, **program.options}.items():
            setattr(st, option, value)
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = program.tol
        st.equilibrate_enable = equilibrate
        q = np.zeros(program.nvar + 1)
        q[-1] = -1.0
        Amat = sparse.csc_matrix((vals, *pattern), shape=c["shape"])
        solver = clarabel.DefaultSolver(sparse.csc_matrix((program.nvar + 1,) * 2), q, Amat, b,
                                        _merge_cones(kinds), st)
        solvers[key] = solver
    else:
        solver.update(A=vals, b=b)
    sol = solver.solve()
    status = str(sol.status)
    if status != "Solved":
        return Solution(status, None, None, "clarabel")
    z = np.asarray(sol.x)
    # sensitivity of the optimum: d(−t*)/dθ = yᵀ(dA/dθ z − db/dθ), y the duals
    y = np.asarray(sol.z) if soc is None else soc.RT @ np.asarray(sol.z)
    w = y[c["rows"]] * z[c["cols"]]
    grad = (c["Bv"] @ y - c["V"] @ w).reshape(len(points), program.n_params)
    return Solution("optimal", z[:-1], float(z[-1]), "clarabel", grad)


def solve_dense_lp(program, points):
    """One solve of a linear margin problem (row blocks only) by the dense
    interior-point method of :mod:`sdconsensus.engine.dense_lp`.

    The data are :meth:`~AffineConicProgram.data` in Clarabel's pattern, made dense, so
    the solution and its sensitivities ``dt*/dp`` read exactly as Clarabel's.

    Returns
    -------
    Solution
    """
    from sdconsensus.engine import dense_lp

    c = program.compiled(len(points))
    vals, b = program.data(points)
    A = np.zeros(c["shape"])
    A[c["rows"], c["cols"]] = vals
    q = np.zeros(program.nvar + 1)
    q[-1] = -1.0
    res = dense_lp.solve(q, A, b, np.asarray(c["kinds"]) == 1, tol=program.tol * 0.1)
    if res.z is None:
        return Solution(res.status, None, None, "dense-lp")
    z, y = res.z, res.y
    w = y[c["rows"]] * z[c["cols"]]
    grad = (c["Bv"] @ y - c["V"] @ w).reshape(len(points), program.n_params)
    return Solution("optimal", z[:-1], float(z[-1]), "dense-lp", grad)


def _merge_cones(kinds):
    """Clarabel cones for rows of the given kinds.

    A kind ``k ≥ 2`` is a ``k × k`` PSD block, ``SOC3`` a second-order cone of dimension 3
    (a 2 × 2 block in :func:`~sdconsensus.engine.soc_form.soc_form`'s form), ``1`` one
    nonnegative row, ``0`` one equality row; runs of 1s and of 0s are merged into one cone.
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
        elif k == SOC3:
            out.extend([clarabel.SecondOrderConeT(3)] * n)
        else:
            out.extend([clarabel.PSDTriangleConeT(k)] * n)
    return out


# -- cvxpy --------------------------------------------------------------------------
def solve_cvxpy(program, points, solver, models):
    """One solve of ``program``'s margin problem at ``points`` by a cvxpy solver.

    Parameters
    ----------
    program : AffineConicProgram
    points : list of ndarray, each shape (n_params,)
    solver : str
        A cvxpy solver name (its options from :data:`FALLBACK_OPTIONS`).
    models : dict
        The cvxpy models kept between solves, keyed by ``len(points)``; a kept one only
        has its parameters' values set.

    Returns
    -------
    Solution
        Without sensitivities (``grad`` is None).
    """
    cp = _cvxpy()
    n = len(points)
    model = models.get(n)
    if model is None:
        model = models[n] = _build_cvxpy(program, n)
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


def _build_cvxpy(program, n_points):
    """The same margin problem as a cvxpy model with one parameter vector per point."""
    cp = _cvxpy()
    z = cp.Variable(program.nvar + 1, name="z")
    params = [cp.Parameter(program.n_params, name=f"p{i}") for i in range(n_points)]
    cons = []

    def block_expr(blk, par):
        G0 = blk["C0"]
        expr = G0[:, :-1] @ z[:-1] + G0[:, -1]
        for i, C in blk["Cp"].items():
            expr = expr + par[i] * (C[:, :-1] @ z[:-1] + C[:, -1])
        return expr

    def constraint(blk, expr):
        if blk["kind"] == "rows":
            return expr - program.margin_column(blk) * z[-1] >= 0
        k = blk["size"]
        ci, cj, w = svec_index(k)
        U = np.zeros((k * k, ci.size))
        for r, (a, b, ww) in enumerate(zip(ci, cj, w, strict=True)):
            U[a * k + b, r] = 1.0 / ww
            U[b * k + a, r] = 1.0 / ww
        M = cp.reshape(U @ expr, (k, k), order="C")
        M = 0.5 * (M + M.T)
        return M - blk["scale"] * z[-1] * np.eye(k) >> 0

    for j, k in program.block_order(n_points):
        blk = program.blocks[j]
        cons.append(constraint(blk, block_expr(blk, params[0] if k is None else params[k])))
    cons += [program.normalisation_row[:-1] @ z[:-1] == program.normalisation_rhs, z[-1] <= 1]
    prob = cp.Problem(cp.Maximize(z[-1]), cons)
    return prob, params, z


def _cvxpy():
    import cvxpy as cp  # imported only when a cvxpy backend or fallback is used

    return cp
