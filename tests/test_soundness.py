"""No certificate of a valid method above any upper bound, on random systems."""
import numpy as np
import pytest

from sdconsensus import families
from sdconsensus.analysis import bounds
from sdconsensus.settings import SearchSettings


def _random_system(rng, m):
    """A sampled-data system ẏ = A y + B_d y(t_k) that is stable for small intervals."""
    while True:
        A = rng.normal(size=(m, m))
        Bd = rng.normal(size=(m, m))
        if bounds.continuous_rate(A, Bd) > 0.05:
            return A, Bd


@pytest.mark.parametrize("m,count", [(2, 10), (3, 5)])
def test_valid_certificates_never_exceed_the_bounds(m, count):
    rng = np.random.default_rng(20261215 + m)
    checked = 0
    for _ in range(count):
        A, Bd = _random_system(rng, m)
        tau = float(rng.uniform(0.1, 1.0))
        ub = bounds.mode_upper_bound(A, Bd, tau, SearchSettings())["upper_bound"]
        for method in families.VALID_METHODS:
            if method == "polar" and m != 2:
                continue
            res = families.make(method, A, Bd, tau).max_alpha(1.0, tol=1e-3)
            if res.alpha is not None:
                checked += 1
                assert res.alpha <= ub + 1e-6, (method, A, Bd, tau, res.alpha, ub)
    assert checked >= count  # most draws are certified by at least one method
