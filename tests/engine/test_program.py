"""The affine conic programme assembled once (sdconsensus.engine.program): non-affine blocks
refused, exclusive parameters compiled as the generic way does, the compiled value map
equal to a direct assembly for every family, and the margin's slope from the duals equal
to finite differences."""

import numpy as np
import pytest

from sdconsensus import engine, families
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAM2 = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])


def _toy(blocks, n_params=2):
    lay = engine.Layout([("P", "sym", 2)])
    return engine.AffineConicProgram(lay, blocks, n_params,
                                     lambda V: np.trace(V["P"], axis1=-2, axis2=-1))


def test_non_affine_blocks_are_refused():
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    with pytest.raises(ValueError, match="not affine"):
        _toy(lambda V, p: [V["P"], -(A.T @ V["P"] + V["P"] @ A) - p[0] ** 2 * V["P"]])


def test_a_programmes_own_clarabel_options_reach_its_solver():
    """``options`` are set on the programme's Clarabel solver after the engine's own: one
    interior-point iteration cannot solve what the defaults solve; other programmes keep
    the defaults (the tiny families carry no options of their own)."""
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])

    def blocks(V, p):
        return [V["P"], -(A.T @ V["P"] + V["P"] @ A) - 2.0 * p[0] * V["P"]]

    lay = engine.Layout([("P", "sym", 2)])
    norm = lambda V: np.trace(V["P"], axis1=-2, axis2=-1)  # noqa: E731
    plain = engine.AffineConicProgram(lay, blocks, 1, norm, fallback=())
    capped = engine.AffineConicProgram(lay, blocks, 1, norm, fallback=(),
                                       options={"max_iter": 1})
    assert plain.options == {} and capped.options == {"max_iter": 1}
    ok = plain.solve([[0.1]])
    assert ok.status == "optimal" and ok.t > 0
    cut = capped.solve([[0.1]])
    assert cut.status != "optimal" and cut.x is None and cut.t is None
    # the defaults untouched: a new programme's first solve is the first one's, to the bit
    again = engine.AffineConicProgram(lay, blocks, 1, norm, fallback=()).solve([[0.1]])
    assert again.t == ok.t
    lifted = families.make("lifted", *system_matrices(1.0, 2.0, "full"), 1.0).program
    assert lifted.options == {}
    # fixed once built (a kept solver would not see a change), and only Clarabel's names
    with pytest.raises(TypeError):
        capped.options["max_iter"] = 50
    with pytest.raises(ValueError, match="'max_iters': no Clarabel setting"):
        engine.AffineConicProgram(lay, blocks, 1, norm, options={"max_iters": 1})
    assert "iterative_refinement_enable" not in engine.CLARABEL_OPTIONS
    assert engine.LARGE_PROGRAMME_OPTIONS == {"iterative_refinement_enable": False}


def _weighted(V, p):
    """Three blocks, the last two weighted by their own parameter (p[1], p[2]), one of
    them also by the shared p[0]."""
    P = V["P"]
    return [P, p[1] * P - np.eye(2) * P[..., :1, :1], (p[2] + 3 * p[0]) * P + P]


def test_exclusive_parameters_compile_to_the_same_blocks():
    """Declaring the grid weights exclusive gives the coefficients of the generic
    compilation (one evaluation per parameter), and a wrong declaration is refused."""
    lay = engine.Layout([("P", "sym", 2)])
    norm = lambda V: np.trace(V["P"], axis1=-2, axis2=-1)  # noqa: E731
    generic = engine.AffineConicProgram(lay, _weighted, 3, norm)
    fast = engine.AffineConicProgram(lay, _weighted, 3, norm, exclusive=[1, 2])
    for g, f in zip(generic.blocks, fast.blocks, strict=True):
        np.testing.assert_array_equal(g["C0"], f["C0"])
        assert sorted(g["Cp"]) == sorted(f["Cp"])
        for i in g["Cp"]:
            np.testing.assert_allclose(f["Cp"][i], g["Cp"][i], atol=1e-15)
    with pytest.raises(ValueError, match="exclusive|not affine"):
        engine.AffineConicProgram(lay, lambda V, p: [(p[1] + p[2]) * V["P"]], 3, norm,
                                  exclusive=[1, 2])
    # the lifted family declares its grid weights: its blocks are those of the generic way
    A, B = system_matrices(1.0, 2.0, "full")
    lifted = families.make("lifted", A, B, 1.0).program
    again = engine.AffineConicProgram(lifted.layout, lifted_blocks(A, B), lifted.n_params,
                                      norm)
    for g, f in zip(again.blocks, lifted.blocks, strict=True):
        assert sorted(g["Cp"]) == sorted(f["Cp"])
        for i in g["Cp"]:
            np.testing.assert_allclose(f["Cp"][i], g["Cp"][i], atol=1e-13)


def lifted_blocks(A, B):
    fam = families.make("lifted", A, B, 1.0)
    return lambda V, p: fam.program_blocks(V["P"], p)


@pytest.mark.parametrize("method", families.METHODS)
def test_compiled_values_match_a_direct_assembly(method, rng):
    """The affine value map of the compiled pattern equals the data built at p."""
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make(method, A, B, 1.0)
    prog = fam.program_for(LAM2)
    for n_points in (1, 3) if fam.supports_vertices else (1,):
        pts = [rng.normal(size=prog.n_params) for _ in range(n_points)]
        dense, b, _ = prog.conic_data(pts)
        c = prog.compiled(n_points)
        vals, bb = prog.data(pts)
        rebuilt = np.zeros(c["shape"])
        rebuilt[c["rows"], c["cols"]] = vals
        np.testing.assert_allclose(rebuilt, dense, atol=1e-12)
        np.testing.assert_allclose(bb, b, atol=1e-12)


@pytest.mark.parametrize("method", families.METHODS)
def test_margin_slope_from_the_duals_matches_finite_differences(method):
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make(method, A, B, 1.0)
    for alpha in (0.05, 0.1):
        r = fam.test(LAM2, alpha)
        r2 = fam.test(LAM2, alpha + 1e-5)
        fd = (r2.margin - r.margin) / 1e-5
        assert r.slope == pytest.approx(fd, rel=2e-2, abs=1e-6)
