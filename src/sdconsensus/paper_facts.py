"""The original paper's example and claims, as packaged data (claims, not results).

``data/paper_facts.yaml`` holds the paper's example (its graph's adjacency, the gains,
the maximal sampling interval), its claims (decay rates and properties of β), what it
leaves unstated, and its figures.  The analysis (the claims audit) and the output (the
tables' ``paper_claim`` column, the article) both read it from here.
"""

from __future__ import annotations

import functools
from importlib import resources

import yaml


@functools.lru_cache(maxsize=1)
def paper_facts() -> dict:
    """The paper's example and claims, as packaged data (claims, not results)."""
    text = resources.files("sdconsensus").joinpath("data/paper_facts.yaml").read_text()
    return yaml.safe_load(text)


def is_paper_point(graph, kp, kd, tau_bar) -> bool:
    """Whether this is the paper's example configuration (its graph, gains and τ̄)."""
    ex = paper_facts()["example"]
    return graph == "paper" and (kp, kd, tau_bar) == (ex["kp"], ex["kd"], ex["tau_bar"])


def paper_claim(graph, kp, kd, tau_bar, variant):
    """The decay rate the paper states for this configuration, or ``None``.

    The paper states rates for its own protocol only (``full``, ``position``); the
    self-sampled variants have no claim.
    """
    if not is_paper_point(graph, kp, kd, tau_bar):
        return None
    for c in paper_facts()["claims"]:
        if c.get("variant") == variant and "alpha" in c:
            return float(c["alpha"])
    return None
