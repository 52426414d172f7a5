"""The replication article: generated macros and tables, the PDF build and its checks.

Every number the article quotes comes from :func:`macros` and :func:`report_tables`,
computed from the pipeline's tables, the run's settings and ``results/provenance.json``;
:func:`build_pdf` typesets it and refuses a log with an overfull box or an undefined
reference (:func:`latex_log_problems`); :func:`typed_numbers` finds numbers typed into the
TeX source that the config determines; :func:`check_report_text` confirms that the
certified values are in the PDF's text.
"""

from __future__ import annotations

import json
import math
import re

import pandas as pd

#: how the article names the protocol variants
from sdconsensus import io
from sdconsensus.analysis import evidence

#: how the article names the protocol variants
from sdconsensus.output import tables

#: how the article names the protocol variants
VARIANT_NAMES = {"full": "full", "position": "position-only",
                 "self_sampled": "self-sampled",
                 "self_sampled_position": "self-sampled, position-only"}
#: the original's protocols: the replication sections show these only
PAPER_VARIANTS = ("full", "position")
#: claim id -> macro tag (letters only: TeX control words)
CLAIM_TAGS = {"alpha_full": "AlphaFull", "alpha_position": "AlphaPosition",
              "almost_half": "AlmostHalf", "lemma1_beta": "LemmaBeta", "caseB_beta": "CaseB",
              "appendix_case2_beta": "CaseTwo", "appendix_case1_interval": "CaseOne",
              "consensus_rate": "ConsensusRate"}
#: a verdict of the claims audit as the article states it
VERDICT_WORDS = {"holds": "reproduced", "fails": "not reproduced"}
#: overfull boxes up to this width (pt) are tolerated in the build log
OVERFULL_PT = 1.0
_NUMBER_WORDS = {3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight",
                 9: "nine", 10: "ten", 11: "eleven", 12: "twelve"}


def _f(x, digits=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "--"
    # a value that rounds to zero prints as 0, not as -0.0000; a negative one with a minus
    # sign, not a hyphen
    x = 0.0 if abs(x) < 0.5 * 10 ** -digits else x
    return f"$-${-x:.{digits}f}" if x < 0 else f"{x:.{digits}f}"


def digits_for(tol) -> int:
    """Decimals a rate found to tolerance ``tol`` supports (1e-4 → 4)."""
    return max(1, int(math.ceil(-math.log10(float(tol)) - 1e-9)))


def tex_number(x) -> str:
    """A number as TeX math content: ``10^{-4}``, ``2.5\\times 10^{-3}``, ``400``, ``0.25``."""
    x = float(x)
    if x == 0:
        return "0"
    if x.is_integer() and abs(x) < 1e6:
        return f"{int(x)}"
    e = math.floor(math.log10(abs(x)))
    m = x / 10 ** e
    if abs(e) < 3:
        return f"{x:g}"
    if math.isclose(m, 1.0, rel_tol=1e-12):
        return f"10^{{{e}}}"
    return f"{m:g}\\times 10^{{{e}}}"


def tex_escape(text) -> str:
    """Plain text safe inside TeX (underscores, percent signs, braces, ...)."""
    out = str(text)
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("$", r"\$"),
                 ("#", r"\#"), ("_", r"\_"), ("{", r"\{"), ("}", r"\}"),
                 ("~", r"\textasciitilde{}"), ("^", r"\textasciicircum{}")):
        out = out.replace(a, b) if a != "\\" else out.replace(a, "\0")
    return out.replace("\0", r"\textbackslash{}")


def variant_name(variant) -> str:
    return VARIANT_NAMES.get(variant, tex_escape(variant))


def _sequence_tex(text):
    """``1*3;0.001*2941`` as ``1 (×3), 0.001 (×2941)``."""
    items = []
    for item in str(text).split(";"):
        h, _, n = item.partition("*")
        items.append(f"{h} ($\\times${n})" if n else h)
    return ", ".join(items)


def _na(x):
    """Missing: ``None``, or NaN (how a CSV reads an empty cell)."""
    return x is None or (isinstance(x, float) and math.isnan(x))


def _original(frame):
    """The rows of the original's protocols (the extensions have their own section)."""
    return frame[frame["variant"].isin(PAPER_VARIANTS)] if "variant" in frame else frame


def _percent(x):
    return f"{100 * x:.0f}\\,\\%"


def _claim_values(claims):
    out = {}
    for rec in claims.to_dict("records"):
        vals = rec.get("values")
        out[rec["id"]] = (json.loads(vals) if isinstance(vals, str) and vals else {},
                          rec["verdict"])
    return out


