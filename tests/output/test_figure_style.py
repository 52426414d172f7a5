"""The figures' common ground (sdconsensus.output.figure_style): the layout check finds cut-off
legends and colliding ticks and save warns about them, saving is byte-identical with fixed
metadata, and the style and layout helpers."""

import warnings

import numpy as np
import pytest

from sdconsensus.output import figure_style


def test_the_check_finds_a_cut_off_legend_and_colliding_ticks():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1], label="a label far too long for this small canvas to hold")
    ax.legend(loc="upper left", bbox_to_anchor=(0.5, 1.0))
    ax.set_xticks([0, 0.01], ["a long tick label", "another long one"])
    problems = figure_style.layout_problems(fig)
    assert any("legend lies outside" in p for p in problems)
    assert any("tick labels overlap on the x axis" in p for p in problems)
    with pytest.warns(figure_style.FigureLayoutWarning):
        figure_style.save(fig, [])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig, ax = plt.subplots(figsize=(3, 3), layout="constrained")
        ax.plot([0, 1], [0, 1])
        ax.set_xlabel("x (s)")
        figure_style.save(fig, [])


def test_saving_twice_gives_the_same_bytes(tmp_path):
    import matplotlib.pyplot as plt

    out = []
    for name in ("a", "b"):
        fig, ax = plt.subplots(figsize=(3, 2), layout="constrained")
        ax.plot([0, 1, 2], [1, 0, 2], label="a curve")
        ax.legend()
        paths = [tmp_path / f"{name}.pdf", tmp_path / f"{name}.png"]
        figure_style.save(fig, paths, dpi=40)
        out.append([p.read_bytes() for p in paths])
    assert out[0] == out[1]  # no creation date, no version string
    assert out[0][0][:5] == b"%PDF-" and out[0][1][:4] == b"\x89PNG"
    assert b"sdconsensus" in out[0][0]  # the fixed producer
    assert not list(tmp_path.glob(".*"))  # no temporary file left
    # an upper-case suffix gets the same fixed metadata
    upper = []
    for name in ("c", "d"):
        fig, ax = plt.subplots(figsize=(3, 2), layout="constrained")
        ax.plot([0, 1, 2], [1, 0, 2])
        figure_style.save(fig, [tmp_path / f"{name}.PDF"], dpi=40)
        upper.append((tmp_path / f"{name}.PDF").read_bytes())
    assert upper[0] == upper[1] and b"sdconsensus" in upper[0]


def test_a_legend_fits_at_the_resolution_the_png_is_saved_at():
    """Small text is hinted wider, relative to the canvas, at 150 dpi than at 100: a legend
    row that fits the figure at its own 100 dpi is cut off in a 150 dpi PNG unless the
    legend is fitted at the wider of the two."""
    import matplotlib.pyplot as plt

    labels = ["empirical rate (one run)", "slowest asynchronous schedule found",
              "synchronous exact bound", "synchronous best valid certificate",
              "asynchronous certificate"]
    cols = {}
    try:
        for dpi in (100, 150):
            figure_style.apply_style({"dpi": dpi})
            fig, ax = plt.subplots(figsize=(6.4, 4), dpi=100, layout="constrained")
            handles = [ax.plot([0, 1], label=lab)[0] for lab in labels]
            leg = figure_style.fitting_legend(fig, handles, labels, 3)
            assert fig.dpi == 100  # left as it was
            fig.set_dpi(dpi)
            width = leg.get_window_extent(fig.canvas.get_renderer()).width
            assert width <= fig.bbox.width
            cols[dpi] = leg._ncols
            plt.close(fig)
    finally:
        figure_style.apply_style(None)
    assert cols == {100: 3, 150: 2}


def test_style_and_layout_helpers():
    import matplotlib.pyplot as plt

    s = figure_style.apply_style({"font_size": 7})
    assert s == dict(figure_style.STYLE, font_size=7) and plt.rcParams["font.size"] == 7
    figure_style.apply_style(None)
    assert figure_style.rows_height(s, 1) == s["height"]
    assert figure_style.rows_height(s, 5) == pytest.approx(2.5 * s["height"])
    assert figure_style.lower_ylim([0.1, 0.3], [np.nan]) == 0.0
    assert figure_style.lower_ylim([0.1, -1.0]) == pytest.approx(-1.08)
    assert figure_style.present_variants(["self_sampled", "full", "full"]) == [
        "full", "self_sampled"]
    colours = figure_style.agent_colors(12)
    assert len(colours) == 12 and len(set(colours)) == 12
    assert len(set(figure_style.agent_colors(6))) == 6
