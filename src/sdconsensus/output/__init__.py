"""What a reader sees: the result tables, the figures and the article.

- :mod:`~sdconsensus.output.tables`: the result tables' columns and rows, written as CSV,
  Markdown and LaTeX, and their comparison with stored expectations.
- :mod:`~sdconsensus.output.figure_style`: the figures' style, saving with fixed
  metadata, the layout checks and the shared legends.
- :mod:`~sdconsensus.output.figures`: the paper's state figures, the graph, the curves,
  the brackets and the sweeps.
- :mod:`~sdconsensus.output.evidence_figures`: the simulated decay, β of the consensus
  mode, the protocols side by side, the gain design and the asynchronous exchange.
- :mod:`~sdconsensus.output.latex`: how the article typesets numbers, text, variants and
  tables.
- :mod:`~sdconsensus.output.article`: the article's generated macros and tables.
- :mod:`~sdconsensus.output.extensions`: its generated section beyond the original, whose
  prose is in ``templates/*.tex``.
- :mod:`~sdconsensus.output.article_checks`: the PDF build and the checks of the log, the
  source and the PDF's text.

Nothing is imported here: callers import the module they need, so that matplotlib is
loaded only by the jobs that draw.
"""
