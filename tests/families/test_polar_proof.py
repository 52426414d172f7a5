"""The polar certificate V(y) = |y|² p(θ) proved without a solver
(sdconsensus.families.polar_proof): the trigonometric basis and its coefficient bounds, the
quadratic form of order one, the verification refusing what does not hold, and the interval
enclosures it keeps per mode (the enclosures themselves: test_enclosures.py), and its boxes'
bounds and final bisection (sdconsensus.families.polar_boxes).
``full_lam2`` (tests/conftest.py) is the polar certificate of the paper's slowest mode."""
import numpy as np
import pytest
from helpers import worst_log_ratio as _worst_log_ratio

from sdconsensus.families import polar_boxes
from sdconsensus.families import polar_proof as polar
from sdconsensus.graphs import from_spec, spectrum
from sdconsensus.modes import interval_map

LAM = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
HS = np.unique(np.concatenate([np.geomspace(1e-7, 1.0, 5000), np.linspace(1e-4, 1.0, 5000)]))


def test_basis_derivatives_and_coefficient_bounds(rng):
    K = 5
    c = rng.normal(size=2 * K + 1)
    th = np.linspace(0, np.pi, 20001)
    p = polar.basis(th, K) @ c
    P = polar.derivative_sums(c, K)
    for n in range(4):
        exact = polar.basis(th, K, n) @ c
        if n < 3:  # the derivative of the n-th is the (n+1)-th
            fd = np.gradient(exact, th)
            np.testing.assert_allclose(fd[5:-5], (polar.basis(th, K, n + 1) @ c)[5:-5],
                                       rtol=1e-3, atol=1e-3 * (1 + np.abs(fd).max()))
        assert np.abs(exact).max() <= P[n]
    assert p.min() >= -P[0]


def test_order_one_is_a_quadratic_form(rng):
    """K = 1: |y|²(c0 + c1 cos 2θ + c2 sin 2θ) = yᵀPy with P = [[c0+c1, c2], [c2, c0−c1]]."""
    c = np.array([1.0, 0.3, -0.2])
    cert = polar.PolarCertificate(0.0, 0.0, c, 1, 0.0, 0.0)
    P = np.array([[c[0] + c[1], c[2]], [c[2], c[0] - c[1]]])
    y = rng.normal(size=(50, 2))
    np.testing.assert_allclose(cert.value(y), np.einsum("ni,ij,nj->n", y, P, y), rtol=1e-12)


@pytest.mark.xdist_group("polar")
def test_verification_refuses_what_does_not_hold(full_lam2):
    A, Bd, res = full_lam2
    c = res.certificate
    # a bump in p: the verified rate drops, and what it proves still holds densely
    bumped = c.coef.copy()
    bumped[5] += 0.05
    rate, _ = polar.polar_rate(bumped, c.order, A, Bd, 1.0)
    assert rate < c.alpha - 1e-3
    weaker = polar.PolarCertificate(rate, c.lam, bumped, c.order, rate, 0.0)
    assert _worst_log_ratio(weaker, A, Bd, HS[::5]) <= 0.0
    # a p that is negative somewhere proves nothing
    bad = c.coef.copy()
    bad[0] = -0.1
    assert polar.polar_rate(bad, c.order, A, Bd, 1.0)[0] == -np.inf
    # an unstable system: nothing
    rate, _ = polar.polar_rate(np.array([1.0, 0.0, 0.0]), 1, np.array([[0.1, 1.0], [0.0, 0.1]]),
                               np.zeros((2, 2)), 1.0)
    assert rate == -np.inf or rate < 0


@pytest.mark.xdist_group("polar")
def test_a_floor_stops_only_verifications_that_cannot_reach_it(full_lam2):
    """With a floor below the rate the pass proves, the same rate and boxes; above it, a
    refusal (-inf) after fewer boxes than the full pass."""
    A, Bd, res = full_lam2
    c = res.certificate
    rate, boxes = polar.polar_rate(c.coef, c.order, A, Bd, 1.0)
    assert rate > 0.29
    assert polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate - 1e-3) == (rate, boxes)
    assert polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate) == (rate, boxes)
    stopped, counted = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, floor=rate + 1e-3)
    assert stopped == -np.inf and counted < boxes


