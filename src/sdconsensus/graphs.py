"""Communication graphs: construction by name, validation and spectrum.

A graph is given by a *spec* string:

``paper``
    the 6-agent graph of the paper's example;
``ring:N``, ``path:N``, ``star:N``, ``complete:N``
    the usual families on ``N`` nodes (``star:N`` is one hub and ``N − 1`` leaves);
``grid:RxC``
    an ``R × C`` grid;
``file:PATH``
    an adjacency matrix in a CSV file of 0/1 entries (no header);
``erdos_renyi:N:P:SEED``, ``geometric:N:R:SEED``, ``barabasi_albert:N:M:SEED``,
``watts_strogatz:N:K:P:SEED``
    seeded random graphs from networkx (G(N, P); random geometric with radius R in
    the unit square; preferential attachment with M edges per new node; ring of
    N nodes with K neighbours rewired with probability P).  The seed is part of
    the name, so a spec always names the same graph.

Every graph must be undirected (symmetric adjacency), without self-loops or
isolated nodes, and connected; anything else raises :class:`GraphError` with a
one-line message naming the problem.
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib
import re
from importlib import resources

import numpy as np

__all__ = ["GraphError", "Graph", "Spectrum", "from_spec", "slug", "paper_adjacency",
           "validate_adjacency", "spectrum", "weighted_adjacency"]


class GraphError(ValueError):
    """An adjacency matrix or graph spec that cannot be used."""


@dataclasses.dataclass(frozen=True)
class Graph:
    """A validated undirected graph.

    Attributes
    ----------
    name : str
        The spec it was built from.
    adjacency : ndarray of float, shape (n, n)
        Symmetric 0/1 matrix with zero diagonal.
    """

    name: str
    adjacency: np.ndarray

    @property
    def n(self) -> int:
        return self.adjacency.shape[0]

    @property
    def degrees(self) -> np.ndarray:
        return self.adjacency.sum(axis=1)


@dataclasses.dataclass(frozen=True)
class Spectrum:
    """Eigen-decomposition of ``W = Δ⁻¹ A_d``.

    Attributes
    ----------
    eigenvalues : ndarray, shape (n,)
        ``λ_1 = 1 > λ_2 ≥ … ≥ λ_n ≥ −1``, sorted descending.
    T : ndarray, shape (n, n)
        Right eigenvectors of ``W`` as columns (``W T = T diag(λ)``), ``T = Δ^{-1/2} U``.
    pi : ndarray, shape (n,)
        Left eigenvector of λ_1 normalised to sum 1: ``π = δ / Σδ``.
    """

    eigenvalues: np.ndarray
    T: np.ndarray
    pi: np.ndarray


@functools.lru_cache(maxsize=1)
def paper_adjacency() -> np.ndarray:
    """Adjacency of the paper's 6-agent example (from the packaged facts file)."""
    import yaml

    text = resources.files("sdconsensus").joinpath("data/paper_facts.yaml").read_text()
    adj = np.array(yaml.safe_load(text)["example"]["adjacency"], dtype=float)
    adj.setflags(write=False)
    return adj


def slug(spec: str) -> str:
    """File-system-safe identifier of a graph spec (``ring:8`` → ``ring-8``).

    ``file:PATH`` becomes ``file-STEM``; a decimal point becomes ``p``
    (``erdos_renyi:50:0.1:3`` → ``erdos_renyi-50-0p1-3``).
    """
    spec = spec.strip()
    if spec.startswith("file:"):
        return "file-" + re.sub(r"[^A-Za-z0-9_]+", "_", pathlib.Path(spec[5:]).stem)
    return re.sub(r"[^A-Za-z0-9_x]+", "-", spec.replace(".", "p"))


def _count(spec: str, arg: str, minimum: int) -> int:
    if not re.fullmatch(r"\d+", arg):
        raise GraphError(f"graph {spec!r}: size {arg!r} is not a whole number")
    n = int(arg)
    if n < minimum:
        raise GraphError(f"graph {spec!r}: needs at least {minimum} nodes, got {n}")
    return n


def _nx():
    import networkx  # imported only to build a random family

    return networkx


RANDOM_FAMILIES = {
    # name: (argument kinds after N, networkx builder)
    "erdos_renyi": ("f", lambda n, a, seed: _nx().gnp_random_graph(n, a[0], seed=seed)),
    "geometric": ("f", lambda n, a, seed: _nx().random_geometric_graph(n, a[0], seed=seed)),
    "barabasi_albert": ("i", lambda n, a, seed: _nx().barabasi_albert_graph(n, a[0], seed=seed)),
    "watts_strogatz": ("if", lambda n, a, seed: _nx().watts_strogatz_graph(n, a[0], a[1],
                                                                          seed=seed)),
}


def family(spec: str) -> str:
    """The family part of a spec (``ring:8`` → ``ring``)."""
    return spec.strip().partition(":")[0]


