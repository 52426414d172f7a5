"""One certification engine: the largest α at which an affine conic programme is feasible.

Every certificate family of the project (:mod:`sdconsensus.families`) is a formulation
on this core.  Which module owns which concept:

* :mod:`~sdconsensus.engine.layout`: :class:`Layout` (a family's variables packed into
  one vector), :class:`Batch`, :func:`svec_index` (the PSD triangle's vector form);
* :mod:`~sdconsensus.engine.program`: :class:`AffineConicProgram`, the margin problem
  assembled once as an affine function of the parameters, and its solve;
* :mod:`~sdconsensus.engine.backends`: the solver adapters (Clarabel's own API, cvxpy),
  the fallback chain (:data:`DEFAULT_FALLBACK`, :data:`FALLBACK_OPTIONS`),
  :class:`Solution` and :func:`quiet_stdout`;
* :mod:`~sdconsensus.engine.search`: :func:`max_alpha`, the search for the largest
  certified α, with :class:`Test`, :class:`ModeCertificate`, :data:`DEFAULT_MARGIN`
  and :data:`TOL_SPACINGS`;
* :mod:`~sdconsensus.engine.family`: :class:`ConicFamily`, the base of a family.
"""

from sdconsensus.engine.backends import (
    CLARABEL_OPTIONS,
    DEFAULT_FALLBACK,
    FALLBACK_OPTIONS,
    LARGE_PROGRAMME_OPTIONS,
    Solution,
    quiet_stdout,
)
from sdconsensus.engine.family import ConicFamily
from sdconsensus.engine.layout import Batch, Layout, svec_index
from sdconsensus.engine.program import AffineConicProgram
from sdconsensus.engine.search import (
    DEFAULT_MARGIN,
    TOL_SPACINGS,
    ModeCertificate,
    Test,
    max_alpha,
    search_from_guess,
)

__all__ = [
    "CLARABEL_OPTIONS",
    "DEFAULT_FALLBACK",
    "DEFAULT_MARGIN",
    "FALLBACK_OPTIONS",
    "LARGE_PROGRAMME_OPTIONS",
    "TOL_SPACINGS",
    "AffineConicProgram",
    "Batch",
    "ConicFamily",
    "Layout",
    "ModeCertificate",
    "Solution",
    "Test",
    "max_alpha",
    "quiet_stdout",
    "search_from_guess",
    "svec_index",
]
