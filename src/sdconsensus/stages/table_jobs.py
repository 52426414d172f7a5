"""Stage ``tables``: per-mode and per-configuration tables with the paper's claims."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus.analysis import refinement
from sdconsensus.output import tables as tables_lib
from sdconsensus.stages import log


def tables(*, certificates, bounds, modes, network, brackets, bracket, certification, search):
    certs = [r for p in certificates for r in io.read_records(p)]
    bnds = [r for p in bounds for r in io.read_records(p)]
    summaries = tables_lib.summaries(certs, bnds, bracket.soundness_tol)
    tables_lib.write_tables(tables_lib.modes_frame(summaries), modes)
    frame = tables_lib.certificates_frame(summaries)
    tables_lib.write_tables(frame, network)
    br = tables_lib.brackets_frame(
        summaries, lambda rows: refinement.refine_table(rows, bracket, certification, search,
                                                         progress=log.info))
    tables_lib.write_tables(br, brackets)
    for r in br[br["scope"] == "network"].to_dict("records"):
        log.info("%s kp=%g kd=%g tau_bar=%g %s: the true rate lies in [%s, %.6f] (%s, "
                 "width %s, refined %s)", r["graph"], r["kp"], r["kd"], r["tau_bar"],
                 r["variant"], r["lower"], r["upper"], r["lower_method"], r["width"],
                 r["refined"])
    for r in frame.to_dict("records"):
        alpha = "none" if r["alpha"] != r["alpha"] or r["alpha"] is None else f"{r['alpha']:.6f}"
        log.info("%s kp=%g kd=%g tau_bar=%g %-8s %-7s alpha=%s bound=%.6f valid=%s "
                 "consistent=%s claim=%s", r["graph"], r["kp"], r["kd"], r["tau_bar"],
                 r["variant"], r["method"], alpha, r["upper_bound"], r["valid"],
                 r["consistent"], r["paper_claim"])


def protocols(*, certificates, tables_out, figure, style, example):
    """The paper's protocol against the self-sampled one: table and figure."""
    import pandas as pd

    from sdconsensus.output import evidence_figures

    df = tables_lib.protocol_comparison(pd.read_csv(certificates))
    tables_lib.write_tables(df, tables_out)
    # the figure shows one configuration: the paper's example if it was computed
    ex = df[(df["graph"] == example["graph"]) & (df["kp"] == example["kp"])
            & (df["kd"] == example["kd"]) & (df["tau_bar"] == example["tau_bar"])]
    shown = ex if len(ex) else df[(df[["graph", "kp", "kd", "tau_bar"]]
                                   == df[["graph", "kp", "kd", "tau_bar"]].iloc[0]).all(axis=1)]
    evidence_figures.protocols_figure(shown, figure, style)
    for r in df.to_dict("records"):
        log.info("%s kp=%g kd=%g tau_bar=%g %-22s best alpha=%s (%s) bound=%.6f",
                 r["graph"], r["kp"], r["kd"], r["tau_bar"], r["protocol"], r["best_alpha"],
                 r["best_method"], r["upper_bound"])
