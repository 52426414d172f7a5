"""Atomic file output (sdconsensus.io): what is written reads back, a write leaves no
temporary file and ordinary permissions, a failed write leaves the old file as it was, and
equal arrays give equal bytes."""

import json
import os
import stat

import numpy as np
import pandas as pd
import pytest

from sdconsensus import io


def _leftovers(d):
    return sorted(p.name for p in d.iterdir() if p.name.startswith("."))


def test_writes_read_back_and_leave_no_temporary_file(tmp_path):
    io.write_text(tmp_path / "sub" / "a.txt", "one\n")  # the folder is made
    assert (tmp_path / "sub" / "a.txt").read_text() == "one\n"
    io.write_json(tmp_path / "b.json", {"z": 1, "a": [1.5, None]})
    text = (tmp_path / "b.json").read_text()
    assert text == json.dumps({"a": [1.5, None], "z": 1}, indent=1) + "\n"  # keys sorted
    assert io.read_json(tmp_path / "b.json") == {"a": [1.5, None], "z": 1}
    frame = pd.DataFrame({"x": [1.0, None], "worst_sequence": ["1", "0.5*2"], "n": [1, 2]})
    io.write_csv(tmp_path / "c.csv", frame)
    assert (tmp_path / "c.csv").read_bytes() == b"x,worst_sequence,n\n1.0,1,1\n,0.5*2,2\n"
    recs = io.read_records(tmp_path / "c.csv")
    # an empty cell is None, a sequence stays text, numbers are Python's
    assert recs == [{"x": 1.0, "worst_sequence": "1", "n": 1},
                    {"x": None, "worst_sequence": "0.5*2", "n": 2}]
    assert type(recs[0]["n"]) is int and type(recs[0]["x"]) is float
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path / "sub") == []
    # ordinary permissions (the temporary file is private until it is renamed)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(tmp_path / "c.csv").st_mode) == 0o666 & ~umask


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "table.csv"
    io.write_text(path, "old\n")
    with pytest.raises(RuntimeError, match="interrupted"), io.atomic_path(path) as tmp:
        tmp.write_text("half of the new")
        assert tmp.parent == tmp_path and tmp.suffix == ".csv" and tmp != path
        raise RuntimeError("interrupted")
    assert path.read_text() == "old\n"
    assert _leftovers(tmp_path) == []

    class Unwritable:
        def __array__(self, *a, **k):
            raise ValueError("not an array")

    with pytest.raises(ValueError, match="not an array"):
        io.write_npz(tmp_path / "a.npz", {"x": Unwritable()})
    assert not (tmp_path / "a.npz").exists() and _leftovers(tmp_path) == []


def test_equal_arrays_give_equal_bytes(tmp_path):
    arrays = {"t": np.linspace(0, 1, 5), "x": np.arange(6.0).reshape(3, 2)}
    io.write_npz(tmp_path / "a.npz", arrays)
    io.write_npz(tmp_path / "b.npz", dict(reversed(list(arrays.items()))))
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    back = io.read_npz(tmp_path / "a.npz")
    assert set(back) == {"t", "x"}
    np.testing.assert_array_equal(back["x"], arrays["x"])
    # numpy reads it as any .npz
    with np.load(tmp_path / "a.npz") as z:
        np.testing.assert_array_equal(z["t"], arrays["t"])


def _both(tmp_path, rows, columns=None):
    a, b = tmp_path / "pandas.csv", tmp_path / "rows.csv"
    io.write_csv(a, pd.DataFrame(rows, columns=columns))
    io.write_rows(b, rows, columns)
    return a.read_bytes(), b.read_bytes()


def test_rows_are_written_as_pandas_writes_them(tmp_path):
    """write_rows gives pandas' bytes without pandas: the column types pandas infers (an
    integer column with a gap written as floats, bools, text with commas and quotes,
    numpy scalars, NaN and None as empty cells, ±0, ±inf, the shortest float forms) and
    the order of the columns, given or first seen."""
    rng = np.random.default_rng(5)
    odd = [dict(a=1, b=2.5, c=None, d=True, e='x,"y"', f=np.float64(0.1), g=np.int64(3),
                h=float("nan"), i=1e-300, j=-0.0, k=float("inf"), m=np.bool_(False))
           for _ in range(3)]
    odd[1].update(a=None, c=0.2, d=None, e=None, g=None, k=-np.inf)
    rand = [dict(x=float(rng.standard_normal() * 10.0 ** rng.integers(-20, 20)),
                 y=int(rng.integers(0, 10)), z=None if rng.random() < 0.3 else rng.random(),
                 s=str(rng.random()), t=bool(rng.random() < 0.5)) for _ in range(300)]
    for rows, columns in [(odd, None), (rand, None), (rand, ["z", "x", "absent"]),
                          ([], ["a", "b"]), ([dict(a=1), dict(b=2.0)], None)]:
        want, got = _both(tmp_path, rows, columns)
        assert got == want
    # and it reads back to the same values
    back = pd.read_csv(tmp_path / "rows.csv")
    assert list(back.columns) == ["a", "b"] and back["b"].iloc[1] == 2.0
