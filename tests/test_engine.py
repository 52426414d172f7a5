"""The certification engine: assembly, sensitivities, the search, and solver faults."""
import os

import numpy as np
import pytest

from sdconsensus import engine, families
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAM2 = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])


def test_layout_round_trip(rng):
    lay = engine.Layout([("P", "sym", 3), ("Q", "mat", (2, 3)), ("e", "vec", 4)])
    assert lay.size == 6 + 6 + 4
    x = rng.normal(size=lay.size)
    V = lay.unpack(x)
    np.testing.assert_array_equal(V["P"], V["P"].T)
    assert V["Q"].shape == (2, 3) and V["e"].shape == (4,)
    batch = lay.unpack(np.vstack([x, 2 * x]))
    np.testing.assert_allclose(batch["P"][1], 2 * V["P"])
    np.testing.assert_allclose(batch["Q"].T[0], V["Q"].T)  # Batch transposes each matrix


def _toy(blocks, n_params=2):
    lay = engine.Layout([("P", "sym", 2)])
    return engine.AffineConicProgram(lay, blocks, n_params,
                                     lambda V: np.trace(V["P"], axis1=-2, axis2=-1))


def test_non_affine_blocks_are_refused():
    A = np.array([[0.0, 1.0], [-1.0, -1.0]])
    with pytest.raises(ValueError, match="not affine"):
        _toy(lambda V, p: [V["P"], -(A.T @ V["P"] + V["P"] @ A) - p[0] ** 2 * V["P"]])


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


def test_search_on_a_known_threshold():
    """Feasible iff α < root; margin linear in α: the bracket closes on the root."""
    for root in (0.0123, 0.2, 0.49):
        def test(a, root=root):
            t = 0.1 * (root - a)
            ok = a < root
            return engine.Test("c" if ok else None, t, False, -0.1 if ok else None)

        res = engine.max_alpha(test, 0.5, 1e-4)
        assert root - 1e-4 <= res.alpha < root
        assert res.n_solves <= 6
        # every accepted point is a tested, feasible one
        assert all(a < root for a, _ in res.accepted)


def test_search_without_slopes_is_a_bisection():
    def test(a):
        return engine.Test("c" if a < 0.3 else None, None, False)

    res = engine.max_alpha(test, 0.5, 1e-4)
    assert 0.3 - 1e-4 <= res.alpha < 0.3 and res.n_solves <= 16


def test_search_infeasible_at_zero_certifies_nothing():
    res = engine.max_alpha(lambda a: engine.Test(None, -1.0, False), 0.5, 1e-4)
    assert res.alpha is None and res.n_solves == 2  # the probe and α = 0


# -- solver faults, the same for every family -------------------------------------
def _inject(fam, fault):
    """Make every Clarabel solve with α > 0.05 fail in one way."""
    prog = fam.program_for(LAM2)
    real = prog._solve_clarabel

    def faulty(points, equilibrate=True):
        if points[0][0] <= 0.05:
            return real(points, equilibrate)
        if fault == "raise":
            raise RuntimeError("injected solver crash")
        if fault == "inaccurate":
            return engine.Solution("AlmostSolved", None, None, "clarabel")
        sol = real(points, equilibrate)
        if sol.x is not None:
            sol.x = -sol.x  # every matrix negated: fails any re-check
        return sol

    prog._solve_clarabel = faulty
    return fam


@pytest.fixture(scope="module")
def unfaulted():
    A, B = system_matrices(1.0, 2.0, "full")
    return {m: families.make(m, A, B, 1.0).max_alpha(LAM2).alpha for m in families.METHODS}


@pytest.mark.parametrize("method", families.METHODS)
@pytest.mark.parametrize("fault", ["raise", "inaccurate", "bad_matrices"])
def test_solver_faults_are_not_certified(method, fault, unfaulted):
    A, B = system_matrices(1.0, 2.0, "full")
    fam = _inject(families.make(method, A, B, 1.0, fallback=()), fault)
    res = fam.max_alpha(LAM2)
    assert res.solver_failures >= 3  # the probe and the steps above 0.05
    tested = max(a for a, _ in res.accepted)
    assert 0.05 - 1e-4 <= tested <= 0.05
    # what is reported never exceeds what the unfaulted family certifies; a family that
    # verifies its candidates reports what the verification proves for one found below 0.05
    assert res.alpha <= unfaulted[method] + 1e-9
    if type(fam).finalize is engine.ConicFamily.finalize:
        assert res.alpha == tested


@pytest.mark.parametrize("method", families.METHODS)
@pytest.mark.parametrize("fault", ["raise", "inaccurate"])
def test_fallback_solver_recovers_from_a_failing_primary(method, fault, unfaulted):
    """With Clarabel failing above α = 0.05, SCS (its answers re-checked) carries on."""
    A, B = system_matrices(1.0, 2.0, "full")
    fam = _inject(families.make(method, A, B, 1.0, fallback=("SCS",)), fault)
    res = fam.max_alpha(LAM2)
    assert 0.05 < res.alpha <= unfaulted[method] + 2e-4
    assert res.certificate.checked_margin > 0.5 * fam.margin


def test_solver_output_on_stdout_is_captured(capfd):
    with engine.quiet_stdout():
        os.write(1, b"KKT matrix ERROR from C code\n")
    out, _ = capfd.readouterr()
    assert out == ""
