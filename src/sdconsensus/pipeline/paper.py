"""Stage ``paper``: the replication report's generated parts and its PDF."""

from __future__ import annotations

import os

from .. import io, report
from . import log


def paper(*, tex, graph_json, certificates, modes, decay, consensus, claims, brackets, figures,
          pdf, macros, generated, latex_log):
    import pandas as pd

    certs, mds = pd.read_csv(certificates), pd.read_csv(modes)
    dec, cons, clm = pd.read_csv(decay), pd.read_csv(consensus), pd.read_csv(claims)
    br = pd.read_csv(brackets, dtype={"worst_sequence": str})
    io.write_text(macros, report.macros(certs, mds, dec, cons,
                                        io.read_json(graph_json)["eigenvalues"], br))
    parts = report.report_tables(certs, mds, cons, clm)
    by_name = {os.path.basename(p): p for p in generated}
    for name, text in parts.items():
        io.write_text(by_name[f"{name}_report.tex"], text)
    out = report.build_pdf(tex, dict({"macros.tex": macros}, **by_name),
                           os.path.dirname(figures[0]), pdf, latex_log)
    log.info("latexmk finished\n%s", out[-2000:])
