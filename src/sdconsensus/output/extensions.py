"""The article's generated section "Beyond the original": self-sampled agents,
asynchronous exchange and gain design.

Which of these ran depends on the config, so the section is generated, numbers included:
:func:`extensions_text` writes it from the pipeline's ``protocols``, ``asynchronous`` and
``design`` tables, :func:`beyond_macro` the introduction's pointer to it.  The prose is in
``templates/*.tex`` (one file per subsection, read by :func:`fragment`); this module
chooses the sentences the data call for and fills in their numbers.
"""

from __future__ import annotations

import functools
import re
import string
from importlib import resources

import pandas as pd

from sdconsensus.analysis.claims import paper_example
from sdconsensus.families import METHODS
from sdconsensus.modes import SELF_SAMPLED_VARIANTS
from sdconsensus.output.latex import (
    digits_for,
    is_missing,
    tex_escape,
    tex_fixed,
    tex_rate,
    tex_table,
    variant_name,
)
from sdconsensus.settings import AsyncSettings, CertificationSettings


class TexTemplate(string.Template):
    """A :class:`string.Template` with ``@name`` placeholders (``@@``: a literal ``@``).

    LaTeX keeps ``$`` for mathematics and braces for arguments, so neither can mark a
    placeholder.
    """

    delimiter = "@"


_FRAGMENT = re.compile(r"%% (\w+)")


@functools.cache
def fragments(template) -> dict:
    """The fragments of ``templates/<template>.tex``, ``{name: TexTemplate}``.

    A line ``%% name`` starts the fragment ``name``; the lines before the first one and
    the lines that start with ``%`` are comments; a fragment's other lines, stripped, are
    joined with single spaces (so a paragraph can be wrapped freely in the file).
    """
    text = resources.files("sdconsensus.output").joinpath(
        f"templates/{template}.tex").read_text(encoding="utf-8")
    out, name, lines = {}, None, []
    for line in text.splitlines() + ["%% end"]:
        start = _FRAGMENT.fullmatch(line.strip())
        if start:
            if name is not None:
                out[name] = TexTemplate(" ".join(lines))
            name, lines = start.group(1), []
        elif name is not None and line.strip() and not line.lstrip().startswith("%"):
            lines.append(line.strip())
    return out


def fragment(template, name, **values) -> str:
    """The fragment ``name`` of ``templates/<template>.tex`` with its placeholders filled in.

    Raises ``KeyError`` for a placeholder without a value.
    """
    return fragments(template)[name].substitute(values)


def extensions_text(tables_by_name, figures=(), settings=None) -> str:
    """The article's section on what goes beyond the original (empty when nothing does).

    ``tables_by_name`` holds the pipeline's ``protocols``, ``asynchronous`` and ``design``
    tables where the config computed them, ``figures`` the names of the figures there are.
    Generated, numbers included, because which extensions ran depends on the config.  A
    ``benchmark`` table (:mod:`sdconsensus.output.benchmark`) adds the section "Related
    work and the classic benchmark" after it (:func:`related_text`).
    """
    related = related_text(tables_by_name.get("benchmark"))
    return _beyond_text(tables_by_name, figures, settings) + related


def _beyond_text(tables_by_name, figures, settings):
    d = digits_for((settings or {}).get("tol", CertificationSettings.tol))
    figures = set(figures)
    parts = []
    prot = tables_by_name.get("protocols")
    if prot is not None:
        parts.append(_self_sampled_text(paper_example(prot), figures, d))
    asy = tables_by_name.get("asynchronous")
    if asy is not None and len(asy):
        parts.append(_async_text(asy, figures, digits_for((settings or {}).get(
            "async_tol", AsyncSettings.tol)), tables_by_name.get("asynchronous_brackets")))
    des = tables_by_name.get("design")
    if des is not None and len(des):
        parts.append(_design_text(des, figures, digits_for((settings or {}).get(
            "design_tol", 1e-4))))
    if not parts:
        return ""
    open_ = [fragment("extensions", q) for q, t in (
        ("question_self_sampled", prot is not None),
        ("question_asynchronous", asy is not None and len(asy))) if t]
    design = des is not None and len(des)
    intro = (fragment("extensions", "open_questions", questions=" and ".join(open_),
                      design=fragment("extensions", "also_design") if design else "")
             if open_ else fragment("extensions", "design_only"))
    head = fragment("extensions", "heading") + "\n" + intro + "\n\n"
    return head + "\n".join(parts) + _trajectory_floats(figures)


