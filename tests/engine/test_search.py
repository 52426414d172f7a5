"""The search for the largest certified α (sdconsensus.engine.search): a known threshold,
a curved margin whose root lies near the cap, a bisection without slopes, nothing
certified at α = 0, and tolerances below the float spacing of the bracket."""

import pytest

from sdconsensus import engine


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


def _curved(root, k):
    """Margin ``(1 − α)^k − (1 − root)^k``: convex for k > 1, feasible iff α < root, with
    its slope on both sides (as a linear programme's margin reports it)."""
    def test(a):
        t = (1 - a) ** k - (1 - root) ** k
        return engine.Test("c" if a < root else None, t, False, -k * (1 - a) ** (k - 1))
    return test


@pytest.mark.parametrize("k", [2.0, 3.0, 6.0])
def test_a_root_close_to_the_cap_is_reached_from_the_failed_probe(k):
    """A margin that bends upwards (k > 1) makes steps from the feasible side undershoot
    (on these, 7–11 solves when only that side was used); a root near the cap is reached
    from the failed probe's own margin and slope, without the solve at the bracket's
    bottom."""
    for root in (0.4995, 0.498, 0.45):
        res = engine.max_alpha(_curved(root, k), 0.5, 1e-4)
        assert root - 1e-4 <= res.alpha < root
        assert 0.0 not in [a for a, _ in res.accepted]
        assert res.n_solves <= 5
    # far from the cap the bottom is tried first, as before, and the bracket still closes
    far = engine.max_alpha(_curved(0.2, k), 0.5, 1e-4)
    assert 0.2 - 1e-4 <= far.alpha < 0.2 and far.accepted[0][0] == 0.0
    assert far.n_solves <= 8


def test_search_without_slopes_is_a_bisection():
    def test(a):
        return engine.Test("c" if a < 0.3 else None, None, False)

    res = engine.max_alpha(test, 0.5, 1e-4)
    assert 0.3 - 1e-4 <= res.alpha < 0.3 and res.n_solves <= 16


def test_search_infeasible_at_zero_certifies_nothing():
    res = engine.max_alpha(lambda a: engine.Test(None, -1.0, False), 0.5, 1e-4)
    assert res.alpha is None and res.n_solves == 2  # the probe and α = 0


@pytest.mark.parametrize("tol", [1e-17, 1e-300])
def test_a_tolerance_below_float_spacing_ends(tol):
    """The search's tolerance is raised to 64 spacings of its bracket: it ends."""
    calls = []

    def test(alpha):
        calls.append(alpha)
        ok = alpha <= 0.3
        return engine.Test(certificate=ok or None, margin=None, slope=None, failed=False)

    res = engine.max_alpha(test, 1.0, tol)
    assert len(calls) < 80 and res.alpha == pytest.approx(0.3, abs=1e-13)
    with pytest.raises(ValueError, match="tol"):
        engine.max_alpha(test, 1.0, float("nan"))


def test_search_from_guess_restarts_from_zero_and_counts_every_solve():
    """A guess below the threshold narrows the bracket; one above it costs its solves and
    the search starts again from 0; a guess outside (0, hi) is ignored."""
    seen = []

    def test(a):
        seen.append(a)
        ok = a <= 0.3
        return engine.Test(object() if ok else None, 0.3 - a, False)

    tops = []

    def search(lo, hi):
        tops.append(hi)
        return engine.max_alpha(test, hi, 1e-3, lo=lo, probe=False)

    plain = engine.search_from_guess(search, 0.31)
    good = engine.search_from_guess(search, 0.31, guess=0.28)
    seen.clear()
    tops.clear()
    wrong = engine.search_from_guess(search, 0.31, guess=0.305)
    assert seen[0] == 0.305 and 0.0 in seen  # the guess, then again from 0
    assert tops == [0.31, 0.305]  # below a guess not certified
    for r in (plain, good, wrong):
        assert r.alpha == pytest.approx(0.3, abs=1e-3)
    assert good.n_solves < plain.n_solves and wrong.n_solves == len(seen)
    assert engine.search_from_guess(search, 0.31, guess=0.5).n_solves == plain.n_solves
    # several guesses, largest first: the first certified starts the bracket, below
    # every one that was not
    seen.clear()
    tops.clear()
    ladder = engine.search_from_guess(search, 0.31, guess=[0.2, 0.305, 0.302])
    assert seen[:3] == [0.305, 0.302, 0.2] and 0.0 not in seen
    assert tops == [0.31, 0.305, 0.302]
    assert ladder.alpha == pytest.approx(0.3, abs=1e-3) and ladder.n_solves == len(seen)
    assert max(seen) <= 0.305 and all(a <= 0.302 for a in seen[2:])
    # NaN, duplicates and guesses at or above the top are skipped, the order kept
    seen.clear()
    odd = engine.search_from_guess(search, 0.31, guess=[0.2, float("nan"), 0.305, 0.305, 0.31])
    assert seen[:2] == [0.305, 0.2] and odd.alpha == pytest.approx(0.3, abs=1e-3)


def test_search_from_guess_counts_a_solver_failure_and_reports_only_certificates():
    """A solver failure at a guess is no certificate: the search goes on above it, a guess
    whose search certifies nothing tops the later brackets, and every failure is counted."""
    seen = []
    limit = {"ok": 0.3}

    def test(a):
        seen.append(a)
        if abs(a - 0.29) < 1e-12:
            return engine.Test(None, None, True)  # the solver failed at the guess
        ok = a <= limit["ok"]
        return engine.Test(object() if ok else None, limit["ok"] - a, False)

    def search(lo, hi):
        return engine.max_alpha(test, hi, 1e-3, lo=lo, probe=False)

    res = engine.search_from_guess(search, 0.31, guess=[0.29, 0.25])
    assert res.solver_failures == 1 and res.n_solves == len(seen) and 0.25 not in seen
    assert res.alpha == pytest.approx(0.3, abs=1e-3) and res.alpha <= 0.3
    # certified only up to 0.27: the search above the failed guess finds nothing, and the
    # next guess searches below it
    seen.clear()
    limit["ok"] = 0.27
    res = engine.search_from_guess(search, 0.31, guess=[0.29, 0.25])
    after = seen[seen.index(0.25):]
    assert res.solver_failures == 1 and res.n_solves == len(seen)
    assert res.alpha == pytest.approx(0.27, abs=1e-3) and res.alpha <= 0.27
    assert all(a < 0.29 for a in after) and max(seen[:seen.index(0.25)]) < 0.31
