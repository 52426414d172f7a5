"""Brackets on the true decay rate, refined where they are too wide.

A bracket is ``[lower, upper]``: ``lower`` the best valid certificate, ``upper`` the
exact rate of the slowest admissible sequence found (:mod:`sdconsensus.analysis.bounds`).
Its relative width is ``(upper − lower)/upper``.  The cheap certificates and the
pipeline's bound come first; where the width exceeds the target
(:class:`~sdconsensus.settings.BracketSettings`), the refinement spends a fixed budget,
in this order, and stops as soon as the target is met:

0. in a network, only the modes that can bind are refined: a mode that the lifted
   certificate proves at the network's upper bound binds neither side
   (:func:`binding_candidates`);
1. the lower side: a polar certificate (:mod:`sdconsensus.families.polar_search`) of
   order 8, searched above the bracket's lower side and verified to a tolerance of a
   quarter of the target width at that lower side;
2. the upper side: a longer burst search (``search_length``, ``search_starts``);
3. the lower side again: polar certificates of rising order 16, 24, 32 up to
   ``max_order`` (``paper_order`` at the paper's operating point).

Every row says what happened (``refined``): ``no`` (the cheap bracket met the target),
``met`` (refined until it did), ``budget`` (every order up to ``max_order`` was tried
first: the row keeps the best bracket reached), ``stalled`` (an order did not raise the
lower side, so the higher ones were not tried), ``floor`` (not refined: the upper bound
lies below ``min_rate``, where a relative width says little and, below zero, nothing can
be certified) or ``inconsistent`` (a certificate above the bound by more than
``soundness_tol``: a defect, shown rather than hidden) or, in a sweep, ``large`` (a graph
certified from its spectrum enclosure, not refined mode by mode).  Only the budget is
fixed, never a time, so that the same config gives the same rows.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from sdconsensus.analysis import bounds, mode_tables
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings

log = logging.getLogger(__name__)

#: the polar orders the refinement climbs, up to ``BracketSettings.max_order``
ORDERS = (8, 16, 24, 32)
#: what a bracket's ``refined`` column may say (see the module docstring)
REFINED = ("no", "met", "budget", "stalled", "floor", "inconsistent", "large")
#: the verification tolerance of a refinement's polar certificate lies in this range (1/s)
VERIFY_TOL = (2e-5, 1e-3)


@dataclasses.dataclass
class Bracket:
    """A bracket ``[lower, upper]`` (1/s) and how it was reached.

    ``lower_method`` names the certificate (``polar:16`` for a refinement's polar
    certificate of order 16), ``worst_sequence`` the sequence attaining ``upper``
    (:func:`bounds.format_sequence`), ``refined`` one of ``no``, ``met``, ``budget``.
    """

    lower: float | None
    lower_method: str | None
    upper: float
    worst_sequence: str
    refined: str = "no"

    @property
    def width(self) -> float | None:
        return width(self.lower, self.upper)

    def meets(self, target) -> bool:
        w = self.width
        return w is not None and w <= target

    def raise_lower(self, alpha, method):
        if alpha is not None and (self.lower is None or alpha > self.lower):
            self.lower, self.lower_method = float(alpha), method

    def lower_upper(self, rate, sequence):
        if rate < self.upper:
            self.upper, self.worst_sequence = float(rate), sequence


def width(lower, upper):
    """``(upper − lower)/upper``; None without a certificate or for ``upper ≤ 0``."""
    if lower is None or upper is None or not upper > 0 or not np.isfinite(lower):
        return None
    return (upper - lower) / upper


def orders(max_order) -> tuple:
    """The polar orders a refinement tries: :data:`ORDERS` up to ``max_order``."""
    out = tuple(k for k in ORDERS if k <= max_order)
    return out if out else (int(max_order),)


def verify_tol(target, upper) -> float:
    """A quarter of the target width, in 1/s, within :data:`VERIFY_TOL`."""
    return float(np.clip(0.25 * target * abs(upper), *VERIFY_TOL))


def _search(search: SearchSettings, bracket: BracketSettings) -> SearchSettings:
    return search.replace(search_length=max(search.search_length, bracket.search_length),
                          search_starts=max(search.search_starts, bracket.search_starts))


def _polar(A, B, tau_bar, order, certification, tol):
    from sdconsensus.families.polar_search import PolarFamily

    c = certification
    return PolarFamily(A, B, tau_bar, order=order, h_min=c.h_min,
                       margin=c.margin, backend=c.backend, verify_tol=tol)


def refine_mode(A, B, factor, tau_bar, start: Bracket, target,
                bracket: BracketSettings | None = None,
                certification: CertificationSettings | None = None,
                search: SearchSettings | None = None) -> Bracket:
    """Refine the bracket of one mode ``ẏ = A y + factor·B y(t_k)`` to ``target``.

    Parameters
    ----------
    A, B : array_like, shape (2, 2)
    factor : float
        The mode's factor of ``B`` (:func:`sdconsensus.modes.mode_parameter`).
    tau_bar : float
        Largest sampling interval (s).
    start : Bracket
        The cheap bracket (its certificate and bound).
    target : float
        Relative width to reach, in (0, 1).
    bracket, certification, search : settings, optional
        The budget; the certificates' margin, backend and ``h_min``; the bound's search
        (defaults: the settings' defaults).

    Returns
    -------
    Bracket
        A new bracket, never wider than ``start``.
    """
    f = float(factor)

    def certify(fam, tol, out, uppers, keep):
        # the search starts at the bracket's lower side: only a better certificate helps
        res = fam.max_alpha(f, tol=tol, alpha_max=out.upper + tol,
                            alpha_min=0.0 if out.lower is None else out.lower)
        return res.alpha, None

    return _refine(A, B, [f], tau_bar, start, target, certify, bracket, certification,
                   search)[0]


def binding_candidates(A, B, factors, tau_bar, upper, certification=None) -> list:
    """The modes that can bind a network whose rate is at most ``upper`` (1/s).

    A mode that a valid certificate proves at rate ``upper`` decays at least that fast
    under every admissible sequence, so it binds neither side of the network's bracket:
    no sequence brings its rate below ``upper`` and the network's certificate never rests
    on it.  The cheap certificate asked is the lifted family's, verified at ``upper``
    (:meth:`~sdconsensus.engine.family.ConicFamily.feasible`).  With one mode, or if
    every mode is proved (the bracket is then a point), every mode is kept.

    Returns
    -------
    list of int
        Indices into ``factors`` of the modes left to refine.
    """
    from sdconsensus import families

    every = list(range(len(factors)))
    if len(factors) < 2 or not upper > 0:
        return every
    c = CertificationSettings() if certification is None else certification
    fam = families.make("lifted", A, B, tau_bar, c)
    keep = [i for i in every if fam.feasible(float(factors[i]), float(upper)) is None]
    return keep or every


def _refine(A, B, factors, tau_bar, start, target, certify, bracket, certification, search,
            longer_search=True):
    """What :func:`refine_mode` and :func:`refine_network` share: the floor, the modes
    that can bind (:func:`binding_candidates`), the climb of polar orders, in which
    ``certify(family, tol, bracket, uppers, keep) -> (alpha, binding λ)`` proves the
    lower side over the modes ``keep`` (``uppers`` their bounds, which order them), and,
    where the first order leaves the bracket wider than the target, the longer search on
    their upper sides.  Without ``longer_search`` the upper side stays the start's.

    Returns ``(Bracket, binding λ of the last order that raised the lower side)``.
    """
    b = BracketSettings() if bracket is None else bracket
    c = CertificationSettings() if certification is None else certification
    s = SearchSettings.matching(c, search)
    out = dataclasses.replace(start, refined="no")
    if out.meets(target):
        return _judged(out, b), None
    if not out.upper >= b.min_rate:
        out.refined = "floor"
        return out, None
    keep = binding_candidates(A, B, factors, tau_bar, out.upper, c)
    Bds = [float(factors[i]) * np.asarray(B, float) for i in keep]
    # the modes' order until the longer search has run: cheap, exact for constant h
    uppers = ([bounds.constant_sampling_bound(Bd=Bd, A=A, tau_bar=tau_bar,
                                              h_min=c.h_min).upper_bound for Bd in Bds]
              if len(keep) > 1 else [out.upper])
    searched = not longer_search
    binding, ladder, stalled = None, orders(b.max_order), False
    for i, k in enumerate(ladder):
        if out.meets(target):
            break
        # the target width at the lower side (below the true rate), not at an upper side
        # the longer search may still lower: the tolerance does not loosen with the order
        tol = verify_tol(target, out.upper if out.lower is None else out.lower)
        alpha, lam = certify(_polar(A, B, tau_bar, k, c, tol), tol, out, uppers, keep)
        raised = alpha is not None and (out.lower is None or alpha > out.lower)
        if raised:
            binding = lam
            out.raise_lower(alpha, f"polar:{k}")
        if not searched and not out.meets(target):
            # the upper side only where the lower one alone did not meet the target
            searched, uppers = True, []
            for Bd in Bds:
                r = bounds.mode_upper_bound(A, Bd, tau_bar, _search(s, b))
                uppers.append(r["upper_bound"])
                out.lower_upper(r["upper_bound"], r["worst_sequence"])
        if not raised:
            # a higher order proves more only where this one came close: where it fell
            # short of the bracket's lower side, the rest of the budget is not spent
            stalled = i + 1 < len(ladder) and not out.meets(target)
            break
    out.refined = "met" if out.meets(target) else ("stalled" if stalled else "budget")
    return _judged(out, b), binding


def _judged(out: Bracket, bracket: BracketSettings) -> Bracket:
    """``out``, labelled ``inconsistent`` if its lower side exceeds its upper side by
    more than the soundness tolerance."""
    if out.lower is not None and out.lower > out.upper + bracket.soundness_tol:
        out.refined = "inconsistent"
    return out


def refine_network(A, B, factors, lambdas, tau_bar, start: Bracket, target,
                   bracket: BracketSettings | None = None,
                   certification: CertificationSettings | None = None,
                   search: SearchSettings | None = None,
                   longer_search=True) -> tuple[Bracket, float | None]:
    """Refine the bracket of a network (the minimum over its modes) to ``target``.

    Only the modes that can bind are refined (:func:`binding_candidates`: those a lifted
    certificate does not prove at the network's upper bound).  The lower side takes polar
    certificates of rising order over them, taken in order of their bounds so that only
    the binding ones are searched to the end (:func:`mode_tables.network_max_alpha`); the
    upper side the longer search on each of them where order 8 leaves the bracket wider
    than the target (unless ``longer_search`` is False: the start's bound stands).

    Returns
    -------
    (Bracket, binding_lambda)
        ``binding_lambda`` is the mode binding the refined certificate (None if the
        refinement did not raise the lower side).
    """
    def certify(fam, tol, out, uppers, keep):
        # as for one mode: the search starts at the bracket's lower side
        return mode_tables.network_max_alpha(fam, [lambdas[i] for i in keep], uppers, tol,
                                             factors=[factors[i] for i in keep],
                                             alpha_min=0.0 if out.lower is None else out.lower)

    return _refine(A, B, factors, tau_bar, start, target, certify, bracket, certification,
                   search, longer_search)


# -- the curves' brackets ----------------------------------------------------------
def _best_valid(rows, key, uppers, soundness_tol):
    """Per value of ``key``: (best valid α, its method, its row) over the methods' rows,
    among the certificates consistent with that point's bound ``uppers[key]`` (as the
    tables' ``best_alpha``)."""
    from sdconsensus import families

    best = {}
    for r in rows:
        a = r.get("alpha")
        if not families.is_valid(r["method"]) or a is None or not np.isfinite(a):
            continue
        k = float(r[key])
        if k in uppers and a > uppers[k] + soundness_tol:
            log.warning("%s = %g: %s certifies %g above the bound %g; not a result", key, k,
                        r["method"], a, uppers[k])
            continue
        if k not in best or a > best[k][0]:
            best[k] = (float(a), r["method"], r)
    return best


def lambda_brackets(cert_rows, bound_rows, kp, kd, tau_bar, variant,
                    bracket: BracketSettings | None = None,
                    certification: CertificationSettings | None = None,
                    search: SearchSettings | None = None, progress=None):
    """The bracket of each single mode λ of the α-versus-λ curve, refined to the target.

    ``cert_rows`` are the curve's rows of every method (``method, lambda, alpha``),
    ``bound_rows`` its bounds (``lambda, upper_bound, worst_sequence``).

    Returns
    -------
    list of dict with the columns of :data:`BRACKET_COLUMNS` (``curve = lambda``)
    """
    from sdconsensus.modes import mode_parameter, system_matrices

    b = BracketSettings() if bracket is None else bracket
    A, B = system_matrices(kp, kd, variant)
    best = _best_valid(cert_rows, "lambda",
                       {float(r["lambda"]): float(r["upper_bound"]) for r in bound_rows},
                       b.soundness_tol)
    out = []
    for i, r in enumerate(sorted(bound_rows, key=lambda r: r["lambda"]), 1):
        lam = float(r["lambda"])
        lo, method, _ = best.get(lam, (None, None, None))
        start = Bracket(lo, method, float(r["upper_bound"]), str(r["worst_sequence"]))
        res = refine_mode(A, B, mode_parameter(variant, lam), tau_bar, start, b.target, b,
                          certification, search)
        out.append(_row("lambda", variant, None, kp, kd, tau_bar, lam, res))
        if progress and res.refined != "no":
            progress(f"lambda {i}/{len(bound_rows)} = {lam:+.4f}: [{res.lower}, {res.upper}] "
                     f"{res.refined} ({res.lower_method})")
    return out


def tau_brackets(eigenvalues, cert_rows, bound_rows, graph, kp, kd, variant,
                 bracket: BracketSettings | None = None,
                 certification: CertificationSettings | None = None,
                 search: SearchSettings | None = None, progress=None):
    """The bracket of the network rate at each τ̄ of the α-versus-τ̄ curve, refined.

    ``cert_rows`` are the curve's rows of every method (``method, tau_bar, alpha,
    binding_lambda``), ``bound_rows`` its bounds (``tau_bar, upper_bound,
    worst_sequence``).  After refinement the brackets are made monotone again: a
    certificate valid up to τ̄' holds at every smaller τ̄ (down to ``h_min``), and a
    sequence admissible at τ̄ is admissible at every larger one.

    Returns
    -------
    list of dict with the columns of :data:`BRACKET_COLUMNS` (``curve = tau_bar``)
    """
    from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices

    b = BracketSettings() if bracket is None else bracket
    c = CertificationSettings() if certification is None else certification
    lams, _ = distinct_modes(eigenvalues)
    A, B = system_matrices(kp, kd, variant)
    factors = mode_parameter(variant, lams)
    best = _best_valid(cert_rows, "tau_bar",
                       {float(r["tau_bar"]): float(r["upper_bound"]) for r in bound_rows},
                       b.soundness_tol)
    rows = sorted(bound_rows, key=lambda r: r["tau_bar"])
    out = []
    for i, r in enumerate(rows, 1):
        tau = float(r["tau_bar"])
        lo, method, row = best.get(tau, (None, None, None))
        binding = None if row is None else row.get("binding_lambda")
        start = Bracket(lo, method, float(r["upper_bound"]), str(r["worst_sequence"]))
        res, lam = refine_network(A, B, factors, lams, tau, start, b.target, b, c, search)
        out.append(_row("tau_bar", variant, graph, kp, kd, tau,
                        lam if lam is not None else binding, res))
        if progress and res.refined != "no":
            progress(f"tau_bar {i}/{len(rows)} = {tau:g}: [{res.lower}, {res.upper}] "
                     f"{res.refined} ({res.lower_method})")
    for i in range(len(out) - 2, -1, -1):  # certificates hold at smaller τ̄
        nxt, cur = out[i + 1], out[i]
        if nxt["lower"] is not None and cur["tau_bar"] >= c.h_min and (
                cur["lower"] is None or nxt["lower"] > cur["lower"]):
            cur.update(lower=nxt["lower"], lower_method=nxt["lower_method"],
                       **{"lambda": nxt["lambda"]})
    for i in range(1, len(out)):  # sequences are admissible at larger τ̄
        if out[i - 1]["upper"] < out[i]["upper"]:
            out[i].update(upper=out[i - 1]["upper"],
                          worst_sequence=out[i - 1]["worst_sequence"])
    for r in out:
        r["width"] = width(r["lower"], r["upper"])
        if (r["refined"] in ("budget", "stalled") and r["width"] is not None
                and r["width"] <= b.target):
            r["refined"] = "met"
        if r["lower"] is not None and r["lower"] > r["upper"] + b.soundness_tol:
            r["refined"] = "inconsistent"
    return out


#: the columns of ``results/curves/brackets.csv``
BRACKET_COLUMNS = ["curve", "variant", "graph", "kp", "kd", "tau_bar", "lambda", "lower",
                   "lower_method", "upper", "width", "worst_sequence", "refined"]


def _row(curve, variant, graph, kp, kd, tau_bar, lam, res: Bracket) -> dict:
    return {"curve": curve, "variant": variant, "graph": graph, "kp": float(kp),
            "kd": float(kd), "tau_bar": float(tau_bar),
            "lambda": None if lam is None else float(lam), "lower": res.lower,
            "lower_method": res.lower_method, "upper": res.upper, "width": res.width,
            "worst_sequence": res.worst_sequence, "refined": res.refined}


# -- the certificate tables' brackets ----------------------------------------------
def refine_table(rows, bracket: BracketSettings | None = None,
                 certification: CertificationSettings | None = None,
                 search: SearchSettings | None = None, progress=None):
    """Refine the certificate tables' brackets (:func:`mode_tables.brackets` rows).

    The paper's operating point (:func:`sdconsensus.paper_facts.is_paper_point`) is
    refined to ``bracket.paper_point``, every other configuration to ``bracket.target``.
    Each mode below ``upper_net·(1 − target)`` is refined on its own; the network row
    then takes the minimum over its modes (the lower side, with the binding mode's
    method) and the smallest mode bound (the upper side).

    Returns
    -------
    list of dict: the rows with ``refined`` added (the network row says ``met`` or
    ``budget`` when any of its modes was refined, ``no`` otherwise)
    """
    from sdconsensus.modes import mode_parameter, system_matrices
    from sdconsensus.paper_facts import is_paper_point

    b = BracketSettings() if bracket is None else bracket
    groups = {}
    for r in rows:
        key = (r["graph"], r["kp"], r["kd"], r["tau_bar"], r["variant"])
        groups.setdefault(key, []).append(dict(r))
    out = []
    for (graph, kp, kd, tau, variant), grp in groups.items():
        paper = is_paper_point(graph, kp, kd, tau)
        target = b.paper_point if paper else b.target
        budget = dataclasses.replace(b, max_order=b.paper_order) if paper else b
        net = next(r for r in grp if r["scope"] == "network")
        modes = [r for r in grp if r["scope"] == "mode"]
        A, B = system_matrices(kp, kd, variant)
        touched = False
        for r in modes:
            start = Bracket(r["lower"], r["lower_method"], r["upper"], r["worst_sequence"])
            need = start.lower is None or start.lower < net["upper"] * (1 - target)
            res = (refine_mode(A, B, mode_parameter(variant, r["lambda"]), tau, start, target,
                               budget, certification, search) if need
                   else dataclasses.replace(start, refined="no"))
            touched |= res.refined in ("met", "budget", "stalled")
            r.update(lower=res.lower, lower_method=res.lower_method, upper=res.upper,
                     worst_sequence=res.worst_sequence, width=res.width, refined=res.refined)
            if progress and res.refined != "no":
                progress(f"{graph} {variant} lambda {r['lambda']:+.4f}: [{res.lower}, "
                         f"{res.upper}] {res.refined} ({res.lower_method}, target {target:g})")
        if modes:
            lows = [r for r in modes if r["lower"] is not None]
            low = min(lows, key=lambda r: r["lower"]) if len(lows) == len(modes) else None
            up = min(modes, key=lambda r: r["upper"])
            net.update(lower=None if low is None else low["lower"],
                       lower_method=None if low is None else low["lower_method"],
                       upper=up["upper"], worst_sequence=up["worst_sequence"],
                       **{"lambda": up["lambda"]})
        net["width"] = w = width(net["lower"], net["upper"])
        labels = {r["refined"] for r in modes}
        if net["lower"] is not None and net["lower"] > net["upper"] + b.soundness_tol:
            net["refined"] = "inconsistent"
        elif w is not None and w <= target:
            net["refined"] = "met" if touched else "no"
        elif not net["upper"] >= b.min_rate:
            net["refined"] = "floor"
        else:
            net["refined"] = "stalled" if "stalled" in labels else "budget"
        out += grp
    return out
