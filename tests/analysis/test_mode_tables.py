"""Network-level tables (sdconsensus.analysis.mode_tables): modes × gains × τ̄ certified and
bounded, the network rate as the minimum over modes, consistency with the bounds, the best
valid certificate per mode, brackets; and any sampled-data system (certified rate and
maximal interval), on a benchmark from the literature.

The self-sampled protocol's tables: on ``[t_k, t_{k+1})`` agent i applies
    v̇_i = k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i + k_d Σ_j (v_j(t_k) − v_i(t_k))/δ_i
(``self_sampled``) or k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i − k_d v_i
(``self_sampled_position``); each mode obeys ẏ = A y + (λ − 1) B y(t_k).

The benchmark (tests/helpers.py) is the standard example of aperiodic sampled-data
stability analysis (Fridman, Seuret and Richard 2004; Naghshtabrizi, Hespanha and Teel
2008; Fridman 2010; Seuret 2012, Automatica 48(1):177-182).
"""

import numpy as np
import pytest
from helpers import BENCH_A, BENCH_BD, PUBLISHED

from sdconsensus import families, graphs, io
from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.engine import ModeCertificate
from sdconsensus.families import VALID_METHODS
from sdconsensus.modes import SELF_SAMPLED_VARIANTS, interval_map, system_matrices

KP, KD = 1.0, 2.0
A, BD = BENCH_A, BENCH_BD


@pytest.fixture(scope="module")
def paper_rows(paper_tables):
    """The self-sampled variants' mode rows of the paper's example, as the pipeline's jobs
    wrote them (tests/conftest.py): ``bound_modes_table`` with ``SearchSettings()`` and
    ``certify_modes_table`` of every valid method with ``CertificationSettings()``."""
    d, _, _ = paper_tables
    out = {}
    for variant in SELF_SAMPLED_VARIANTS:
        bnd = io.read_records(d / f"bounds_{variant}.csv")
        certs = [r for m in VALID_METHODS for r in io.read_records(d / f"cert_{variant}_{m}.csv")]
        out[variant] = (bnd, certs)
    return out


@pytest.mark.xdist_group("paper_tables")
@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_certificates_never_exceed_the_exact_bound(paper_rows, variant):
    bnd, certs = paper_rows[variant]
    by_mode = {r["mode"]: r for r in bnd}
    A, B = system_matrices(KP, KD, variant)
    for r in certs:
        if r["alpha"] is not None:
            # also below the continuous-time limit of constant sampling, when it is lower
            b = by_mode[r["mode"]]
            assert r["alpha"] <= min(b["upper_bound"], b["constant_bound"]) + 1e-6, r
    for b in bnd:
        # the bound is the exact rate of its stored sequence: brute-force spectral radius
        seq = bounds.parse_sequence(b["worst_sequence"])
        Bd = (b["lambda"] - 1.0) * B
        if seq.sum() == 0:  # the limit h -> 0: the continuous-time rate
            rate = -np.linalg.eigvals(A + Bd).real.max()
        else:
            M = np.eye(2)
            for h in seq:
                M = interval_map(A, Bd, h) @ M
            rate = -np.log(np.abs(np.linalg.eigvals(M)).max()) / seq.sum()
        assert rate == pytest.approx(b["upper_bound"], abs=1e-6)
        # no worse than constant sampling at τ̄
        tau = interval_map(A, (b["lambda"] - 1.0) * B, 1.0)
        assert b["upper_bound"] <= -np.log(np.abs(np.linalg.eigvals(tau)).max()) + 1e-9


@pytest.mark.xdist_group("paper_tables")
def test_paper_example_values(paper_rows):
    """λ_2 = 0.6235 mode of the full self-sampled protocol is certified; λ ≤ 0 are not."""
    bnd, certs = paper_rows["self_sampled"]
    lam2 = [r for r in certs if r["mode"] == 0]
    assert all(r["alpha"] is not None and r["alpha"] > 0.19 for r in lam2)
    assert all(r["alpha"] is None for r in certs if r["mode"] > 0)
    # constant sampling at τ̄ destabilises λ_n = −0.901: ρ(Φ(1)) > 1
    assert min(b["upper_bound"] for b in bnd) == pytest.approx(-1.19741, abs=1e-4)
    bnd, certs = paper_rows["self_sampled_position"]
    net = {m: min(r["alpha"] for r in certs if r["method"] == m) for m in VALID_METHODS}
    assert min(b["upper_bound"] for b in bnd) == pytest.approx(0.21041, abs=1e-4)
    assert net["lifted"] == pytest.approx(0.2104, abs=1e-3)
    assert all(0.19 < a <= 0.21041 + 1e-6 for a in net.values())


