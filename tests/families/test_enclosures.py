"""Rigorous enclosures of the interval map (sdconsensus.families.enclosures), checked
against the map's Taylor series in exact rational arithmetic (no arb, no numpy)."""
from fractions import Fraction

import numpy as np
import pytest
from helpers import spy

from sdconsensus.families import enclosures
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import system_matrices

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]


def _mul(X, Y):
    return [[sum(X[i][k] * Y[k][j] for k in range(len(Y))) for j in range(len(Y[0]))]
            for i in range(len(X))]


def _exact(A, Bd, h, terms=70):
    """e^{Ah}, Γ(h) and Φ(h) = e^{Ah} + Γ(h)B_d as Fractions, from the series (the tail
    after 70 terms is below 1e-40 for ‖A‖h ≤ 5)."""
    A = [[Fraction(float(x)) for x in row] for row in A]
    Bd = [[Fraction(float(x)) for x in row] for row in Bd]
    h = Fraction(float(h))
    m = len(A)
    power = [[Fraction(int(i == j)) for j in range(m)] for i in range(m)]
    E = [[Fraction(0)] * m for _ in range(m)]
    G = [[Fraction(0)] * m for _ in range(m)]
    fact = Fraction(1)
    for k in range(terms):
        hk = h ** k / fact
        for i in range(m):
            for j in range(m):
                E[i][j] += hk * power[i][j]
                G[i][j] += hk * h / (k + 1) * power[i][j]
        power = _mul(power, A)
        fact *= k + 1
    GB = _mul(G, Bd)
    Phi = [[E[i][j] + GB[i][j] for j in range(m)] for i in range(m)]
    return E, G, Phi


def _inside(exact, mid, rad, slack=1e-35):
    return all(abs(exact[i][j] - Fraction(float(mid[i, j]))) <= Fraction(float(rad[i, j]))
               + Fraction(slack) for i in range(len(exact)) for j in range(len(exact)))


@pytest.mark.parametrize("variant", ["full", "position", "self_sampled"])
def test_enclosures_contain_the_exact_maps_and_are_tight(rng, variant):
    A, B = system_matrices(1.0, 2.0, variant)
    Bd = LAM[0] * B
    hs = np.concatenate([[1e-9, 1e-3], rng.uniform(1e-6, 2.0, 6)])
    enc = enclosures.map_enclosures(A, Bd, hs)
    Acl = A + Bd
    for i, h in enumerate(hs):
        E, G, Phi = _exact(A, Bd, h)
        assert _inside(Phi, enc["mid"][i], enc["rad"][i])
        # the radii are at the level of the doubles' rounding, not wide
        assert np.all(enc["rad"][i] <= 1e-14 * (1 + np.abs(enc["mid"][i])))
        F = np.array([[float(x) for x in row] for row in Phi])
        Gf = np.array([[float(x) for x in row] for row in G])
        Ef = np.array([[float(x) for x in row] for row in E])
        assert np.linalg.norm(F - enc["mid"][i], 2) <= enc["err"][i] + 1e-30
        for key, M in (("phi", F), ("xi", Gf @ Acl), ("d1", Ef @ Acl), ("d2", A @ Ef @ Acl)):
            true = np.linalg.norm(M, 2)
            # an upper bound (the Frobenius norm of the enclosure), within a factor √2
            assert true * (1 - 1e-12) <= enc[key][i] <= np.sqrt(2) * true * (1 + 1e-9) + 1e-300


