"""The base of every certificate family (sdconsensus.engine.family): the search ends at any
tolerance, a feasibility test agrees with the largest certified α, and vertex lists are
certified where the family supports them."""

import time

import pytest

from sdconsensus import engine, families
from sdconsensus.families.intervals import triangle
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAM2 = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])


@pytest.mark.parametrize("method", ["derived", "lifted", "printed"])
def test_families_end_at_a_tolerance_of_1e_300(method):
    A, B = system_matrices(1.0, 2.0, "full")
    start = time.perf_counter()
    res = families.make(method, A, B, 1.0).max_alpha(LAM2, tol=1e-300)
    assert res.alpha is not None and res.n_solves < 60 and time.perf_counter() - start < 10


@pytest.mark.parametrize("method", ["printed", "derived"])
def test_feasible_agrees_with_the_largest_certified_alpha(method):
    """The LMI families report what the search found (no verification afterwards, which may
    prove more than the search's bracket: the lifted and polar families')."""
    A, B = system_matrices(1.0, 2.0, "position")
    fam = families.make(method, A, B, 1.0)
    res = fam.max_alpha(LAM2, tol=1e-3)
    assert isinstance(fam, engine.ConicFamily) and res.lam == LAM2
    assert fam.feasible(LAM2, res.alpha) is not None
    # above what the search found (by more than its tolerance) nothing is certified
    assert fam.feasible(LAM2, res.alpha + 5e-3) is None
    assert res.n_solves >= 2 and res.solver_failures == 0
    capped = fam.max_alpha(LAM2, tol=1e-3, alpha_max=0.5 * res.alpha)
    assert capped.alpha <= 0.5 * res.alpha


def test_a_vertex_list_is_certified_where_the_family_supports_it():
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make("derived", A, B, 1.0)
    assert fam.supports_vertices
    # one certificate for every λ in [0.4, 0.6]: the vertices of a triangle around the
    # points (λ, λ²) (tests/families/test_intervals.py checks the triangle)
    verts = triangle(0.4, 0.6)
    res = fam.max_alpha(verts, tol=1e-3)
    assert res.lam == [tuple(v) for v in verts] and res.alpha is not None
    for lam in (0.4, 0.5, 0.6):  # no better than each λ's own certificate
        assert res.alpha <= fam.max_alpha(lam, tol=1e-3).alpha + 1e-3