# -- the network rate and the tables' judgements -------------------------------------------
def test_network_rate_is_the_minimum_over_fully_certified_modes():
    """Certifying modes only just below the running minimum gives the minimum of every
    mode certified to the end (to the tolerance), and names its mode."""
    lams = np.unique(graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues[1:])
    A, B = system_matrices(KP, KD, "full")
    fam = families.make("derived", A, B, 1.0)
    ub = [bounds.constant_sampling_bound(A, lam * B, 1.0, 50).upper_bound for lam in lams]
    alpha, binding = certify.network_max_alpha(fam, lams, ub, tol=1e-3)
    each = {float(lam): fam.max_alpha(lam, tol=1e-3).alpha for lam in lams}
    assert alpha == pytest.approx(min(each.values()), abs=1e-3)
    assert each[binding] == pytest.approx(alpha, abs=1e-3)
    assert binding == pytest.approx(0.6234898, abs=1e-6)  # the paper's λ₂
    # an uncertified mode makes the network uncertified, and is the one named
    A, B = system_matrices(1.0, 0.2, "position")
    bad = families.make("derived", A, B, 3.0)
    assert certify.network_max_alpha(bad, np.array([0.5, -1.0]), [0.1, -0.5], tol=1e-3) == (
        None, -1.0)


def test_network_search_above_a_held_rate_stops_at_the_first_mode_below_it():
    """With ``alpha_min`` (a network rate held by another method) the modes are searched
    above it: a floor the network reaches gives the same rate as a search from 0, and one
    above the network's rate ends with nothing at the first mode that misses it."""
    lams = np.unique(graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues[1:])
    A, B = system_matrices(KP, KD, "full")
    fam = families.make("derived", A, B, 1.0)
    ub = [bounds.constant_sampling_bound(A, lam * B, 1.0, 50).upper_bound for lam in lams]
    alpha, binding = certify.network_max_alpha(fam, lams, ub, tol=1e-3)
    held, held_binding = certify.network_max_alpha(fam, lams, ub, tol=1e-3,
                                                   alpha_min=0.5 * alpha)
    assert held == pytest.approx(alpha, abs=1e-3) and held_binding == binding
    seen = []
    missed = certify.network_max_alpha(fam, lams, ub, tol=1e-3, on_mode=seen.append,
                                       alpha_min=alpha + 0.01)
    # the binding mode misses it, and no mode after it in the order of the bounds is tried
    order = [float(lams[k]) for k in np.argsort(ub, kind="stable")]
    assert missed == (None, binding)
    assert [r.lam for r in seen] == order[:order.index(binding) + 1]
    assert seen[-1].alpha is None and all(r.alpha > alpha + 0.01 for r in seen[:-1])


def test_a_verified_rate_below_the_held_one_ends_the_network_search():
    """A family that verifies its candidates may report less than ``alpha_min``: that
    mode is not certified above it, so the search ends there with nothing."""

    class Verifying:
        def __init__(self):
            self.calls = []

        def max_alpha(self, c, tol, alpha_max=None, alpha_min=0.0):
            self.calls.append(c)
            rate = {0.5: 0.31, -0.5: 0.28, 0.1: 0.4}[c]  # −0.5 verifies below the held 0.3
            return ModeCertificate(c, rate, None, 1, 0)

    fam = Verifying()
    out = certify.network_max_alpha(fam, [0.5, -0.5, 0.1], [0.1, 0.2, 0.3], tol=1e-3,
                                    alpha_min=0.3)
    assert out == (None, -0.5) and fam.calls == [0.5, -0.5]


def test_consistency_is_being_within_the_bound():
    assert certify.is_consistent(None, 0.3) is None
    assert certify.is_consistent(0.3, 0.3) is True
    assert certify.is_consistent(0.3 + 1e-6, 0.3) is True  # the default tolerance, 1e-6
    assert certify.is_consistent(0.3 + 2e-6, 0.3) is False
    assert certify.is_consistent(0.31, 0.3, soundness_tol=0.02) is True


