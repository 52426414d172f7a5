"""Exact upper bounds (sdconsensus.analysis.bounds): rates of constant, periodic and burst
sampling sequences against iterated maps, the sequences' text form, the minimum interval,
tiny intervals, and the constant-sampling limit of a benchmark from the literature."""
import numpy as np
import pytest
from helpers import BENCH_A, BENCH_BD, PUBLISHED, spy

from sdconsensus.analysis import bounds
from sdconsensus.analysis.bounds import constant_sampling_bound, continuous_rate, periodic_rate
from sdconsensus.modes import system_matrices
from sdconsensus.settings import SearchSettings

LAM2 = 0.6234898018587336


def test_sequence_rate_matches_iteration():
    from sdconsensus.analysis.bounds import sequence_rate
    from sdconsensus.modes import interval_map

    A, B = system_matrices(1.0, 2.0, "full")
    Bd = -0.5 * B
    seq = (1.0, 0.17)
    y = np.array([1.0, 0.5])
    logs = []
    for k in range(4000):
        y = interval_map(A, Bd, seq[k % 2]) @ y
        if k % 2:
            n = np.linalg.norm(y)
            logs.append(np.log(n))
            y /= n
    measured = -np.sum(logs[1000:]) / (len(logs[1000:]) * sum(seq))
    assert sequence_rate(A, Bd, seq) == pytest.approx(measured, abs=1e-3)


def test_sequence_bound_sharpens_constant_sampling():
    from sdconsensus.analysis.bounds import sequence_bound

    A, B = system_matrices(1.0, 2.0, "full")
    for lam in (0.62, -0.5, -0.9):
        s = sequence_bound(A, lam * B, 1.0)
        c = constant_sampling_bound(A, lam * B, 1.0)
        # the same constant interval, two evaluations (eigenvalues of Φ and of Φ − I)
        assert s.upper_bound <= c.upper_bound + 1e-12
        assert all(0 < h <= 1.0 for h in s.sequence)
    s = sequence_bound(A, -0.5 * B, 1.0)
    const = constant_sampling_bound(A, -0.5 * B, 1.0).upper_bound
    assert len(s.sequence) == 2 and s.upper_bound < const - 1e-5


def test_no_sound_certificate_beats_the_worst_sequence():
    """Adversarial check: simulate the worst sequence found and measure its decay."""
    from sdconsensus import families
    from sdconsensus.analysis.bounds import sequence_bound
    from sdconsensus.graphs import from_spec, spectrum
    from sdconsensus.modes import interval_map

    lams = spectrum(from_spec("paper").adjacency).eigenvalues[1:]
    for variant in ("full", "position"):
        A, B = system_matrices(1.0, 2.0, variant)
        for lam in (lams[0], lams[3]):
            seq = sequence_bound(A, lam * B, 1.0).sequence
            y = np.array([1.0, 1.0])
            logs = []
            for k in range(3000 * len(seq)):
                y = interval_map(A, lam * B, seq[k % len(seq)]) @ y
                if k % len(seq) == len(seq) - 1:
                    n = np.linalg.norm(y)
                    logs.append(np.log(n))
                    y /= n
            measured = -np.sum(logs[1500:]) / (len(logs[1500:]) * sum(seq))
            derived = families.make("derived", A, B, 1.0).max_alpha(lam).alpha
            lifted = families.make("lifted", A, B, 1.0).max_alpha(lam).alpha
            assert derived <= measured + 1e-3 and lifted <= measured + 1e-3
            if lam == lams[0]:
                printed = families.make("printed", A, B, 1.0).max_alpha(lam).alpha
                assert printed > measured + 1e-2  # the printed reading is beaten


def test_burst_sequence_is_slower_than_any_periodic_one_and_its_rate_is_exact():
    """The full protocol's λ₂: τ̄-long intervals with a burst of short ones beat τ̄ alone."""
    from sdconsensus.analysis import bounds
    from sdconsensus.graphs import from_spec, spectrum

    lam = spectrum(from_spec("paper").adjacency).eigenvalues[1]
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = lam * B
    b = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())
    periodic = bounds.sequence_bound(A, Bd, 1.0).upper_bound
    assert b["upper_bound"] < periodic - 0.03  # 0.2961 against 0.3370
    seq = bounds.parse_sequence(b["worst_sequence"])
    assert np.all((seq > 0) & (seq <= 1.0)) and seq.size > 100
    # the stored text is the sequence: its rate, measured by iterating the maps, is the bound
    maps = {h: bounds.interval_map(A, Bd, h) for h in np.unique(seq)}
    y, logs = np.array([1.0, 1.0]), []
    for _ in range(400):
        for h in seq:
            y = maps[h] @ y
        n = np.linalg.norm(y)
        logs.append(np.log(n))
        y /= n
    measured = -np.sum(logs[200:]) / (200 * seq.sum())
    assert measured == pytest.approx(b["upper_bound"], abs=1e-6)