def macros(certs, modes, decay, consensus, eigenvalues, brackets=None, claims=None,
           settings=None, provenance=None, periodic_fit=None) -> str:
    """``\\newcommand`` lines for every number the article's text quotes.

    ``settings`` holds the config values the methods depend on (tolerances, margins,
    grids, sequence lengths, simulation and Monte Carlo settings); ``provenance`` the
    record of :func:`sdconsensus.provenance.collect`; ``periodic_fit`` the result of
    :func:`sdconsensus.analysis.evidence.periodic_fit_modes` for the full protocol.
    """
    settings = settings or {}
    d = digits_for(settings.get("tol", 1e-4))
    consensus = _original(consensus)

    def f(x):
        return _f(x, d)

    ex = tables.paper_facts()["example"]
    claimed = {c["variant"]: c["alpha"] for c in tables.paper_facts()["claims"] if "alpha" in c}
    c = evidence.paper_example(certs).set_index(["variant", "method"])
    m = evidence.paper_example(modes)
    lam2 = m[(m["variant"] == "full") & (m["lambda"] == m["lambda"].max())].set_index("method")
    vals = {
        "claimFull": f"{claimed['full']:g}", "claimPosition": f"{claimed['position']:g}",
        "boundFull": f(c.loc[("full", "derived"), "upper_bound"]),
        "boundPosition": f(c.loc[("position", "derived"), "upper_bound"]),
        "derivedFull": f(c.loc[("full", "derived"), "alpha"]),
        "derivedPosition": f(c.loc[("position", "derived"), "alpha"]),
        "liftedFull": f(c.loc[("full", "lifted"), "alpha"]),
        "liftedPosition": f(c.loc[("position", "lifted"), "alpha"]),
        "printedFull": f(c.loc[("full", "printed"), "alpha"]),
        "printedPosition": f(c.loc[("position", "printed"), "alpha"]),
        # (typeset inside mathematics: a plain minus)
        "printedFullBinding": f"{c.loc[('full', 'printed'), 'binding_lambda']:.4f}",
        "bestFull": f(c.loc[("full", "derived"), "best_alpha"]),
        "bestPosition": f(c.loc[("position", "derived"), "best_alpha"]),
        "printedFullLamTwo": f(lam2.loc["printed", "alpha"]),
        "boundFullLamTwo": f(lam2.loc["printed", "upper_bound"]),
        "derivedOverClaim": _percent(c.loc[("full", "derived"), "alpha"] / claimed["full"]),
        "bestOverClaim": _percent(c.loc[("full", "derived"), "best_alpha"] / claimed["full"]),
        "derivedOverBound": _percent(c.loc[("full", "derived"), "alpha"]
                                     / c.loc[("full", "derived"), "upper_bound"]),
        "liftedOverBound": _percent(c.loc[("full", "lifted"), "alpha"]
                                    / c.loc[("full", "lifted"), "upper_bound"]),
        "exKp": f"{ex['kp']:g}", "exKd": f"{ex['kd']:g}", "exTau": f"{ex['tau_bar']:g}",
        "exAgents": str(len(eigenvalues)),
        "origFigFirst": "1", "origFigLast": str(len(tables.paper_facts()["figures"])),
        "eigenvalues": ", ".join(f"${x:.4f}$" for x in eigenvalues),
        "lambdaTwo": f"{sorted(eigenvalues)[-2]:.4f}", "lambdaN": f"{min(eigenvalues):.4f}",
        "mcRuns": str(int(decay["run"].max()) + 1),
        "mcFull": f(decay.loc[decay["variant"] == "full", "rate"].min()),
        "mcPosition": f(decay.loc[decay["variant"] == "position", "rate"].min()),
        "consensusError": f"{consensus['position_error'].max():.1e}",
        "consensusIntervals": str(int(consensus["intervals"].max())),
    }
    per = decay[(decay["variant"] == "full") & (decay["law"] == "periodic")]
    if len(per):
        vals.update(fitStart=f"{per['t_start'].min():g}", fitEnd=f"{per['t_end'].max():g}",
                    periodicFitMin=f(per["rate"].min()), periodicFitMax=f(per["rate"].max()))
    if brackets is not None:
        net = evidence.paper_example(brackets)
        net = net[net["scope"] == "network"].set_index("variant")
        for variant, tag in (("full", "Full"), ("position", "Position")):
            r = net.loc[variant]
            vals[f"bracketLo{tag}"] = f(r["lower"])
            vals[f"bracketHi{tag}"] = f(r["upper"])
            vals[f"bracketWidth{tag}"] = f"{100 * r['width']:.2g}"
            vals[f"bracketMethod{tag}"] = str(r["lower_method"])
            vals[f"worstSequence{tag}"] = _sequence_tex(r["worst_sequence"])
            vals[f"worstSource{tag}"] = _sequence_phrase(r["worst_sequence"], r["tau_bar"])
    if claims is not None:
        vals.update(_claims_macros(claims, d))
    vals.update(_settings_macros(settings))
    if provenance is not None:
        vals.update(_provenance_macros(provenance))
    if periodic_fit is not None:
        vals.update(_fit_macros(periodic_fit, d))
    return "".join(f"\\newcommand{{\\{k}}}{{{v}}}\n" for k, v in vals.items())


def _claims_macros(claims, d):
    out = {}
    for cid, (values, verdict) in _claim_values(claims).items():
        tag = CLAIM_TAGS.get(cid)
        if tag is None:
            continue
        out[f"verdict{tag}"] = VERDICT_WORDS.get(verdict, tex_escape(verdict))
        for key, v in values.items():
            name = "claim" + tag + "".join(p.capitalize() for p in key.split("_"))
            if isinstance(v, float):
                if key in ("low", "high", "h_max", "at"):
                    out[name] = f"{v:g}"
                elif "ratio" in key or tag == "AlmostHalf":
                    out[name] = f"{v:.3f}"
                elif "error" in key or (key.startswith("min") and abs(v) < 1e-3):
                    sig = ".3g" if abs(v) >= 1e-3 else ".2g"
                    out[name] = f"${tex_number(float(format(v, sig)))}$"
                elif key == "max_beta":
                    out[name] = f"{v:.6f}"
                else:
                    out[name] = _f(v, d)
            else:
                out[name] = tex_escape(v)
    return out