def beyond_macro(extensions) -> str:
    """``\\beyondSentence``: the introduction's pointer to the extensions, if there are any."""
    text = ""
    if r"\label{sec:beyond}" in extensions:
        text = fragment("extensions", "pointer")
    return f"\\newcommand{{\\beyondSentence}}{{{text}}}\n"


def figure_float(name, caption, figures) -> str:
    r"""A ``figure`` float of ``name.pdf`` labelled ``fig:name`` (empty if it was not drawn).

    The figure is drawn for the text's width and printed at its own size by the article's
    ``\plot`` (scaled down only if it would not fit), so its fonts print at their sizes;
    top, bottom or float page, where LaTeX finds room (never ``[H]``, which leaves holes).
    """
    if name not in figures:
        return ""
    return (r"\begin{figure}[tbp]\centering" "\n"
            rf"\plot{{{name}.pdf}}" "\n"
            rf"\caption{{{caption}}}\label{{fig:{name.replace('_', '-')}}}" "\n"
            r"\end{figure}" "\n")


def table_float(tabular, caption, label) -> str:
    """A ``table`` float (small type) of ``tabular``, captioned and labelled."""
    return (r"\begin{table}[tbp]\centering\small" "\n" + tabular
            + rf"\caption{{{caption}}}\label{{{label}}}" "\n" r"\end{table}" "\n")


def _self_sampled_text(prot, figures, d):
    rows = []
    methods = [m for m in METHODS if m in prot]
    for r in prot.to_dict("records"):
        rows.append(dict(protocol=variant_name(r["variant"]), own=r["own_state"],
                         **{m: tex_fixed(r[m], d) for m in methods},
                         best=tex_rate(r["best_alpha"], d), bound=tex_fixed(r["upper_bound"], d)))
    cols = ["protocol", "own", *methods, "best", "bound"]
    tab = tex_table(pd.DataFrame(rows), cols,
                    ["protocol", "own state", *methods, "best valid", "bound"],
                    fmt={k: str for k in cols},
                    spec=r">{\raggedright\arraybackslash}Xl" + "r" * (len(methods) + 2),
                    width=r"\linewidth")
    by = {r["variant"]: r for r in prot.to_dict("records")}
    where = fragment("self_sampled", "where_table_and_figure" if "protocols" in figures
                     else "where_table")
    text = [fragment("self_sampled", "heading"),
            fragment("self_sampled", "model", where=where)]
    ss = by.get("self_sampled")
    if ss is not None:
        if ss["upper_bound"] < 0:
            text.append(fragment("self_sampled", "full_unstable",
                                 growth=tex_fixed(-ss["upper_bound"], d),
                                 bound=tex_fixed(ss["upper_bound"], d)))
        elif ss["best_alpha"] == ss["best_alpha"] and ss["best_alpha"] is not None:
            text.append(fragment("self_sampled", "full_certified",
                                 rate=tex_rate(ss["best_alpha"], d),
                                 bound=tex_fixed(ss["upper_bound"], d)))
        else:
            text.append(fragment("self_sampled", "full_uncertified",
                                 bound=tex_fixed(ss["upper_bound"], d)))
    sp = by.get("self_sampled_position")
    pp = by.get("position")
    if sp is not None and pp is not None and sp["best_alpha"] == sp["best_alpha"]:
        text.append(fragment("self_sampled", "position_certified",
                             rate=tex_rate(sp["best_alpha"], d), method=sp["best_method"],
                             bound=tex_fixed(sp["upper_bound"], d),
                             ratio=f"{sp['upper_bound'] / pp['upper_bound']:.2f}",
                             original_bound=tex_fixed(pp["upper_bound"], d)))
    out = "\n".join(text) + "\n\n"
    out += table_float(tab, fragment("self_sampled", "table_caption"), "tab:protocols")
    out += figure_float("protocols", fragment("self_sampled", "figure_protocols"), figures)
    return out


def _trajectory_floats(figures) -> str:
    """The state-trajectory figures of the extensions, queued after all their text: they
    illustrate, while the tables and rate figures carry the results and must stay near
    the paragraphs that cite them."""
    out = ""
    for v in SELF_SAMPLED_VARIANTS:
        out += figure_float(f"states_{v}_paper", fragment("self_sampled", "figure_states",
                                                          protocol=variant_name(v)),
                            figures)
    for name in sorted(f for f in figures if f.startswith("async_states_")):
        out += figure_float(name, fragment("asynchronous", "figure_states"), figures)
    return out


