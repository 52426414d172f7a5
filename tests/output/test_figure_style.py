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


def test_the_check_reads_the_raster_draw_at_its_resolution(tmp_path, monkeypatch):
    """With a PNG among the paths, the check reads the PNG's draw (no draw of its own) at
    the PNG's resolution: a cut-off legend still warns, and a figure whose y label sits
    at the canvas edge, placed by that draw in its own pixels, does not."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    draws = []
    real = Figure.draw_without_rendering
    monkeypatch.setattr(Figure, "draw_without_rendering",
                        lambda self: draws.append(1) or real(self))
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1], label="a label far too long for this small canvas to hold")
    ax.legend(loc="upper left", bbox_to_anchor=(0.5, 1.0))
    with pytest.warns(figure_style.FigureLayoutWarning, match="legend lies outside"):
        figure_style.save(fig, [tmp_path / "a.pdf", tmp_path / "a.png"], dpi=150)
    assert not draws and (tmp_path / "a.pdf").stat().st_size and (tmp_path / "a.png").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for dpi in (40, 150, 300):
            fig, ax = plt.subplots(figsize=(3, 2.5), layout="constrained")
            ax.plot([0, 1], [0.1, 0.3])
            ax.set_ylabel(figure_style.RATE_LABEL)
            ax.set_xlabel("x (s)")
            figure_style.save(fig, [tmp_path / "b.pdf", tmp_path / "b.png"], dpi=dpi)
    assert not draws
    figure_style.save(plt.subplots()[0], [tmp_path / "c.pdf"])  # no raster: its own draw
    assert draws == [1]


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