def _random_graph(spec):
    """Sparse adjacency of a seeded random family member."""
    import networkx as nx

    fam, *parts = spec.split(":")
    kinds, build = RANDOM_FAMILIES[fam]
    if len(parts) != len(kinds) + 2:
        names = {"erdos_renyi": "N:P:SEED", "geometric": "N:R:SEED",
                 "barabasi_albert": "N:M:SEED", "watts_strogatz": "N:K:P:SEED"}[fam]
        raise GraphError(f"graph {spec!r}: expected {fam}:{names}")
    n = _count(spec, parts[0], 2)
    args = []
    for kind, text in zip(kinds, parts[1:-1], strict=True):
        try:
            args.append(int(text) if kind == "i" else float(text))
        except ValueError:
            raise GraphError(f"graph {spec!r}: {text!r} is not a "
                             f"{'whole number' if kind == 'i' else 'number'}") from None
    if not re.fullmatch(r"\d+", parts[-1]):
        raise GraphError(f"graph {spec!r}: seed {parts[-1]!r} is not a whole number")
    seed = int(parts[-1])
    if fam in ("erdos_renyi", "watts_strogatz") and not 0 <= args[-1] <= 1:
        raise GraphError(f"graph {spec!r}: probability {args[-1]} is not in [0, 1]")
    if fam == "geometric" and not args[0] > 0:
        raise GraphError(f"graph {spec!r}: radius must be > 0")
    if fam == "barabasi_albert" and not 1 <= args[0] < n:
        raise GraphError(f"graph {spec!r}: M must satisfy 1 <= M < N")
    if fam == "watts_strogatz" and not (2 <= args[0] < n):
        raise GraphError(f"graph {spec!r}: K must satisfy 2 <= K < N")
    G = build(n, args, seed)
    return nx.to_scipy_sparse_array(G, nodelist=range(n), format="csr", dtype=float)


def _family(spec: str) -> np.ndarray:
    fam, _, arg = spec.partition(":")
    if fam in RANDOM_FAMILIES:
        return _random_graph(spec).toarray()
    if fam == "paper" and not arg:
        return np.array(paper_adjacency())
    if not arg:
        raise GraphError(f"graph {spec!r}: unknown name (expected paper, ring:N, path:N, "
                         "star:N, complete:N, grid:RxC or file:PATH)")
    if fam == "file":
        return read_adjacency_csv(arg)
    if fam == "grid":
        m = re.fullmatch(r"(\d+)x(\d+)", arg)
        if not m:
            raise GraphError(f"graph {spec!r}: grid size must be RxC, e.g. grid:3x4")
        r, c = int(m.group(1)), int(m.group(2))
        if r * c < 2 or r < 1 or c < 1:
            raise GraphError(f"graph {spec!r}: a grid needs at least 2 nodes")
        return _grid(r, c)
    minimum = {"ring": 3, "path": 2, "star": 2, "complete": 2}
    if fam not in minimum:
        raise GraphError(f"graph {spec!r}: unknown family {fam!r} (expected ring, path, "
                         "star, complete, grid, file, " + ", ".join(RANDOM_FAMILIES) + ")")
    n = _count(spec, arg, minimum[fam])
    adj = np.zeros((n, n))
    if fam == "ring":
        i = np.arange(n)
        adj[i, (i + 1) % n] = 1
    elif fam == "path":
        i = np.arange(n - 1)
        adj[i, i + 1] = 1
    elif fam == "star":
        adj[0, 1:] = 1
    else:
        adj[:] = 1
        np.fill_diagonal(adj, 0)
    return np.maximum(adj, adj.T)


def _grid(r: int, c: int) -> np.ndarray:
    n = r * c
    adj = np.zeros((n, n))
    for i in range(r):
        for j in range(c):
            k = i * c + j
            if j + 1 < c:
                adj[k, k + 1] = 1
            if i + 1 < r:
                adj[k, k + c] = 1
    return np.maximum(adj, adj.T)


def read_adjacency_csv(path) -> np.ndarray:
    """Read a 0/1 adjacency matrix from a CSV file (comma-separated, no header)."""
    p = pathlib.Path(path)
    if not p.is_file():
        raise GraphError(f"adjacency file {str(path)!r} does not exist")
    try:
        adj = np.loadtxt(p, delimiter=",", ndmin=2)
    except ValueError as exc:
        raise GraphError(f"adjacency file {str(path)!r} is not a numeric CSV: "
                         f"{str(exc).splitlines()[0]}") from None
    return adj