def _rows(method, alphas, bounds_=(0.30, 0.50)):
    return [dict(graph="g", kp=1.0, kd=2.0, tau_bar=1.0, h_min=0.0, variant="full",
                 method=method, mode=i, **{"lambda": lam}, alpha=a, upper_bound=ub,
                 worst_sequence=f"{i + 1}", solver_failures=i)
            for i, (lam, a, ub) in enumerate(zip((0.6, -0.9), alphas, bounds_, strict=True))]


def test_summaries_best_certificates_and_brackets_of_hand_made_rows():
    rows = (_rows("printed", (0.40, 0.45)) + _rows("derived", (0.14, 0.32))
            + _rows("lifted", (0.26, None)))
    summaries = certify.network_summary(rows)
    by = {s["method"]: s for s in summaries}
    # the network rate is the minimum over modes, None when a mode is not certified
    assert (by["derived"]["alpha"], by["derived"]["binding_lambda"]) == (0.14, 0.6)
    assert by["lifted"]["alpha"] is None and by["lifted"]["consistent"] is None
    assert by["printed"]["valid"] is False and by["printed"]["consistent"] is False
    assert by["derived"]["consistent"] is True and by["derived"]["upper_bound"] == 0.30
    assert by["derived"]["solver_failures"] == 1
    certify.best_over_methods(summaries)
    # per mode the largest valid, consistent certificate; never the printed one
    modes = by["derived"]["modes"]
    assert [(m["best_alpha"], m["best_method"]) for m in modes] == [(0.26, "lifted"),
                                                                     (0.32, "derived")]
    assert by["printed"]["best_alpha"] == by["derived"]["best_alpha"] == 0.26
    assert by["derived"]["gap_ratio"] == pytest.approx(0.26 / 0.30)
    assert by["derived"]["worst_sequence"] == "1" and by["derived"]["bound_lambda"] == 0.6
    br = certify.brackets(summaries)
    assert [b["scope"] for b in br] == ["mode", "mode", "network"]  # one configuration
    net = br[-1]
    assert (net["lower"], net["upper"], net["lower_method"]) == (0.26, 0.30, "lifted")
    assert net["width"] == pytest.approx((0.30 - 0.26) / 0.30)
    assert br[1]["width"] == pytest.approx((0.50 - 0.32) / 0.50)


def test_merge_bounds_matches_modes_and_refuses_mismatches():
    cert = [dict(graph="g", kp=1.0, kd=2.0, tau_bar=1.0, variant="full", mode=0,
                 **{"lambda": 0.6}, alpha=0.1)]
    bnd = [dict(cert[0], upper_bound=0.3, h=1.0, constant_bound=0.33, worst_sequence="1",
                h_min=0.0, alpha="not copied")]
    merged = certify.merge_bounds(cert, bnd)
    assert merged[0]["upper_bound"] == 0.3 and merged[0]["alpha"] == 0.1
    assert merged[0]["worst_sequence"] == "1" and merged[0]["constant_bound"] == 0.33
    with pytest.raises(KeyError, match="no upper bound for mode"):
        certify.merge_bounds([dict(cert[0], mode=1)], bnd)
    with pytest.raises(ValueError, match="eigenvalue differs"):
        certify.merge_bounds([dict(cert[0], **{"lambda": 0.5})], bnd)


def test_network_bound_rows_take_the_smallest_mode_bound():
    rows = [dict(graph="g", kp=1.0, kd=2.0, tau_bar=t, h_min=0.0, variant="full", mode=i,
                 **{"lambda": lam}, upper_bound=ub, h=1.0, worst_sequence=seq)
            for t in (0.5, 1.0)
            for i, (lam, ub, seq) in enumerate(((0.6, 0.3 / t, "1"), (-0.9, 0.2 / t, "2")))]
    out = certify.network_bound_rows(rows)
    assert [r["tau_bar"] for r in out] == [0.5, 1.0]
    assert [r["upper_bound"] for r in out] == [0.4, 0.2]
    assert all(r["bound_lambda"] == -0.9 and r["worst_sequence"] == "2" for r in out)
    assert [m["lambda"] for m in out[0]["modes"]] == [0.6, -0.9]


# -- any sampled-data system: the benchmark -------------------------------------------------
@pytest.fixture(scope="module")
def benchmark_tau():
    return {m: certify.system_max_tau_bar(A, BD, m, 0.0, rtol=1e-3)
            for m in ("derived", "printed", "lifted")}


