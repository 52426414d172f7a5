"""The lifted certificate (sdconsensus.families.lifted): a quadratic function of the sampled
state found on a grid of intervals and verified on every admissible interval; its values on
the paper's example, soundness between and below the grid points, along adversarial and
random sequences, the verification refusing what does not hold, both backends, and a
benchmark system."""
import numpy as np
import pytest

from sdconsensus import families
from sdconsensus.analysis.bounds import constant_sampling_bound, sequence_bound
from sdconsensus.families import lifted
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map, system_matrices
from sdconsensus.settings import CertificationSettings

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
BENCH_A = np.array([[0.0, 1.0], [0.0, -0.1]])
BENCH_BD = np.array([[0.0, 0.0], [-0.375, -1.15]])
HS = np.unique(np.concatenate([np.geomspace(1e-7, 1.0, 10000), np.linspace(1e-4, 1.0, 10000)]))


@pytest.fixture(scope="module")
def paper_lifted():
    out = {}
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        fam = families.make("lifted", A, B, 1.0)
        for lam in LAM:
            out[variant, lam] = (A, lam * B, fam.max_alpha(lam))
    return out


def _log_contraction(P, A, Bd, alpha, hs):
    """max over h of ln‖RΦ(h)R⁻¹‖ + αh (P = RᵀR): ≤ 0 means V shrinks by e^{−2αh}."""
    R = np.linalg.cholesky(P).T
    Ri = np.linalg.inv(R)
    n = np.linalg.norm(R @ interval_map(A, Bd, hs) @ Ri, ord=2, axis=(1, 2))
    return float((np.log(n) + alpha * hs).max())


def test_lifted_values_on_paper_example(paper_lifted):
    """Not lower than the robust-SDP certificate this replaces (0.2553, 0.1711)."""
    full2 = paper_lifted["full", LAM[0]][2].alpha
    pos2 = paper_lifted["position", LAM[0]][2].alpha
    fulln = paper_lifted["full", LAM[-1]][2].alpha
    zero = paper_lifted["full", LAM[1]][2].alpha
    assert full2 == pytest.approx(0.2651, abs=1e-3) and full2 >= 0.2553
    assert pos2 == pytest.approx(0.1745, abs=1e-3) and pos2 >= 0.1711
    assert fulln == pytest.approx(0.3218, abs=1e-3)
    # the λ = 0 mode (A a Jordan block, no sampled term): close to its true rate 1
    assert zero >= 0.95


def test_lifted_is_sound_between_and_below_grid_points(paper_lifted):
    """Dense check of Φ(h)ᵀPΦ(h) ⪯ e^{−2αh}P on 20,000 h, down to 1e-7 s."""
    for (variant, lam), (A, Bd, res) in paper_lifted.items():
        c = res.certificate
        assert _log_contraction(c.P, A, Bd, c.alpha, HS) <= 0.0, (variant, lam)
        assert c.alpha <= constant_sampling_bound(A, Bd, 1.0).upper_bound + 1e-9