def _settings_macros(s):
    """Tolerances, margins, grids and lengths of the run, as TeX math (from the config)."""
    names = {"tol": "setTol", "margin": "setMargin", "soundness_tol": "setSoundnessTol",
             "n_grid": "setNGrid", "sequence_length": "setSequenceLength",
             "sequence_grid": "setSequenceGrid", "search_length": "setSearchLength",
             "search_starts": "setSearchStarts", "lifted_cells": "setLiftedCells",
             "polar_order": "setPolarOrder", "evidence_runs": "setEvidenceRuns",
             "evidence_horizon": "setEvidenceHorizon", "simulation_horizon": "setSimHorizon",
             "sampling_low": "setSamplingLow", "sampling_high": "setSamplingHigh",
             "check_atol": "setCheckAtol", "fit_skip": "setFitSkip", "seed": "setSeed",
             "curves_tol": "setCurvesTol"}
    out = {}
    for key, macro in names.items():
        if key in s:
            v = s[key]
            out[macro] = (f"{100 * v:g}\\,\\%" if key == "fit_skip"
                          else str(int(v)) if key == "seed" else f"${tex_number(v)}$")
    if "sequence_length" in s:
        out["setSequenceLengthWord"] = _NUMBER_WORDS.get(int(s["sequence_length"]),
                                                         str(int(s["sequence_length"])))
    return out


def _provenance_macros(p):
    pk = p.get("packages", {})

    def v(name):
        return tex_escape(pk.get(name) or "not installed")

    commit = p.get("commit")
    return {
        "provCommit": r"\texttt{" + tex_escape(commit) + "}" if commit else "no git checkout",
        "provCommitShort": r"\texttt{" + tex_escape(commit[:12]) + "}" if commit else "none",
        "provDirty": {True: "with local changes to tracked files", False: "clean",
                      None: "unknown"}[p.get("dirty")],
        "provRepository": (r"\texttt{" + tex_escape(p["repository"]) + "}"
                           if p.get("repository") else "a local checkout without a remote"),
        "provConfigHash": r"\texttt{" + tex_escape(p.get("config_hash", "")) + "}",
        "provSeed": str(p.get("seed", "")),
        "provPython": tex_escape(p.get("python", "")),
        "provLicense": tex_escape(p.get("license") or "no licence recorded"),
        "provPlatform": r"\texttt{" + tex_escape(p.get("platform", "")) + "}",
        "provNumpy": v("numpy"), "provScipy": v("scipy"), "provCvxpy": v("cvxpy"),
        "provClarabel": v("clarabel"), "provScs": v("scs"), "provSnakemake": v("snakemake"),
        "provFlint": v("python-flint"), "provPandas": v("pandas"),
        "provMatplotlib": v("matplotlib"), "provPackage": v("sdconsensus"),
    }


def _fit_macros(fit, d):
    runs = fit["runs"]
    lo = min(runs, key=lambda r: r["window_rate"])
    return {
        "fitSlowestRate": _f(fit["slowest_rate"], d),
        "fitSlowestLambda": f"{fit['slowest_lambda']:.4f}",
        "fitNextRate": _f(fit["next_rate"], d),
        "fitGapPercent": f"{100 * (fit['next_rate'] / fit['slowest_rate'] - 1):.1f}",
        "fitShareStartMin": _percent(min(r["share_start"] for r in runs)),
        "fitShareStartMax": _percent(max(r["share_start"] for r in runs)),
        "fitShareEndMin": _percent(min(r["share_end"] for r in runs)),
        "fitShareEndMax": _percent(max(r["share_end"] for r in runs)),
        "fitLowestRun": _f(lo["window_rate"], d),
        "fitLowestShareStart": _percent(lo["share_start"]),
        "fitLongMin": _f(min(r["long_rate"] for r in runs), d),
        "fitLongMax": _f(max(r["long_rate"] for r in runs), d),
        "fitLongEnd": f"{fit['long_end']:g}",
    }


# -- tables -------------------------------------------------------------------------
def _cell(v):
    return str(v).replace("_", r"\_").replace("|", r"$|$").replace("^", r"\^{}")


def _sequence_phrase(text, tau_bar):
    """How the article names the slowest sequence: constant sampling, or the sequence."""
    items = str(text).split(";")
    if len(items) == 1 and "*" not in items[0]:
        h = float(items[0])
        return (r"constant sampling at $\bar\tau$" if h == float(tau_bar) else
                rf"constant sampling at $h={h:g}$\,s")
    return (r"not constant sampling at $\bar\tau$ but the periodic sequence "
            + _sequence_tex(text))