def test_sequence_text_round_trip():
    from sdconsensus.analysis import bounds

    runs = ((1.0, 3), (0.001, 2941), (0.21875, 1), (1.0, 2))
    text = bounds.format_sequence(runs)
    assert text == "1*3;0.001*2941;0.21875;1*2"
    assert bounds.parse_runs(text) == runs
    assert bounds.parse_sequence(text).size == 2947
    assert bounds.format_sequence([0.5, 0.5, 1.0]) == "0.5*2;1"


def test_minimum_interval_restricts_every_bound():
    from sdconsensus.analysis import bounds

    A, B = system_matrices(1.0, 2.0, "full")
    Bd = 0.6234898 * B
    for h_min in (0.05, 0.3):
        b = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings(h_min=h_min))
        seq = bounds.parse_sequence(b["worst_sequence"])
        assert seq.min() >= h_min - 1e-12 and seq.max() <= 1.0
        assert bounds.constant_sampling_bound(A, Bd, 1.0, h_min=h_min).h >= h_min
    free = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings())["upper_bound"]
    held = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings(h_min=0.3))
    assert held["upper_bound"] >= free - 1e-9  # fewer admissible sequences: a larger bound


def test_rate_of_very_short_intervals_is_accurate():
    """−ln ρ(Φ(h))/h from Φ − I = Γ(h)A_cl: no round-off at h ≪ 1e-9."""
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = 0.6234898 * B
    ct = continuous_rate(A, Bd)
    for h in (1e-30, 1e-12, 1e-9):
        assert periodic_rate(A, Bd, h) == pytest.approx(ct, rel=1e-6)
    assert constant_sampling_bound(A, Bd, 1e-9).upper_bound == pytest.approx(
        periodic_rate(A, Bd, 1e-9), rel=1e-9)


@pytest.mark.parametrize("tau", [1e-9, 1e-12, 1e-30])
def test_the_bound_keeps_its_digits_at_tiny_intervals(tau):
    A, B = system_matrices(1.0, 2.0, "full")
    # as h -> 0 the sampled-data rate tends to that of the continuous closed loop
    cont = bounds.continuous_rate(A, LAM2 * B)
    b = bounds.constant_sampling_bound(A, LAM2 * B, tau)
    assert b.upper_bound == pytest.approx(cont, rel=1e-6)


def test_benchmark_constant_sampling_limit():
    """Constant sampling of the benchmark (tests/helpers.py) is stable up to h = 1.729."""
    A, BD = BENCH_A, BENCH_BD
    b = bounds.max_tau_bar_bound(A, BD, 0.0)
    assert b.upper_bound == pytest.approx(PUBLISHED["constant sampling"], abs=1e-3)
    # just below the limit Φ(h) is Schur, just above it is not
    assert bounds.periodic_rate(A, BD, b.upper_bound - 1e-4) > 0 > bounds.periodic_rate(
        A, BD, b.upper_bound + 1e-4)


def _descend_one_by_one(maps, lengths, start, sweeps=8):
    """The coordinate descent written plainly: every candidate sequence's product is
    formed factor by factor and its spectral radius taken by an eigenvalue routine."""
    cur = list(start)

    def rate(seq):
        M = np.eye(maps.shape[-1])
        for i in seq:
            M = maps[i] @ M
        with np.errstate(divide="ignore"):
            return -np.log(np.abs(np.linalg.eigvals(M)).max()) / lengths[seq].sum()

    best = rate(cur)
    for _ in range(sweeps):
        improved = False
        for j in range(len(cur)):
            r = [rate(cur[:j] + [x] + cur[j + 1:]) for x in range(lengths.size)]
            k = int(np.argmin(r))
            if r[k] < best - 1e-15:
                best, cur[j], improved = r[k], k, True
        if not improved:
            break
    return best, cur


