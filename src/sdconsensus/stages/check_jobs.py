"""Stage ``check``: the reproduced bounds against the stored expectations."""

from __future__ import annotations

from sdconsensus import io
from sdconsensus.output import tables
from sdconsensus.stages import log


def check(*, certificates, modes, expected_certificates, expected_modes, report, atol):
    import pandas as pd

    ok, lines, own = True, [], 0
    for got, exp, key in ((certificates, expected_certificates, tables.KEY),
                          (modes, expected_modes, tables.KEY + ["lambda"])):
        expected = pd.read_csv(exp)
        if "atol" in expected:
            own += int(expected["atol"].notna().sum())
        good, found = tables.check_expected(pd.read_csv(got), expected, atol, key)
        ok &= good
        lines += [f"{got}: {line}" for line in found]
    for line in lines:
        log.info(line)
    if not ok:
        bad = [line for line in lines if "FAIL" in line or "MISSING" in line]
        raise RuntimeError(f"reproduced-bounds check failed on {len(bad)} of {len(lines)} "
                           f"rows, first: {bad[0]}")
    mine = f" ({own} of them within their own atol)" if own else ""
    io.write_text(report, "\n".join(lines) + f"\nall {len(lines)} expected rows reproduced "
                  f"within atol={atol}{mine}\n")
