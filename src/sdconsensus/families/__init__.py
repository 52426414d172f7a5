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

from sdconsensus.engine import DEFAULT_FALLBACK
from sdconsensus.families.lifted import LiftedFamily
from sdconsensus.families.lmi import DerivedLMI, PrintedLMI
from sdconsensus.families.polar_search import PolarFamily
from sdconsensus.settings import CertificationSettings

FAMILIES = {"printed": PrintedLMI, "derived": DerivedLMI, "lifted": LiftedFamily,
            "polar": PolarFamily}
METHODS = tuple(FAMILIES)
#: methods whose certificates are proofs (the others are computed and judged only)
VALID_METHODS = tuple(name for name, cls in FAMILIES.items() if cls.valid)


def is_valid(method: str) -> bool:
    """Whether ``method`` certifies with a proof (see the module docstring)."""
    return FAMILIES[method].valid


def check_valid_methods(methods) -> tuple:
    """The valid methods named, in order and without repeats, as a tuple of str.

    ``methods`` is one name or a sequence of names of :data:`METHODS`; an empty one, an
    unknown name or a method without proof (``printed``) is refused with a one-line
    :class:`sdconsensus.domains.DomainError`.
    """
    from sdconsensus.domains import DomainError

    names = (methods,) if isinstance(methods, str) else tuple(methods)
    if not names:
        raise DomainError(f"methods: empty, expected one or more of {VALID_METHODS}")
    out = []
    for m in names:
        if m not in METHODS:
            raise DomainError(f"methods: {m!r} is not a method, expected one of "
                              f"{VALID_METHODS}")
        if not is_valid(m):
            raise DomainError(f"methods: {m!r} has no proof (its certificates are no "
                              f"results), use one of {VALID_METHODS}")
        if m not in out:
            out.append(m)
    return tuple(out)


def supports_vertices(method: str) -> bool:
    """Whether one certificate of ``method`` can cover an interval of λ."""
    return FAMILIES[method].supports_vertices


def make(method, A, B, tau_bar, settings: CertificationSettings | None = None, *,
         fallback=DEFAULT_FALLBACK):
    """A compiled family for ``ẏ = A y + λ B y(t_k)`` with intervals in ``[h_min, τ̄]``.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    A, B : array_like, shape (m, m)
    tau_bar : float
        Maximal sampling interval (s).
    settings : CertificationSettings, optional
        The margin, backend, the lifted family's grid ``cells``, the polar family's
        ``order`` and ``h_min`` (default ``CertificationSettings()``; the tolerance is the
        caller's, at each search).  The lifted and polar families prove their condition
        on ``[h_min, τ̄]`` only; the LMI families' argument covers every interval in
        ``(0, τ̄]``, which includes ``[h_min, τ̄]``, so they ignore ``h_min``.
    fallback : tuple of str
        The engine's solver protocol after the first solver.

    Raises
    ------
    sdconsensus.domains.DomainError
        (a ``ValueError``) for a value outside its domain (:data:`domains.DOMAINS`):
        τ̄, h_min not below τ̄, the size of ``A`` and its entries (the settings' own
        fields are checked when they are made).
    """
    from sdconsensus import domains

    s = CertificationSettings() if settings is None else settings
    if method not in FAMILIES:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    tau_bar = domains.check("tau_bar", tau_bar, "tau_bar")
    domains.check_h_min(s.h_min, tau_bar)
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
    cls = FAMILIES[method]
    options = {"cells": s.cells, "order": s.order, "h_min": float(s.h_min)}
    kw = {k: v for k, v in options.items() if k in cls.OPTIONS}
    return cls(A, B, tau_bar, margin=s.margin, backend=s.backend, fallback=fallback, **kw)