def test_interval_product_contains_every_product(rng):
    """Points drawn inside two interval matrices (corners included) multiply, exactly,
    into the enclosure of their product."""
    for _ in range(20):
        X, Y = rng.normal(size=(2, 3, 3)) * 10.0 ** rng.integers(-5, 5, size=(2, 1, 1))
        Xr, Yr = np.abs(rng.normal(size=(2, 3, 3))) * 1e-10 * rng.integers(0, 2)
        Z, Zr = enclosures.interval_product(X, Xr, Y, Yr)
        for _ in range(10):
            x = X + Xr * rng.choice([-1.0, 1.0, 0.3], size=X.shape)
            y = Y + Yr * rng.choice([-1.0, 1.0, -0.7], size=Y.shape)
            # x, y rounded to doubles may leave the box by an ulp: compare with the box's
            # own points only where they are inside it
            inside = np.all(np.abs(x - X) <= Xr) and np.all(np.abs(y - Y) <= Yr)
            if not inside:
                continue
            exact = _mul([[Fraction(float(v)) for v in row] for row in x],
                         [[Fraction(float(v)) for v in row] for row in y])
            assert _inside(exact, Z, Zr, slack=0)


def test_the_drift_part_is_shared_through_the_cache(monkeypatch):
    """e^{Ah} and Γ(h) are computed once per (A, h): a second mode of the same drift and a
    repeated h reuse them, another drift does not, and the results are the same."""
    calls = spy(monkeypatch, enclosures, "_exponentials", lambda A, hs: list(hs))
    monkeypatch.setattr(enclosures, "_CACHE", {})
    A, B = system_matrices(1.0, 2.0, "full")
    first = enclosures.map_enclosures(A, LAM[0] * B, [0.25, 0.5])
    again = enclosures.map_enclosures(A, LAM[0] * B, [0.5, 0.25, 0.5])
    other_mode = enclosures.map_enclosures(A, LAM[-1] * B, [0.5, 0.75])
    assert calls == [[0.25, 0.5], [0.75]]
    np.testing.assert_array_equal(again["mid"][1], first["mid"][0])
    assert not np.array_equal(other_mode["mid"][0], first["mid"][1])
    A2, _ = system_matrices(1.5, 2.0, "full")
    enclosures.map_enclosures(A2, LAM[0] * B, [0.25])
    assert calls[-1] == [0.25]


def test_a_full_cache_is_emptied_not_grown(monkeypatch):
    monkeypatch.setattr(enclosures, "_CACHE", {})
    monkeypatch.setattr(enclosures, "CACHE_SIZE", 5)
    A, _ = system_matrices(1.0, 2.0, "full")
    enclosures.drift_enclosures(A, [0.1, 0.2, 0.3, 0.4])
    enclosures.drift_enclosures(A, [0.5, 0.6])
    assert len(enclosures._CACHE) == 2


def test_a_full_cache_serves_a_call_that_mixes_kept_and_new_nodes(monkeypatch):
    """Emptied when full, the cache is refilled with every node the call asks for (the
    subdivision asks for new midpoints beside kept ends)."""
    monkeypatch.setattr(enclosures, "_CACHE", {})
    monkeypatch.setattr(enclosures, "CACHE_SIZE", 4)
    A, _ = system_matrices(1.0, 2.0, "full")
    enclosures.drift_enclosures(A, [0.1, 0.2, 0.3])
    E, Er, G, Gr = enclosures.drift_enclosures(A, [0.1, 0.4, 0.5])
    monkeypatch.setattr(enclosures, "_CACHE", {})
    fresh = enclosures.drift_enclosures(A, [0.1, 0.4, 0.5])
    np.testing.assert_array_equal(E, fresh[0])
    np.testing.assert_array_equal(Gr, fresh[3])


def test_tiny_maps_keep_upper_bounds():
    """A fast-decaying drift: Φ(0.5) = e^{−500}I ≈ 7e-218, whose squares underflow; the
    norm bounds stay above the true norms (the squares are taken after scaling)."""
    A = -1000.0 * np.eye(2)
    enc = enclosures.map_enclosures(A, np.zeros((2, 2)), [0.5])
    true = np.exp(-500.0)
    assert enc["phi"][0] >= true and enc["phi"][0] <= 2 * true
    assert enc["d1"][0] >= 1000 * true and enc["err"][0] > 0
