"""The replication article's generated parts, its checks, and the provenance record."""
import json
import re
import subprocess

import numpy as np
import pandas as pd
import pytest

from sdconsensus import graphs, provenance
from sdconsensus.analysis.claims import audit_claims
from sdconsensus.analysis.decay import FIT_SKIP, LAWS, monte_carlo, periodic_fit_modes
from sdconsensus.config import load_schema, validate_config
from sdconsensus.output import article as report
from sdconsensus.output import article_checks, extensions, latex
from sdconsensus.settings import EvidenceSettings

SETTINGS_KEYS = ("tol", "margin", "lifted_cells", "polar_order", "soundness_tol", "n_grid",
                 "sequence_length", "sequence_grid", "search_length", "search_starts")


@pytest.fixture(scope="module")
def default_settings(root):
    import yaml

    cfg = validate_config(yaml.safe_load((root / "config.yaml").read_text()),
                          load_schema(root / "workflow" / "schemas" / "config.schema.yaml"))
    c, b = cfg["certify"], cfg["bounds"]
    return dict(tol=c["tol"], margin=c["margin"], lifted_cells=c["lifted_cells"],
                polar_order=c["polar_order"], soundness_tol=b["soundness_tol"],
                n_grid=b["n_grid"], sequence_length=b["sequence_length"],
                sequence_grid=b["sequence_grid"], search_length=b["search_length"],
                search_starts=b["search_starts"], evidence_runs=cfg["evidence"]["runs"],
                evidence_horizon=cfg["evidence"]["horizon"],
                simulation_horizon=cfg["simulation"]["horizon"],
                sampling_low=cfg["simulation"]["sampling"]["low"],
                sampling_high=cfg["simulation"]["sampling"]["high"],
                check_atol=cfg["check"]["atol"], curves_tol=cfg["curves"]["tol"],
                seed=cfg["seed"], fit_skip=FIT_SKIP)


@pytest.mark.parametrize("x, tex", [(1e-4, "10^{-4}"), (1e-7, "10^{-7}"), (2.5e-3,
                                    "2.5\\times 10^{-3}"), (400, "400"), (0.25, "0.25"),
                                    (5e-4, "5\\times 10^{-4}"), (0, "0"), (60.0, "60")])
def test_tex_number(x, tex):
    assert latex.tex_number(x) == tex


def test_digits_follow_the_tolerance():
    assert [latex.digits_for(t) for t in (1e-4, 1e-3, 5e-4, 1e-2)] == [4, 3, 4, 2]


def test_tex_escape_makes_identifiers_safe():
    assert latex.tex_escape("Linux-6.1_x86_64 #1 50%") == r"Linux-6.1\_x86\_64 \#1 50\%"
    assert latex.tex_escape(r"a\b{c}") == r"a\textbackslash{}b\{c\}"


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


def test_config_hash_ignores_key_order_but_not_values():
    a = {"seed": 1, "certify": {"tol": 1e-4, "margin": 1e-7}}
    b = {"certify": {"margin": 1e-7, "tol": 1e-4}, "seed": 1}
    c = {"certify": {"margin": 1e-7, "tol": 1e-3}, "seed": 1}
    assert provenance.config_hash(a) == provenance.config_hash(b)
    assert provenance.config_hash(a) != provenance.config_hash(c)
    assert re.fullmatch(r"[0-9a-f]{16}", provenance.config_hash(a))


def test_provenance_record(root):
    from importlib import metadata

    rec = provenance.collect("0123456789abcdef", 7, root)
    assert rec["config_hash"] == "0123456789abcdef" and rec["seed"] == 7
    for name in ("numpy", "scipy", "cvxpy", "clarabel", "scs", "snakemake"):
        assert rec["packages"][name] == metadata.version(name)
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                          text=True)
    if head.returncode == 0:
        assert rec["commit"] == head.stdout.strip()
        assert isinstance(rec["dirty"], bool)
    json.dumps(rec)  # JSON-ready


def test_provenance_outside_a_checkout(tmp_path):
    rec = provenance.collect("x", 1, tmp_path)
    assert rec["commit"] is None and rec["dirty"] is None and rec["repository"] is None


