"""Gain design (sdconsensus.analysis.design) on the paper's example: τ̄ = 1 s, variant full;
and the design table's row, which flags an optimum at the edge of the search box.

The reference values are computed here, independently of the design module's own
evaluator (families.make + certify.network_max_alpha + bounds.mode_upper_bound), at a
coarse tolerance so that the file runs in well under a minute on one core.
"""

import json

import numpy as np
import pytest

from sdconsensus import families, graphs, modes
from sdconsensus.analysis import bounds, design, design_tight
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.analysis.network_rate import network_rate
from sdconsensus.output import tables
from sdconsensus.settings import (
    BracketSettings,
    CertificationSettings,
    DesignSettings,
    SearchSettings,
)

TOL = 1e-3
TAU = 1.0
VARIANT = "full"
BOX = (0.1, 10.0)
LAMS = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues


def _modes():
    lams, _ = modes.distinct_modes(LAMS)
    return lams, np.array([modes.mode_parameter(VARIANT, lam) for lam in lams])


def _reference_rate(kp, kd, method="derived", tol=TOL):
    """Network rate straight from the library's certification functions."""
    lams, cs = _modes()
    A, B = modes.system_matrices(kp, kd, VARIANT)
    fam = families.make(method, A, B, TAU)
    ub = [bounds.constant_sampling_bound(A, c * B, TAU).upper_bound for c in cs]
    alpha, _ = certify.network_max_alpha(fam, cs, ub, tol=tol)
    return alpha


def _reference_bound(kp, kd):
    lams, cs = _modes()
    A, B = modes.system_matrices(kp, kd, VARIANT)
    return min(bounds.mode_upper_bound(A, c * B, TAU, SearchSettings())["upper_bound"]
               for c in cs)


@pytest.fixture(scope="module")
def lines():
    return []


@pytest.fixture(scope="module")
def result(lines):
    """The certificate search alone (no polish: :func:`polished` tests it)."""
    return design.design_gains("paper", VARIANT,
                               DesignSettings(tau_bar=TAU, methods="derived", kp_range=BOX,
                                              kd_range=BOX, grid=9, polish=0),
                               CertificationSettings(tol=TOL), progress=lines.append)


@pytest.fixture(scope="module")
def polish_lines():
    return []


@pytest.fixture(scope="module")
def polished(polish_lines):
    """A short certificate search, then the polish on the tight footing."""
    return design.design_gains("paper", VARIANT,
                               DesignSettings(tau_bar=TAU, methods="derived", grid=5,
                                              max_evaluations=20, polish=16),
                               CertificationSettings(tol=TOL), progress=polish_lines.append)


@pytest.fixture(scope="module")
def dense():
    """The certified rate on a 17 × 17 log grid over the same box (NaN: not certified)."""
    kps = kds = np.geomspace(*BOX, 17)
    out = np.full((17, 17), np.nan)
    for i, kp in enumerate(kps):
        for j, kd in enumerate(kds):
            a = _reference_rate(float(kp), float(kd))
            if a is not None:
                out[i, j] = a
    return out


def test_refined_optimum_beats_the_dense_grid(result, dense):
    assert result.alpha is not None and result.method == "derived"
    assert np.isfinite(dense).any()
    assert result.alpha >= np.nanmax(dense) - TOL
    assert BOX[0] <= result.kp <= BOX[1] and BOX[0] <= result.kd <= BOX[1]
    # the paper's gains are far from optimal for the derived LMI at τ̄ = 1
    assert result.speedup == pytest.approx(result.alpha / result.compare.alpha)
    assert result.speedup > 1.3