@pytest.mark.parametrize("variant,lam,m", [("full", LAM2, 2), ("position", -0.9, 2),
                                           ("random", None, 3)])
def test_batched_descent_is_the_plain_descent(variant, lam, m):
    """Many starts at once, each letter of a position tried through one trace of the other
    factors' cyclic product: the same rates and letters as the plain descent."""
    rng = np.random.default_rng(7)
    if variant == "random":
        A, Bd = rng.normal(size=(m, m)) - 1.5 * np.eye(m), 0.5 * rng.normal(size=(m, m))
    else:
        A, B = system_matrices(1.0, 2.0, variant)
        Bd = lam * B
    h = np.linspace(0.05, 1.0, 9)
    maps = bounds.interval_map(A, Bd, h)
    starts = rng.integers(0, h.size, size=(6, 4))
    vals, curs = bounds._descend_many(maps, h, starts)
    # rows of several sizes in one batch: the same starts padded to 6 letters, and
    # starts of 2 letters beside them
    short = rng.integers(0, h.size, size=(3, 2))
    padded = np.vstack([np.hstack([starts, np.zeros((6, 2), int)]),
                        np.hstack([short, np.zeros((3, 4), int)])])
    pvals, pcurs = bounds._descend_many(maps, h, padded, sizes=[4] * 6 + [2] * 3)
    assert (pcurs[:6, 4:] == -1).all() and (pcurs[6:, 2:] == -1).all()
    for s in range(starts.shape[0]):
        val, cur = _descend_one_by_one(maps, h, starts[s].tolist())
        assert vals[s] == pytest.approx(val, rel=1e-9, abs=1e-12)
        assert pvals[s] == pytest.approx(val, rel=1e-9, abs=1e-12)
        # the letters found give that rate (ties between letters may be broken apart)
        assert bounds.sequence_rate(A, Bd, h[curs[s]]) == pytest.approx(val, rel=1e-9)
    for s in range(short.shape[0]):
        val, _ = _descend_one_by_one(maps, h, short[s].tolist())
        assert pvals[6 + s] == pytest.approx(val, rel=1e-9, abs=1e-12)


def test_the_descent_stops_where_no_letter_lowers_the_rate():
    """The stopping rule (docs/methods.md): a descent that ends before its last sweep
    ends at a sequence where no single letter, tried at any position, lowers the exact
    rate by more than 1e-15 (a coordinate-wise minimum)."""
    A, B = system_matrices(1.0, 2.0, "full")
    h = np.linspace(0.02, 1.0, 12)
    maps = bounds.interval_map(A, LAM2 * B, h)
    starts = np.random.default_rng(3).integers(0, h.size, size=(8, 5))
    vals, curs = bounds._descend_many(maps, h, starts, sweeps=100)
    for val, cur in zip(vals, curs, strict=True):
        assert bounds.sequence_rate(A, LAM2 * B, h[cur]) == pytest.approx(val, rel=1e-9)
        for j in range(cur.size):
            for x in range(h.size):
                other = cur.copy()
                other[j] = x
                assert bounds.sequence_rate(A, LAM2 * B, h[other]) >= val - 1e-9


def _rate_by_ode(A, Bd, runs):
    """Exact rate of a periodic sequence with each interval's map integrated by solve_ivp."""
    from scipy.integrate import solve_ivp

    m = A.shape[0]
    M = np.eye(m)
    for h, n in runs:
        cols = []
        for y0 in np.eye(m):
            def f(t, z, y0=y0):
                return A @ z + Bd @ y0
            cols.append(solve_ivp(f, (0, h), y0, rtol=1e-11, atol=1e-13).y[:, -1])
        M = np.linalg.matrix_power(np.column_stack(cols), n) @ M
    return -np.log(np.abs(np.linalg.eigvals(M)).max()) / sum(h * n for h, n in runs)


DOUBLE_A = np.array([[0.0, 1.0], [0.0, 0.0]])
DOUBLE_BD = np.array([[0.0, 0.0], [-2.0, -1.5]])


