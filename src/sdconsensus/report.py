"""The replication report: generated macros and tables, and the PDF build.

Every number the report quotes comes from :func:`macros` and :func:`report_tables`,
computed from the pipeline's tables; :func:`build_pdf` typesets it and
:func:`check_report_text` confirms that the certified values are in its text.
"""

from __future__ import annotations

import math

import pandas as pd

from . import evidence, io, tables


def _f(x, digits=4):
    return "--" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def macros(certs, modes, decay, consensus, eigenvalues, brackets=None) -> str:
    """``\\newcommand`` lines for every number the report's text quotes."""
    ex = tables.paper_facts()["example"]
    claims = {c["variant"]: c["alpha"] for c in tables.paper_facts()["claims"] if "alpha" in c}
    c = evidence.paper_example(certs).set_index(["variant", "method"])
    m = evidence.paper_example(modes)
    lam2 = m[(m["variant"] == "full") & (m["lambda"] == m["lambda"].max())].set_index("method")
    eig = eigenvalues
    vals = {
        "claimFull": f"{claims['full']:g}", "claimPosition": f"{claims['position']:g}",
        "boundFull": _f(c.loc[("full", "derived"), "upper_bound"]),
        "boundPosition": _f(c.loc[("position", "derived"), "upper_bound"]),
        "derivedFull": _f(c.loc[("full", "derived"), "alpha"]),
        "derivedPosition": _f(c.loc[("position", "derived"), "alpha"]),
        "liftedFull": _f(c.loc[("full", "lifted"), "alpha"]),
        "printedFullLamTwo": _f(lam2.loc["printed", "alpha"]),
        "boundFullLamTwo": _f(lam2.loc["printed", "upper_bound"]),
        "exKp": f"{ex['kp']:g}", "exKd": f"{ex['kd']:g}", "exTau": f"{ex['tau_bar']:g}",
        "eigenvalues": ", ".join(f"${x:.4f}$" for x in eig),
        "mcRuns": str(int(decay["run"].max()) + 1),
        "mcFull": _f(decay.loc[decay["variant"] == "full", "rate"].min()),
        "mcPosition": _f(decay.loc[decay["variant"] == "position", "rate"].min()),
        "consensusError": f"{consensus['position_error'].max():.1e}",
    }
    if brackets is not None:
        net = evidence.paper_example(brackets)
        net = net[net["scope"] == "network"].set_index("variant")
        for variant, tag in (("full", "Full"), ("position", "Position")):
            r = net.loc[variant]
            vals[f"bracketLo{tag}"] = _f(r["lower"])
            vals[f"bracketHi{tag}"] = _f(r["upper"])
            vals[f"bracketWidth{tag}"] = f"{100 * r['width']:.2g}"
            vals[f"bracketMethod{tag}"] = str(r["lower_method"])
            vals[f"worstSequence{tag}"] = _sequence_tex(r["worst_sequence"])
    return "".join(f"\\newcommand{{\\{k}}}{{{v}}}\n" for k, v in vals.items())


def _sequence_tex(text):
    """``1*3;0.001*2941`` as ``1 (×3), 0.001 (×2941)``."""
    items = []
    for item in str(text).split(";"):
        h, _, n = item.partition("*")
        items.append(f"{h} ($\\times${n})" if n else h)
    return ", ".join(items)