def _tex_table(df, columns, heads, fmt=None, spec=None, width=None):
    fmt = fmt or {}
    env = "tabularx" if width else "tabular"
    head = (r"\begin{tabularx}{" + width + "}{" if width else r"\begin{tabular}{")
    lines = [head + (spec or "l" * len(columns)) + "}", r"\toprule",
             " & ".join(heads) + r" \\", r"\midrule"]
    for rec in df[columns].astype(object).to_dict("records"):
        cells = []
        for col in columns:
            v = rec[col]
            if col in fmt:
                v = fmt[col](v)
            elif isinstance(v, bool):
                v = "yes" if v else "no"
            elif isinstance(v, float):
                v = _f(v)
            else:
                v = _cell(v)
            cells.append(str(v))
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", rf"\end{{{env}}}"]
    return "\n".join(lines) + "\n"


def _yes_no(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "--"
    return "yes" if bool(v) and str(v) != "False" else "no"


def report_tables(certs, modes, consensus, claims, settings=None) -> dict:
    """The article's LaTeX tables, ``{name: tabular source}``."""
    d = digits_for((settings or {}).get("tol", 1e-4))

    def rate(x):
        return _f(x, d)

    paper = _original(evidence.paper_example(certs))
    cert_tab = _tex_table(
        paper, ["variant", "method", "alpha", "binding_lambda", "upper_bound", "valid",
                "consistent", "paper_claim", "gap_ratio"],
        ["protocol", "method", r"$\alpha$", r"binding $\lambda$", "bound", "valid",
         "consistent", "paper", "best/bound"],
        fmt={"variant": variant_name, "alpha": rate, "upper_bound": rate, "best_alpha": rate,
             "binding_lambda": lambda v: _f(v, 4), "gap_ratio": lambda v: _f(v, 3),
             "valid": _yes_no, "consistent": _yes_no,
             "paper_claim": lambda v: "--" if v != v else f"{v:g}"},
        spec=r">{\raggedright\arraybackslash}Xlrrrccrr", width=r"\linewidth")
    mds = _original(evidence.paper_example(modes))
    consensus = _original(consensus)
    wide = mds.pivot_table(index=["variant", "lambda"], columns="method", values="alpha",
                           aggfunc="first", dropna=False)
    extra = mds.groupby(["variant", "lambda"])[["upper_bound", "worst_sequence"]].first()
    wide = wide.join(extra).reset_index()
    order = {v: i for i, v in enumerate(VARIANT_NAMES)}
    wide = wide.sort_values(["variant", "lambda"], key=lambda s: s.map(order)
                            if s.name == "variant" else -s, kind="mergesort")
    methods = [mth for mth in ("printed", "derived", "lifted", "polar") if mth in wide]
    modes_tab = _tex_table(
        wide, ["variant", "lambda", *methods, "upper_bound", "worst_sequence"],
        ["protocol", r"$\lambda$", *methods, "bound", r"slowest sequence found (s)"],
        fmt={"variant": variant_name, "lambda": lambda v: "$+$" + _f(v) if v > 0 else _f(v),
             **{mth: rate for mth in methods}, "upper_bound": rate,
             "worst_sequence": _sequence_tex},
        spec="lr" + "r" * len(methods) + r"r>{\raggedright\arraybackslash}X",
        width=r"\linewidth")
    cons_tab = _tex_table(
        consensus, ["variant", "intervals", "predicted_position", "simulated_position",
                    "position_error"],
        ["protocol", "intervals", "predicted (m)", "simulated (m)", "difference (m)"],
        fmt={"variant": variant_name, "intervals": lambda v: str(int(v)),
             "predicted_position": lambda v: f"{v:.8f}",
             "simulated_position": lambda v: f"{v:.8f}",
             "position_error": lambda v: f"${tex_number(float(f'{v:.1e}'))}$"},
        spec="lrrrr")
    rows = []
    for rec in claims.to_dict("records"):
        tag = CLAIM_TAGS.get(rec["id"])
        if tag is None:
            continue
        rows.append({"claim": CLAIM_TITLES.get(rec["id"], tex_escape(rec["claim"])),
                     "verdict": VERDICT_WORDS.get(rec["verdict"], tex_escape(rec["verdict"])),
                     "where": rf"\ref{{sec:claim-{rec['id'].replace('_', '-')}}}"})
    claims_tab = _tex_table(
        pd.DataFrame(rows, columns=["claim", "verdict", "where"]), ["claim", "verdict", "where"],
        ["claim of the original article", "verdict", "section"],
        fmt={"claim": str, "verdict": str, "where": str},
        spec=r">{\raggedright\arraybackslash}Xlc", width=r"\linewidth")
    return {"certificates": cert_tab, "modes": modes_tab, "consensus": cons_tab,
            "claims": claims_tab}


#: the original's claims as the article's summary table states them (typeset)
CLAIM_TITLES = {
    "alpha_full": r"the LMIs certify the decay rate $\alpha=\claimFull$ (full protocol)",
    "alpha_position": r"the LMIs certify $\alpha=\claimPosition$ (positions only)",
    "almost_half": r"the position-only rate is almost half of the full one",
    "lemma1_beta": r"Lemma~1: $|\beta(T)|<1$ for every $T>0$",
    "caseB_beta": r"Lemma~1, case $k_d^2=4k_p$: $\beta'(T)=-e^{sT}$, $s=-k_d/2$",
    "appendix_case2_beta": r"Appendix~A, $\sigma<0$: $\beta=e^{-Tk_d/2}\cos\sqrt{\sigma}$",
    "appendix_case1_interval": r"Appendix~A, $\sigma>0$: "
                               r"$\beta\in\bigl((1+\sqrt{k_p})e^{-\sqrt{k_p}},\,1\bigr)$",
    "consensus_rate": r"consensus is reached at a rate of at least the certified $\alpha$",
}


# -- build and checks ------------------------------------------------------------------
_OVERFULL = re.compile(r"^(Overfull \\[hv]box \(([0-9.]+)pt too (?:wide|high)\).*)$", re.M)
_UNDEFINED = re.compile(r"^(LaTeX Warning: (?:Reference|Citation) `[^']*' on page .* "
                        r"undefined.*|LaTeX Warning: There were undefined references\..*|"
                        r"Package natbib Warning: Citation `[^']*' .*undefined.*)$", re.M)


def latex_log_problems(log_text, overfull_pt=OVERFULL_PT):
    """Lines of a LaTeX log that make a build unacceptable.

    An overfull box wider than ``overfull_pt`` (pt), an undefined reference or citation.
    """
    out = [m.group(1) for m in _OVERFULL.finditer(log_text) if float(m.group(2)) > overfull_pt]
    out += [m.group(1) for m in _UNDEFINED.finditer(log_text)]
    return out


_ARG = r"\{((?:[^{}]|\{[^{}]*\})*)\}"
_LENGTH = r"(?:pt|cm|mm|in|em|ex|\\linewidth|\\textwidth|\\textheight|\\columnwidth)"


def typed_numbers(tex_text, settings=None):
    """Numbers typed into the article's body that should come from generated macros.

    Flags every decimal number and power of ten (results and tolerances are macros), every
    integer of three or more digits or from 3 up that equals a config setting, and a
    setting written as a word ("three intervals").  Lengths (``0.8\\linewidth``, ``2pt``),
    labels, references and citations are layout, not numbers.

    Returns
    -------
    list of str
        One line per finding: the number and its line of the source.
    """
    body = tex_text.split(r"\begin{document}", 1)[-1]
    findings = []
    ints = {int(v) for k, v in (settings or {}).items()
            if isinstance(v, (int, float)) and float(v).is_integer() and int(v) >= 3
            and k != "seed"}
    words = {_NUMBER_WORDS[i] for i in ints if i in _NUMBER_WORDS}
    for n, line in enumerate(body.splitlines(), 1):
        code = re.sub(r"(?<!\\)%.*", "", line)
        code = re.sub(r"\\(?:ref|label|cite[tp]?|eqref|input|includegraphics\[[^]]*\])"
                      r"\{[^}]*\}", "", code)
        code = re.sub(r"\\(?:begin|end)\{[^}]*\}(\{[^}]*\})?", "", code)
        code = re.sub(r"\[[^]]*\]", lambda m: m.group(0) if "$" in m.group(0) else "", code)
        code = re.sub(r"[-+]?\d*\.?\d+\s*" + _LENGTH, "", code)
        code = re.sub(r"\\texorpdfstring" + _ARG + _ARG, r"\1", code)
        # integers inside math are mathematics (k_d^2/4); decimals and powers of ten are not
        for i, seg in enumerate(code.split("$")):
            pattern = (r"\d+\.\d+|10\^\{?-?\d+\}?|\d+e-?\d+" if i % 2 else
                       r"\d+\.\d+|10\^\{?-?\d+\}?|\d+e-?\d+|\d{3,}|\b\d+\b")
            for m in re.finditer(pattern, seg):
                tok = m.group(0)
                if re.fullmatch(r"\d+", tok) and int(tok) not in ints and len(tok) < 3:
                    continue
                findings.append(f"line {n}: {tok!r} in {line.strip()[:80]!r}")
        for w in words:
            if re.search(rf"\b{w}\b", code, re.I):
                findings.append(f"line {n}: the word {w!r} (a config setting) in "
                                f"{line.strip()[:80]!r}")
    return findings


def build_pdf(tex_source, generated, figure_dir, pdf, latex_log, bib=None):
    """Typeset the article with latexmk (BibTeX included) in a scratch directory.

    ``generated`` maps file names (``macros.tex``, ``*_report.tex``) to paths that the
    TeX source inputs by name; figures are found through ``TEXINPUTS``; ``bib`` is the
    bibliography file.  Only the PDF (written atomically) and the LaTeX log leave the
    scratch directory.  A log with an overfull box over :data:`OVERFULL_PT` or an
    undefined reference or citation fails the build.
    """
    import os
    import pathlib
    import shutil
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="sdconsensus-tex-") as tmp:
        tmp = pathlib.Path(tmp)
        shutil.copy(tex_source, tmp / "replication.tex")
        if bib is not None:
            shutil.copy(bib, tmp / pathlib.Path(bib).name)
        for name, path in generated.items():
            shutil.copy(path, tmp / name)
        env = dict(os.environ, SOURCE_DATE_EPOCH="0", FORCE_SOURCE_DATE="1",
                   TEXINPUTS=f"{pathlib.Path(figure_dir).resolve()}{os.pathsep}")
        proc = subprocess.run(["latexmk", "-pdf", "-bibtex", "-interaction=nonstopmode",
                               "-halt-on-error", "replication.tex"], cwd=tmp,
                              capture_output=True, text=True, env=env)
        log_text = (tmp / "replication.log").read_text(errors="replace") \
            if (tmp / "replication.log").exists() else proc.stdout
        io.write_text(latex_log, log_text)
        if proc.returncode != 0:
            raise RuntimeError(f"latexmk failed with exit status {proc.returncode} "
                               f"(see {latex_log})")
        problems = latex_log_problems(log_text)
        if problems:
            raise RuntimeError(f"{len(problems)} typesetting problem(s), first: "
                               f"{problems[0]} (see {latex_log})")
        with io.atomic_path(pdf) as out:
            shutil.copy(tmp / "replication.pdf", out)
    return proc.stdout