def test_landscape_is_the_coarse_grid_of_the_dense_one(result, dense):
    np.testing.assert_allclose(result.kp_grid, np.geomspace(*BOX, 9), rtol=1e-12)
    np.testing.assert_allclose(result.kd_grid, np.geomspace(*BOX, 9), rtol=1e-12)
    coarse = dense[::2, ::2]  # the 9-point log grid is every second point of the 17-point one
    assert result.landscape.shape == (9, 9)
    np.testing.assert_array_equal(np.isnan(result.landscape), np.isnan(coarse))
    np.testing.assert_allclose(result.landscape, coarse, atol=TOL, equal_nan=True)
    # the refinement starts from the best grid point and only goes up
    assert result.path[0][2] == pytest.approx(np.nanmax(result.landscape))
    assert all(b[2] > a[2] for a, b in zip(result.path, result.path[1:], strict=False))
    assert result.path[-1] == (result.kp, result.kd, result.alpha)


def test_returned_certificate_rechecks(result):
    again = _reference_rate(result.kp, result.kd)
    assert again == pytest.approx(result.alpha, abs=TOL)
    ub = _reference_bound(result.kp, result.kd)
    assert result.upper_bound.upper_bound == pytest.approx(ub, abs=1e-12)
    assert result.alpha <= ub + certify.DEFAULT_SOUNDNESS_TOL
    assert result.consistent is True
    lams, _ = _modes()
    assert result.binding_lambda in lams and result.upper_bound.binding_lambda in lams
    assert result.solver_failures == 0


def test_comparison_gains_reproduced(result):
    c = result.compare
    assert (c.kp, c.kd) == (1.0, 2.0)
    assert c.alpha == pytest.approx(0.1418, abs=1.5 * TOL)
    assert result.compare_bound.upper_bound == pytest.approx(_reference_bound(1.0, 2.0),
                                                             abs=1e-12)
    assert c.alpha <= result.compare_bound.upper_bound
    # at the pipeline's tolerance: the derived network rate of the paper's example
    fine = network_rate("paper", 1.0, 2.0, TAU, VARIANT, "derived",
                        CertificationSettings(tol=1e-4))
    assert fine.alpha == pytest.approx(0.1418, abs=1e-4)
    assert fine.binding_lambda == pytest.approx(LAMS[1])
    assert fine.binding_method == "derived"


def test_accounting_and_progress(result, lines):
    assert result.n_evaluations > 81  # the grid, the refinement and the comparison
    assert result.n_solves >= result.n_evaluations
    assert result.refine_runs >= 2  # one run and at least one confirming restart
    assert sum(line.startswith("grid row") for line in lines) == 9
    assert sum(line.startswith("refine") for line in lines) == result.refine_runs
    assert all(isinstance(line, str) and "\n" not in line for line in lines)
    d = result.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["landscape"][-1][-1] is None  # kp = kd = 10 is not certified at τ̄ = 1
    assert d["alpha"] == result.alpha and d["methods"] == ["derived"]


def test_deterministic_and_graph_forms():
    kw = (DesignSettings(tau_bar=TAU, methods="derived", grid=3, max_evaluations=12,
                         compare=None, polish=0), CertificationSettings(tol=TOL),
          SearchSettings(n_grid=50))
    a = design.design_gains("paper", VARIANT, *kw)
    b = design.design_gains(LAMS, VARIANT, *kw)
    assert (a.kp, a.kd, a.alpha, a.n_solves) == (b.kp, b.kd, b.alpha, b.n_solves)
    np.testing.assert_array_equal(a.landscape, b.landscape)
    assert a.graph == "paper" and b.graph is None and a.compare is None and a.speedup is None
    assert a.n_evaluations <= 9 + 12


