"""Sweeps (sdconsensus.analysis.sweeps): chunk names stable and one-to-one, the figure kinds
of a sweep, a chunk certified as the modes are, and large graphs certified from their
spectrum's enclosure."""
import math
import re

import numpy as np
import pytest

from sdconsensus import families, graphs
from sdconsensus.analysis import sweeps
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

DEFAULTS = {"graphs": ["paper"], "kp": [1.0], "kd": [2.0], "tau_bar": [1.0],
            "variants": ["full", "position"], "methods": ["derived"]}


def test_chunk_names_are_stable_when_a_value_is_added():
    a = sweeps.chunks("s", sweeps.resolve({"tau_bar": [0.5, 1.0]}, DEFAULTS))
    b = sweeps.chunks("s", sweeps.resolve({"tau_bar": [0.5, 1.0, 1.5]}, DEFAULTS))
    assert set(a) < set(b) and len(b) - len(a) == 2  # one per variant
    for name in a:
        assert a[name] == b[name]
    assert all("/" not in n and ":" not in n for n in b)


def test_figure_kinds():
    assert sweeps.figure_kinds(sweeps.resolve({"tau_bar": [0.5, 1.0]}, DEFAULTS)) == ["tau"]
    assert sweeps.figure_kinds(sweeps.resolve({"kp": [1, 2], "kd": [1, 2]}, DEFAULTS)) == ["gains"]
    sizes = sweeps.resolve({"graphs": ["ring:5", "ring:7"]}, DEFAULTS)
    assert sweeps.figure_kinds(sizes) == ["size"]


def test_run_chunk_matches_direct_certification():
    """Every method of a chunk certifies as the family does mode by mode; the
    configuration's bound is computed once and shared by its methods' rows."""
    chunk = sweeps.chunks("s", sweeps.resolve({"kd": [1.5, 2.0], "methods": ["derived",
                                                                           "lifted"]},
                                              DEFAULTS))
    name = next(n for n in chunk if "__full__" in n)
    rows = sweeps.run_chunk(chunk[name])
    assert [(r["kd"], r["method"]) for r in rows] == [(1.5, "derived"), (1.5, "lifted"),
                                                      (2.0, "derived"), (2.0, "lifted")]
    lams = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues[1:]
    for r in rows:
        A, B = system_matrices(1.0, r["kd"], "full")
        cert = families.make(r["method"], A, B, 1.0)
        direct = min(cert.max_alpha(lam).alpha for lam in lams)
        assert r["alpha"] == pytest.approx(direct, abs=2e-4)
        assert r["consistent"] and r["valid"] and r["certified_by"] == "modes" and r["modes"] == 5
    assert rows[0]["upper_bound"] == rows[1]["upper_bound"] > rows[1]["alpha"]


def test_the_sweep_bound_is_the_sequence_search_over_the_modes():
    """A sweep row's bound is the network minimum of the search behind every bound
    (bounds.mode_upper_bound), not constant sampling alone: at the paper's configuration
    the flow-burst sequence gives 0.2961 where constant sampling gives 0.3218."""
    from sdconsensus.analysis import bounds
    from sdconsensus.modes import distinct_modes, mode_parameter

    chunk = {"sweep": "s", "graph": "paper", "variant": "full", "methods": ["derived"],
             "tau_bar": 1.0, "kp": 1.0, "kd": [2.0]}
    row = sweeps.run_chunk(chunk)[0]
    lams, _ = distinct_modes(graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues)
    A, B = system_matrices(1.0, 2.0, "full")
    each = [bounds.mode_upper_bound(A, mode_parameter("full", lam) * B, 1.0)["upper_bound"]
            for lam in lams]
    constant = min(bounds.constant_sampling_bound(A, mode_parameter("full", lam) * B,
                                                  1.0).upper_bound for lam in lams)
    assert row["upper_bound"] == pytest.approx(min(each), abs=1e-12)
    assert row["upper_bound"] == pytest.approx(0.29615, abs=1e-4)
    assert constant == pytest.approx(0.32182, abs=1e-4)
    assert row["alpha"] <= row["upper_bound"] and row["consistent"]
    with pytest.raises(ValueError, match="h_min"):
        sweeps.run_chunk(chunk, CertificationSettings(h_min=0.1), SearchSettings())


