"""The solver adapters and the fallback chain (sdconsensus.engine.backends): solver faults
never certified, the fallback recovering from a failing primary, and solver output kept off
stdout."""

import os

import pytest

from sdconsensus import engine, families
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAM2 = float(spectrum(from_spec("paper").adjacency).eigenvalues[1])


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
    # a linear programme goes to the dense interior-point method first: fault it alike
    real_lp = prog._solve_dense_lp
    prog._solve_dense_lp = lambda points: faulty(points) if points[0][0] > 0.05 \
        else real_lp(points)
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


def test_solver_failures_never_reach_stdout(capfd):
    """Huge gains: Clarabel fails, SCS is tried (bounded) and fails; nothing on stdout."""
    A, B = system_matrices(1.0, 1e4, "full")
    res = families.make("derived", A, B, 1.0).max_alpha(LAM2, tol=1e-4)
    out, _ = capfd.readouterr()
    assert out == ""
    assert res.solver_failures > 0 and res.alpha is None  # a failure is "not certified"


@pytest.mark.parametrize("method", ["derived", "lifted"])
def test_one_clarabel_solver_is_kept_and_updated(method):
    """The solver object is built once per (points, equilibration, cone form) and updated
    at every later step and mode, with Clarabel's options of engine.CLARABEL_OPTIONS."""
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make(method, A, B, 1.0)
    fam.max_alpha(LAM2)
    solvers = fam.program_for(LAM2)._solvers
    key = (1, True, True)  # one point, equilibrated, 2 × 2 blocks as second-order cones
    assert list(solvers) == [key]
    first = solvers[key]
    res = fam.max_alpha(-0.9009688679024188)
    assert res.n_solves > 1 and list(solvers) == [key] and solvers[key] is first
