"""Stage ``provenance`` (sdconsensus.stages.provenance_jobs): the record of what produced
the results, with the git state the workflow took when it parsed the Snakefile."""

from importlib import metadata

from sdconsensus import io
from sdconsensus.stages import provenance_jobs


def test_provenance_job_records_the_given_git_state(tmp_path):
    out = tmp_path / "provenance.json"
    provenance_jobs.provenance(config_hash="0123456789abcdef", seed=5, root=str(tmp_path),
                               commit="c0ffee", dirty=False, repository="https://x/y",
                               json=str(out))
    rec = io.read_json(out)
    # the git state is the one passed (the rule's parameters), not taken from root
    assert (rec["commit"], rec["dirty"], rec["repository"]) == ("c0ffee", False, "https://x/y")
    assert rec["config_hash"] == "0123456789abcdef" and rec["seed"] == 5
    assert rec["packages"]["numpy"] == metadata.version("numpy")
    # nothing depends on the clock: the same call writes the same bytes
    first = out.read_bytes()
    provenance_jobs.provenance(config_hash="0123456789abcdef", seed=5, root=str(tmp_path),
                               commit="c0ffee", dirty=False, repository="https://x/y",
                               json=str(out))
    assert out.read_bytes() == first