def _tex_table(df, columns, heads, fmt=None, spec=None):
    fmt = fmt or {}
    lines = [r"\begin{tabular}{" + (spec or "l" * len(columns)) + "}", r"\toprule",
             " & ".join(heads) + r" \\", r"\midrule"]
    for rec in df[columns].astype(object).to_dict("records"):
        cells = []
        for col in columns:
            v = rec[col]
            if col in fmt:
                v = fmt[col](v)
            elif isinstance(v, float):
                v = _f(v)
            elif isinstance(v, bool):
                v = "yes" if v else "no"
            cells.append(str(v).replace("_", r"\_").replace("|", r"$|$").replace("^", r"\^{}"))
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def report_tables(certs, modes, consensus, claims) -> dict:
    """The report's LaTeX tables, ``{name: tabular source}``."""
    paper = certs[certs["graph"] == "paper"]
    return {
        "certificates": _tex_table(
            paper, ["variant", "method", "alpha", "binding_lambda", "upper_bound", "valid",
                    "consistent", "paper_claim", "best_alpha", "gap_ratio"],
            ["variant", "method", r"$\alpha$", r"binding $\lambda$", "bound", "valid",
             "consistent", "paper", "best", "ratio"], spec="llrrrllrrr"),
        "modes": _tex_table(
            modes[modes["graph"] == "paper"],
            ["variant", "method", "lambda", "alpha", "upper_bound", "worst_sequence",
             "consistent"],
            ["variant", "method", r"$\lambda$", r"$\alpha$", "bound", "worst sequence (s)",
             "consistent"],
            fmt={"worst_sequence": _sequence_tex}, spec="llrrrll"),
        "consensus": _tex_table(
            consensus, ["variant", "intervals", "predicted_position", "simulated_position",
                        "position_error"],
            ["variant", "intervals", "predicted", "simulated", "error"],
            fmt={"predicted_position": lambda v: f"{v:.8f}",
                 "simulated_position": lambda v: f"{v:.8f}",
                 "position_error": lambda v: f"{v:.1e}"}, spec="lrrrr"),
        "claims": _tex_table(
            claims, ["id", "claim", "computed", "verdict"],
            ["claim", "statement", "our computation", "verdict"],
            spec=r">{\raggedright\arraybackslash}p{2.9cm}>{\raggedright\arraybackslash}p{3.4cm}"
                 r">{\raggedright\arraybackslash}p{7.0cm}>{\raggedright\arraybackslash}p{2.2cm}"),
    }


def build_pdf(tex_source, generated, figure_dir, pdf, latex_log):
    """Typeset the report with latexmk in a scratch directory.

    ``generated`` maps file names (``macros.tex``, ``*_report.tex``) to paths that the
    TeX source inputs by name; figures are found through ``TEXINPUTS``.  Only the
    PDF (written atomically) and latexmk's log leave the scratch directory, so the
    build writes no file that its caller did not name.
    """
    import os
    import pathlib
    import shutil
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="sdconsensus-tex-") as tmp:
        tmp = pathlib.Path(tmp)
        shutil.copy(tex_source, tmp / "replication.tex")
        for name, path in generated.items():
            shutil.copy(path, tmp / name)
        env = dict(os.environ, SOURCE_DATE_EPOCH="0", FORCE_SOURCE_DATE="1",
                   TEXINPUTS=f"{pathlib.Path(figure_dir).resolve()}{os.pathsep}")
        proc = subprocess.run(["latexmk", "-pdf", "-interaction=nonstopmode",
                               "-halt-on-error", "replication.tex"], cwd=tmp,
                              capture_output=True, text=True, env=env)
        log_text = (tmp / "replication.log").read_text(errors="replace") \
            if (tmp / "replication.log").exists() else proc.stdout
        io.write_text(latex_log, log_text)
        if proc.returncode != 0:
            raise RuntimeError(f"latexmk failed with exit status {proc.returncode} "
                               f"(see {latex_log})")
        with io.atomic_path(pdf) as out:
            shutil.copy(tmp / "replication.pdf", out)
    return proc.stdout


def check_report_text(pdf, certificates_csv):
    """Every network certificate of the example, to 4 decimals, appears in the PDF's text."""
    import subprocess

    text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout
    certs = pd.read_csv(certificates_csv)
    paper = certs[certs["graph"] == "paper"]
    wanted = {f"{a:.4f}" for a in paper["alpha"].dropna()}
    wanted |= {f"{b:.4f}" for b in paper["upper_bound"]}
    missing = sorted(w for w in wanted if w not in text)
    return wanted, missing