@pytest.mark.parametrize("kwargs, match", [
    (dict(methods="printed"), "methods: 'printed' has no proof"),
    (dict(methods="nonsense"), "methods: 'nonsense' is not a method"),
    (dict(methods=()), "methods: empty"),
    (dict(tau_bar=-1.0), "tau_bar"),
    (dict(tol=0.5), "tol"),
    (dict(variant="bogus"), "variant"),
    (dict(kp_range=(5.0, 1.0)), "kp_range: low end 5 is not below high end 1"),
    (dict(kd_range=(0.0, 1.0)), "kd_range low end"),
    (dict(kp_range=(1.0, 1e5)), "kp_range high end"),
    (dict(kp_range=3.0), "kp_range"),
    (dict(grid=1), "grid"),
    (dict(grid=(9, 2.5)), "grid"),
    (dict(compare=(1.0, -2.0)), "compare kd"),
    (dict(min_step=0.0), "min_step"),
    (dict(starts=0), "starts"),
    (dict(max_evaluations=-1), "max_evaluations"),
    (dict(polish=-1), "polish"),
    (dict(polish=1001), "polish"),
    (dict(progress="loud"), "progress"),
    (dict(search=3), "search: 3 is not a SearchSettings"),
    (dict(h_min=2.0), "h_min"),
    (dict(graph=[0.5, 0.2]), "graph: the largest eigenvalue"),
    (dict(graph=[1.0, 2.0]), "graph eigenvalue"),
    (dict(graph="no-such-graph"), "no-such-graph"),
])
def test_bad_inputs_are_refused_in_one_line(kwargs, match):
    """Each setting is refused where it is made (its settings object) or used (the call)."""
    args = dict(graph="paper", tau_bar=TAU, variant=VARIANT, methods="derived")
    args.update(kwargs)
    with pytest.raises(ValueError, match=match) as info:
        cert = {k: args.pop(k) for k in ("tol", "h_min") if k in args}
        call = {k: args.pop(k) for k in ("graph", "variant", "progress", "search") if k in args}
        design.design_gains(call.pop("graph"), call.pop("variant"), DesignSettings(**args),
                            CertificationSettings(**cert), **call)
    assert "\n" not in str(info.value)


def test_design_table_row_flags_the_box_edge():
    rec = dict(variant="full", tau_bar=1.0, methods=["derived"], kp=9.99645, kd=6.0,
               alpha=0.39, method="derived", binding_lambda=0.6, upper_bound=None,
               consistent=True, compare=None, compare_bound=None, speedup=None,
               n_evaluations=10, solver_failures=0, kp_grid=[0.1, 1.0, 10.0],
               kd_grid=[0.1, 1.0, 10.0], graph="paper")
    assert tables.design_row(rec)["at_box_edge"] is True
    assert tables.design_row(dict(rec, kp=3.0))["at_box_edge"] is False
    assert tables.design_row(dict(rec, kp=None))["at_box_edge"] is None


def test_both_gains_are_judged_on_the_tight_footing(result):
    """The derived LMI certifies the paper's gains at 0.1418 only; refined with polar
    certificates they are certified within the bracket target of their bound, and the
    designed gains are judged the same way."""
    ct, t = result.compare_tight, result.tight
    assert ct["lower_method"].startswith("polar:") and ct["lower"] >= 0.2929
    assert ct["upper"] <= result.compare_bound.upper_bound + 1e-12
    assert ct["lower"] <= ct["upper"] and ct["refined"] in ("met", "budget")
    assert t["lower"] >= result.alpha and t["lower"] <= t["upper"]
    assert t["upper"] <= result.upper_bound.upper_bound + 1e-12
    assert result.tight_speedup == pytest.approx(t["lower"] / ct["lower"])
    # the cheap footing flatters the design: its speed-up shrinks once both are tight
    assert result.speedup > result.tight_speedup


