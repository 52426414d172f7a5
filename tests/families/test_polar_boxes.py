"""The polar proof's boxes (sdconsensus.families.polar_boxes): the final bisection that
evaluates only the boxes failing at its top, against the plain bisection (also inside
polar_rate) and on bounds that are not monotone or not finite, and the boxes' bounds against
the formula polar_rate used before.  ``full_lam2`` (tests/conftest.py) is the polar
certificate of the paper's slowest mode."""
import numpy as np
import pytest

from sdconsensus.families import polar_boxes
from sdconsensus.families import polar_proof as polar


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
