"""How a family's variables become one vector (sdconsensus.engine.layout): the layout's
round trip, batches whose ``.T`` transposes each matrix, and the PSD triangle's vector form,
whose inner product is the trace inner product."""

import numpy as np

from sdconsensus import engine


def test_layout_round_trip(rng):
    lay = engine.Layout([("P", "sym", 3), ("Q", "mat", (2, 3)), ("e", "vec", 4)])
    assert lay.size == 6 + 6 + 4
    x = rng.normal(size=lay.size)
    V = lay.unpack(x)
    np.testing.assert_array_equal(V["P"], V["P"].T)
    assert V["Q"].shape == (2, 3) and V["e"].shape == (4,)
    batch = lay.unpack(np.vstack([x, 2 * x]))
    np.testing.assert_allclose(batch["P"][1], 2 * V["P"])
    np.testing.assert_allclose(batch["Q"].T[0], V["Q"].T)  # Batch transposes each matrix


def test_svec_index_is_clarabels_scaled_upper_triangle(rng):
    cols, rows, w = engine.svec_index(2)
    # the upper triangle of a 2 × 2 matrix column by column: (0,0), (0,1), (1,1)
    assert list(zip(cols.tolist(), rows.tolist(), strict=True)) == [(0, 0), (0, 1), (1, 1)]
    np.testing.assert_allclose(w, [1.0, np.sqrt(2.0), 1.0])
    n = 5
    cols, rows, w = engine.svec_index(n)
    assert cols.size == n * (n + 1) // 2 and np.all(cols <= rows)
    X, Y = (rng.normal(size=(n, n)) for _ in range(2))
    X, Y = X + X.T, Y + Y.T
    # the vector form's inner product is trace(XY)
    assert np.isclose((w * X[cols, rows]) @ (w * Y[cols, rows]), np.trace(X @ Y), rtol=1e-12)


def test_batch_transposes_each_matrix():
    stack = np.arange(12.0).reshape(3, 2, 2).view(engine.Batch)
    assert stack.T.shape == (3, 2, 2)
    np.testing.assert_array_equal(np.asarray(stack.T)[1], np.asarray(stack)[1].T)