def check_report_text(pdf, certificates_csv):
    """Every network certificate of the example, to 4 decimals, appears in the PDF's text."""
    import subprocess

    text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout.replace("\u2212", "-")
    certs = pd.read_csv(certificates_csv)
    paper = evidence.paper_example(certs)
    wanted = {f"{a:.4f}" for a in paper["alpha"].dropna()}
    wanted |= {f"{b:.4f}" for b in paper["upper_bound"]}
    missing = sorted(w for w in wanted if w not in text)
    return wanted, missing


def extensions_text(tables_by_name, figures=(), settings=None) -> str:
    """The article's section on what goes beyond the original (empty when nothing does).

    ``tables_by_name`` holds the pipeline's ``protocols``, ``asynchronous`` and ``design``
    tables where the config computed them, ``figures`` the names of the figures there are.
    Generated, numbers included, because which extensions ran depends on the config.
    """
    d = digits_for((settings or {}).get("tol", 1e-4))
    figures = set(figures)
    parts = []
    prot = tables_by_name.get("protocols")
    if prot is not None:
        parts.append(_self_sampled_text(evidence.paper_example(prot), figures, d))
    asy = tables_by_name.get("asynchronous")
    if asy is not None and len(asy):
        parts.append(_async_text(asy, figures, digits_for((settings or {}).get(
            "async_tol", 1e-3))))
    des = tables_by_name.get("design")
    if des is not None and len(des):
        parts.append(_design_text(des, figures, digits_for((settings or {}).get(
            "design_tol", 1e-4))))
    if not parts:
        return ""
    open_ = [w for w, t in (("agents without perfect knowledge of their own state",
                             prot is not None), ("asynchronous exchange", asy is not None
                                                 and len(asy))) if t]
    head = (r"\section{Beyond the original}\label{sec:beyond}" "\n"
            + (f"The original leaves open {' and '.join(open_)}"
               + ("; we also ask which gains to choose" if des is not None and len(des)
                  else "") if open_ else "We ask which gains to choose")
            + ". These computations are ours, not the original's claims.\n\n")
    return head + "\n".join(parts)


