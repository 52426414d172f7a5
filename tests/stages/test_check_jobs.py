"""Stage ``check`` (sdconsensus.stages.check_jobs): the reproduced bounds against the stored
expectations, a report when they agree and a one-line failure when they do not."""

import pandas as pd
import pytest


def test_check_passes_on_the_expectations_and_names_a_drift(root, tmp_path):
    from sdconsensus.stages import check_jobs

    certs = root / "tests" / "expected" / "paper_certificates.csv"
    modes = root / "tests" / "expected" / "paper_modes.csv"
    report = tmp_path / "bounds.txt"
    check_jobs.check(certificates=str(certs), modes=str(modes),
                     expected_certificates=str(certs), expected_modes=str(modes),
                     report=str(report), atol=5e-4)
    n = len(pd.read_csv(certs)) + len(pd.read_csv(modes))
    lines = report.read_text().splitlines()
    own = int(pd.read_csv(modes)["atol"].notna().sum())
    assert own == 2  # the λ = 0 lifted rows (tests/expected/paper_modes.csv)
    assert lines[-1] == (f"all {n} expected rows reproduced within atol=0.0005 ({own} of them "
                         "within their own atol)")
    assert sum(line.split(": ", 1)[1].startswith("ok ") for line in lines[:-1]) == n
    drifted = pd.read_csv(certs)
    drifted.loc[3, "upper_bound"] += 1e-3
    drifted.to_csv(tmp_path / "drifted.csv", index=False)
    with pytest.raises(RuntimeError, match=r"failed on 1 of \d+ rows, first: .*FAIL") as exc:
        check_jobs.check(certificates=str(tmp_path / "drifted.csv"), modes=str(modes),
                         expected_certificates=str(certs), expected_modes=str(modes),
                         report=str(tmp_path / "again.txt"), atol=5e-4)
    assert "\n" not in str(exc.value)
    assert not (tmp_path / "again.txt").exists()
