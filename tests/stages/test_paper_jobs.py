"""Stage ``paper`` (sdconsensus.stages.paper_jobs): the article's generated macros and tables
from the result tables, handed to the build; a hand-typed number refused before anything is
written.  The build itself (latexmk) is :func:`sdconsensus.output.article_checks.build_pdf`'s
(tests/output/test_article_checks.py); here it is replaced by a recorder."""

import json
import pathlib
import re

import pandas as pd
import pytest

from sdconsensus import provenance
from sdconsensus.analysis.claims import audit_claims
from sdconsensus.output import article_checks
from sdconsensus.stages import paper_jobs

pytestmark = pytest.mark.xdist_group("paper_tables")

REPORT_TABLES = ["certificates", "modes", "consensus", "claims", "extensions"]


@pytest.fixture
def inputs(paper_tables, shared_lemma1, default_settings, root, tmp_path):
    d, _, _ = paper_tables
    decay = pd.DataFrame([dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant=v,
                               law="uniform", run=0, rate=0.33, stderr=1e-3, t_start=12.0,
                               t_end=60.0) for v in ("full", "position")])
    decay.to_csv(tmp_path / "decay.csv", index=False)
    claims = pd.DataFrame(audit_claims(pd.read_csv(d / "certificates.csv"),
                                       pd.read_csv(d / "modes.csv"), decay))
    claims["values"] = claims["values"].map(json.dumps)
    claims.to_csv(tmp_path / "claims.csv", index=False)
    pd.DataFrame([dict(variant="full", intervals=36, predicted_position=0.1,
                       simulated_position=0.1, position_error=2e-16)]).to_csv(
        tmp_path / "consensus.csv", index=False)
    (tmp_path / "provenance.json").write_text(json.dumps(provenance.collect("0" * 16, 1, root)))
    out = tmp_path / "out"
    return dict(tex=str(root / "paper" / "replication.tex"),
                bib=str(root / "paper" / "replication.bib"), graph_json=str(d / "paper.json"),
                certificates=str(d / "certificates.csv"), modes=str(d / "modes.csv"),
                decay=str(tmp_path / "decay.csv"), consensus=str(tmp_path / "consensus.csv"),
                claims=str(tmp_path / "claims.csv"), brackets=str(d / "brackets.csv"),
                provenance=str(tmp_path / "provenance.json"),
                figures=[str(tmp_path / "figures" / "fig1_paper.pdf")], extra_tables=[],
                extra_figures=[], settings=dict(default_settings, async_tol=1e-3,
                                                design_tol=1e-3),
                pdf=str(out / "replication.pdf"), macros=str(out / "macros.tex"),
                generated=[str(out / f"{n}_report.tex") for n in REPORT_TABLES],
                latex_log=str(tmp_path / "latex.log"))


def test_paper_job_generates_the_parts_and_builds(inputs, paper_tables, monkeypatch):
    d, _, _ = paper_tables
    built = []

    def build(tex, generated, figure_dir, pdf, latex_log, bib=None):
        built.append(dict(tex=tex, generated=dict(generated), figure_dir=figure_dir, pdf=pdf))
        return "latexmk: done"

    monkeypatch.setattr(article_checks, "build_pdf", build)
    paper_jobs.paper(**inputs)
    assert len(built) == 1
    b = built[0]
    assert b["pdf"] == inputs["pdf"] and b["figure_dir"].endswith("figures")
    assert set(b["generated"]) == {"macros.tex"} | {f"{n}_report.tex" for n in REPORT_TABLES}
    text = pathlib.Path(inputs["macros"]).read_text()
    # the certified derived network rate of the full protocol, to the tolerance's 4 digits
    certs = pd.read_csv(d / "certificates.csv").set_index(["variant", "method"])
    alpha = certs.loc[("full", "derived"), "alpha"]
    assert rf"\newcommand{{\derivedFull}}{{{alpha:.4f}}}" in text
    assert "0" * 16 in text  # the provenance record's config hash
    tex = pathlib.Path(inputs["generated"][0]).read_text()
    assert r"\toprule" in tex and "position-only" in tex


def test_a_typed_number_stops_the_job_before_anything_is_written(inputs, tmp_path):
    tex = pathlib.Path(inputs["tex"]).read_text().replace(r"\section{Methods}",
                                             r"\section{Methods}" + "\nbisection to 1e-4\n")
    (tmp_path / "typed.tex").write_text(tex)
    with pytest.raises(ValueError, match=r"1 hand-typed number\(s\) in .*typed\.tex") as exc:
        paper_jobs.paper(**dict(inputs, tex=str(tmp_path / "typed.tex")))
    assert re.search("1e-4", str(exc.value)) and "\n" not in str(exc.value)
    assert not (tmp_path / "out").exists()