@pytest.mark.parametrize("h_min", [0.0, 0.8])
def test_max_tau_bar_search_finds_an_unstable_sequence_below_constant_sampling(h_min):
    """The double integrator under u = -2x - 1.5v: constant sampling is stable up to
    4/3 s, but an admissible sequence mixing one long interval with short ones is not
    stable at a shorter τ̄; the reported τ̄ is that sequence's longest interval."""
    r = bounds.max_tau_bar_search(DOUBLE_A, DOUBLE_BD, 0.0, SearchSettings(h_min=h_min))
    assert r["constant_tau_bar"] == pytest.approx(4.0 / 3.0, abs=1e-6)
    runs = bounds.parse_runs(r["worst_sequence"])
    assert max(h for h, _ in runs) == pytest.approx(r["tau_bar"], rel=1e-10)
    assert min(h for h, _ in runs) >= h_min
    assert r["tau_bar"] < (1.12 if h_min == 0 else 1.25)
    # the sequence does not decay: checked with maps integrated independently
    assert _rate_by_ode(DOUBLE_A, DOUBLE_BD, runs) < 1e-6
    assert r["rate"] < 0


def test_max_tau_bar_search_of_a_stable_continuous_loop_keeps_constant_sampling():
    r = bounds.max_tau_bar_search(BENCH_A, BENCH_BD, 0.0)
    assert r["tau_bar"] <= r["constant_tau_bar"]
    assert r["tau_bar"] == pytest.approx(PUBLISHED["constant sampling"], abs=1e-3)
    # an unstable continuous-time loop admits no τ̄ at all
    r = bounds.max_tau_bar_search(DOUBLE_A, -DOUBLE_BD, 0.0)
    assert r["tau_bar"] == 0.0 and r["worst_sequence"] == "0" and r["rate"] < 0


def test_every_bound_includes_the_limit_h_to_0_exactly():
    """Self-sampled position protocol, slowest mode: the rate keeps falling as h -> 0,
    so the bound is the continuous-time rate itself, stored as the sequence ``0``."""
    A, B = system_matrices(1.0, 2.0, "self_sampled_position")
    Bd = (LAM2 - 1.0) * B
    b = bounds.mode_upper_bound(A, Bd, 1.0)
    cont = -np.linalg.eigvals(A + Bd).real.max()
    assert b["worst_sequence"] == "0" and b["h"] == 0.0
    assert b["upper_bound"] == cont == pytest.approx(0.2103863, abs=1e-7)
    # the grid's shortest intervals lie above it, and approach it
    r = [periodic_rate(A, Bd, h) for h in (1e-3, 1e-4, 1e-5)]
    assert r[0] > r[1] > r[2] > cont and r[2] - cont < 1e-6
    assert bounds.sequence_rate(A, Bd, bounds.parse_runs("0")) == cont
    # with a minimum interval the limit is not admissible
    s = bounds.mode_upper_bound(A, Bd, 1.0, SearchSettings(h_min=0.1))
    assert s["worst_sequence"] != "0" and s["upper_bound"] > cont


def _reference_descent(maps, lengths, start, size, sweeps):
    """Coordinate descent on one row, written out: every letter at every position tried
    by the explicit product of the whole sequence."""
    cur = list(start[:size])

    def rate(seq):
        M = np.eye(maps.shape[-1])
        for x in seq:
            M = maps[x] @ M
        return -np.log(np.abs(np.linalg.eigvals(M)).max()) / lengths[seq].sum()

    best = rate(cur)
    for _ in range(sweeps):
        improved = False
        for j in range(size):
            vals = [rate(cur[:j] + [x] + cur[j + 1:]) for x in range(len(maps))]
            k = int(np.argmin(vals))
            if vals[k] < best - 1e-15:
                cur[j], best, improved = k, vals[k], True
        if not improved:
            break
    return best, cur


