"""Result tables: their columns and rows, and writing them as CSV, Markdown and LaTeX.

The paper's claims beside the results (the ``paper_claim`` column) come from
:mod:`sdconsensus.paper_facts`.
"""

from __future__ import annotations

import math

import pandas as pd

from sdconsensus.paper_facts import paper_claim

MODE_COLUMNS = ["graph", "kp", "kd", "tau_bar", "variant", "method", "lambda", "alpha",
                "upper_bound", "valid", "consistent", "h_min", "multiplicity", "h",
                "constant_bound", "worst_sequence", "best_alpha", "best_method", "gap_ratio",
                "solver_failures"]
CERT_COLUMNS = ["graph", "kp", "kd", "tau_bar", "variant", "method", "alpha",
                "binding_lambda", "upper_bound", "valid", "consistent", "h_min", "paper_claim",
                "best_alpha", "gap_ratio", "worst_sequence", "solver_failures"]
BRACKET_COLUMNS = ["graph", "kp", "kd", "tau_bar", "h_min", "variant", "scope", "lambda",
                   "lower", "lower_method", "upper", "width", "worst_sequence", "refined"]
KEY = ["graph", "kp", "kd", "tau_bar", "variant", "method"]

#: significant digits of floats in the published tables
DIGITS = 6


def protocol_columns() -> list:
    """Columns of :func:`protocol_comparison`: one per method, in the order of
    :data:`sdconsensus.families.METHODS`, between the protocol and its best certificate."""
    from sdconsensus.families import METHODS  # the solvers' imports, only where needed

    return ["graph", "kp", "kd", "tau_bar", "h_min", "variant", "protocol", "sends",
            "own_state", *METHODS, "best_alpha", "best_method", "upper_bound",
            "binding_lambda", "paper_claim", "bound_vs_paper"]


def protocol_comparison(certs: pd.DataFrame) -> pd.DataFrame:
    """The protocols side by side: one row per (graph, k_p, k_d, τ̄, variant).

    From ``certificates.csv`` (:func:`certificates_frame`): the network α of each method
    (empty where nothing was certified or the method was not run; the printed LMI is
    listed but has no proof), the best valid certificate, the network bound and, for a
    self-sampled variant, its bound over that of the paper's protocol with the same
    exchanged state (``bound_vs_paper``; empty when that protocol is not in the table
    or its bound is not positive).
    """
    from sdconsensus.families import METHODS, is_valid
    from sdconsensus.modes import SELF_SAMPLED_VARIANTS, VARIANTS, variant_label

    keys = ["graph", "kp", "kd", "tau_bar", "variant"]
    rows = []
    for key, grp in certs.groupby(keys, sort=False):
        first = grp.iloc[0]
        rec = dict(zip(keys, key, strict=True), h_min=first.get("h_min"),
                   protocol=variant_label(key[4]),
                   sends="positions" if key[4].endswith("position") else
                   "positions and velocities",
                   own_state="sampled" if key[4] in SELF_SAMPLED_VARIANTS else "continuous")
        alphas = dict(zip(grp["method"], grp["alpha"], strict=True))
        for m in METHODS:
            rec[m] = alphas.get(m)
        consistent = dict(zip(grp["method"], grp["consistent"], strict=True)) \
            if "consistent" in grp else {}
        # the best method among the valid and consistent ones, as best_alpha is
        valid = {m: a for m, a in alphas.items() if is_valid(m) and not pd.isna(a)
                 and consistent.get(m, True) in (True, "True", 1)}
        rec["best_alpha"] = first.get("best_alpha")
        rec["best_method"] = (max(valid, key=valid.get) if valid and not
                              pd.isna(rec["best_alpha"]) else None)
        rec["upper_bound"] = first["upper_bound"]
        bind = grp.loc[grp["method"] == rec["best_method"], "binding_lambda"]
        rec["binding_lambda"] = float(bind.iloc[0]) if len(bind) else None
        rec["paper_claim"] = first.get("paper_claim")
        rows.append(rec)
    df = pd.DataFrame(rows, columns=protocol_columns())
    ratio = []
    for r in df.to_dict("records"):
        ref = None
        if r["variant"] in SELF_SAMPLED_VARIANTS:
            # the paper's protocol that exchanges the same state
            base = "full" if r["variant"] == "self_sampled" else "position"
            m = df[(df["graph"] == r["graph"]) & (df["kp"] == r["kp"]) & (df["kd"] == r["kd"])
                   & (df["tau_bar"] == r["tau_bar"]) & (df["variant"] == base)]
            if len(m) and m["upper_bound"].iloc[0] > 0:
                ref = r["upper_bound"] / m["upper_bound"].iloc[0]
        ratio.append(ref)
    df["bound_vs_paper"] = ratio
    order = {v: i for i, v in enumerate(VARIANTS)}
    df = df.assign(_v=df["variant"].map(order))
    return (df.sort_values(["graph", "kp", "kd", "tau_bar", "_v"], kind="mergesort")
            .drop(columns="_v").reset_index(drop=True))


