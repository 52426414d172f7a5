"""Parameter sweeps: named products of graphs × gains × τ̄ × variants × methods.

A sweep is split into *chunks*, one per (graph, variant, τ̄, k_p) with all of its k_d
values and methods, each a separate pipeline job: a configuration's upper bound is
computed once for all its methods, and the same job refines the configurations' brackets
(:func:`refine_chunk`).  A chunk's name is built from its own values, so
adding a τ̄ (or k_p, graph, …) to a sweep adds chunks without renaming the others: only
the new chunks and the aggregation rerun (adding a method reruns every chunk).
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from sdconsensus import families, graphs
from sdconsensus.analysis import bounds as _bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.domains import DENSE_LIMIT
from sdconsensus.modes import distinct_modes, mode_parameter, system_matrices
from sdconsensus.settings import BracketSettings, CertificationSettings, SearchSettings

if TYPE_CHECKING:  # a chunk's job runs without pandas; the tables' functions import it
    import pandas as pd

log = logging.getLogger(__name__)

SWEEP_KEYS = ("graphs", "kp", "kd", "tau_bar", "variants", "methods")
COLUMNS = ["sweep", "graph", "family", "n", "kp", "kd", "tau_bar", "h_min", "variant",
           "method", "alpha", "binding_lambda", "upper_bound", "valid", "consistent", "modes",
           "certified_by", "solver_failures"]

#: the aggregated table: the chunks' columns and each configuration's bracket, the same
#: in every method's row (``lower``: its best valid, consistent certificate over the
#: sweep's methods, or the refinement's; ``upper``: its smallest bound, or the
#: refinement's; ``width = (upper − lower)/upper``; ``refined``: what the refinement did,
#: :data:`sdconsensus.analysis.refinement.REFINED`)
TABLE_COLUMNS = COLUMNS + ["lower", "lower_method", "upper", "width", "refined"]
#: what identifies a configuration of a sweep (its methods share one bracket)
CONFIG_KEY = ["graph", "variant", "tau_bar", "kp", "kd", "h_min"]
#: the columns of a chunk's refined brackets (:func:`refine_chunk`)
BRACKET_COLUMNS = CONFIG_KEY + ["lower", "lower_method", "upper", "width", "refined"]

#: graphs with more distinct modes than this are certified from their spectrum enclosure
INTERVAL_THRESHOLD = 60


def _num(x) -> str:
    """A float as file-name characters, one-to-one: its shortest round-trip ``repr``.

    ``1.0 → 1``, ``0.1 → 0p1``, ``0.1000001 → 0p1000001``, ``1e-300 → 1em300``,
    ``1e+308 → 1e308``: two different floats never share a name (a rounded format such
    as ``%g`` would merge 0.1 and 0.1000001 and drop one), and the characters are the
    chunk wildcard's ``[A-Za-z0-9_.-]``.
    """
    text = repr(float(x))
    if text.endswith(".0"):
        text = text[:-2]
    return text.replace(".", "p").replace("-", "m").replace("+", "")


def chunk_name(graph, variant, tau_bar, kp) -> str:
    """File-system-safe name of one chunk, built from its own values (one-to-one)."""
    return f"{graphs.slug(graph)}__{variant}__tau{_num(tau_bar)}__kp{_num(kp)}"


def resolve(sweep: dict, defaults: dict) -> dict:
    """A sweep's lists, with the top-level config's values for the keys it omits.

    ``tol`` (the search tolerance on α) defaults to ``certify.tol``.
    """
    out = {}
    for key in SWEEP_KEYS:
        out[key] = list(sweep.get(key, defaults[key]))
    default_tol = defaults.get("certify", {}).get("tol", CertificationSettings.tol)
    out["tol"] = float(sweep.get("tol", default_tol))
    return out


def chunks(name: str, sweep: dict) -> dict:
    """``{chunk name: chunk parameters}`` of one (resolved) sweep, in a stable order."""
    out = {}
    methods = list(dict.fromkeys(sweep["methods"]))
    for g, v, tau, kp in itertools.product(sweep["graphs"], sweep["variants"],
                                           sweep["tau_bar"], sweep["kp"]):
        key = chunk_name(g, v, tau, kp)
        chunk = {"sweep": name, "graph": g, "variant": v, "methods": methods,
                 "tau_bar": float(tau), "kp": float(kp), "kd": [float(x) for x in sweep["kd"]]}
        if key in out and out[key] != chunk:
            old = out[key]
            raise ValueError(f"sweep {name!r}: (graph {old['graph']!r}, tau_bar "
                             f"{old['tau_bar']!r}, kp {old['kp']!r}) and (graph {g!r}, "
                             f"tau_bar {float(tau)!r}, kp {float(kp)!r}) would share the "
                             f"output name {key!r}")
        out[key] = chunk
    return out


def figure_kinds(sweep: dict) -> list:
    """Which figures a sweep supports: ``tau`` (α vs τ̄), ``gains`` (heat map), ``size``."""
    kinds = []
    if len(sweep["tau_bar"]) > 1:
        kinds.append("tau")
    if len(sweep["kp"]) > 1 and len(sweep["kd"]) > 1:
        kinds.append("gains")
    if len({graphs.family(g) for g in sweep["graphs"]}) < len(sweep["graphs"]):
        kinds.append("size")  # at least one family with several sizes
    return kinds


def graph_modes(spec):
    """Distinct modes of a graph, or the enclosure ``[λ_n, λ_2]`` of a large one.

    Returns
    -------
    (n, lambdas, interval)
        ``lambdas``: distinct non-unit eigenvalues (for a large graph: just λ_2 and
        λ_n, the extreme ones); ``interval``: ``(λ_n, λ_2)`` when the graph must be
        certified from its enclosure, else ``None``.
    """
    from sdconsensus.families.intervals import spectrum_enclosure

    a = graphs.sparse_from_spec(spec)
    n = a.shape[0]
    if n <= DENSE_LIMIT:
        lams, _ = distinct_modes(graphs.spectrum(a.toarray()).eigenvalues)
        if lams.size <= INTERVAL_THRESHOLD:
            return n, lams, None
        return n, np.array([lams[0], lams[-1]]), (float(lams[-1]), float(lams[0]))
    lo, hi = graphs.known_extremes(spec) or spectrum_enclosure(a)
    return n, np.array([hi, lo]), (lo, hi)


def run_chunk(chunk: dict, certification: CertificationSettings | None = None,
              search: SearchSettings | None = None, bracket: BracketSettings | None = None,
              progress=None):
    """Certify every k_d of one chunk with each of its methods; one row per configuration
    and method (see :data:`COLUMNS`), the configuration's bound computed once.

    ``certification`` (default ``CertificationSettings()``) is how each configuration is
    certified; its ``upper_bound`` is the smallest over the modes of the sequence search
    ``search`` (:func:`bounds.mode_upper_bound`, the search behind every bound of the
    project; default ``SearchSettings`` with the certification's ``h_min``), judged with
    ``bracket`` (default ``BracketSettings()``).
    """
    from sdconsensus.families.intervals import max_alpha_interval

    c = CertificationSettings() if certification is None else certification
    search = SearchSettings.matching(c, search)
    soundness_tol = (BracketSettings() if bracket is None else bracket).soundness_tol
    tol, h_min = c.tol, c.h_min

    spec, variant = chunk["graph"], chunk["variant"]
    tau, kp = chunk["tau_bar"], chunk["kp"]
    n, lams, interval = graph_modes(spec)
    rows = []
    for i, kd in enumerate(chunk["kd"], 1):
        start = time.perf_counter()
        A, B = system_matrices(kp, kd, variant)
        cs = mode_parameter(variant, lams)
        ub = [_bounds.mode_upper_bound(A, f * B, tau, search)["upper_bound"] for f in cs]
        bound = float(min(ub))
        done = []
        for method in chunk["methods"]:
            failures = 0
            if interval is not None and families.supports_vertices(method):
                res = max_alpha_interval(A, B, tau, *interval, method=method, certification=c,
                                         variant=variant)
                alpha, binding, by = res.alpha, None, "interval"
                failures = res.solver_failures
            elif interval is not None:
                alpha, binding, by = None, None, f"skipped: {method} needs every mode"
            else:
                fam = families.make(method, A, B, tau, c)

                def counted(res):
                    nonlocal failures
                    failures += res.solver_failures

                alpha, binding = certify.network_max_alpha(fam, lams, ub, tol, on_mode=counted,
                                                           factors=cs)
                by = "modes"
            rows.append({"sweep": chunk["sweep"], "graph": spec,
                         "family": graphs.family(spec), "n": n, "kp": kp, "kd": float(kd),
                         "tau_bar": tau, "h_min": float(h_min), "variant": variant,
                         "method": method, "alpha": alpha, "binding_lambda": binding,
                         "upper_bound": bound, "valid": families.is_valid(method),
                         "consistent": certify.is_consistent(alpha, bound, soundness_tol),
                         "modes": int(lams.size) if interval is None else None,
                         "certified_by": by, "solver_failures": failures})
            done.append(f"{method} {alpha}")
        if progress:
            progress(f"kd {i}/{len(chunk['kd'])} = {kd:g}: alpha = {', '.join(done)}, bound "
                     f"= {bound:.6g} ({by}, {time.perf_counter() - start:.2f} s)")
    return rows


def aggregate(frames, refined=(), soundness_tol=certify.DEFAULT_SOUNDNESS_TOL) -> pd.DataFrame:
    """One sorted table from the chunks' tables, with each configuration's bracket
    (:data:`TABLE_COLUMNS`): the refined one of ``refined`` (frames of
    :data:`BRACKET_COLUMNS`, the tables of :func:`refine_chunk`'s rows) where given, else
    the chunks' own, marked ``refined = no``.  Where the refinement lowered the upper side below the
    chunk's ``upper_bound``, each row's ``consistent`` is judged again against it
    (:func:`mode_tables.is_consistent` to ``soundness_tol``): consistency is against the
    best upper bound."""
    import pandas as pd

    df = _chunks(frames)
    out = pd.concat([df, brackets(df)], axis=1)
    out["refined"] = "no"
    ref = [f for f in refined if len(f)]
    if ref:
        r = pd.concat(ref, ignore_index=True)
        key = _keys(out)
        by = dict(zip(_keys(r), r.to_dict("records"), strict=True))
        for col in ("lower", "lower_method", "upper", "width", "refined"):
            out[col] = [by[k][col] if k in by else v for k, v in zip(key, out[col], strict=True)]
        alpha = pd.to_numeric(out["alpha"], errors="coerce")
        lowered = alpha.notna() & (out["upper"] < pd.to_numeric(out["upper_bound"]))
        out["consistent"] = out["consistent"].astype(object)
        out.loc[lowered, "consistent"] = [
            certify.is_consistent(float(a), float(u), soundness_tol)
            for a, u in zip(alpha[lowered], out.loc[lowered, "upper"], strict=True)]
    return out[TABLE_COLUMNS]


def _chunks(frames) -> pd.DataFrame:
    import pandas as pd

    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=COLUMNS)
    return df[COLUMNS].sort_values(["graph", "variant", "method", "tau_bar", "kp", "kd"],
                                   kind="mergesort").reset_index(drop=True)


def _key(values) -> tuple:
    """A configuration (the values of :data:`CONFIG_KEY`) as a tuple of floats and
    strings, equal across tables."""
    return tuple(float(v) if isinstance(v, (int, float, np.floating)) else str(v)
                 for v in values)


def _keys(df) -> list:
    """Each row's configuration (:func:`_key`)."""
    return [_key(row) for row in df[CONFIG_KEY].itertuples(index=False)]


#: how a table's ``valid`` and ``consistent`` cells say yes (as written, or read back)
_YES = (True, "True", "true")


def _number(value) -> float:
    """``value`` as a float, NaN where it is missing or not a number."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def config_bracket(rows) -> dict:
    """The bracket of one configuration from its rows (every method's; dicts with the
    columns ``alpha``, ``upper_bound``, ``valid``, ``consistent`` and ``method``).

    ``lower`` and ``lower_method``: the best valid certificate that is consistent with its
    bound (among equal ones the first method by name; NaN and None without one);
    ``upper``: the smallest bound of the rows; ``width``: ``(upper − lower)/upper``, NaN
    without a certificate or for ``upper ≤ 0``.
    """
    bounds = [b for b in (_number(r["upper_bound"]) for r in rows) if not math.isnan(b)]
    upper = min(bounds) if bounds else math.nan
    ok = [(a, str(r["method"])) for r in rows
          if r["valid"] in _YES and r["consistent"] in _YES
          and not math.isnan(a := _number(r["alpha"]))]
    lower, method = min(ok, key=lambda am: (-am[0], am[1])) if ok else (math.nan, None)
    width = (upper - lower) / upper if upper > 0 else math.nan
    return {"lower": lower, "lower_method": method, "upper": upper, "width": width}


def refine_chunk(rows, bracket: BracketSettings | None = None,
                 certification: CertificationSettings | None = None,
                 search: SearchSettings | None = None, progress=None) -> list:
    """The brackets of one chunk's configurations (one graph, variant, τ̄ and k_p; every
    k_d; ``rows`` its rows as dicts, :data:`COLUMNS`, every method of the sweep), refined
    to ``bracket.target`` as the curves' network points are
    (:func:`sdconsensus.analysis.refinement.refine_network`): the cheap bracket of the
    chunk first (:func:`config_bracket`), then, where it is wider than the target, on the
    modes that can bind, a polar certificate of order 8, the longer sequence search
    (``bracket.search_length``, ``bracket.search_starts`` over ``search``, the chunk's
    search settings) where that alone does not meet the target, and the higher orders.

    A graph certified from its spectrum enclosure (more than :data:`INTERVAL_THRESHOLD`
    distinct modes) is not refined mode by mode: its rows say ``refined = large``.
    Pandas is not needed (a chunk's job starts without it).

    Returns
    -------
    list of dict with :data:`BRACKET_COLUMNS`, one per configuration, in the order of
    (τ̄, k_p, k_d)
    """
    from sdconsensus.analysis import refinement

    b = BracketSettings() if bracket is None else bracket
    by_config = {}
    for r in sorted(rows, key=lambda r: (str(r["graph"]), str(r["variant"]),
                                         float(r["tau_bar"]), float(r["kp"]), float(r["kd"]))):
        by_config.setdefault(_key(r[k] for k in CONFIG_KEY), []).append(r)
    out = []
    modes = {}
    for i, group in enumerate(by_config.values(), 1):
        r = {**group[0], **config_bracket(group)}
        spec = r["graph"]
        if spec not in modes:
            modes[spec] = graph_modes(spec)
        _, lams, interval = modes[spec]
        lower = None if math.isnan(r["lower"]) else float(r["lower"])
        start = refinement.Bracket(lower, None if lower is None else r["lower_method"],
                                   float(r["upper"]), None)
        if interval is not None:
            res = dataclasses.replace(start, refined="no" if start.meets(b.target) else "large")
        else:
            A, B = system_matrices(r["kp"], r["kd"], r["variant"])
            res, _ = refinement.refine_network(A, B, mode_parameter(r["variant"], lams), lams,
                                               r["tau_bar"], start, b.target, b, certification,
                                               search)
        out.append({**{k: r[k] for k in CONFIG_KEY}, "lower": res.lower,
                    "lower_method": res.lower_method, "upper": res.upper, "width": res.width,
                    "refined": res.refined})
        if progress:
            progress(f"kd {i}/{len(by_config)} = {r['kd']:g}: [{res.lower}, {res.upper}] "
                     f"{res.refined} ({res.lower_method})")
    return out


def brackets(df: pd.DataFrame) -> pd.DataFrame:
    """Each row's configuration bracket (:data:`CONFIG_KEY`, :func:`config_bracket`),
    aligned with ``df``: ``lower``, ``lower_method``, ``upper`` and ``width``."""
    import pandas as pd

    keys = _keys(df)
    groups = {}
    for key, r in zip(keys, df.to_dict("records"), strict=True):
        groups.setdefault(key, []).append(r)
    per = {key: config_bracket(rs) for key, rs in groups.items()}
    return pd.DataFrame([per[k] for k in keys], index=df.index,
                        columns=["lower", "lower_method", "upper", "width"])


def summary_line(name: str, df: pd.DataFrame) -> str:
    """One line: configurations, how many certified, consistency, the range of α."""
    cert = df["alpha"].notna()
    rng = (f"alpha in [{df.loc[cert, 'alpha'].min():.4g}, {df.loc[cert, 'alpha'].max():.4g}]"
           if cert.any() else "nothing certified")
    bad = int((df.loc[cert, "consistent"].astype(str).str.lower() == "false").sum())
    return (f"sweep {name}: {len(df)} configurations, {int(cert.sum())} certified, "
            f"{'all within their bounds' if bad == 0 else f'{bad} ABOVE THEIR BOUND'}, {rng}")