def beyond_macro(extensions) -> str:
    """``\\beyondSentence``: the introduction's pointer to the extensions, if there are any."""
    text = ""
    if extensions:
        text = r"Section~\ref{sec:beyond} goes beyond the original."
    return f"\\newcommand{{\\beyondSentence}}{{{text}}}\n"


def _fig(name, caption, figures, width="0.8"):
    if name not in figures:
        return ""
    return (r"\begin{figure}[H]\centering" "\n"
            rf"\includegraphics[width={width}\linewidth,height=0.42\textheight,"
            rf"keepaspectratio]{{{name}.pdf}}" "\n"
            rf"\caption{{{caption}}}\label{{fig:{name.replace('_', '-')}}}" "\n"
            r"\end{figure}" "\n")


def _rate(x, d):
    return "not certified" if x is None or (isinstance(x, float) and math.isnan(x)) \
        else _f(float(x), d)


def _self_sampled_text(prot, figures, d):
    rows = []
    methods = [m for m in ("printed", "derived", "lifted", "polar") if m in prot]
    for r in prot.to_dict("records"):
        rows.append(dict(protocol=variant_name(r["variant"]), own=r["own_state"],
                         **{m: _f(r[m], d) for m in methods},
                         best=_rate(r["best_alpha"], d), bound=_f(r["upper_bound"], d)))
    cols = ["protocol", "own", *methods, "best", "bound"]
    tab = _tex_table(pd.DataFrame(rows), cols,
                     ["protocol", "own state", *methods, "best valid", "bound"],
                     fmt={k: str for k in cols},
                     spec=r">{\raggedright\arraybackslash}Xl" + "r" * (len(methods) + 2),
                     width=r"\linewidth")
    by = {r["variant"]: r for r in prot.to_dict("records")}
    text = [r"\subsection{Agents that sample their own state}\label{sec:self-sampled}",
            "The original assumes that every agent knows its own state at all times. If it "
            "uses its own sampled state too, "
            r"$\dot v_i=k_p\sum_{j\in N_i}(x_j(t_k)-x_i(t_k))/\delta_i+k_d\sum_{j\in N_i}"
            r"(v_j(t_k)-v_i(t_k))/\delta_i$, every mode obeys "
            r"$\dot y=A_0y+(\lambda-1)By(t_k)$ with "
            r"$A_0=\left[\begin{smallmatrix}0&1\\0&0\end{smallmatrix}\right]$; with positions "
            r"only, $A_0=\left[\begin{smallmatrix}0&1\\0&-k_d\end{smallmatrix}\right]$ and "
            r"$B'$. The consensus mode ($\lambda=1$) then moves at a common velocity (full) or "
            "settles (positions only). The same certificates and bounds apply with the factor "
            r"$\lambda-1\in[-2,0)$ in place of $\lambda$ (Table~\ref{tab:protocols}"
            + (r", Figure~\ref{fig:protocols}" if "protocols" in figures else "") + ")."]
    ss = by.get("self_sampled")
    if ss is not None:
        if ss["upper_bound"] < 0:
            text.append(
                "On the example the self-sampled full protocol is not stable for every "
                r"admissible sequence at this $\bar\tau$: under the slowest sequence found the "
                rf"fastest-growing mode grows at {_f(-ss['upper_bound'], d)}\,/s (the network "
                rf"bound is {_f(ss['upper_bound'], d)}), so no rate can be certified. Sampling "
                "its own velocity removes the continuous damping that the original's protocol "
                "keeps.")
        elif ss["best_alpha"] == ss["best_alpha"] and ss["best_alpha"] is not None:
            text.append(rf"The self-sampled full protocol certifies {_rate(ss['best_alpha'], d)} "
                        rf"against the bound {_f(ss['upper_bound'], d)}.")
        else:
            text.append(r"No valid method certifies the self-sampled full protocol here (its "
                        rf"bound is {_f(ss['upper_bound'], d)}).")
    sp = by.get("self_sampled_position")
    pp = by.get("position")
    if sp is not None and pp is not None and sp["best_alpha"] == sp["best_alpha"]:
        text.append(
            rf"With positions only it certifies {_rate(sp['best_alpha'], d)} "
            rf"({sp['best_method']}; bound {_f(sp['upper_bound'], d)}), "
            rf"{sp['upper_bound'] / pp['upper_bound']:.2f} times the bound of the original's "
            rf"position-only protocol ({_f(pp['upper_bound'], d)}): each agent compares its "
            "neighbours' sampled positions with its own position sampled at the same "
            "instant, not with its current one.")
    out = "\n".join(text) + "\n\n"
    out += (r"\begin{table}[H]\centering\small" "\n" + tab + r"\caption{The original's "
            r"protocols and the self-sampled ones on the example (rates in 1/s).}"
            r"\label{tab:protocols}" "\n" r"\end{table}" "\n")
    out += _fig("protocols", "Best valid certificate and exact bound of each protocol.",
                figures)
    for v in ("self_sampled", "self_sampled_position"):
        out += _fig(f"states_{v}_paper", f"Positions and velocities, {variant_name(v)} "
                    "protocol, with the initial conditions and sampling sequence of "
                    r"Figure~\ref{fig:fig1}.", figures, "0.7")
    return out