@pytest.mark.parametrize("m", [2, 3])
def test_batched_descent_matches_each_row_descended_alone(m):
    """The batched coordinate descent (rows of several sizes; rows that a sweep leaves
    alone stop while the others sweep on) gives every row what a plain descent of that row
    alone gives, letters and rate."""
    rng = np.random.default_rng(11)
    K, L, S = 7, 5, 12
    maps = rng.normal(size=(K, m, m)) * 0.6
    lengths = rng.uniform(0.2, 1.5, K)
    starts = rng.integers(0, K, size=(S, L))
    sizes = rng.integers(1, L + 1, size=S)
    vals, curs = bounds._descend_many(maps, lengths, starts, sweeps=8, sizes=sizes)
    stopped_early = 0
    for s in range(S):
        want, letters = _reference_descent(maps, lengths, list(starts[s]), sizes[s], 8)
        assert vals[s] == pytest.approx(want, rel=1e-9, abs=1e-12)
        assert list(curs[s, :sizes[s]]) == letters and (curs[s, sizes[s]:] == -1).all()
        stopped_early += _reference_descent(maps, lengths, list(starts[s]), sizes[s], 1)[1] \
            == letters
    assert 0 < stopped_early < S  # some rows were done after one sweep, others went on


@pytest.mark.parametrize("m", [2, 3])
def test_grid_products_are_the_general_contraction(m):
    """The sequence search's products over the grid, entry by entry for 2 × 2 matrices,
    equal the general contraction bit for bit, row ``i * J + j`` being Φ_j P_i."""
    rng = np.random.default_rng(3)
    Phi, P = rng.normal(size=(5, m, m)), rng.normal(size=(7, m, m))
    out = bounds._grid_products(Phi, P)
    assert out.shape == (35, m, m)
    assert np.array_equal(out, np.einsum("jab,ibc->ijac", Phi, P).reshape(-1, m, m))
    np.testing.assert_allclose(out[2 * 5 + 3], Phi[3] @ P[2], rtol=1e-14)


@pytest.mark.parametrize("h_min, n_grid", [(0.0, 400), (0.1, 400), (0.0, 97)])
def test_mode_bound_is_the_best_of_its_searches_run_alone(monkeypatch, h_min, n_grid):
    """mode_upper_bound computes constant sampling on its grid, and on the searches'
    default grid only when that is another one (once, for both searches); the result is
    the best of the three searches each run on its own, recomputed from its stored text."""
    A, B = system_matrices(1.0, 2.0, "full")
    Bd = LAM2 * B  # the binding mode: a burst sequence beats constant sampling
    s = SearchSettings(h_min=h_min, n_grid=n_grid)
    grids = spy(monkeypatch, bounds, "constant_sampling_bound",
                lambda *a, **kw: kw.get("n_grid", bounds.DEFAULT_GRID))
    got = bounds.mode_upper_bound(A, Bd, 1.0, s)
    assert grids == ([n_grid] if n_grid == bounds.DEFAULT_GRID else [n_grid, bounds.DEFAULT_GRID])
    monkeypatch.undo()
    const = constant_sampling_bound(A, Bd, 1.0, n_grid=n_grid, h_min=h_min)
    seq = bounds.sequence_bound(A, Bd, 1.0, max_len=s.sequence_length,
                                n_grid=s.sequence_grid, h_min=h_min)
    burst = bounds.burst_bound(A, Bd, 1.0, h_min=h_min, max_len=s.search_length,
                               starts=s.search_starts, seed=s.seed)
    rates = [bounds.sequence_rate(A, Bd, bounds.parse_runs(bounds.format_sequence(r)))
             for r in (((const.h, 1),), seq.runs, burst.runs)]
    assert got["upper_bound"] == min(rates)
    assert got["constant_bound"] == const.upper_bound and got["h"] == const.h
    assert got["upper_bound"] < const.upper_bound - 1e-4  # the searches, not the start, won


@pytest.mark.parametrize("m", [2, 3])
def test_burst_powers_are_numpys_matrix_powers(m):
    """The bursts' powers share their repeated squares and equal numpy's matrix_power bit
    for bit (its order of products: n = 2, 3 directly, larger n by its bits)."""
    rng = np.random.default_rng(8)
    M = rng.normal(size=(m, m)) * 0.3 + 0.9 * np.eye(m)
    M *= 0.999 / np.abs(np.linalg.eigvals(M)).max()  # its powers neither overflow nor vanish
    counts = np.unique(np.geomspace(2, 10000, 40).astype(int))
    want = np.stack([np.linalg.matrix_power(M, int(n)) for n in counts])
    assert np.array_equal(bounds._matrix_powers(M, counts), want)
    assert np.array_equal(bounds._matrix_powers(M, [2, 3, 4, 7]),
                          np.stack([M @ M, M @ M @ M, (M @ M) @ (M @ M),
                                    np.linalg.matrix_power(M, 7)]))