def test_periodic_fit_taken_apart_reproduces_the_simulated_fit():
    """The mode-by-mode recomputation gives the Monte Carlo fit; a longer window tends to
    the exact rate of periodic sampling, which is the smallest mode rate."""
    from sdconsensus.modes import interval_map, system_matrices

    g = graphs.from_spec("paper")
    sp = graphs.spectrum(g.adjacency)
    seed, runs, horizon = 20140601, 2, 60.0
    ev = EvidenceSettings(runs=runs, seed=seed, horizon=horizon, low=0.1, high=1.0)
    rows = monte_carlo(g.adjacency, sp.pi, sp.eigenvalues, "full", ev, worst=(0.3, "1"))
    per = [r for r in rows if r["law"] == "periodic"]
    fit = periodic_fit_modes(g.adjacency, 1.0, 2.0, 1.0, "full", runs, seed,
                             per[0]["t_start"], per[0]["t_end"])
    for r, f in zip(per, fit["runs"], strict=True):
        assert f["window_rate"] == pytest.approx(r["rate"], abs=1e-9)
        assert fit["slowest_rate"] < f["long_rate"] < f["window_rate"]
        assert f["long_rate"] == pytest.approx(fit["slowest_rate"], rel=5e-3)
        assert 0 < f["share_start"] < 1 and 0 < f["share_end"] <= 1
    A, B = system_matrices(1.0, 2.0, "full")
    exact = min(-np.log(max(abs(np.linalg.eigvals(interval_map(A, lam * B, 1.0))))) for lam
                in sp.eigenvalues[1:])
    assert fit["slowest_rate"] == pytest.approx(exact, abs=1e-12)
    assert fit["slowest_rate"] < fit["next_rate"]


def _tables(root):
    """Certificate, mode, bracket, decay and claims tables shaped like the pipeline's."""
    certs = pd.read_csv(root / "tests" / "expected" / "paper_certificates.csv")
    modes = pd.read_csv(root / "tests" / "expected" / "paper_modes.csv")
    certs = certs[certs["variant"].isin(["full", "position"])].copy()
    modes = modes[modes["variant"].isin(["full", "position"])].copy()
    best = certs[certs["valid"]].groupby("variant")["alpha"].max()
    certs["best_alpha"] = certs["variant"].map(best)
    certs["gap_ratio"] = certs["best_alpha"] / certs["upper_bound"]
    certs["paper_claim"] = certs["variant"].map({"full": 0.38, "position": 0.21})
    modes["worst_sequence"] = "1"
    brackets = pd.DataFrame([dict(graph="paper", kp=1, kd=2, tau_bar=1, variant=v,
                                  scope="network", lower=best[v],
                                  upper=float(certs.loc[certs.variant == v, "upper_bound"]
                                              .iloc[0]), width=0.01, lower_method="polar",
                                  worst_sequence="1*3;0.001*2941") for v in best.index])
    decay = pd.DataFrame([dict(graph="paper", kp=1, kd=2, tau_bar=1, variant=v, law=law,
                               run=r, rate=0.33, stderr=1e-3, t_start=12.0, t_end=60.0)
                          for v in ("full", "position") for law in LAWS
                          for r in range(2)])
    claims = pd.DataFrame(audit_claims(certs, modes, decay))
    claims["values"] = claims["values"].map(json.dumps)
    consensus = pd.DataFrame([dict(variant="full", intervals=36, predicted_position=0.1,
                                   simulated_position=0.1, position_error=2e-16)])
    return certs, modes, brackets, decay, claims, consensus


def test_every_macro_the_article_uses_is_generated(root, default_settings):
    certs, modes, brackets, decay, claims, consensus = _tables(root)
    g = graphs.from_spec("paper")
    fit = periodic_fit_modes(g.adjacency, 1.0, 2.0, 1.0, "full", 2, 1, 12.0, 60.0)
    prov = provenance.collect("0123456789abcdef", 1, root)
    text = report.macros(certs, modes, decay, consensus,
                         graphs.spectrum(g.adjacency).eigenvalues.tolist(), brackets, claims,
                         default_settings, prov, fit) + extensions.beyond_macro("")
    defined = set(re.findall(r"\\newcommand\{\\(\w+)\}", text))
    tex = (root / "paper" / "replication.tex").read_text()
    own = set(re.findall(r"\\newcommand\{\\(\w+)\}", tex))
    used = set(re.findall(r"\\([a-z]+[A-Z]\w*)", tex.split(r"\begin{document}")[1]))
    assert used - defined - own == set()
    # the numbers come from the inputs, to the tolerance's precision
    assert r"\newcommand{\derivedFull}{0.1418}" in text
    assert r"\newcommand{\setTol}{$10^{-4}$}" in text
    assert r"\newcommand{\setSequenceLengthWord}{three}" in text
    assert r"\newcommand{\claimFull}{0.38}" in text
    assert "0123456789abcdef" in text
    tables = report.report_tables(certs, modes, consensus, claims, default_settings)
    assert "_" not in re.sub(r"\\_|\$[^$]*\$|\\[a-z]+\{[^}]*\}", "", tables["certificates"])
    assert "position-only" in tables["certificates"] and r"\toprule" in tables["modes"]
    assert "sqrt(" not in tables["claims"] and "kp=" not in tables["claims"]


# -- the generated section beyond the original ------------------------------------------
def _design_row(**kw):
    row = dict(graph="paper", variant="full", tau_bar=1.0, methods="derived+lifted",
               kp=0.709, kd=2.26, alpha=0.2762, method="lifted", binding_lambda=0.62,
               upper_bound=0.2763, bound_lambda=-0.9, consistent=True, compare_kp=1.0,
               compare_kd=2.0, compare_alpha=0.2651, compare_bound=0.2961, speedup=1.042,
               gain_points=200, solver_failures=0, at_box_edge=False)
    row.update(kw)
    return row