def test_large_graph_uses_the_spectrum_enclosure():
    spec = "erdos_renyi:200:0.05:2"
    n, lams, interval = sweeps.graph_modes(spec)
    assert n == 200 and interval is not None
    ev = graphs.spectrum(graphs.from_spec(spec).adjacency).eigenvalues[1:]
    assert interval[0] <= ev.min() + 1e-9 and ev.max() <= interval[1] + 1e-9
    chunk = {"sweep": "s", "graph": spec, "variant": "full", "methods": ["derived"],
             "tau_bar": 1.0, "kp": 1.0, "kd": [2.0]}
    row = sweeps.run_chunk(chunk)[0]
    assert row["certified_by"] == "interval" and row["alpha"] > 0.1 and row["consistent"]


def test_a_long_ring_gets_its_modes_without_lanczos():
    n, lams, interval = sweeps.graph_modes("ring:30000")
    assert n == 30000 and interval[1] == pytest.approx(np.cos(2 * np.pi / 30000), abs=1e-14)


# -- 6. chunk names are one-to-one --------------------------------------------------------
def test_close_values_get_their_own_chunks():
    defaults = {"graphs": ["paper"], "kp": [1.0], "kd": [2.0], "tau_bar": [1.0],
                "variants": ["full"], "methods": ["derived"]}
    taus = [0.1, 0.1000001, 1e-6, 1e308, 1.0, 2.0]
    ch = sweeps.chunks("s", sweeps.resolve({"tau_bar": taus}, defaults))
    assert len(ch) == len(taus)
    assert sorted(c["tau_bar"] for c in ch.values()) == sorted(taus)
    assert all(re.fullmatch(r"[A-Za-z0-9_.-]+", name) for name in ch)
    assert "paper__full__tau1__kp1" in ch  # integers keep short names


def test_aggregate_sorts_the_chunks_and_the_summary_counts_them():
    import pandas as pd

    def row(tau, kd, alpha, consistent):
        return dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph="paper",
                    variant="full", method="derived", tau_bar=tau, kp=1.0, kd=kd,
                    alpha=alpha, consistent=consistent)

    df = sweeps.aggregate([pd.DataFrame([row(1.0, 2.0, 0.1, True)]),
                           pd.DataFrame([row(0.5, 3.0, None, None), row(0.5, 2.0, 0.3, False)])])
    assert list(df.columns) == sweeps.TABLE_COLUMNS
    assert list(zip(df["tau_bar"], df["kd"], strict=True)) == [(0.5, 2.0), (0.5, 3.0),
                                                               (1.0, 2.0)]
    line = sweeps.summary_line("s", df)
    assert line.startswith("sweep s: 3 configurations, 2 certified")
    assert line.endswith("2 certified, 1 ABOVE THEIR BOUND, alpha in [0.1, 0.3]")


def test_each_configuration_gets_one_bracket_over_its_methods():
    import pandas as pd

    def row(method, kd, alpha, bound, valid=True, consistent=True):
        return dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph="paper",
                    variant="full", method=method, tau_bar=1.0, kp=1.0, kd=kd, h_min=0.0,
                    alpha=alpha, upper_bound=bound, valid=valid, consistent=consistent)

    df = sweeps.aggregate([pd.DataFrame([
        row("derived", 2.0, 0.14, 0.2962), row("lifted", 2.0, 0.2651, 0.2961),
        # the printed LMI has no proof, an inconsistent certificate is no result
        row("printed", 2.0, 0.29, 0.2961, valid=False),
        row("polar", 2.0, 0.30, 0.2961, consistent=False),
        row("derived", 3.0, None, -0.1)])])
    at2 = df[df["kd"] == 2.0]
    assert set(at2["lower"]) == {0.2651} and set(at2["lower_method"]) == {"lifted"}
    assert set(at2["upper"]) == {0.2961}
    assert at2["width"].iloc[0] == pytest.approx((0.2961 - 0.2651) / 0.2961)
    at3 = df[df["kd"] == 3.0].iloc[0]
    assert pd.isna(at3["lower"]) and at3["upper"] == -0.1 and pd.isna(at3["width"])