def modes_frame(summaries) -> pd.DataFrame:
    """One row per (configuration, mode) from
    :func:`sdconsensus.analysis.mode_tables.network_summary` output."""
    rows = [{k: r.get(k) for k in MODE_COLUMNS} for s in summaries for r in s["modes"]]
    return _sorted(pd.DataFrame(rows, columns=MODE_COLUMNS), extra=["lambda"],
                   ascending_extra=[False])


def brackets_frame(summaries, refine=None) -> pd.DataFrame:
    """One row per (configuration, mode) and per network: the true rate's bracket.

    ``refine`` (optional) takes the rows of :func:`mode_tables.brackets` and returns
    them refined (:func:`sdconsensus.analysis.refinement.refine_table`); without it
    ``refined`` is empty.
    """
    from sdconsensus.analysis.mode_tables import brackets

    rows = brackets(summaries)
    if refine is not None:
        rows = refine(rows)
    df = pd.DataFrame(rows, columns=BRACKET_COLUMNS)
    order = {"network": 0, "mode": 1}
    df = df.assign(_s=df["scope"].map(order))
    df = df.sort_values(["graph", "kp", "kd", "tau_bar", "variant", "_s", "lambda"],
                        ascending=[True, True, True, True, True, True, False],
                        kind="mergesort")
    return df.drop(columns="_s").reset_index(drop=True)


def certificates_frame(summaries) -> pd.DataFrame:
    """One row per configuration, with the paper's claim where it states one."""
    rows = []
    for s in summaries:
        row = {k: s.get(k) for k in CERT_COLUMNS if k != "paper_claim"}
        row["paper_claim"] = paper_claim(s["graph"], s["kp"], s["kd"], s["tau_bar"],
                                         s["variant"])
        rows.append(row)
    return _sorted(pd.DataFrame(rows, columns=CERT_COLUMNS))


def _sorted(df, extra=(), ascending_extra=()):
    by = KEY + list(extra)
    asc = [True] * len(KEY) + list(ascending_extra)
    return df.sort_values(by, ascending=asc, kind="mergesort").reset_index(drop=True)


def _fmt(x):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x + 0.0:.{DIGITS}g}"  # + 0.0: a negative zero prints as 0
    return str(x)


def write_tables(frame: pd.DataFrame, paths) -> None:
    """Write one table as CSV, Markdown and LaTeX, atomically.

    ``paths`` is a stem (``stem.csv``, ``stem.md``, ``stem.tex``) or the three paths,
    in any order (the suffix picks the format).
    """
    from sdconsensus.io import write_csv, write_text

    if isinstance(paths, (str, bytes)) or not hasattr(paths, "__iter__"):
        paths = [f"{paths}.{ext}" for ext in ("csv", "md", "tex")]
    for p in map(str, paths):
        if p.endswith(".csv"):
            write_csv(p, frame, float_format=f"%.{DIGITS}g")
        elif p.endswith(".md"):
            write_text(p, to_markdown(frame))
        elif p.endswith(".tex"):
            write_text(p, to_latex(frame))
        else:
            raise ValueError(f"unknown table format: {p}")


def summaries(cert_records, bound_records, soundness_tol):
    """Network summaries with the bounds and the best certificate of every mode."""
    from sdconsensus.analysis import mode_tables as certify

    return certify.best_over_methods(
        certify.network_summary(certify.merge_bounds(cert_records, bound_records),
                                soundness_tol))