@pytest.mark.xdist_group("polar")
def test_shared_enclosures_and_the_subdivision(full_lam2):
    """Enclosures kept between verifications of one mode change nothing; the subdivision
    finishes most boxes at the first resolution, so it proves with fewer boxes than a
    uniform grid at its finest resolution would hold; and the rate proved never exceeds
    the rate ``p`` attains on a dense grid (the verification can only lose)."""
    A, Bd, res = full_lam2
    c = res.certificate
    alone = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4)
    nodes = {}
    first = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4, nodes=nodes)
    assert first == alone and len(nodes) > 30
    kept = dict(nodes)
    again = polar.polar_rate(c.coef, c.order, A, Bd, 1.0, tol=1e-4, nodes=nodes)
    assert again == alone and all(nodes[h] is kept[h] for h in kept)
    # the enclosures of one mode never serve another (they would prove a wrong rate)
    with pytest.raises(ValueError, match="another mode"):
        polar.polar_rate(c.coef, c.order, A, 0.99 * Bd, 1.0, tol=1e-4, nodes=nodes)
    rate, boxes = alone
    dense = polar.PolarCertificate(0.0, 0.0, c.coef, c.order, 0.0, 0.0)
    assert 0.2935 < rate <= _attained_rate(dense, A, Bd)
    # 2049 θ nodes on each of ~50 cells would be the uniform grid of the finest boxes
    assert boxes < 50 * 2048 / 2


def _attained_rate(cert, A, Bd):
    """min over a dense (h, θ) grid of −ln(V(Φ(h)u_θ)/p(θ))/(2h): what p attains."""
    th = np.linspace(0, np.pi, 1024, endpoint=False)
    U = np.stack([np.cos(th), np.sin(th)], -1)
    hs = np.linspace(1e-3, 1.0, 2000)
    Y = np.einsum("hab,ib->hia", interval_map(A, Bd, hs), U)
    return float((-np.log(cert.value(Y) / cert.p(th)[None]) / (2 * hs[:, None])).min())


class _Bounds:
    """Box bounds ``F_i(α)`` given as a vectorised function, counting the boxes evaluated."""

    def __init__(self, f, n):
        self.f, self.n, self.evaluated = f, n, 0

    def __call__(self, alpha, idx=None):
        idx = np.arange(self.n) if idx is None else idx
        self.evaluated += idx.size
        return self.f(alpha)[idx]


def _plain_bisection(bound, least, top):
    """The final bisection on every box, as written before boxes were pruned."""
    def holds(a):
        return bound(a).max() <= 0

    lo, hi = least, top
    if not holds(lo):
        lo = -np.inf if not holds(0.0) else 0.0
        hi = least
    if holds(hi):
        lo = hi
    for _ in range(40 if lo == 0.0 else 24):
        if not (lo > -np.inf and hi - lo > 1e-12 * max(1.0, hi)):
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return lo


def test_the_final_bisection_evaluates_only_failing_boxes(rng):
    """Increasing bounds: the pruned bisection returns the plain one's α to the bit, in
    every case of the bracket (both ends hold, the top fails, the bottom fails), and on a
    fraction of the box evaluations."""
    n = 4000
    roots = 0.3 + 0.01 * rng.random(n)  # box i holds up to its root
    slope = 1 + rng.random(n)

    def f(a):
        return slope * (np.exp(a) - np.exp(roots))

    for least, top in [(0.29, 0.2995), (0.29, 0.32), (0.2995, 0.32), (0.31, 0.32)]:
        pruned, plain = _Bounds(f, n), _Bounds(f, n)
        got = polar_boxes.largest_holding(pruned, least, top)
        assert got == _plain_bisection(plain, least, top)
        assert got == -np.inf or f(got).max() <= 0
        if least < roots.min() < top:
            assert roots.min() - (top - least) * 2.0 ** -23 < got <= roots.min()
            assert pruned.evaluated < 0.25 * plain.evaluated


def test_the_final_bisection_checks_its_answer_on_every_box():
    """A bound that is not monotone (box 1 fails only inside a window below the top, where
    box 0's root lies): pruning drops box 1 at the top and lands in its window; the check
    on every box catches that and the answer is the plain bisection's, where all hold.
    A NaN bound counts as failing."""
    def f(a):
        window = 1.0 if 0.30 < a < 0.36 else -1.0
        return np.array([a - 0.35, window])

    got = polar_boxes.largest_holding(_Bounds(f, 2), 0.2, 0.4)
    assert got == _plain_bisection(_Bounds(f, 2), 0.2, 0.4)
    assert f(got).max() <= 0 and got <= 0.30
    nan = polar_boxes.largest_holding(_Bounds(lambda a: np.array([a - 0.35, np.nan]), 2), 0.2, 0.4)
    assert nan == -np.inf