def test_benchmark_maximal_intervals(benchmark_tau):
    limit = bounds.max_tau_bar_bound(A, BD, 0.0).upper_bound
    for tau in benchmark_tau.values():
        assert tau <= limit
    # the two readings coincide at α = 0
    assert benchmark_tau["derived"] == pytest.approx(benchmark_tau["printed"], rel=2e-3)
    # the paper's functional: better than the input-delay and looped approaches of
    # 2004/2008, slightly below Fridman 2010
    derived = benchmark_tau["derived"]
    assert PUBLISHED["Naghshtabrizi et al. 2008"] < derived < PUBLISHED["Fridman 2010"]
    assert benchmark_tau["derived"] == pytest.approx(1.689, abs=2e-3)
    # the lifted certificate beats every published LMI value above and sits within
    # 0.2 % of the constant-sampling limit
    assert benchmark_tau["lifted"] > PUBLISHED["Seuret 2012"]
    assert benchmark_tau["lifted"] >= 0.998 * limit


def test_max_tau_bar_for_a_rate():
    b = bounds.max_tau_bar_bound(A, BD, 0.2)
    tau = certify.system_max_tau_bar(A, BD, "derived", 0.2, rtol=1e-3)
    assert 0 < tau <= b.upper_bound
    assert certify.system_max_alpha(A, BD, tau, "derived").alpha >= 0.2 - 1e-3


#: the double integrator under the feedback -2 y - 1.5 v, sampled: its longest τ̄ grows
#: with a floor h_min on the intervals
DI_A = np.array([[0.0, 1.0], [0.0, 0.0]])
DI_BD = np.array([[0.0, 0.0], [-2.0, -1.5]])


@pytest.mark.parametrize(("method", "free", "floored"),
                         [("lifted", 1.0781, 1.2044), ("polar", 1.1123, 1.228)])
def test_max_tau_bar_honours_h_min_and_the_rate_mode_confirms_it(method, free, floored):
    """Intervals in [0.8, τ̄]: a longer τ̄ than in (0, τ̄], below the sequence search's
    bound at that h_min; the τ̄ returned has the printed digits and the rate mode at that
    τ̄ (same method and settings) certifies a rate ≥ 0 again."""
    from sdconsensus.settings import CertificationSettings, SearchSettings

    got = {}
    for h_min in (0.0, 0.8):
        c = CertificationSettings(h_min=h_min)
        rec = certify.system_max_tau_bar_record(DI_A, DI_BD, method, certification=c,
                                                digits=5)
        tau = rec["tau_bar"]
        assert tau == float(f"{tau:.5g}") and rec["h_min"] == h_min
        again = certify.system_max_alpha(DI_A, DI_BD, tau, method, c)
        assert again.alpha is not None and again.alpha >= 0
        assert again.alpha == rec["alpha_at_tau_bar"]
        bound = bounds.max_tau_bar_search(DI_A, DI_BD, 0.0, SearchSettings(h_min=h_min))
        assert tau <= bound["tau_bar"]
        got[h_min] = tau
    assert got[0.0] == pytest.approx(free, abs=2e-4)
    assert got[0.8] == pytest.approx(floored, abs=2e-4)


def test_polar_rate_mode_certifies_up_to_its_largest_tau_bar():
    """Near the benchmark's limit every candidate of the upper α bracket can fail the
    verification: the rate mode then verifies lower down (to α = 0) and still certifies
    what the largest-τ̄ search proved."""
    rec = certify.system_max_tau_bar_record(A, BD, "polar", digits=5)
    assert rec["tau_bar"] == pytest.approx(1.7243, abs=2e-4)
    for tau in (1.72, rec["tau_bar"]):
        res = certify.system_max_alpha(A, BD, tau, "polar")
        assert res.alpha is not None and 0 <= res.alpha < 0.01


@pytest.mark.parametrize("method", ["printed", "derived", "lifted"])
def test_three_state_system(method, rng):
    """Any size m: a stable 3-state example, certificate below its exact bound."""
    A3 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.5, -1.5, -2.0]])
    B3 = np.zeros((3, 3))
    B3[2] = [-0.3, -0.2, -0.1]
    res = certify.system_max_alpha(A3, B3, 0.5, method)
    bound = bounds.sequence_bound(A3, B3, 0.5).upper_bound
    assert res.alpha is not None and res.alpha > 0
    if method != "printed":
        assert res.alpha <= bound + 1e-6
