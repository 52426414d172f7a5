"""The article's checks (sdconsensus.output.article_checks): numbers typed into the TeX source
that the config determines, layout and mathematics that are not such numbers, and the
problems of a LaTeX log."""

import pytest

from sdconsensus.output import article_checks


def test_the_article_source_has_no_typed_numbers(root, default_settings):
    tex = (root / "paper" / "replication.tex").read_text()
    assert article_checks.typed_numbers(tex, default_settings) == []


@pytest.mark.parametrize("line, token", [
    (r"bisection to $10^{-4}$ here", "10^{-4}"),
    (r"the margin exceeds 1e-7", "1e-7"),
    (r"the bound is 0.3218 per second", "0.3218"),
    (r"on a grid of 400 values", "400"),
    (r"periodic sequences of up to three intervals", "three"),
    (r"sequences of up to 8 blocks", "'8'"),
])
def test_typed_numbers_are_found(root, default_settings, line, token):
    tex = (root / "paper" / "replication.tex").read_text()
    body = tex.replace(r"\section{Methods}", r"\section{Methods}" + "\n" + line + "\n")
    found = article_checks.typed_numbers(body, default_settings)
    assert len(found) == 1 and token in found[0], found


@pytest.mark.parametrize("line", [
    r"\includegraphics[width=0.8\linewidth,height=0.42\textheight]{x.pdf}",
    r"$k_d^2/4-k_p$ and $\sqrt{k_p-k_d^2/4}$", r"Lemma~1 and Appendix~A, see~\ref{sec:x2}",
    r"\vspace{2pt}", r"% a comment with 0.3218 and 10^{-4}",
])
def test_layout_and_mathematics_are_not_typed_numbers(default_settings, line):
    assert article_checks.typed_numbers(r"\begin{document}" + "\n" + line, default_settings) == []


def test_latex_log_problems():
    log = "\n".join([
        r"Overfull \hbox (0.51pt too wide) in paragraph at lines 3--4",
        r"Overfull \hbox (53.6152pt too wide) in paragraph at lines 1--137",
        r"Overfull \vbox (43.5981pt too high) has occurred while \output is active []",
        r"LaTeX Warning: Reference `tab:x' on page 3 undefined on input line 12.",
        r"Package natbib Warning: Citation `zareh' on page 1 undefined on input line 9.",
        r"Underfull \hbox (badness 10000) in paragraph at lines 5--6",
    ])
    found = article_checks.latex_log_problems(log)
    assert len(found) == 4
    assert not any("0.51pt" in f for f in found)
    assert article_checks.latex_log_problems(log, overfull_pt=100) == found[2:]


def test_the_report_text_check_needs_pdftotext_or_names_the_missing_values(tmp_path,
                                                                          monkeypatch):
    """The certified values of the table are looked for in the PDF's text (pdftotext); a
    value missing from the text is named."""
    import subprocess

    import pandas as pd

    certs = tmp_path / "certificates.csv"
    pd.DataFrame(dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant=["full"],
                      method=["derived"], alpha=[0.1418], upper_bound=[0.2961])).to_csv(
        certs, index=False)
    text = "the derived LMI certifies 0.1418 below the bound"

    def fake_run(args, **kw):
        return subprocess.CompletedProcess(args, 0, stdout=text, stderr="")

    monkeypatch.setattr(subprocess, "run", fake_run)
    wanted, missing = article_checks.check_report_text(tmp_path / "x.pdf", certs)
    assert "0.1418" in wanted and "0.2961" in wanted
    assert missing == ["0.2961"]
