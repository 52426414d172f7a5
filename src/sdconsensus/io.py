"""Atomic file output: nothing half-written is ever left under a result's name."""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import tempfile

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    The temporary file keeps the final suffix (so writers that dispatch on it,
    such as matplotlib, behave) and is removed if the block raises.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        yield pathlib.Path(tmp)
        # mkstemp makes the file private (0600); results are ordinary files
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path, obj) -> None:
    """Write ``obj`` as indented, key-sorted JSON, atomically."""
    write_text(path, json.dumps(obj, indent=1, sort_keys=True) + "\n")


def write_csv(path, frame, **kwargs) -> None:
    """Write a pandas DataFrame as CSV (no index, ``\\n`` line ends), atomically."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, lineterminator="\n", **kwargs)


def write_rows(path, rows, columns=None) -> None:
    """Write a list of dicts as CSV, atomically, byte for byte as
    ``write_csv(path, pandas.DataFrame(rows, columns=columns))`` would, without pandas.

    A job that only writes its rows then starts without importing pandas (a third of a
    second).  A column is written as pandas would type it: only numbers (bools apart) with a
    float or a missing value are floats, in their shortest round-trip form (an integer
    written ``2.0``); every other value (integers, bools, text) as its ``str``; a missing
    value (``None`` or NaN) is an empty cell.

    Parameters
    ----------
    rows : sequence of dict
    columns : sequence of str, optional
        The columns in order (default: the keys in order of first appearance).
    """
    import csv
    import io as _io
    import math
    import numbers

    rows = list(rows)
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    table = [[_plain(r.get(c)) for c in columns] for r in rows]

    def missing(v):
        return v is None or (isinstance(v, float) and math.isnan(v))

    def float_column(vals):
        # pandas' float64: numbers only (bools apart), with a float or a missing value
        present = [v for v in vals if not missing(v)]
        return (bool(present)
                and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                        for v in present)
                and (len(present) < len(vals)
                     or not all(isinstance(v, numbers.Integral) for v in present)))

    floats = [float_column(col) for col in zip(*table, strict=True)]

    def cell(v, is_float):
        if missing(v):
            return ""
        return repr(float(v)) if is_float else str(v)

    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for vals in table:
        w.writerow([cell(v, f) for v, f in zip(vals, floats, strict=True)])
    write_text(path, buf.getvalue())


def _plain(v):
    """A numpy scalar as the Python number it holds; anything else unchanged."""
    item = getattr(v, "item", None)
    if item is not None and getattr(v, "shape", None) == ():
        return item()
    return v


def write_npz(path, arrays: dict) -> None:
    """Write arrays as an uncompressed ``.npz`` with fixed zip timestamps, atomically.

    :func:`numpy.savez` stamps each member with the current time; a fixed stamp
    makes equal arrays give equal bytes.
    """
    import zipfile

    import numpy as np

    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w",
                                                   compression=zipfile.ZIP_STORED) as zf:
        for name in sorted(arrays):
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asarray(arrays[name]), allow_pickle=False)


def read_json(path):
    """The JSON document at ``path``."""
    with open(path) as fh:
        return json.load(fh)


def read_records(path, text_columns=("worst_sequence", "sequence")):
    """Rows of a CSV table as dicts, ``None`` where a cell is empty.

    Columns named in ``text_columns`` stay strings (a sequence such as ``"1"`` must
    not become a number); numpy scalars become Python numbers.
    """
    import numpy as np
    import pandas as pd

    df = pd.read_csv(path, dtype={c: str for c in text_columns})
    recs = df.astype(object).where(df.notna(), None).to_dict("records")
    for r in recs:
        for k, v in r.items():
            if isinstance(v, (np.floating, np.integer, np.bool_)):
                r[k] = v.item()
    return recs


def read_npz(path) -> dict:
    """Every array of an ``.npz`` file, loaded."""
    import numpy as np

    with np.load(path) as z:
        return {k: z[k] for k in z.files}
