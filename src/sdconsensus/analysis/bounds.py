"""Exact upper bounds on any certified decay rate.

Every admissible sampling sequence (intervals in ``[h_min, τ̄]``, ``h_min = 0`` by
default, meaning ``(0, τ̄]``) has an exact decay rate, and no sound certificate can claim
more.  Three families of sequences are searched, each reported bound is the exact rate of
an actual sequence, and that sequence is stored so that a simulation can replay it:

* constant sampling ``h`` (:func:`constant_sampling_bound`), with its continuous-time
  limit ``−max Re eig(A + B_d)`` when ``h_min = 0``;
* periodic sequences of up to three intervals on a grid, refined
  (:func:`sequence_bound`);
* longer periodic sequences that mix long intervals with *bursts* of short ones, found
  by local search from seeded starts (:func:`burst_bound`).  A burst of ``N`` equal
  intervals ``δ`` behaves, as ``δ → 0``, like a stretch of continuous flow under
  ``ẏ = (A + B_d) y``; sequences that alternate long intervals with such stretches can
  decay more slowly than any constant sampling.

A sequence is written as ``;``-separated items ``h`` or ``h*n`` (``n`` repetitions of
``h`` seconds), e.g. ``1;1;1;0.001*2700`` (:func:`format_sequence`, :func:`parse_sequence`).
The sequence ``0`` stands for the limit ``h → 0`` of constant sampling, the
continuous-time rate: it is admissible as a limit when ``h_min = 0``, and every bound
includes it exactly rather than through a short interval on a grid.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sdconsensus.analysis.rates import (  # noqa: F401  (re-exported: the bounds' API)
    DEFAULT_GRID,
    RateBound,
    constant_sampling_bound,
    continuous_rate,
    linspace_maps,
    max_tau_bar_bound,
    periodic_rate,
    radius_2x2,
    spectral_radius,
)
from sdconsensus.modes import interval_map
from sdconsensus.settings import SearchSettings


# -- sequences ----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SequenceBound:
    """Exact decay rate of a periodic sampling sequence: an upper bound on certificates.

    ``runs`` is one period as ``((h, n), …)``: ``n`` consecutive intervals of ``h`` s.
    """

    upper_bound: float
    runs: tuple

    @property
    def sequence(self) -> tuple:
        """One period, every interval written out (s)."""
        return tuple(float(h) for h, n in self.runs for _ in range(int(n)))

    @property
    def period(self) -> float:
        return float(sum(h * n for h, n in self.runs))


def _runs(seq):
    """``((h, n), …)`` from a flat sequence, merging equal neighbours."""
    out = []
    for h in seq:
        h = float(h)
        if out and out[-1][0] == h:
            out[-1][1] += 1
        else:
            out.append([h, 1])
    return tuple((h, n) for h, n in out)


def format_sequence(seq) -> str:
    """A sequence as the tables store it: ``;``-separated ``h`` or ``h*n``, 12 digits.

    ``seq`` is a flat sequence of intervals or ``((h, n), …)`` runs.
    """
    runs = seq if seq and isinstance(seq[0], tuple) else _runs(seq)
    return ";".join(f"{h:.12g}" if n == 1 else f"{h:.12g}*{int(n)}" for h, n in runs)


def parse_sequence(text) -> np.ndarray:
    """The intervals (s) of a sequence written by :func:`format_sequence`."""
    return np.array([h for h, n in parse_runs(text) for _ in range(n)])


def sequence_rate(A, Bd, seq) -> float:
    """Exact rate ``−ln ρ(Φ(h_p)…Φ(h_1)) / Σh`` of the periodic sequence ``seq``.

    ``seq`` is a flat sequence of intervals or ``((h, n), …)`` runs (a run's power is
    taken by repeated squaring).  A sequence of zero length (``0``) is the limit
    ``h → 0``: the continuous-time rate :func:`continuous_rate`.
    """
    runs = seq if len(seq) and isinstance(seq[0], tuple) else _runs(np.atleast_1d(seq))
    if sum(h * n for h, n in runs) == 0:
        return continuous_rate(A, Bd)
    m = np.asarray(A).shape[0]
    M = np.eye(m)
    maps = interval_map(A, Bd, np.array([h for h, _ in runs]))
    for (_, n), Phi in zip(runs, maps, strict=True):
        M = np.linalg.matrix_power(Phi, int(n)) @ M
    rho = np.abs(np.linalg.eigvals(M)).max()
    with np.errstate(divide="ignore"):
        return float(-np.log(rho) / sum(h * n for h, n in runs))


def _product_rates(maps, lengths, index):
    """Rates of the periodic sequences ``index`` (rows of alphabet indices), vectorised."""
    M = maps[index[:, 0]]
    for j in range(1, index.shape[1]):
        M = maps[index[:, j]] @ M
    with np.errstate(divide="ignore"):
        return -np.log(spectral_radius(M)) / lengths[index].sum(axis=1)


def _descend_many(maps, lengths, starts, sweeps=8, sizes=None):
    """Coordinate descent over alphabet indices from many starts at once.

    ``starts`` has shape (S, L): S sequences of L letters, or of ``sizes[s] ≤ L``
    letters (the first ones of the row; the others are ignored).  Each sweep visits the
    positions in order and gives each its best letter, as long as that lowers the rate
    by more than 1e-15; a start whose sweep improves nothing stops there.  The rate of a
    sequence with letter ``x`` at position ``j`` is ``−ln ρ(Φ_x R_j) / T`` with ``R_j``
    the product of the other factors in cyclic order (the spectral radius is invariant
    under rotation), so trying every letter at one position costs one batched trace.

    Returns
    -------
    (rates, letters) : ndarray (S,), ndarray (S, L) of int (past ``sizes``: −1)
    """
    cur = np.array(starts, dtype=int, copy=True)
    S, L = cur.shape
    K, m = lengths.size, maps.shape[-1]
    sizes = np.full(S, L) if sizes is None else np.asarray(sizes, int)
    used = np.arange(L)[None, :] < sizes[:, None]
    # past its size a row holds the identity, an extra letter of length 0 that is never
    # offered, so that rows of every size descend together
    cur[~used] = K
    ext = np.concatenate([maps, np.eye(m)[None]])
    ext_len = np.append(lengths, 0.0)
    flat = dets = None
    if m == 2:  # the letters flattened for the traces, and their determinants
        flat = maps.reshape(-1, 4).T
        dets = maps[:, 0, 0] * maps[:, 1, 1] - maps[:, 0, 1] * maps[:, 1, 0]
    best = _product_rates(ext, ext_len, cur)
    total = ext_len[cur].sum(axis=1)
    active = np.arange(S)  # the rows whose last sweep improved them (all, at first)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(sweeps):
            # a row that a whole sweep left alone stays as it is: only the others sweep
            # again (each row's arithmetic is its own, so the results are unchanged)
            c, u, b, tot = cur[active], used[active], best[active], total[active]
            n = active.size
            rows = np.arange(n)
            eye = np.broadcast_to(np.eye(m), (n, m, m))
            # suffixes: after[j] = Φ(c_{L−1})…Φ(c_{j+1}), fixed during the sweep because
            # position j only changes positions ≤ j
            after = [None] * L
            acc = eye
            for j in range(L - 1, -1, -1):
                after[j] = acc
                acc = acc @ ext[c[:, j]]
            before = eye  # Φ(c_{j−1})…Φ(c_0), with the letters already updated
            improved = np.zeros(n, bool)
            for j in range(L):
                rest = tot - ext_len[c[:, j]]
                R = before @ after[j]
                if m == 2:
                    tr = R.transpose(0, 2, 1).reshape(-1, 4) @ flat
                    rho = radius_2x2(tr, dets[None, :] * (R[:, 0, 0] * R[:, 1, 1]
                                                          - R[:, 0, 1] * R[:, 1, 0])[:, None])
                else:
                    rho = spectral_radius(maps[None, :, :, :] @ R[:, None, :, :])
                r = -np.log(rho)
                r /= rest[:, None] + lengths
                k = np.argmin(r, axis=1)
                val = r[rows, k]
                take = u[:, j] & (val < b - 1e-15)
                if take.any():
                    c[take, j] = k[take]
                    b = np.where(take, val, b)
                    tot = np.where(take, rest + lengths[k], tot)
                    improved |= take
                before = ext[c[:, j]] @ before
            cur[active], best[active], total[active] = c, b, tot
            active = active[improved]
            if not active.size:
                break
    cur[~used] = -1
    return best, cur


def _constant_start(A, Bd, tau_bar, h_min, base=None):
    """Constant sampling at the best interval, as a sequence (the continuous-time limit,
    which is no sequence, becomes sampling at ``max(h_min, τ̄/1000)``); ``base`` is
    :func:`constant_sampling_bound` on its default grid if the caller has it."""
    if base is None:
        base = constant_sampling_bound(A, Bd, tau_bar, h_min=h_min)
    h = base.h if base.h > 0 else max(h_min, tau_bar / 1000.0)
    return SequenceBound(sequence_rate(A, Bd, ((h, 1),)), ((h, 1),))


def _interval_grid(tau_bar, h_min, count):
    """``count`` admissible interval lengths, ``τ̄`` and ``h_min`` (if > 0) among them."""
    lo = h_min if h_min > 0 else tau_bar / count
    return np.linspace(lo, tau_bar, count)


def _grid_products(Phi, prods):
    """``Phi[j] @ prods[i]`` for every pair, rows ``i * len(Phi) + j`` (shape (I·J, m, m));
    2×2 matrices entry by entry (several times faster than the general contraction)."""
    m = Phi.shape[-1]
    if m != 2:
        return np.einsum("jab,ibc->ijac", Phi, prods).reshape(-1, m, m)
    out = np.empty((prods.shape[0], Phi.shape[0], 2, 2))
    for a in range(2):
        for c in range(2):
            out[:, :, a, c] = (Phi[None, :, a, 0] * prods[:, None, 0, c]
                               + Phi[None, :, a, 1] * prods[:, None, 1, c])
    return out.reshape(-1, 2, 2)


def sequence_bound(A, Bd, tau_bar, max_len=SearchSettings.sequence_length,
                   n_grid=SearchSettings.sequence_grid, refine=True, fine=400,
                   h_min=0.0, start=None) -> SequenceBound:
    """Smallest exact rate over periodic sequences of 1..``max_len`` intervals.

    All sequences on a grid of ``n_grid`` admissible intervals are tried (up to
    rotation); the best of each length is then refined by coordinate descent on a
    grid of ``fine`` intervals (each interval in turn takes its best value, until none
    improves).  Every rate is that of an actual sequence of exact maps, and the best
    constant interval is among the candidates (:func:`_constant_start`; ``start``, if
    given, is that candidate, computed by the caller).

    Returns
    -------
    SequenceBound
    """
    best = _constant_start(A, Bd, tau_bar, h_min) if start is None else start
    if max_len < 2:
        return best
    h = _interval_grid(tau_bar, h_min, n_grid)
    Phi = linspace_maps(A, Bd, h)
    prods, lengths = Phi, h
    if refine:
        hf = _interval_grid(tau_bar, h_min, fine)
        maps = linspace_maps(A, Bd, hf)
    cands, rows = [], []
    for p in range(2, max_len + 1):
        # products Φ(h_p)…Φ(h_1) over the whole grid, one more factor per round
        prods = _grid_products(Phi, prods)
        lengths = (lengths[:, None] + h[None, :]).reshape(-1)
        with np.errstate(divide="ignore"):
            r = -np.log(spectral_radius(prods)) / lengths
        k = int(np.argmin(r))
        idx = np.unravel_index(k, (n_grid,) * p)[::-1]
        cands.append(SequenceBound(float(r[k]), _runs(h[i] for i in idx)))
        rows.append([int(np.argmin(np.abs(hf - h[i]))) for i in idx] if refine else None)
    if refine:
        # every length's best grid sequence descends on the fine grid, all at once
        sizes = [len(r) for r in rows]
        starts = np.array([r + [0] * (max_len - len(r)) for r in rows])
        vals, curs = _descend_many(maps, hf, starts, sizes=sizes)
    for i, cand in enumerate(cands):
        if refine and vals[i] < cand.upper_bound:
            cand = SequenceBound(float(vals[i]), _runs(hf[j] for j in curs[i, :sizes[i]]))
        if cand.upper_bound < best.upper_bound - 1e-12:
            best = cand
    return best


def burst_bound(A, Bd, tau_bar, h_min=0.0, max_len=SearchSettings.search_length,
                starts=SearchSettings.search_starts, seed=0, intervals=64,
                burst_step=None, horizon=None, start=None) -> SequenceBound:
    """Smallest exact rate found over periodic sequences of long intervals and bursts.

    The alphabet holds ``intervals`` admissible interval lengths and bursts of ``N``
    intervals ``δ`` (``δ = burst_step``, default ``max(h_min, τ̄/1000)``; ``N δ``
    geometric up to ``horizon``, default ``10 τ̄``).  From ``starts`` seeded random
    sequences of each length ``2..max_len`` (and from the best constant interval,
    :func:`_constant_start`, or ``start`` if the caller has it), a
    coordinate descent gives each position in turn its best letter; each reported
    rate is that of the finite sequence found, computed exactly.

    Returns
    -------
    SequenceBound
    """
    delta = burst_step if burst_step is not None else max(h_min, tau_bar / 1000.0)
    horizon = 10.0 * tau_bar if horizon is None else horizon
    h = _interval_grid(tau_bar, h_min, intervals)
    counts = np.unique(np.geomspace(2, max(horizon / delta, 3), 40).astype(int))
    single = linspace_maps(A, Bd, h)
    step = interval_map(A, Bd, np.array([delta]))[0]
    bursts = _matrix_powers(step, counts)
    maps = np.concatenate([single, bursts])
    lengths = np.concatenate([h, delta * counts])
    letters = [(float(x), 1) for x in h] + [(float(delta), int(n)) for n in counts]
    best = _constant_start(A, Bd, tau_bar, h_min) if start is None else start
    rng = np.random.default_rng(seed)
    top = int(np.argmin(np.abs(h - tau_bar)))
    # from each length 2..max_len: constant sampling at τ̄, then random starts (drawn in
    # that order); all of them descend at once
    starts_, sizes = [], []
    for length in range(2, max_len + 1):
        for s in range(starts):
            row = np.full(max_len, top)
            if s > 0:
                row[:length] = rng.integers(0, lengths.size, size=length)
            starts_.append(row)
            sizes.append(length)
    if starts_:
        vals, curs = _descend_many(maps, lengths, np.stack(starts_), sizes=sizes)
        for val, cur, size in zip(vals, curs, sizes, strict=True):
            if val < best.upper_bound - 1e-12:
                best = SequenceBound(float(val),
                                     _merge_runs([letters[i] for i in cur[:size]]))
    return best


def _matrix_powers(M, counts):
    """``M**n`` for every ``n ≥ 2`` of ``counts`` (shape (len(counts), m, m)): the products of
    :func:`numpy.linalg.matrix_power`, in its order (``n = 2, 3`` directly, larger ``n`` by
    its bits from the lowest), with the repeated squares shared by all ``n``."""
    counts = [int(n) for n in counts]
    squares = [M]
    while (1 << len(squares)) <= max(counts, default=0):
        squares.append(squares[-1] @ squares[-1])
    out = np.empty((len(counts),) + M.shape)
    for i, n in enumerate(counts):
        if n == 2:
            out[i] = M @ M
        elif n == 3:
            out[i] = (M @ M) @ M
        else:
            result, k = None, 0
            while n:
                n, bit = divmod(n, 2)
                if bit:
                    result = squares[k] if result is None else result @ squares[k]
                k += 1
            out[i] = result
    return out


def _merge_runs(runs):
    out = []
    for h, n in runs:
        if out and out[-1][0] == h:
            out[-1][1] += n
        else:
            out.append([h, n])
    return tuple((h, n) for h, n in out)


def parse_runs(text):
    """``((h, n), …)`` of a sequence written by :func:`format_sequence`."""
    out = []
    for item in str(text).split(";"):
        h, _, n = item.partition("*")
        out.append((float(h), int(n) if n else 1))
    return tuple(out)


def mode_upper_bound(A, Bd, tau_bar, search: SearchSettings | None = None) -> dict:
    """The best upper bound of one mode over the three families of sequences.

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
        The mode ``ẏ = A y + B_d y(t_k)``.
    tau_bar : float
        Largest sampling interval (s).
    search : SearchSettings, optional
        Which sequences are tried (default: ``SearchSettings()``, the pipeline's
        defaults, so that the library, the CLI and the pipeline judge certificates
        against the same bound): constant sampling on ``n_grid`` intervals, periodic
        sequences of up to ``sequence_length`` intervals, and with ``search_length > 1``
        sequences of long intervals and bursts (:func:`burst_bound`).

    Each candidate is written as the tables store it (:func:`format_sequence`) and its
    rate recomputed from that text, so the reported bound is the exact rate of the
    stored, replayable sequence.  With ``h_min = 0`` the continuous-time limit of
    constant sampling enters exactly, as the sequence ``0`` (:func:`sequence_rate`).

    Returns
    -------
    dict with ``upper_bound`` (1/s), ``h`` and ``constant_bound`` (the best constant
    interval and its rate; ``h = 0`` for the continuous-time limit) and
    ``worst_sequence`` (the sequence attaining ``upper_bound``)

    Raises
    ------
    sdconsensus.domains.DomainError
        for a system that overflows over one interval (:func:`domains.check_growth`)
        or a grid outside its domain.
    """
    from sdconsensus import domains

    s = SearchSettings() if search is None else search
    domains.check_growth(A, tau_bar)
    b = constant_sampling_bound(A, Bd, tau_bar, n_grid=s.n_grid, h_min=s.h_min)
    candidates = [((b.h, 1),)]  # b.h = 0: the limit h → 0
    # both searches start from constant sampling on the default grid: computed once
    start = None
    if s.sequence_length > 1 or s.search_length > 1:
        start = _constant_start(A, Bd, tau_bar, s.h_min,
                                base=b if s.n_grid == DEFAULT_GRID else None)
    if s.sequence_length > 1:
        candidates.append(sequence_bound(A, Bd, tau_bar, max_len=s.sequence_length,
                                         n_grid=s.sequence_grid, h_min=s.h_min,
                                         start=start).runs)
    if s.search_length > 1:
        candidates.append(burst_bound(A, Bd, tau_bar, h_min=s.h_min, max_len=s.search_length,
                                      starts=s.search_starts, seed=s.seed, start=start).runs)
    best = None
    for runs in candidates:
        text = format_sequence(runs)
        rate = sequence_rate(A, Bd, parse_runs(text))
        if best is None or rate < best[0]:
            best = (rate, text)
    return {"upper_bound": float(best[0]), "h": b.h, "constant_bound": b.upper_bound,
            "worst_sequence": best[1]}


def max_tau_bar_search(A, Bd, alpha=0.0, search: SearchSettings | None = None,
                       rel_tol=1e-6, h_max=None) -> dict:
    """Upper bound on the largest τ̄ any certificate of rate ``alpha`` can reach.

    A periodic sequence with every interval in ``[h_min, T]`` and exact rate below
    ``alpha`` is admissible at every ``τ̄ ≥ T``, so no certificate of rate ``alpha`` is
    valid there.  Bisection on τ̄, between 0 and the constant-sampling limit
    (:func:`max_tau_bar_bound`), runs :func:`mode_upper_bound` with ``search`` at each
    τ̄; a τ̄ where a sequence below ``alpha`` is found is replaced by that sequence's
    longest interval.  The reported τ̄ is thus the longest interval of a stored sequence
    whose exact rate is below ``alpha`` or, when the search finds none below the
    constant-sampling limit, that limit itself (the root of ``r(h) = alpha``, to
    ``1e-12 h_max``, where the stored constant sequence decays at ``alpha`` to round-off).

    Parameters
    ----------
    A, Bd : array_like, shape (m, m)
    alpha : float
        Decay rate (1/s), ``≥ 0``.
    search : SearchSettings, optional
        The sequences tried (default ``SearchSettings()``); its ``h_min`` is honoured.
    rel_tol : float
        Bisection stops when the bracket is narrower than ``rel_tol`` times τ̄.
    h_max : float, optional
        Range of the constant-sampling limit (:func:`max_tau_bar_bound`).

    Returns
    -------
    dict with ``tau_bar`` (s; ``inf`` when no sequence below ``alpha`` exists in the
    range, ``0`` when the continuous-time rate itself is below it),
    ``constant_tau_bar`` (the constant-sampling limit, s), ``worst_sequence`` and its
    exact ``rate`` (1/s)
    """
    s = SearchSettings() if search is None else search
    const = max_tau_bar_bound(A, Bd, alpha, h_max=h_max, h_min=s.h_min)
    out = {"tau_bar": const.upper_bound, "constant_tau_bar": const.upper_bound,
           "worst_sequence": None, "rate": None}
    if const.upper_bound == 0.0:
        out.update(worst_sequence="0", rate=continuous_rate(A, Bd))
        return out
    if s.h_min > 0 and const.upper_bound == s.h_min:
        out.update(worst_sequence=format_sequence(((s.h_min, 1),)),
                   rate=sequence_rate(A, Bd, ((s.h_min, 1),)))
        return out
    if not np.isfinite(const.upper_bound):
        return out
    hi = const.upper_bound
    out.update(worst_sequence=format_sequence(((hi, 1),)),
               rate=sequence_rate(A, Bd, ((hi, 1),)))
    lo = s.h_min
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if not mid > s.h_min:
            break
        b = mode_upper_bound(A, Bd, mid, s)
        if b["upper_bound"] < alpha:
            runs = parse_runs(b["worst_sequence"])
            top = max(h for h, _ in runs)
            hi = min(mid, top) if top > 0 else mid
            out.update(tau_bar=hi, worst_sequence=b["worst_sequence"], rate=b["upper_bound"])
        else:
            lo = mid
    return out
