"""The 2 × 2 PSD blocks as second-order cones (sdconsensus.engine.soc_form): the rows of the
map, the new pattern and its value map against a dense product, and Clarabel's optimum,
duals and sensitivities in both forms."""

import numpy as np
import pytest
from scipy import sparse

from sdconsensus import families
from sdconsensus.engine import backends
from sdconsensus.engine.layout import svec_index
from sdconsensus.engine.soc_form import M, soc_form
from sdconsensus.modes import system_matrices


def test_a_2x2_block_is_psd_exactly_when_its_image_is_in_the_cone(rng):
    rows, cols, w = svec_index(2)
    for _ in range(2000):
        X = rng.normal(size=(2, 2))
        X = X + X.T + rng.normal() * np.eye(2)
        s = M @ (w * X[rows, cols])
        assert (np.linalg.eigvalsh(X).min() >= 0) == (s[0] >= np.hypot(s[1], s[2]))
    # the boundary: a rank-one block lies on the cone's boundary
    v = rng.normal(size=2)
    X = np.outer(v, v)
    s = M @ (w * X[rows, cols])
    assert s[0] == pytest.approx(np.hypot(s[1], s[2]), rel=1e-12)


@pytest.fixture(scope="module")
def lifted_program():
    A, B = system_matrices(1.0, 2.0, "full")
    fam = families.make("lifted", A, B, 1.0)
    return fam.program_for(0.6234898)


def test_the_new_pattern_and_values_are_the_row_map_of_the_old(lifted_program, rng):
    prog = lifted_program
    c = prog.compiled(1)
    soc = soc_form(c)
    assert soc.kinds.count(-3) == list(c["kinds"]).count(2) > 30
    p = rng.normal(size=prog.n_params)
    vals, b = prog.data([p])
    old = sparse.csc_matrix((vals, c["rows"], c["indptr"]), shape=c["shape"]).toarray()
    new = sparse.csc_matrix((soc.T @ vals, soc.rows, soc.indptr), shape=c["shape"])
    assert new.has_sorted_indices
    np.testing.assert_allclose(new.toarray(), soc.R.toarray() @ old, rtol=0, atol=1e-14)
    # R is M on every 2 × 2 block and the identity elsewhere: invertible, rows kept
    R = soc.R.toarray()
    assert abs(np.linalg.det(R)) > 0
    kept = [i for i in range(R.shape[0]) if np.count_nonzero(R[i]) == 1 and R[i, i] == 1.0]
    assert len(kept) == R.shape[0] - 3 * soc.kinds.count(-3)


def test_a_programme_without_2x2_blocks_is_left_alone():
    c = dict(kinds=[0, 1, 4, 1], shape=(13, 3), rows=np.array([0]), indptr=np.array([0, 1, 1, 1]))
    assert soc_form(c) is None


@pytest.mark.parametrize("method", ["lifted", "derived"])
def test_clarabel_finds_the_same_optimum_and_slope(method, monkeypatch):
    """At points along α of the paper's slowest mode: the same margin t*, and the same
    slope dt*/dα from the duals mapped back (z = Rᵀz'), which a central difference of t*
    confirms.  (The duals themselves need not be unique, nor the sensitivities to the
    other parameters.)"""
    A, B = system_matrices(1.0, 2.0, "full")
    lam, eps = 0.6234898, 1e-4
    out = {}
    for flag in (False, True):
        monkeypatch.setattr(backends, "SECOND_ORDER_CONES", flag)
        fam = families.make(method, A, B, 1.0)
        prog = fam.program_for(lam)

        def solve(a, fam=fam, prog=prog):
            return backends.solve_clarabel(prog, fam.points(lam, a), True, {})

        rows = []
        for a in (0.01, 0.1, 0.2, 0.26, 0.4):
            sol = solve(a)
            assert sol.status == "optimal"
            dp = (np.asarray(fam.points(lam, a + eps)) - np.asarray(fam.points(lam, a - eps)))
            slope = float(np.sum(sol.grad * dp / (2 * eps)))
            rows.append((sol.t, slope, (solve(a + eps).t - solve(a - eps).t) / (2 * eps)))
        out[flag] = np.array(rows)
    psd, soc = out[False], out[True]
    assert (soc[:, 0] < 0).any() and (soc[:, 0] > 1e-3).any()
    np.testing.assert_allclose(soc[:, 0], psd[:, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(soc[:, 1], psd[:, 1], rtol=2e-3, atol=1e-5)
    np.testing.assert_allclose(soc[:, 1], soc[:, 2], rtol=2e-3, atol=1e-5)
