"""The polar certificate V(y) = |y|² p(θ) found by a solver (sdconsensus.families.polar_search):
the paper's slowest mode certified within 5 % of the best upper bound, the certificate
holding densely in h and along the worst and random sequences, a minimum interval, and
two-dimensional systems only.  ``full_lam2`` (tests/conftest.py) is that certificate."""
import numpy as np
import pytest
from helpers import worst_log_ratio as _worst_log_ratio

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map, system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
HS = np.unique(np.concatenate([np.geomspace(1e-7, 1.0, 5000), np.linspace(1e-4, 1.0, 5000)]))


@pytest.mark.xdist_group("polar")
def test_paper_lambda2_reaches_the_bound(full_lam2):
    """The full protocol's slowest mode: within 5 % of the best upper bound (here 1.1 %)."""
    A, Bd, res = full_lam2
    ub = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())["upper_bound"]
    assert res.alpha == pytest.approx(0.2929, abs=1e-3)
    assert ub == pytest.approx(0.2961, abs=5e-4)
    assert 0.95 * ub <= res.alpha <= ub
    # better than any quadratic function of the sampled state
    lifted = families.make("lifted", A, Bd, 1.0).max_alpha(1.0).alpha
    assert res.alpha > lifted + 0.02


@pytest.mark.xdist_group("polar")
def test_certificate_holds_densely(full_lam2):
    """V(Φ(h)u_θ) ≤ e^{−2αh}V(u_θ) on 10⁴ values of h down to 1e-7 s and 256 of θ."""
    A, Bd, res = full_lam2
    assert _worst_log_ratio(res.certificate, A, Bd, HS) <= 0.0


@pytest.mark.xdist_group("polar")
def test_certificate_decays_along_the_worst_and_random_sequences(full_lam2, rng):
    A, Bd, res = full_lam2
    c = res.certificate
    worst = bounds.parse_sequence(
        bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())["worst_sequence"])
    assert worst.size > 100  # a burst of short intervals
    seqs = [np.tile(worst, 3), rng.uniform(1e-3, 1.0, 300),
            np.where(rng.random(300) < 0.5, 1.0, 1e-3)]
    steps = {h: interval_map(A, Bd, h) for h in np.unique(np.concatenate(seqs))}
    for seq in seqs:
        for y0 in (np.array([1.0, 0.0]), np.array([0.3, -1.0])):
            y, t, V0 = y0, 0.0, c.value(y0)
            for h in seq:
                y = steps[h] @ y
                t += h
                assert c.value(y) <= V0 * np.exp(-2 * c.alpha * t) * (1 + 1e-9)


def test_minimum_interval_certifies_more_and_holds_on_its_range():
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = LAM[0] * B
    h_min = 0.5
    res = families.make("polar", A, B, 1.0, CertificationSettings(h_min=h_min)).max_alpha(LAM[0])
    free = families.make("polar", A, B, 1.0).max_alpha(LAM[0])
    ub = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings(h_min=h_min))
    assert res.alpha > free.alpha
    assert res.alpha <= ub["upper_bound"]
    assert _worst_log_ratio(res.certificate, A, Bd, np.linspace(h_min, 1.0, 2000)) <= 0.0


def test_only_two_dimensional_systems():
    with pytest.raises(ValueError, match="2-dimensional"):
        families.make("polar", np.eye(3), np.eye(3), 1.0)


def test_the_search_grid_grows_with_the_order():
    from sdconsensus.families.polar_search import PolarFamily, search_size

    assert search_size(1) == search_size(8) == (64, 16)
    assert search_size(16) == (128, 32) and search_size(32) == (256, 64)
    A, B = system_matrices(1.0, 2.0, "full")
    fam = PolarFamily(A, B, 1.0, order=16)
    prog, h, _ = fam._program(0.5)
    # positivity, the continuous-time rows and one block of 128 θ rows per h point
    assert [b["size"] for b in prog.blocks] == [128] * (2 + h.size)
    assert PolarFamily(A, B, 1.0, order=16, cells=8).cells == 8