def _async_text(asy, figures, d):
    rows = []
    for r in asy.to_dict("records"):
        rows.append(dict(graph=tex_escape(r["graph"]), protocol=variant_name(r["variant"]),
                         cert=_rate(r["certified"], d),
                         sched=_f(r["slowest_schedule"], d),
                         emp=f"{_f(r['empirical_min'], d)} ({tex_escape(r['empirical_min_law'])})",
                         below="--" if _na(r["below_certificate"])
                         else str(int(r["below_certificate"])),
                         sync=_rate(r["sync_best"], d)))
    tab = _tex_table(pd.DataFrame(rows), ["graph", "protocol", "cert", "sched", "emp", "below",
                                          "sync"],
                     ["graph", "protocol", "certified", "slowest schedule", "slowest run (law)",
                      "runs below", "synchronous"],
                     fmt={k: str for k in ("graph", "protocol", "cert", "sched", "emp",
                                           "below", "sync")},
                     spec=r"l>{\raggedright\arraybackslash}Xrrrrr", width=r"\linewidth")
    text = [r"\subsection{Asynchronous exchange}\label{sec:async}",
            "Each agent broadcasts at its own instants, every interval in "
            r"$(0,\bar\tau]$, independently of the others, so the modes no longer decouple. "
            "We simulate the network exactly between consecutive events of any agent, search "
            "periodic asynchronous schedules for a slow one (its exact rate bounds any "
            "guaranteed rate from above), and certify with a Lyapunov--Krasovskii functional "
            "that has one sawtooth delay per agent (its proof is in the repository's "
            r"\texttt{docs/asynchronous.md}); the numbers are in Table~\ref{tab:async}"
            + (r" and Figure~\ref{fig:async-decay}" if "async_decay" in figures else "")
            + "."]
    for r in asy.to_dict("records"):
        name = variant_name(r["variant"])
        where = rf"For the {name} protocol on {tex_escape(r['graph'])}"
        cert = r["certified"]
        if not _na(cert):
            text.append(
                rf"{where} the certificate gives {_f(cert, d)} against a slowest schedule of "
                rf"{_f(r['slowest_schedule'], d)} and a synchronous best of "
                rf"{_rate(r['sync_best'], d)}; of {int(r['runs'])} runs, "
                rf"{int(r['below_certificate'])} decay more slowly than certified.")
        elif str(r.get("certified_attempted")) in ("False", "0"):
            text.append(rf"{where} no certificate was attempted (more agents than the "
                        rf"configured limit); the slowest schedule found decays at "
                        rf"{_f(r['slowest_schedule'], d)}.")
        elif r["variant"] == "full":
            text.append(
                rf"{where} no rate is certified, and none can be with this functional: the "
                "common velocity makes its condition fail at every rate "
                r"(\texttt{docs/asynchronous.md}, \S 5). The slowest schedule found decays at "
                rf"{_f(r['slowest_schedule'], d)}"
                + (", and on this graph schedules in which half of the agents broadcast twice "
                   "as often as the others decay ever more slowly as the interval shrinks, so "
                   "no positive rate holds for every schedule." if r["graph"] == "paper"
                   else "."))
        else:
            text.append(rf"{where} no rate is certified; the slowest schedule found decays at "
                        rf"{_f(r['slowest_schedule'], d)}.")
    out = "\n".join(text) + "\n\n"
    out += (r"\begin{table}[H]\centering\small" "\n" + tab + r"\caption{Asynchronous "
            r"exchange (rates in 1/s): the certified rate, the exact rate of the slowest "
            r"periodic schedule found, the slowest fitted Monte Carlo run, how many runs fall "
            r"below the certificate, and the synchronous best valid certificate.}"
            r"\label{tab:async}" "\n" r"\end{table}" "\n")
    out += _fig("async_decay", "Fitted decay rates of asynchronous runs per law against the "
                "certificates and bounds.", figures)
    for name in sorted(f for f in figures if f.startswith("async_states_")):
        out += _fig(name, "Positions and velocities under asynchronous exchange.", figures,
                    "0.7")
    return out