def test_chunks_hold_every_method_and_the_refined_brackets_in_the_table():
    """A chunk holds every method of its configurations (so that it refines their one
    bracket); the aggregate takes a chunk's refined bracket by the configuration's exact
    values (a k_p of twelve digits included) and leaves the cheap one, marked ``no``,
    where no refined bracket is given."""
    import pandas as pd

    sw = sweeps.resolve({"kp": [1.0, 0.396850262992], "kd": [2.0], "methods": ["derived",
                                                                            "lifted"]},
                        {"graphs": ["paper"], "kp": [1.0], "kd": [2.0], "tau_bar": [1.0],
                         "variants": ["full"], "methods": ["derived"]})
    chunks = sweeps.chunks("s", sw)
    assert len(chunks) == 2
    assert all(c["methods"] == ["derived", "lifted"] and c["kd"] == [2.0]
               for c in chunks.values())

    def row(method, kp, alpha):
        return dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph="paper",
                    variant="full", method=method, tau_bar=1.0, kp=kp, kd=2.0, h_min=0.0,
                    alpha=alpha, upper_bound=0.3, valid=True, consistent=True)

    kp = 0.396850262992
    refined = pd.DataFrame([{"graph": "paper", "variant": "full", "tau_bar": 1.0, "kp": kp,
                             "kd": 2.0, "h_min": 0.0, "lower": 0.298, "lower_method": "polar:8",
                             "upper": 0.2999, "width": 0.0063, "worst_sequence": "1",
                             "refined": "met"}])
    df = sweeps.aggregate([pd.DataFrame([row("derived", kp, 0.1), row("lifted", kp, 0.2),
                                         row("lifted", 1.0, 0.25)])], [refined])
    at = df[df["kp"] == kp]
    assert set(at["lower"]) == {0.298} and set(at["refined"]) == {"met"}
    assert set(at["lower_method"]) == {"polar:8"} and set(at["upper"]) == {0.2999}
    other = df[df["kp"] == 1.0].iloc[0]
    assert other["lower"] == 0.25 and other["refined"] == "no"


def test_rows_are_judged_again_against_a_refined_upper_side():
    """Where the refinement's longer search lowered a configuration's upper side below
    the chunk's bound, each row's consistency is judged against the lower one: a
    certificate between the two is no longer consistent, and the summary counts it."""
    import pandas as pd

    def row(method, alpha):
        return dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph="paper",
                    variant="full", method=method, tau_bar=1.0, kp=1.0, kd=2.0, h_min=0.0,
                    alpha=alpha, upper_bound=0.32, valid=True,
                    consistent=None if alpha is None else alpha <= 0.32)

    refined = pd.DataFrame([{"graph": "paper", "variant": "full", "tau_bar": 1.0, "kp": 1.0,
                             "kd": 2.0, "h_min": 0.0, "lower": 0.2931, "lower_method": "polar:8",
                             "upper": 0.29615, "width": 0.0103, "refined": "budget"}])
    chunk = pd.DataFrame([row("derived", 0.1418), row("printed", 0.31), row("lifted", None)])
    df = sweeps.aggregate([chunk], [refined], soundness_tol=1e-6)
    judged = dict(zip(df["method"], df["consistent"], strict=True))
    assert judged["derived"] is True and judged["printed"] is False
    assert pd.isna(judged["lifted"])  # nothing certified: nothing to judge
    assert "1 ABOVE THEIR BOUND" in sweeps.summary_line("s", df)
    # without the refinement the chunk's own judgement stands
    cheap = sweeps.aggregate([chunk])
    judged = dict(zip(cheap["method"], cheap["consistent"], strict=True))
    assert judged["derived"] is True and judged["printed"] is True


