"""The claims audit (sdconsensus.analysis.claims): each checkable claim of the paper with a
verdict computed from the certificate, mode and decay tables, and the selection of the
paper's example among the tables' rows."""

import pandas as pd
import pytest

from sdconsensus.analysis.claims import audit_claims, paper_example


@pytest.mark.xdist_group("paper_tables")
def test_claims_audit_verdicts_from_the_tables(paper_tables, shared_lemma1):
    d, _, _ = paper_tables
    certs, modes = pd.read_csv(d / "certificates.csv"), pd.read_csv(d / "modes.csv")
    decay = pd.DataFrame({"variant": ["full", "position"], "rate": [0.33, 0.1746],
                          "stderr": [1e-3, 1e-6]})
    rows = {r["id"]: r for r in audit_claims(certs, modes, decay)}
    assert rows["alpha_full"]["verdict"] == "fails"
    assert rows["alpha_position"]["verdict"] == "fails"
    assert "printed for mode lambda_2" in rows["alpha_full"]["computed"]
    assert rows["lemma1_beta"]["verdict"] == "holds"
    assert rows["caseB_beta"]["verdict"] == "fails"
    assert rows["consensus_rate"]["verdict"] == "holds"
    # a slower empirical rate than a sound certificate would flip the verdict
    slow = decay.assign(rate=[0.1, 0.1])
    assert {r["id"]: r for r in audit_claims(certs, modes, slow)}[
        "consensus_rate"]["verdict"] == "fails"


def test_the_papers_example_is_its_graph_and_gains():
    frame = pd.DataFrame(dict(graph=["paper", "paper", "ring:5", "paper"],
                              kp=[1.0, 2.0, 1.0, 1.0], kd=2.0, tau_bar=[1.0, 1.0, 1.0, 0.5]))
    assert list(paper_example(frame).index) == [0]
    facts = {"example": {"kp": 2.0, "kd": 2.0, "tau_bar": 1.0}}
    assert list(paper_example(frame, facts).index) == [1]