def test_the_polish_proposes_the_best_tight_rate(polished, polish_lines):
    """The derived LMI is loose near the paper's gains (0.1418 against a bound of 0.296),
    so its optimum misleads; the polish maximises the tight rate (polar, refined) from the
    better of the two points and proposes gains faster than the paper's on that footing.
    The proposal is rechecked: its bound independently, its tight rate by an independent
    network certification with the polar family of the refinement's order."""
    p = polished
    assert p.proposed_by == "tight polish" and 0 < p.polish_evaluations <= 16
    t, ct = p.tight, p.compare_tight
    assert t["lower_method"].startswith("polar:") and ct["lower_method"].startswith("polar:")
    assert t["lower"] > ct["lower"] >= 0.2929 and p.tight_speedup > 1.0
    assert p.tight_speedup == pytest.approx(t["lower"] / ct["lower"])
    # the polish path starts at the better of the two points and only goes up, to the proposal
    assert p.polish[0][:2] == (1.0, 2.0) and p.polish[0][2] == ct["lower"]
    assert all(b[2] > a[2] for a, b in zip(p.polish, p.polish[1:], strict=False))
    assert p.polish[-1] == (p.kp, p.kd, t["lower"])
    ub = _reference_bound(p.kp, p.kd)
    assert p.upper_bound.upper_bound == pytest.approx(ub, abs=1e-12)
    assert t["lower"] <= t["upper"] <= ub + 1e-12 and p.consistent is True
    order = int(t["lower_method"].split(":")[1])
    lams, cs = _modes()
    A, B = modes.system_matrices(p.kp, p.kd, VARIANT)
    fam = families.make("polar", A, B, TAU, CertificationSettings(order=order))
    ubs = [bounds.mode_upper_bound(A, c * B, TAU)["upper_bound"] for c in cs]
    again, _ = certify.network_max_alpha(fam, cs, ubs, tol=1e-4)
    assert again == pytest.approx(t["lower"], abs=2e-3)
    # the cheap certificate at the proposal is its own, below the tight one
    assert p.alpha == pytest.approx(_reference_rate(p.kp, p.kd), abs=TOL)
    assert p.alpha < t["lower"]
    assert sum(line.startswith("polish point") for line in polish_lines) >= p.polish_evaluations
    assert any(line.startswith("the polish proposes") for line in polish_lines)
    rec = p.to_dict()
    json.dumps(rec, allow_nan=False)
    assert rec["polish"][-1] == [p.kp, p.kd, t["lower"]]
    row = tables.design_row(dict(rec, graph="paper"))
    assert row["proposed_by"] == "tight polish" and row["polish_points"] == p.polish_evaluations


def test_the_polish_runs_only_where_the_cheap_certificate_may_mislead():
    tight = dict(lower=0.3, refined="no")
    assert not design.needs_polish(tight, dict(lower=0.2, refined="met"))
    assert not design.needs_polish(tight, None)
    assert design.needs_polish(dict(tight, refined="met"), None)
    assert design.needs_polish(dict(tight, refined="budget"), dict(lower=0.1))
    assert design.needs_polish(tight, dict(lower=0.31, refined="met"))
    assert design.needs_polish(dict(lower=None, refined="no"), dict(lower=0.01))
    assert not design.needs_polish(dict(lower=0.01, refined="floor"), dict(lower=0.005))


def test_an_optimum_on_the_box_edge_widens_the_box():
    """The position-only protocol on [0.1, 10]²: the best grid point has k_p at the box's
    top, so the box widens tenfold there and the refinement goes on beyond it."""
    lines = []
    res = design.design_gains("paper", "position",
                              DesignSettings(tau_bar=TAU, methods="derived", grid=3,
                                             max_evaluations=30, compare=None, widen=1,
                                             polish=0),
                              CertificationSettings(tol=1e-2), SearchSettings(n_grid=50),
                              progress=lines.append,
                              bracket=BracketSettings(target=0.9))
    assert res.widened == 1 and res.box[0] == (0.1, 100.0)
    assert any("lies on the box's edge" in line for line in lines)
    assert res.kp > 10.0  # beyond the first box, and certified there
    again = network_rate("paper", res.kp, res.kd, TAU, "position", "derived",
                         CertificationSettings(tol=1e-2))
    assert again.alpha == pytest.approx(res.alpha, abs=1e-12)
    # without widening the optimum stays on the edge, and the row says so
    edge = design.design_gains("paper", "position",
                               DesignSettings(tau_bar=TAU, methods="derived", grid=3,
                                              max_evaluations=30, compare=None, widen=0,
                                              polish=0),
                               CertificationSettings(tol=1e-2), SearchSettings(n_grid=50),
                               bracket=BracketSettings(target=0.9))
    assert edge.widened == 0 and edge.kp == pytest.approx(10.0)
    assert tables.design_row(edge.to_dict())["at_box_edge"] is True
    assert res.alpha > edge.alpha