def test_lifted_decays_under_adversarial_and_random_sequences(paper_lifted, rng):
    for (_variant, _lam), (A, Bd, res) in paper_lifted.items():
        c = res.certificate
        worst = sequence_bound(A, Bd, 1.0).sequence
        seqs = [np.tile(worst, 200 // len(worst)), rng.uniform(1e-3, 1.0, 200),
                np.where(rng.random(200) < 0.5, 1.0, 1e-3)]
        for seq in seqs:
            y = np.array([1.0, -0.3])
            V0 = y @ c.P @ y
            t = 0.0
            for h in seq:
                y = interval_map(A, Bd, h) @ y
                t += h
                assert y @ c.P @ y <= V0 * np.exp(-2 * c.alpha * t) * (1 + 1e-9)


def test_verification_is_below_the_pointwise_rate_and_close_to_it(paper_lifted):
    for (_variant, _lam), (A, Bd, res) in paper_lifted.items():
        c = res.certificate
        v = lifted.verify_rate(c.P, A, Bd, 1.0)
        R = np.linalg.cholesky(c.P).T
        Ri = np.linalg.inv(R)
        n = np.linalg.norm(R @ interval_map(A, Bd, HS) @ Ri, ord=2, axis=(1, 2))
        pointwise = float((-np.log(n) / HS).min())
        assert v.alpha == pytest.approx(c.alpha)
        assert v.alpha <= pointwise
        assert v.alpha >= pointwise - 2e-4  # the cells bind within the refinement target
        # the cells tile [h1, τ̄] without gaps
        assert v.edges[0] == pytest.approx(1e-6) and v.edges[-1] == pytest.approx(1.0)
        assert np.all(np.diff(v.edges) > 0)


def test_verification_rejects_what_does_not_hold(paper_lifted):
    A, Bd, res = paper_lifted["full", LAM[0]]
    P = res.certificate.P
    # a P that is not positive definite proves nothing
    assert lifted.verify_rate(-P, A, Bd, 1.0).alpha == -np.inf
    # an unstable system: no P proves a rate ≥ 0
    assert lifted.verify_rate(np.eye(2), np.array([[0.1, 1.0], [0.0, 0.1]]),
                              np.zeros((2, 2)), 1.0).alpha < 0
    # a rotated P: the verified rate drops and stays below the pointwise rate
    Q = np.array([[np.cos(1.0), -np.sin(1.0)], [np.sin(1.0), np.cos(1.0)]])
    bad = lifted.verify_rate(Q @ P @ Q.T, A, Bd, 1.0)
    assert bad.alpha < res.alpha - 0.01
    assert _log_contraction(Q @ P @ Q.T, A, Bd, bad.alpha, HS) <= 0


def test_backends_agree():
    A, B = system_matrices(1.0, 2.0, "full")
    a = families.make("lifted", A, B, 1.0, CertificationSettings(cells=8, backend="clarabel"))
    b = families.make("lifted", A, B, 1.0, CertificationSettings(cells=8, backend="cvxpy"))
    a, b = a.max_alpha(LAM[0]), b.max_alpha(LAM[0])
    assert a.alpha == pytest.approx(b.alpha, abs=5e-4)


def test_benchmark_system_rate():
    res = families.make("lifted", BENCH_A, BENCH_BD, 1.0).max_alpha(1.0)
    bound = constant_sampling_bound(BENCH_A, BENCH_BD, 1.0).upper_bound
    assert 0.95 * bound <= res.alpha <= bound
    assert _log_contraction(res.certificate.P, BENCH_A, BENCH_BD, res.alpha, HS) <= 0


def _bisected_cell_rate(nm, npl, c, w, steps=200):
    """The cell rate by plain bisection on both conditions (the reference; ``w`` the
    cell's half width)."""
    lo, hi = np.zeros(c.shape), np.full(c.shape, lifted.RATE_CAP)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        arg = 1 - mid * w
        g = ((-mid * c + np.log1p(mid * w) >= np.log(nm))
             & (arg > 0) & (-mid * c + np.log(np.maximum(arg, 1e-300)) >= np.log(npl)))
        lo, hi = np.where(g, mid, lo), np.where(g, hi, mid)
    return lo


@pytest.mark.parametrize("newton_steps", [lifted.NEWTON_STEPS, 0])
def test_cell_rates_are_the_largest_rate_both_ends_hold(monkeypatch, newton_steps):
    """Newton's root of each cell (or, with no Newton step, the bisection it falls back
    to) holds at both ends of the cell and lies within a relative 2e-9 of the largest
    rate that does, found by a long bisection; cells with a norm at 1 or above prove
    nothing, and no cell is held above RATE_CAP."""
    monkeypatch.setattr(lifted, "NEWTON_STEPS", newton_steps)
    rng = np.random.default_rng(3)
    n = 4000
    c = rng.uniform(1e-6, 2.0, n)
    half = c * rng.uniform(1e-3, 0.12, n)
    nm = np.exp(-rng.uniform(0.0, 3.0, n) * c) * rng.uniform(0.9, 1.05, n)
    npl = nm * rng.uniform(0.95, 1.05, n)
    got = lifted._cell_rate(nm, npl, c, half)
    none = (nm >= 1) | (npl >= 1)
    assert np.all(got[none] == -np.inf) and none.any() and not none.all()
    ok = ~none
    # the conditions at the cell's ends, h_c ∓ w/2: w/2 = half
    ref = _bisected_cell_rate(nm[ok], npl[ok], c[ok], half[ok])
    a, w = got[ok], half[ok]
    assert np.all(-a * c[ok] + np.log1p(a * w) >= np.log(nm[ok]))
    assert np.all(-a * c[ok] + np.log(1 - a * w) >= np.log(npl[ok]))
    assert np.all(a <= ref) and np.all(a >= ref * (1 - 2e-9) - 1e-12)
    assert a.max() <= lifted.RATE_CAP