def _design_text(des, figures, d):
    rows = []
    for r in des.to_dict("records"):
        rows.append(dict(graph=tex_escape(r["graph"]), protocol=variant_name(r["variant"]),
                         gains=f"$({r['kp']:.3g},\\,{r['kd']:.3g})$" if r["kp"] == r["kp"]
                         else "--", alpha=_rate(r["alpha"], d), bound=_f(r["upper_bound"], d),
                         cmp=_rate(r["compare_alpha"], d),
                         speed="--" if r["speedup"] != r["speedup"] or r["speedup"] is None
                         else f"{r['speedup']:.2f}"))
    tab = _tex_table(pd.DataFrame(rows), ["graph", "protocol", "gains", "alpha", "bound", "cmp",
                                          "speed"],
                     ["graph", "protocol", r"designed $(k_p,k_d)$", r"$\alpha$", "bound",
                      "at compared gains", "ratio"],
                     fmt={k: str for k in ("graph", "protocol", "gains", "alpha", "bound",
                                           "cmp", "speed")},
                     spec=r"l>{\raggedright\arraybackslash}Xrrrrr", width=r"\linewidth")
    first = des.iloc[0]
    text = [r"\subsection{Gain design}\label{sec:design}",
            "Which gains should one choose? For each protocol we maximise the best valid "
            rf"certified network rate over $(k_p,k_d)$ (methods {tex_escape(first['methods'])}): "
            "a coarse log-spaced grid, then a Nelder--Mead refinement from its best cells, "
            "the result always a point that was certified, with its exact bound "
            r"(Table~\ref{tab:design})."]
    for r in des.to_dict("records"):
        if r["kp"] == r["kp"] and r.get("consistent") is not True \
                and str(r.get("consistent")) != "True":
            text.append(
                rf"For the {variant_name(r['variant'])} protocol on {tex_escape(r['graph'])} "
                rf"the best certificate found ({_rate(r['alpha'], d)}) exceeds its exact bound "
                rf"{_f(r['upper_bound'], d)}: it is not sound and is not reported as a design.")
        elif r["kp"] == r["kp"] and r["speedup"] == r["speedup"] and r["speedup"] is not None:
            text.append(
                rf"For the {variant_name(r['variant'])} protocol on {tex_escape(r['graph'])} "
                rf"the gains $k_p={r['kp']:.3g}$, $k_d={r['kd']:.3g}$ certify "
                rf"{_f(r['alpha'], d)} (bound {_f(r['upper_bound'], d)}), "
                rf"{r['speedup']:.2f} times the {_rate(r['compare_alpha'], d)} certified at "
                rf"$({r['compare_kp']:g},{r['compare_kd']:g})$: the certified envelope "
                rf"$e^{{-\alpha t}}$ of the disagreement has the time constant "
                rf"{1 / r['alpha']:.2f}\,s instead of {1 / r['compare_alpha']:.2f}\,s."
                + (" These gains lie on the edge of the search box, so larger ones may do "
                   "better still." if r.get("at_box_edge") is True else ""))
    out = "\n".join(text) + "\n\n"
    out += (r"\begin{table}[H]\centering\small" "\n" + tab + r"\caption{Designed gains "
            r"(rates in 1/s): the best valid certified network rate, its exact bound, the "
            r"rate certified at the compared gains and the ratio.}\label{tab:design}" "\n"
            r"\end{table}" "\n")
    for name in sorted(f for f in figures if f.startswith("design_")):
        out += _fig(name, "Certified network rate over the gains, the designed gains (star) "
                    "and the compared ones (circle).", figures)
    return out