def test_the_box_never_widens_beyond_the_gains_domain():
    lo, hi = design.GAIN_LIMITS
    assert design.edge_sides((10.0, 0.5), ((0.1, 10.0), (0.1, 10.0))) == [(0, 1)]
    assert design.edge_sides((0.1, 10.0), ((0.1, 10.0), (0.1, 10.0))) == [(0, 0), (1, 1)]
    assert design._widened([[0.1, 10.0], [0.1, 10.0]], [(0, 1), (1, 0)]) == [
        [0.1, 100.0], [0.01, 10.0]]
    assert design._widened([[1.0, hi], [lo, 1.0]], [(0, 1), (1, 0)]) == [[1.0, hi], [lo, 1.0]]


def test_a_start_in_the_basin_of_a_found_optimum_is_not_refined_again(monkeypatch):
    """A grid start within half a grid cell of where an earlier start's refinement ended
    would only find that optimum again: it is skipped, and says so; a start elsewhere is
    refined."""
    kw = dict(tau_bar=TAU, methods="derived", grid=9, compare=None, widen=0, polish=0)
    args = (CertificationSettings(tol=1e-2), SearchSettings(n_grid=50))

    def run(starts):
        monkeypatch.setattr(design, "grid_starts", lambda land, count: starts)
        lines = []
        res = design.design_gains("paper", "position", DesignSettings(**kw), *args,
                                  progress=lines.append, bracket=BracketSettings(target=0.9))
        return res, lines

    # the grid point nearest to where the refinement from (1.778, 1.778) ended lies within
    # half a cell of it (log grid on [0.1, 10]², a cell ln(100)/8 wide)
    one, _ = run([(5, 5)])
    cell = np.log(100.0) / 8
    end = np.log([one.path[-1][0], one.path[-1][1]])
    nearest = tuple(int(k) for k in np.round((end - np.log(0.1)) / cell))
    assert nearest != (5, 5)
    near, lines = run([(5, 5), nearest])
    assert near.refine_runs == one.refine_runs and near.alpha == one.alpha
    assert sum("not refined again" in line for line in lines) == 1
    far_start = tuple(0 if k > 4 else 8 for k in nearest)  # the opposite corner
    far, lines = run([(5, 5), far_start])
    assert far.refine_runs > one.refine_runs and not any("not refined" in x for x in lines)


def test_a_polish_that_finds_nothing_better_keeps_the_better_of_its_starts(monkeypatch):
    """With the polish's search stubbed to return its start: where the compared gains are
    faster on the tight footing they become the proposal (tight ratio 1, the compared
    gains named in the log); where the designed gains are, nothing changes."""
    monkeypatch.setattr(design_tight, "nelder_mead", lambda ev, x0, *a, **kw: x0)
    args = (CertificationSettings(tol=1e-2), SearchSettings(n_grid=50))
    lines = []
    full = design.design_gains("paper", "full",
                               DesignSettings(tau_bar=TAU, methods="derived", grid=3,
                                              refine=False, polish=5), *args,
                               progress=lines.append)
    assert full.proposed_by == "tight polish" and (full.kp, full.kd) == (1.0, 2.0)
    assert full.tight == full.compare_tight and full.tight_speedup == 1.0
    assert full.polish == ((1.0, 2.0, full.compare_tight["lower"]),)
    assert full.polish_evaluations == 0
    assert any("(the compared gains themselves)" in line for line in lines)
    monkeypatch.setattr(design, "needs_polish", lambda tight, cmp: True)
    lines.clear()
    pos = design.design_gains("paper", "position",
                              DesignSettings(tau_bar=TAU, methods="derived", grid=3,
                                             refine=False, polish=5), *args,
                              progress=lines.append)
    assert pos.proposed_by == "certificate search" and pos.tight_speedup > 1.0
    assert pos.polish[0][:2] == (pos.kp, pos.kd)
    assert any("found no better tight rate" in line for line in lines)