def _minimum_interval_text(brackets, graph, tau_bar, d):
    """The full protocol's certificates with a minimum interval (§3b) on ``graph`` at
    ``τ̄``, from the bracket table's rows that have a lower side ("" if none has)."""
    if brackets is None or not len(brackets):
        return ""
    b = brackets[(brackets["graph"] == graph) & (brackets["variant"] == "full")
                 & (brackets["tau_bar"] == tau_bar) & brackets["lower"].notna()]
    if not len(b):
        return ""
    pairs = [fragment("asynchronous", "full_minimum_interval_pair",
                      certified=tex_fixed(r["lower"], d), slowest=tex_fixed(r["upper"], d),
                      h=f"{r['h_min']:g}")
             for r in b.sort_values("h_min").to_dict("records")]
    return fragment("asynchronous", "full_minimum_interval", protocol=variant_name("full"),
                    graph=tex_escape(graph), tau=f"{tau_bar:g}", pairs="; ".join(pairs))


def _async_text(asy, figures, d, brackets=None):
    rows = []
    for r in asy.to_dict("records"):
        rows.append(dict(graph=tex_escape(r["graph"]), protocol=variant_name(r["variant"]),
                         cert=tex_rate(r["certified"], d),
                         sched=tex_fixed(r["slowest_schedule"], d),
                         emp=f"{tex_fixed(r['empirical_min'], d)} "
                             f"({tex_escape(r['empirical_min_law'])})",
                         below="--" if is_missing(r["below_certificate"])
                         else str(int(r["below_certificate"])),
                         sync=tex_rate(r["sync_best"], d)))
    cols = ["graph", "protocol", "cert", "sched", "emp", "below", "sync"]
    tab = tex_table(pd.DataFrame(rows), cols,
                    ["graph", "protocol", "certified", "slowest schedule", "slowest run (law)",
                     "runs below", "synchronous"],
                    fmt={k: str for k in cols},
                    spec=r"l>{\raggedright\arraybackslash}Xrrrrr", width=r"\linewidth")
    where = fragment("asynchronous", "where_table_and_figure" if "async_decay" in figures
                     else "where_table")
    text = [fragment("asynchronous", "heading"),
            fragment("asynchronous", "method", where=where)]
    for r in asy.to_dict("records"):
        row = dict(protocol=variant_name(r["variant"]), graph=tex_escape(r["graph"]),
                   slowest=tex_fixed(r["slowest_schedule"], d))
        cert = r["certified"]
        if not is_missing(cert):
            text.append(fragment("asynchronous", "certified", **row,
                                 certified=tex_fixed(cert, d),
                                 synchronous=tex_rate(r["sync_best"], d), runs=int(r["runs"]),
                                 below=int(r["below_certificate"])))
        elif str(r.get("certified_attempted")) in ("False", "0"):
            text.append(fragment("asynchronous", "not_attempted", **row))
        elif r["variant"] == "full":
            on_paper = fragment("asynchronous", "on_paper_graph") if r["graph"] == "paper" \
                else ""
            text.append(fragment("asynchronous", "full_uncertifiable", **row,
                                 on_paper=on_paper))
            extra = _minimum_interval_text(brackets, r["graph"], float(r["tau_bar"]), d)
            if extra:
                text.append(extra)
        else:
            text.append(fragment("asynchronous", "uncertified", **row))
    out = "\n".join(text) + "\n\n"
    out += table_float(tab, fragment("asynchronous", "table_caption"), "tab:async")
    out += figure_float("async_decay", fragment("asynchronous", "figure_decay"), figures)
    return out


def _design_footing(r):
    """A design row's rates on the footing it is judged on: the tight one (each point's
    bracket refined, polar included) where the row has it, else the cheap certificates'.

    Returns ``(alpha, method, compare_alpha, ratio)``.
    """
    if not is_missing(r.get("tight_alpha")) and not is_missing(r.get("compare_tight_alpha")):
        return (r["tight_alpha"], r.get("tight_method"), r["compare_tight_alpha"],
                r.get("tight_speedup"))
    return r["alpha"], r.get("method"), r["compare_alpha"], r["speedup"]