def test_a_configurations_bracket_from_its_rows():
    """The best valid, consistent certificate (ties to the first method by name, cells
    as written or read back), the smallest bound, and the width where both exist."""
    def row(method, alpha, bound, valid=True, consistent=True):
        return {"method": method, "alpha": alpha, "upper_bound": bound, "valid": valid,
                "consistent": consistent}

    got = sweeps.config_bracket([
        row("printed", 0.31, 0.30, valid=False),         # no proof: never the lower side
        row("polar", 0.29, 0.33, consistent="False"),    # above its bound: not either
        row("lifted", 0.25, None), row("derived", 0.25, 0.296, "True", "true"),
        row("zeta", None, 0.31)])
    assert got["lower"] == 0.25 and got["lower_method"] == "derived"  # the tie, by name
    assert got["upper"] == 0.296 and got["width"] == pytest.approx((0.296 - 0.25) / 0.296)
    none = sweeps.config_bracket([row("derived", float("nan"), 0.2), row("lifted", "", 0.1)])
    assert math.isnan(none["lower"]) and none["lower_method"] is None
    assert none["upper"] == 0.1 and math.isnan(none["width"])
    unstable = sweeps.config_bracket([row("derived", 0.1, -0.05)])
    assert unstable["upper"] == -0.05 and math.isnan(unstable["width"])
    # the aggregate's per-row brackets are the same function's
    import pandas as pd

    df = pd.DataFrame([dict(r, graph="g", variant="full", tau_bar=1.0, kp=1.0, kd=kd,
                            h_min=0.0) for kd in (1.0, 2.0)
                       for r in (row("derived", 0.2 * kd, 0.5), row("lifted", 0.1, 0.45))])
    br = sweeps.brackets(df)
    assert list(br["lower"]) == [0.2, 0.2, 0.4, 0.4]  # each row its configuration's
    assert list(br["lower_method"]) == ["derived"] * 4 and list(br["upper"]) == [0.45] * 4


def test_a_large_graph_is_not_refined_mode_by_mode():
    spec = "erdos_renyi:81:0.1:1"
    assert sweeps.graph_modes(spec)[2] is not None  # certified from its enclosure
    row = dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph=spec, variant="full",
               method="derived", tau_bar=1.0, kp=1.0, kd=2.0, h_min=0.0, alpha=0.18,
               upper_bound=0.34, valid=True, consistent=True)
    out = sweeps.refine_chunk([row])
    assert [r["refined"] for r in out] == ["large"] and out[0]["lower"] == 0.18


def test_a_chunks_refinement_takes_each_configuration_once_over_its_methods():
    """Rows of two methods at two k_d (in any order) give one bracket per k_d, in k_d
    order, each from that k_d's rows only; a target the cheap brackets meet leaves them
    as they are (``refined = no``)."""
    from sdconsensus.settings import BracketSettings

    def row(method, kd, alpha, bound):
        return dict({c: None for c in sweeps.COLUMNS}, sweep="s", graph="paper",
                    variant="full", method=method, tau_bar=1.0, kp=1.0, kd=kd, h_min=0.0,
                    alpha=alpha, upper_bound=bound, valid=True, consistent=True)

    rows = [row("lifted", 3.0, 0.20, 0.25), row("derived", 2.0, 0.14, 0.30),
            row("derived", 3.0, 0.12, 0.26), row("lifted", 2.0, 0.27, 0.29)]
    out = sweeps.refine_chunk(rows, BracketSettings(target=0.5))
    assert [r["kd"] for r in out] == [2.0, 3.0]
    assert [(r["lower"], r["lower_method"], r["upper"]) for r in out] == [
        (0.27, "lifted", 0.29), (0.20, "lifted", 0.25)]
    assert [r["refined"] for r in out] == ["no", "no"]
    assert out[1]["width"] == pytest.approx((0.25 - 0.20) / 0.25)
    assert list(out[0]) == sweeps.BRACKET_COLUMNS
