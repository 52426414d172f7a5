"""The evidence figures (sdconsensus.output.evidence_figures), drawn from small tables:
decay against the certificates, β of the consensus mode, the protocols side by side, the
gain design's landscape and the asynchronous runs; nothing cut off."""

import numpy as np
import pandas as pd
from helpers import figure_texts as _texts

from sdconsensus.output import evidence_figures


def test_decay_and_beta_figures_fit(drawn):
    decay = pd.DataFrame([dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant=v, law=law,
                               rate=0.3 + 0.01 * k)
                          for v in ("full", "position") for law in ("uniform", "periodic",
                                                                    "worst")
                          for k in range(5)])
    certs = pd.DataFrame([dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant=v,
                               method=m, alpha=a, upper_bound=0.3)
                          for v in ("full", "position")
                          for m, a in (("printed", 0.38), ("derived", 0.18),
                                       ("lifted", 0.26), ("polar", 0.29))])
    evidence_figures.decay_figure(decay, certs, [])
    evidence_figures.beta_figure(1.0, 2.0, 1.0, [])
    for _fig, problems in drawn:
        assert problems == []
    labels = _texts(drawn[0][0])
    assert {"empirical rate (one run)", "printed certificate", "best upper bound"} <= set(labels)


def test_protocols_figure_fits(drawn):
    table = pd.DataFrame([dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, variant=v,
                               protocol=p, printed=None, derived=d, lifted=lf, polar=None,
                               best_alpha=b, best_method=m, upper_bound=u)
                          for v, p, d, lf, b, m, u in (
                              ("position", "position-only", 0.1719, 0.1745, 0.1745, "lifted",
                               0.1745),
                              ("self_sampled_position", "self-sampled (position-only)",
                               0.1983, 0.2104, 0.2104, "lifted", 0.2104),
                              ("self_sampled", "self-sampled (full)", None, None, None, None,
                               -1.1974))])
    evidence_figures.protocols_figure(table, [])
    fig, problems = drawn[0]
    assert problems == [] and len(fig.axes) >= 1


def test_design_figure_fits_and_marks_both_gains(drawn):
    kps = np.geomspace(0.1, 10.0, 3).tolist()
    rec = dict(graph="paper", variant="full", kp=0.7, kd=2.3, alpha=0.27, kp_grid=kps,
               kd_grid=kps, landscape=[[0.1, 0.2, None], [0.15, 0.26, 0.1], [None, 0.2, None]],
               compare=dict(kp=1.0, kd=2.0, alpha=0.14), methods=["derived"], tau_bar=1.0)
    evidence_figures.design_figure(rec, [])
    fig, problems = drawn[0]
    assert problems == []
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "not certified" in labels
    assert "designed (certificate search): $k_p$ = 0.7, $k_d$ = 2.3, $\\alpha$ = 0.2700" in labels
    assert "compared: $k_p$ = 1, $k_d$ = 2, $\\alpha$ = 0.1400" in labels
    assert fig.axes[0].get_title().startswith("Gain design: graph paper")
    # a polish's proposal: both points with their tight rates (the best valid certificates)
    tight = dict(rec, proposed_by="tight polish", alpha=None,
                 tight=dict(lower=0.30011, lower_method="polar:8"),
                 compare_tight=dict(lower=0.29323, lower_method="polar:8"))
    evidence_figures.design_figure(tight, [])
    assert drawn[1][1] == []  # the longer labels still fit
    labels = [t.get_text() for t in drawn[1][0].legends[0].get_texts()]
    assert ("designed (tight polish): $k_p$ = 0.7, $k_d$ = 2.3, $\\alpha$ = 0.3001 (polar:8)"
            in labels), labels
    assert "compared: $k_p$ = 1, $k_d$ = 2, $\\alpha$ = 0.2932 (polar:8)" in labels


def test_async_decay_figure_fits(drawn):
    runs = pd.DataFrame([dict(graph="ring:4", variant="position", law=law, run=0, rate=r)
                         for law, r in (("uniform", 0.7), ("fast", 0.5))])
    recs = [dict(graph="ring:4", variant="position", kp=1.0, kd=2.0, tau_bar=1.0,
                 certified=0.3, slowest_schedule_rate=0.45)]
    certs = pd.DataFrame(dict(graph=["ring:4"], kp=[1.0], kd=[2.0], tau_bar=[1.0],
                              variant=["position"], best_alpha=[0.4], upper_bound=[0.45]))
    evidence_figures.async_decay_figure(runs, recs, certs, [])
    fig, problems = drawn[0]
    assert problems == []