def validate_adjacency(adj, name: str = "graph") -> np.ndarray:
    """Check that ``adj`` is a usable undirected connected graph; return it as float.

    Raises
    ------
    GraphError
        Not square, entries other than 0/1, not symmetric, self-loops, an isolated
        node, or more than one connected component.
    """
    a = np.asarray(adj, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise GraphError(f"{name}: adjacency must be a square matrix, got shape {a.shape}")
    if a.shape[0] < 2:
        raise GraphError(f"{name}: needs at least 2 nodes, got {a.shape[0]}")
    if not np.all(np.isin(a, (0.0, 1.0))):
        raise GraphError(f"{name}: adjacency entries must be 0 or 1")
    if np.any(np.diag(a) != 0):
        i = int(np.flatnonzero(np.diag(a))[0])
        raise GraphError(f"{name}: self-loop at node {i}")
    if not np.array_equal(a, a.T):
        i, j = (int(k) for k in np.argwhere(a != a.T)[0])
        raise GraphError(f"{name}: adjacency is not symmetric (entry {i},{j} differs from {j},{i})")
    deg = a.sum(axis=1)
    if np.any(deg == 0):
        raise GraphError(f"{name}: node {int(np.flatnonzero(deg == 0)[0])} is isolated")
    ncomp = _components(a)
    if ncomp > 1:
        raise GraphError(f"{name}: graph is disconnected ({ncomp} components)")
    return a


def sparse_from_spec(spec: str):
    """Validated sparse (CSR) adjacency of ``spec``; random families never go dense."""
    from scipy import sparse
    from scipy.sparse.csgraph import connected_components

    spec = spec.strip() if isinstance(spec, str) else spec
    if family(spec) not in RANDOM_FAMILIES:
        return sparse.csr_matrix(from_spec(spec).adjacency)
    name = f"graph {spec!r}"
    a = _random_graph(spec)
    if a.diagonal().any():
        raise GraphError(f"{name}: self-loop")
    if (a != a.T).nnz:
        raise GraphError(f"{name}: adjacency is not symmetric")
    deg = np.asarray(a.sum(axis=1)).ravel()
    if np.any(deg == 0):
        raise GraphError(f"{name}: node {int(np.flatnonzero(deg == 0)[0])} is isolated "
                         "(try another seed or a denser graph)")
    ncomp = int(connected_components(a, directed=False)[0])
    if ncomp > 1:
        raise GraphError(f"{name}: graph is disconnected ({ncomp} components; try another "
                         "seed or a denser graph)")
    return a


def _components(a: np.ndarray) -> int:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    return int(connected_components(csr_matrix(a), directed=False)[0])


def from_spec(spec: str) -> Graph:
    """Build and validate the graph named by ``spec`` (see module docstring)."""
    if not isinstance(spec, str) or not spec.strip():
        raise GraphError(f"graph spec must be a non-empty string, got {spec!r}")
    spec = spec.strip()
    adj = validate_adjacency(_family(spec), name=f"graph {spec!r}")
    adj.setflags(write=False)
    return Graph(spec, adj)


def weighted_adjacency(adj) -> np.ndarray:
    """``W = Δ⁻¹ A_d`` (rows sum to one)."""
    a = np.asarray(adj, dtype=float)
    return a / a.sum(axis=1, keepdims=True)


def spectrum(adj) -> Spectrum:
    """Eigenvalues and eigenvectors of ``W = Δ⁻¹ A_d`` via its symmetric similarity.

    ``W = Δ^{-1/2} N Δ^{1/2}`` with ``N = Δ^{-1/2} A_d Δ^{-1/2}`` symmetric, so the
    eigenvalues are real and computed with :func:`numpy.linalg.eigh` on ``N``.
    """
    a = np.asarray(adj, dtype=float)
    d = a.sum(axis=1)
    s = 1.0 / np.sqrt(d)
    N = s[:, None] * a * s[None, :]
    lam, U = np.linalg.eigh(0.5 * (N + N.T))
    order = np.argsort(lam)[::-1]
    lam, U = lam[order], U[:, order]
    # λ_1 = 1 exactly (W 1 = 1); pin it so round-off cannot make it look like a mode
    lam[0] = 1.0
    lam = np.clip(lam, -1.0, 1.0)
    # exact zeros (common by symmetry) print and deduplicate as 0, not as ±1e-17
    lam[np.abs(lam) < 1e-13] = 0.0
    T = s[:, None] * U
    return Spectrum(lam, T, d / d.sum())


def record(spec: str) -> dict:
    """JSON-ready description of a graph: adjacency, degrees, W, spectrum, π."""
    g = from_spec(spec)
    sp = spectrum(g.adjacency)
    return {"name": spec, "slug": slug(spec), "n": g.n,
            "edges": int(g.adjacency.sum() // 2),
            "adjacency": g.adjacency.astype(int).tolist(),
            "degrees": g.degrees.astype(int).tolist(),
            "W": weighted_adjacency(g.adjacency).tolist(),
            "eigenvalues": sp.eigenvalues.tolist(), "pi": sp.pi.tolist()}