def _former_box_bound(bx, alpha, norms, P, fp):
    """A box's bound as ``polar_rate`` computed it before :class:`BoxBounds` (term by
    term in the same order), the reference the class must reproduce to the bit."""
    P0, P1, P2, P3 = P
    G = np.sqrt(4 * P0 ** 2 + P1 ** 2)
    H = np.sqrt((2 * P0) ** 2 + 2 * P1 ** 2 + (2 * P0 + P2) ** 2)
    dH = 2 * H + np.sqrt((2 * P1) ** 2 + 2 * P2 ** 2 + (2 * P1 + P3) ** 2)
    d0, d1, d2, xi = norms
    hc = np.stack([bx["ha"], bx["ha"], bx["hb"], bx["hb"]])
    mhh = np.exp(2 * alpha * bx["hb"]) * (4 * alpha ** 2 * P0 * d0 ** 2
                                          + 4 * alpha * G * d0 * d1 + H * d1 ** 2 + G * d0 * d2)
    E = np.exp(2 * alpha * bx["hb"])
    direct = E * (H + G) * d0 ** 2 + P2
    small = np.where(xi < 0.9, xi, 0.9)
    near = E * (H * xi * (2 + xi) + dH * small / np.sqrt(1 - small ** 2)
                + 2 * G * (1 + xi) * xi) + (E - 1) * P2
    curv = np.where(xi < 0.9, np.minimum(direct, near), direct)
    rem_h = (bx["hb"] - bx["ha"]) ** 2 * mhh
    rem_t = (bx["tb"] - bx["ta"]) ** 2 * curv
    corner = (np.exp(2 * alpha * hc) * bx["Vu"] - bx["p"]).max(axis=0)
    return corner + (rem_h + rem_t) / 8 * (1 + 1e-12) + fp, rem_h, rem_t


@pytest.mark.xdist_group("polar")
def test_box_bounds_reproduce_the_former_formula_to_the_bit(full_lam2, rng):
    """On boxes of the paper's slowest mode: the bounds (and remainders) of all boxes and of
    a subset are the former formula's to the bit, and they increase with α (what the
    pruned bisection relies on)."""
    A, Bd, res = full_lam2
    c = res.certificate
    ev = polar._Evaluator(c.coef, c.order, A, Bd)
    ha = np.sort(rng.uniform(1e-3, 0.99, 300))
    hb = ha + rng.uniform(1e-4, 1e-2, ha.size)
    ta = rng.uniform(0, np.pi - 0.05, ha.size)
    tb = ta + rng.uniform(1e-3, 0.05, ha.size)
    h4, t4 = np.stack([ha, ha, hb, hb]), np.stack([ta, tb, ta, tb])
    Vu, _, p = (x.reshape(4, -1) for x in ev.point_values(h4.ravel(), t4.ravel()))
    bx = dict(ha=ha, hb=hb, ta=ta, tb=tb, Vu=Vu, p=p)
    norms = polar._segment_norm_bounds(ev, ha, hb)
    bounds = polar_boxes.BoxBounds(bx, norms, ev.P, 1e-12)
    idx = np.flatnonzero(rng.random(ha.size) < 0.3)
    previous = None
    for alpha in (0.0, 0.1, 0.29, 0.3, 0.5):
        F, rem_h, rem_t = bounds.parts(alpha)
        for mine, former in zip((F, rem_h, rem_t), _former_box_bound(bx, alpha, norms, ev.P,
                                                                     1e-12), strict=True):
            np.testing.assert_array_equal(mine, former)
        np.testing.assert_array_equal(bounds(alpha, idx), F[idx])
        assert (rem_h > 0).all() and (rem_t > 0).all()
        if previous is not None:
            assert (previous <= F).all()
        previous = F


@pytest.mark.xdist_group("polar")
def test_polar_rate_is_the_plain_bisections(full_lam2, monkeypatch):
    """The whole verification with the pruned bisection gives the rates and box counts of
    the plain one: with and without h_min, at two tolerances, and when the node budget
    ends the subdivision."""
    A, Bd, res = full_lam2
    c = res.certificate
    cases = [dict(tol=1e-3), dict(tol=1e-4), dict(tol=1e-3, h_min=0.3),
             dict(tol=1e-3, max_nodes=3000)]
    pruned = [polar.polar_rate(c.coef, c.order, A, Bd, 1.0, **kw) for kw in cases]
    monkeypatch.setattr(polar, "largest_holding", _plain_bisection)
    plain = [polar.polar_rate(c.coef, c.order, A, Bd, 1.0, **kw) for kw in cases]
    assert pruned == plain
    assert pruned[0][0] > 0.29 and 0 < pruned[3][0] < pruned[0][0]