def _design_text(des, figures, d):
    rows = []
    for r in des.to_dict("records"):
        alpha, method, cmp, ratio = _design_footing(r)
        rows.append(dict(graph=tex_escape(r["graph"]), protocol=variant_name(r["variant"]),
                         gains=f"$({r['kp']:.3g},\\,{r['kd']:.3g})$" if r["kp"] == r["kp"]
                         else "--", alpha=tex_rate(alpha, d),
                         method=tex_escape(str(method)) if not is_missing(method) else "--",
                         bound=tex_fixed(r["upper_bound"], d), cmp=tex_rate(cmp, d),
                         speed=f"{ratio:.2f}" if not is_missing(ratio) else "--"))
    cols = ["graph", "protocol", "gains", "alpha", "method", "bound", "cmp", "speed"]
    tab = tex_table(pd.DataFrame(rows), cols,
                    ["graph", "protocol", r"designed $(k_p,k_d)$", r"$\alpha$", "by", "bound",
                     "at compared gains", "ratio"],
                    fmt={k: str for k in cols},
                    spec=r"l>{\raggedright\arraybackslash}Xrrlrrr", width=r"\linewidth")
    first = des.iloc[0]
    text = [fragment("design", "heading"),
            fragment("design", "method", methods=tex_escape(first["methods"]))]
    for r in des.to_dict("records"):
        alpha, method, cmp, ratio = _design_footing(r)
        row = dict(protocol=variant_name(r["variant"]), graph=tex_escape(r["graph"]),
                   bound=tex_fixed(r["upper_bound"], d))
        if r["kp"] == r["kp"] and r.get("consistent") is not True \
                and str(r.get("consistent")) != "True":
            text.append(fragment("design", "not_sound", **row, alpha=tex_rate(alpha, d)))
        elif r["kp"] == r["kp"] and not any(is_missing(x) for x in (ratio, alpha, cmp)):
            polished = r.get("proposed_by") == "tight polish"
            sentence = fragment(
                "design", "designed", **row, kp=f"{r['kp']:.3g}", kd=f"{r['kd']:.3g}",
                alpha=tex_fixed(alpha, d), method=tex_escape(str(method)),
                speedup=f"{ratio:.2f}", compare_alpha=tex_rate(cmp, d),
                compare_kp=f"{r['compare_kp']:g}", compare_kd=f"{r['compare_kd']:g}",
                time_constant=f"{1 / alpha:.2f}", compare_time_constant=f"{1 / cmp:.2f}")
            if polished:
                sentence += " " + fragment("design", "polished",
                                           cheap=tex_rate(r["alpha"], d))
            if r.get("at_box_edge") is True:
                sentence += " " + fragment("design", "at_box_edge")
            text.append(sentence)
    out = "\n".join(text) + "\n\n"
    out += table_float(tab, fragment("design", "table_caption"), "tab:design")
    for name in sorted(f for f in figures if f.startswith("design_")):
        out += figure_float(name, fragment("design", "figure_landscape"), figures)
    return out


def related_text(bench) -> str:
    """The section "Related work and the classic benchmark" (empty without the table).

    ``bench`` is ``results/tables/benchmark.csv`` (:mod:`sdconsensus.output.benchmark`):
    the prose is ``templates/related.tex``, its numbers this table's.
    """
    from sdconsensus.output import benchmark

    if bench is None or not len(bench):
        return ""
    tau = dict(zip(bench["method"], bench["tau_bar"], strict=True))
    limit = tau["constant sampling"]
    values = dict(a22=f"{-benchmark.BENCH_A[1, 1]:g}", b2=f"{benchmark.BENCH_B[1, 0]:g}",
                  k1=f"{-benchmark.BENCH_K[0, 0]:g}", k2=f"{-benchmark.BENCH_K[0, 1]:g}",
                  derived=f"{tau['derived']:.5f}", lifted=f"{tau['lifted']:.5f}",
                  limit=f"{limit:.5f}",
                  gap=f"{100 * (1 - tau['lifted'] / limit):.2g}\\,\\%")
    rows = [dict(method=tex_escape(r["method"]), kind=r["kind"],
                 tau=f"{r['tau_bar']:.5f}", what=_bench_words(r["description"]),
                 published="--")
            for r in bench.to_dict("records")]
    cols = ["method", "kind", "tau", "published", "what"]
    tab = tex_table(pd.DataFrame(rows), cols,
                    ["method", "kind", r"largest $\bar\tau$ (s)", "published",
                     "what it is"], fmt={k: str for k in cols},
                    spec=r"llrc>{\raggedright\arraybackslash}X", width=r"\linewidth")
    text = [fragment("related", "heading"), fragment("related", "approaches"), "",
            fragment("related", "benchmark", **values)]
    if not benchmark.PUBLISHED:
        text.append(fragment("related", "published_none"))
    return ("\n".join(text) + "\n\n"
            + table_float(tab, fragment("related", "table_caption"), "tab:benchmark"))


def _bench_words(text):
    """A benchmark row's description, typeset (its τ̄, Φ(h) and dash as TeX)."""
    return (tex_escape(text).replace("τ̄", r"$\bar\tau$").replace("Φ(h)", r"$\Phi(h)$")
            .replace("–", "--"))
