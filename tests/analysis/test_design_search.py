"""The design's search machinery (sdconsensus.analysis.design_search): the grid's starts
(local maxima, one per plateau), the order of rates with None, the best-point callback, and
the bounded Nelder–Mead run against a known maximum and its budget."""
import dataclasses

import numpy as np
import pytest

from sdconsensus.analysis import design_search as ds


def test_grid_starts_are_local_maxima_best_first_one_per_plateau():
    land = np.array([[0.1, 0.2, 0.1, np.nan],
                     [0.2, 0.5, 0.2, 0.1],
                     [0.1, 0.2, 0.1, 0.4],
                     [0.3, 0.3, 0.1, 0.2]])
    assert ds.grid_starts(land, 5) == [(1, 1), (2, 3), (3, 0)]
    assert ds.grid_starts(land, 1) == [(1, 1)]
    assert ds.grid_starts(np.full((2, 2), np.nan), 3) == []


def test_rates_order_with_uncertified_points_and_the_callback_keeps_the_best():
    assert ds.better(0.2, None) and ds.better(0.2, 0.1)
    assert not ds.better(None, 0.1) and not ds.better(0.1, 0.1) and not ds.better(None, None)
    assert ds.fmt_rate(None) == "not certified" and ds.fmt_rate(0.1234567) == "0.123457"

    @dataclasses.dataclass
    class P:
        kp: float
        kd: float
        alpha: float | None

    state, path = {"best": P(1.0, 1.0, 0.1)}, []
    keep = ds.keep_best(state, path)
    for p in (P(2.0, 1.0, 0.05), P(2.0, 2.0, 0.3), P(3.0, 2.0, None), P(1.0, 3.0, 0.3)):
        keep(p)
    assert state["best"] == P(2.0, 2.0, 0.3) and path == [(2.0, 2.0, 0.3)]


class _Quadratic:
    """α(k) = 1 − |ln k − c|², counting its distinct points; None (not certified) where
    |ln k − c|² exceeds ``reach``."""

    def __init__(self, centre, reach=4.0):
        self.centre, self.reach, self.seen = np.asarray(centre, float), reach, set()

    @property
    def n_evaluations(self):
        return len(self.seen)

    def __call__(self, kp, kd):
        u = np.log([kp, kd])
        self.seen.add(tuple(np.round(u, 12)))
        d = float(np.sum((u - self.centre) ** 2))
        return dataclasses.make_dataclass("R", ["kp", "kd", "alpha"])(
            kp, kd, None if d > self.reach else 1.0 - d)


def test_nelder_mead_finds_the_maximum_in_the_box_within_its_budget():
    box = (np.log([0.1, 0.1]), np.log([10.0, 10.0]))
    ev, points = _Quadratic([0.3, -0.4]), []
    u = ds.nelder_mead(ev, np.log([1.0, 1.0]), np.array([0.3, 0.3]), box, 1e-6, 1e-9, 400,
                       points.append)
    np.testing.assert_allclose(u, [0.3, -0.4], atol=1e-3)
    assert len(points) >= ev.n_evaluations and ev.n_evaluations <= 400
    # the maximum outside the box: the run ends on its edge
    edge = ds.nelder_mead(_Quadratic([3.0, 0.0], reach=16.0), np.log([1.0, 1.0]),
                          np.array([0.3, 0.3]), box, 1e-6, 1e-9, 400, lambda p: None)
    assert edge[0] == pytest.approx(np.log(10.0), abs=1e-3)
    # the budget counts the evaluator's points: a spent budget returns the start
    tight = _Quadratic([0.3, -0.4])
    tight(1.0, 1.0)
    assert np.array_equal(ds.nelder_mead(tight, np.log([2.0, 2.0]), np.array([0.3, 0.3]), box,
                                         1e-6, 1e-9, 1, lambda p: None), np.log([2.0, 2.0]))
    few = _Quadratic([0.3, -0.4])
    ds.nelder_mead(few, np.log([1.0, 1.0]), np.array([0.3, 0.3]), box, 1e-6, 1e-9, 7,
                   lambda p: None)
    assert few.n_evaluations <= 7
