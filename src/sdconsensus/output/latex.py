"""How the article typesets values: numbers, text, sequences, variants and tables in LaTeX.

The article's generated parts (:mod:`sdconsensus.output.article`,
:mod:`sdconsensus.output.extensions`) write every value through these functions, so that
a rate, a missing value or a minus sign looks the same everywhere.
"""

from __future__ import annotations

import math

from sdconsensus.modes import VARIANT_LABELS, variant_prose_name

#: small integers as the article's text spells them ("three intervals")
NUMBER_WORDS = {3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight",
                9: "nine", 10: "ten", 11: "eleven", 12: "twelve"}


def is_missing(x) -> bool:
    """Missing: ``None``, or NaN (how a CSV reads an empty cell)."""
    return x is None or (isinstance(x, float) and math.isnan(x))


def tex_fixed(x, digits=4) -> str:
    """A number with ``digits`` decimals as text: ``--`` when missing, a TeX minus.

    A value that rounds to zero prints as 0, not as -0.0000.
    """
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "--"
    # a negative value gets a minus sign, not a hyphen
    x = 0.0 if abs(x) < 0.5 * 10 ** -digits else x
    return f"$-${-x:.{digits}f}" if x < 0 else f"{x:.{digits}f}"


def tex_rate(x, digits) -> str:
    """A certified rate (1/s) with ``digits`` decimals, or ``not certified`` when missing."""
    return "not certified" if x is None or (isinstance(x, float) and math.isnan(x)) \
        else tex_fixed(float(x), digits)


def tex_percent(x) -> str:
    """A ratio as a whole percentage with a thin space: ``0.47`` → ``47\\,\\%``."""
    return f"{100 * x:.0f}\\,\\%"


def digits_for(tol) -> int:
    """Decimals a rate found to tolerance ``tol`` supports (1e-4 → 4)."""
    return max(1, int(math.ceil(-math.log10(float(tol)) - 1e-9)))


def tex_number(x) -> str:
    """A number as TeX math content: ``10^{-4}``, ``2.5\\times 10^{-3}``, ``400``, ``0.25``."""
    x = float(x)
    if x == 0:
        return "0"
    if x.is_integer() and abs(x) < 1e6:
        return f"{int(x)}"
    e = math.floor(math.log10(abs(x)))
    m = x / 10 ** e
    if abs(e) < 3:
        return f"{x:g}"
    if math.isclose(m, 1.0, rel_tol=1e-12):
        return f"10^{{{e}}}"
    return f"{m:g}\\times 10^{{{e}}}"


def tex_escape(text) -> str:
    """Plain text safe inside TeX (underscores, percent signs, braces, ...)."""
    out = str(text)
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("$", r"\$"),
                 ("#", r"\#"), ("_", r"\_"), ("{", r"\{"), ("}", r"\}"),
                 ("~", r"\textasciitilde{}"), ("^", r"\textasciicircum{}")):
        out = out.replace(a, b) if a != "\\" else out.replace(a, "\0")
    return out.replace("\0", r"\textbackslash{}")


def tex_sequence(text) -> str:
    """A sampling sequence ``1*3;0.001*2941`` (s) as ``1 (×3), 0.001 (×2941)``; ``0``
    (the limit of constant sampling as h → 0) as ``h → 0``."""
    if str(text) == "0":
        return r"$h\to 0$"
    items = []
    for item in str(text).split(";"):
        h, _, n = item.partition("*")
        items.append(f"{h} ($\\times${n})" if n else h)
    return ", ".join(items)


def variant_name(variant) -> str:
    """How the article's text names a protocol variant (its prose name in
    :data:`sdconsensus.modes.VARIANT_LABELS`; an unknown one TeX-escaped as it is)."""
    return variant_prose_name(variant) if variant in VARIANT_LABELS else tex_escape(variant)


def _cell(v):
    return str(v).replace("_", r"\_").replace("|", r"$|$").replace("^", r"\^{}")


def tex_table(df, columns, heads, fmt=None, spec=None, width=None) -> str:
    """A booktabs ``tabular`` (or ``tabularx`` of ``width``) of ``df[columns]``.

    Parameters
    ----------
    df : DataFrame
    columns : list of str
        The columns shown, in order.
    heads : list of str
        Their headings (TeX).
    fmt : dict, optional
        ``{column: function}`` giving a cell's TeX from its value; the other columns
        show booleans as yes/no, floats with four decimals (:func:`tex_fixed`) and
        anything else as text with underscores, bars and carets escaped.
    spec : str, optional
        The column specification (default: every column ``l``).
    width : str, optional
        The width of a ``tabularx`` (e.g. ``\\linewidth``); without it a ``tabular``.
    """
    fmt = fmt or {}
    env = "tabularx" if width else "tabular"
    head = (r"\begin{tabularx}{" + width + "}{" if width else r"\begin{tabular}{")
    lines = [head + (spec or "l" * len(columns)) + "}", r"\toprule",
             " & ".join(heads) + r" \\", r"\midrule"]
    for rec in df[columns].astype(object).to_dict("records"):
        cells = []
        for col in columns:
            v = rec[col]
            if col in fmt:
                v = fmt[col](v)
            elif isinstance(v, bool):
                v = "yes" if v else "no"
            elif isinstance(v, float):
                v = tex_fixed(v)
            else:
                v = _cell(v)
            cells.append(str(v))
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", rf"\end{{{env}}}"]
    return "\n".join(lines) + "\n"