def check_expected(got: pd.DataFrame, exp: pd.DataFrame, atol, key=KEY):
    """Compare a result table with stored expectations.

    Every expected row (matched on ``key``) must be present; ``alpha`` and
    ``upper_bound`` must agree within ``atol`` (both empty counts as agreement), or within
    the row's own ``atol`` where the expectations have that column and the row a value
    there, and ``valid`` and ``consistent`` exactly.

    Returns
    -------
    (ok, lines) : bool, list of str
    """
    key = list(key)
    merged = exp.merge(got, on=key, how="left", suffixes=("_expected", ""), indicator=True)
    ok, lines = True, []
    for d in merged.to_dict("records"):
        name = " ".join(f"{k}={d[k]}" for k in key)
        if d["_merge"] != "both":
            ok = False
            lines.append(f"MISSING {name}")
            continue
        bad = []
        # a row's own tolerance: a certificate whose margin sits at the solver's threshold
        # (the λ = 0 modes, certified near 0.99 where t* is about 1e-7) moves with the
        # solver's rounding by more than the table's tolerance
        tol = atol if pd.isna(d.get("atol", math.nan)) else float(d["atol"])
        for col in ("alpha", "upper_bound"):
            a, b = d[f"{col}_expected"], d[col]
            if pd.isna(a) and pd.isna(b):
                continue
            if pd.isna(a) or pd.isna(b) or abs(a - b) > tol:
                bad.append(f"{col} {b} (expected {a})")
        for col in ("valid", "consistent"):
            a, b = d[f"{col}_expected"], d[col]
            if not (pd.isna(a) and pd.isna(b)) and (pd.isna(a) or pd.isna(b)
                                                    or bool(a) != bool(b)):
                bad.append(f"{col} {b} (expected {a})")
        ok &= not bad
        lines.append(("FAIL " if bad else "ok   ") + name
                     + (": " + "; ".join(bad) if bad else
                        f": alpha={d['alpha']} upper_bound={d['upper_bound']} "
                        f"valid={d['valid']} consistent={d['consistent']}"))
    return ok, lines


def to_markdown(frame: pd.DataFrame) -> str:
    """A GitHub-flavoured Markdown table; empty cells where nothing was certified."""
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for rec in frame.astype(object).itertuples(index=False):
        lines.append("| " + " | ".join(_fmt(v) for v in rec) + " |")
    return "\n".join(lines) + "\n"


_TEX_HEAD = {"own_state": "own state", "bound_vs_paper": "bound / paper's",
             "h_min": r"$h_{\min}$", "lower": "lower", "upper": "upper", "width": "width",
             "kp": "$k_p$", "kd": "$k_d$", "tau_bar": r"$\bar\tau$", "lambda": r"$\lambda$",
             "alpha": r"$\alpha$", "upper_bound": "bound", "binding_lambda": r"binding $\lambda$",
             "paper_claim": "paper", "multiplicity": "mult.", "h": "$h^*$",
             "solver_failures": "fails", "constant_bound": "const.\\ bound",
             "worst_sequence": "worst sequence", "best_alpha": r"best $\alpha$",
             "best_method": "best", "gap_ratio": "ratio"}


def to_latex(frame: pd.DataFrame) -> str:
    """A ``tabular`` (booktabs) body for ``\\input`` into the report."""
    cols = list(frame.columns)
    head = " & ".join(_TEX_HEAD.get(c, c.replace("_", r"\_")) for c in cols)
    lines = [r"\begin{tabular}{" + "l" * 2 + "r" * (len(cols) - 2) + "}", r"\toprule",
             head + r" \\", r"\midrule"]
    for rec in frame.astype(object).itertuples(index=False):
        lines.append(" & ".join(_fmt(v).replace("_", r"\_") for v in rec) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


# -- the design table ---------------------------------------------------------------
def design_row(record) -> dict:
    """One row of the design table from a
    :meth:`~sdconsensus.analysis.design.GainDesign.to_dict` record."""
    ub, cmp, cb = record.get("upper_bound") or {}, record.get("compare") or {}, \
        record.get("compare_bound") or {}
    tight, ct = record.get("tight") or {}, record.get("compare_tight") or {}
    return dict(graph=record.get("graph"), variant=record["variant"],
                tau_bar=record["tau_bar"], methods="+".join(record["methods"]),
                kp=record["kp"], kd=record["kd"], alpha=record["alpha"],
                method=record["method"], binding_lambda=record["binding_lambda"],
                upper_bound=ub.get("upper_bound"), bound_lambda=ub.get("binding_lambda"),
                consistent=record["consistent"], compare_kp=cmp.get("kp"),
                compare_kd=cmp.get("kd"), compare_alpha=cmp.get("alpha"),
                compare_bound=cb.get("upper_bound"), speedup=record["speedup"],
                gain_points=record["n_evaluations"], solver_failures=record["solver_failures"],
                at_box_edge=_at_edge(record), tight_alpha=tight.get("lower"),
                tight_method=tight.get("lower_method"), tight_width=tight.get("width"),
                compare_tight_alpha=ct.get("lower"),
                compare_tight_method=ct.get("lower_method"),
                tight_speedup=record.get("tight_speedup"), widened=record.get("widened", 0),
                proposed_by=record.get("proposed_by", "certificate search"),
                polish_points=record.get("polish_evaluations", 0))


def _at_edge(record):
    """Whether the designed gains lie on the final search box's boundary (within 1 %)."""
    from sdconsensus.analysis.design import edge_sides

    if record["kp"] is None:
        return None
    box = record.get("box") or ((record["kp_grid"][0], record["kp_grid"][-1]),
                                (record["kd_grid"][0], record["kd_grid"][-1]))
    return bool(edge_sides((record["kp"], record["kd"]), box))