def _async_row(**kw):
    row = dict(graph="paper", variant="position", kp=1.0, kd=2.0, tau_bar=1.0,
               certified=0.1671, certified_attempted=True, slowest_schedule=0.1745,
               empirical_min=0.1745, empirical_min_law="periodic", runs=24,
               below_certificate=0, sync_best=0.1745, sync_bound=0.1745)
    row.update(kw)
    return row


def test_extensions_are_empty_without_extensions():
    assert extensions.extensions_text({}) == ""
    assert extensions.beyond_macro("") == "\\newcommand{\\beyondSentence}{}\n"


def test_design_text_states_the_certified_speedup_and_the_box_edge():
    text = extensions.extensions_text({"design": pd.DataFrame([_design_row(),
                                                           _design_row(variant="position",
                                                                       at_box_edge=True)])})
    assert "1.04 times the 0.2651 certified" in text
    assert "time constant 3.62\\,s instead of 3.77\\,s" in text
    assert text.count("edge of the search box") == 1
    assert "provably" not in text


def test_design_text_refuses_an_inconsistent_optimum():
    text = extensions.extensions_text({"design": pd.DataFrame([_design_row(consistent=False)])})
    assert "not sound" in text and "times the" not in text


@pytest.mark.parametrize("row, words, absent", [
    (_async_row(), "the certificate gives 0.167", "no rate"),
    (_async_row(certified=None, certified_attempted=False, below_certificate=None),
     "no certificate was attempted", "none can be"),
    (_async_row(variant="full", certified=None, below_certificate=None),
     "none can be with this functional", "certificate gives"),
    (_async_row(variant="full", graph="ring:5", certified=None, below_certificate=None),
     "none can be with this functional", "twice as often"),
    (_async_row(certified=None, below_certificate=None), "no rate is certified;",
     "none can be"),
])
def test_async_text_follows_the_data(row, words, absent):
    text = extensions.extensions_text({"asynchronous": pd.DataFrame([row])}, settings={
        "async_tol": 1e-3})
    assert words in text and absent not in text


def test_self_sampled_text_branches():
    base = dict(graph="paper", kp=1, kd=2, tau_bar=1, h_min=0.0, own_state="sampled",
                sends="positions", printed=float("nan"), derived=float("nan"),
                lifted=float("nan"), polar=float("nan"), best_method=None,
                binding_lambda=float("nan"), paper_claim=float("nan"), bound_vs_paper=1.0)
    unstable = dict(base, variant="self_sampled", protocol="x", best_alpha=float("nan"),
                    upper_bound=-1.1974)
    stable = dict(base, variant="self_sampled", protocol="x", best_alpha=float("nan"),
                  upper_bound=0.05)
    orig = dict(base, variant="position", protocol="p", own_state="continuous",
                best_alpha=0.1745, upper_bound=0.1745)
    pos = dict(base, variant="self_sampled_position", protocol="y", best_alpha=0.2104,
               best_method="lifted", lifted=0.2104, upper_bound=0.2104)
    text = extensions.extensions_text({"protocols": pd.DataFrame([unstable, orig, pos])})
    assert "grows at 1.1974" in text and "1.21 times the bound" in text
    assert "position-only & continuous" in text
    text = extensions.extensions_text({"protocols": pd.DataFrame([stable, orig])})
    assert "No valid method certifies" in text and "certifies not certified" not in text


def test_rates_that_round_to_zero_print_as_zero():
    assert latex.tex_fixed(-5.8e-15) == "0.0000" and latex.tex_fixed(-0.2) == "$-$0.2000"


def test_design_table_row_flags_the_box_edge():
    from sdconsensus.analysis import design

    rec = dict(variant="full", tau_bar=1.0, methods=["derived"], kp=9.99645, kd=6.0,
               alpha=0.39, method="derived", binding_lambda=0.6, upper_bound=None,
               consistent=True, compare=None, compare_bound=None, speedup=None,
               n_evaluations=10, solver_failures=0, kp_grid=[0.1, 1.0, 10.0],
               kd_grid=[0.1, 1.0, 10.0], graph="paper")
    assert design.table_row(rec)["at_box_edge"] is True
    assert design.table_row(dict(rec, kp=3.0))["at_box_edge"] is False
    assert design.table_row(dict(rec, kp=None))["at_box_edge"] is None


def test_the_slowest_sequence_is_named_from_the_data():
    assert report._sequence_phrase("1", 1.0) == r"constant sampling at $\bar\tau$"
    assert report._sequence_phrase("0.5", 1.0) == r"constant sampling at $h=0.5$\,s"
    phrase = report._sequence_phrase("1*3;0.001*2941;0.21875", 1.0)
    assert phrase.startswith("not constant sampling") and "2941" in phrase
