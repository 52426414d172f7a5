"""The certificate families by name: what ``methods:`` and ``--method`` select.

Every family is a formulation on :mod:`sdconsensus.engine` with the same interface
(``max_alpha(lam, tol, alpha_max)`` and ``feasible(lam, alpha)``), so the callers
never branch on the method's name.  A family's ``valid`` says whether its certificate
has a proof: the printed LMI has none (its sign does not follow from the paper's
functional), so it is computed and judged against the bounds but never counted as a
result.  ``supports_vertices`` says whether one certificate can cover an interval of λ
(:mod:`sdconsensus.families.intervals`).
"""

from __future__ import annotations

import numpy as np

from sdconsensus.engine import DEFAULT_FALLBACK, DEFAULT_MARGIN
from sdconsensus.families.lifted import DEFAULT_CELLS, LiftedFamily
from sdconsensus.families.lmi import DerivedLMI, PrintedLMI
from sdconsensus.families.polar import DEFAULT_ORDER, PolarFamily

FAMILIES = {"printed": PrintedLMI, "derived": DerivedLMI, "lifted": LiftedFamily,
            "polar": PolarFamily}
METHODS = tuple(FAMILIES)
#: methods whose certificates are proofs (the others are computed and judged only)
VALID_METHODS = tuple(name for name, cls in FAMILIES.items() if cls.valid)


def is_valid(method: str) -> bool:
    """Whether ``method`` certifies with a proof (see the module docstring)."""
    return FAMILIES[method].valid


def supports_vertices(method: str) -> bool:
    """Whether one certificate of ``method`` can cover an interval of λ."""
    return FAMILIES[method].supports_vertices


def make(method, A, B, tau_bar, *, margin=DEFAULT_MARGIN, backend="clarabel",
         fallback=DEFAULT_FALLBACK, cells=None, order=None, h_min=0.0):
    """A compiled family for ``ẏ = A y + λ B y(t_k)`` with intervals in ``(0, τ̄]``.

    Parameters
    ----------
    method : {"printed", "derived", "lifted"}
    A, B : array_like, shape (m, m)
    tau_bar : float
        Maximal sampling interval (s).
    margin, backend, fallback
        The engine's strict-feasibility margin and solver protocol.
    cells : int, optional
        Grid of the lifted family's search (ignored by the others).
    order : int, optional
        Order of the polar family's trigonometric polynomial (ignored by the others).
    h_min : float
        Smallest admissible interval (s).  The lifted and polar families prove their
        condition on ``[h_min, τ̄]`` only; the LMI families' argument covers every
        interval in ``(0, τ̄]``, which includes ``[h_min, τ̄]``, so they ignore it.

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``) for a value outside its domain (:data:`domains.DOMAINS`):
        τ̄, h_min, the margin, ``cells``, ``order``, the size of ``A`` and its entries.
    """
    from sdconsensus import domains

    if method not in FAMILIES:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    h_min = domains.check("h_min", h_min, "h_min")
    if not h_min < tau_bar:
        raise domains.DomainError(f"h_min: {h_min!r} is not below tau_bar = {tau_bar!r}")
    margin = domains.check("margin", margin, "margin")
    A, B = np.asarray(A, float), np.asarray(B, float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or B.shape != A.shape:
        raise domains.DomainError(f"A and B: shapes {A.shape} and {B.shape}, expected two "
                                  "square matrices of one size")
    domains.check("matrix_size", A.shape[0], "size of A")
    for name, M in (("A", A), ("B", B)):
        bad = M[~((domains.DOMAINS["matrix_entry"].lo <= M)
                  & (domains.DOMAINS["matrix_entry"].hi >= M))]
        if bad.size:
            domains.check("matrix_entry", bad[0], f"entry of {name}")
    domains.check_growth(A, tau_bar)
    if cells is not None:
        cells = domains.check("cells", cells, "cells")
    if order is not None:
        order = domains.check("order", order, "order")
    cls = FAMILIES[method]
    options = {"cells": cells or DEFAULT_CELLS, "order": order or DEFAULT_ORDER,
               "h_min": float(h_min)}
    kw = {k: v for k, v in options.items() if k in cls.OPTIONS}
    return cls(A, B, tau_bar, margin=margin, backend=backend, fallback=fallback, **kw)
