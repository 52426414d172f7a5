import numpy as np
import pytest

from sdconsensus import families, graphs
from sdconsensus.analysis import sweeps
from sdconsensus.modes import system_matrices
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate

DEFAULTS = {"graphs": ["paper"], "kp": [1.0], "kd": [2.0], "tau_bar": [1.0],
            "variants": ["full", "position"], "methods": ["derived"]}


def test_chunk_names_are_stable_when_a_value_is_added():
    a = sweeps.chunks("s", sweeps.resolve({"tau_bar": [0.5, 1.0]}, DEFAULTS))
    b = sweeps.chunks("s", sweeps.resolve({"tau_bar": [0.5, 1.0, 1.5]}, DEFAULTS))
    assert set(a) < set(b) and len(b) - len(a) == 2  # one per variant
    for name in a:
        assert a[name] == b[name]
    assert all("/" not in n and ":" not in n for n in b)


def test_figure_kinds():
    assert sweeps.figure_kinds(sweeps.resolve({"tau_bar": [0.5, 1.0]}, DEFAULTS)) == ["tau"]
    assert sweeps.figure_kinds(sweeps.resolve({"kp": [1, 2], "kd": [1, 2]}, DEFAULTS)) == ["gains"]
    sizes = sweeps.resolve({"graphs": ["ring:5", "ring:7"]}, DEFAULTS)
    assert sweeps.figure_kinds(sizes) == ["size"]


def test_run_chunk_matches_direct_certification():
    chunk = sweeps.chunks("s", sweeps.resolve({"kd": [1.5, 2.0]}, DEFAULTS))
    name = next(n for n in chunk if "__full__" in n)
    rows = sweeps.run_chunk(chunk[name])
    assert [r["kd"] for r in rows] == [1.5, 2.0]
    lams = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues[1:]
    for r in rows:
        A, B = system_matrices(1.0, r["kd"], "full")
        cert = families.make("derived", A, B, 1.0)
        direct = min(cert.max_alpha(lam).alpha for lam in lams)
        assert r["alpha"] == pytest.approx(direct, abs=2e-4)
        assert r["consistent"] and r["valid"] and r["certified_by"] == "modes" and r["modes"] == 5


def test_large_graph_uses_the_spectrum_enclosure():
    spec = "erdos_renyi:200:0.05:2"
    n, lams, interval = sweeps.graph_modes(spec)
    assert n == 200 and interval is not None
    ev = graphs.spectrum(graphs.from_spec(spec).adjacency).eigenvalues[1:]
    assert interval[0] <= ev.min() + 1e-9 and ev.max() <= interval[1] + 1e-9
    chunk = {"sweep": "s", "graph": spec, "variant": "full", "method": "derived",
             "tau_bar": 1.0, "kp": 1.0, "kd": [2.0]}
    row = sweeps.run_chunk(chunk)[0]
    assert row["certified_by"] == "interval" and row["alpha"] > 0.1 and row["consistent"]


@pytest.mark.parametrize("spec,n", [("erdos_renyi:60:0.15:4", 60), ("geometric:80:0.25:1", 80),
                                    ("barabasi_albert:50:2:3", 50),
                                    ("watts_strogatz:40:4:0.2:5", 40)])
def test_random_families_are_seeded(spec, n):
    a = graphs.sparse_from_spec(spec)
    b = graphs.sparse_from_spec(spec)
    assert a.shape == (n, n) and (a != b).nnz == 0
    assert np.array_equal(graphs.from_spec(spec).adjacency, a.toarray())
    other = spec.rsplit(":", 1)[0] + ":99"
    assert (graphs.sparse_from_spec(other) != a).nnz > 0


@pytest.mark.parametrize("spec,match", [("erdos_renyi:50:0.01:1", "isolated|disconnected"),
                                        ("erdos_renyi:50:1.5:1", "probability"),
                                        ("barabasi_albert:10:10:1", "M must"),
                                        ("watts_strogatz:10:4:1", "expected"),
                                        ("geometric:10:x:1", "not a number")])
def test_bad_random_specs(spec, match):
    with pytest.raises(graphs.GraphError, match=match):
        graphs.sparse_from_spec(spec)


def test_final_only_simulation_matches_dense(rng):
    adj = graphs.sparse_from_spec("watts_strogatz:300:6:0.1:1")
    x0, v0 = initial_conditions(rng, 300)
    h = sampling_intervals(rng, 1.0, 30.0)
    full = simulate(adj, 1.0, 2.0, "full", x0, v0, h, dense=1)
    final = simulate(adj, 1.0, 2.0, "full", x0, v0, h, store="final")
    np.testing.assert_allclose(final.x[-1], full.x[-1], atol=1e-12)
    np.testing.assert_allclose(final.v[-1], full.v[-1], atol=1e-12)
    assert final.x.shape == (2, 300)
