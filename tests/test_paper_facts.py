"""The paper's example and claims as packaged data (sdconsensus.paper_facts): the example's
graph and gains, and the decay rates the paper claims, for its own protocol only."""

import numpy as np

from sdconsensus import graphs
from sdconsensus.paper_facts import paper_claim, paper_facts


def test_the_papers_example():
    ex = paper_facts()["example"]
    assert (ex["agents"], ex["kp"], ex["kd"], ex["tau_bar"]) == (6, 1, 2, 1)
    # the packaged adjacency is the graph the library builds for "paper"
    np.testing.assert_array_equal(np.array(ex["adjacency"]),
                                  graphs.from_spec("paper").adjacency)
    ids = [c["id"] for c in paper_facts()["claims"]]
    assert ids[:2] == ["alpha_full", "alpha_position"] and len(set(ids)) == len(ids)


def test_the_paper_claims_038_and_021_for_its_example_only():
    assert paper_claim("paper", 1, 2, 1, "full") == 0.38
    assert paper_claim("paper", 1.0, 2.0, 1.0, "position") == 0.21
    # no claim for another graph, other gains, another interval or another protocol
    assert paper_claim("ring:6", 1, 2, 1, "full") is None
    assert paper_claim("paper", 2, 2, 1, "full") is None
    assert paper_claim("paper", 1, 2, 0.5, "position") is None
    assert paper_claim("paper", 1, 2, 1, "self_sampled") is None
    assert paper_claim("paper", 1, 2, 1, "self_sampled_position") is None
