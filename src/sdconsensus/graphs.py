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
    if not re.fullmatch(r"[0-9]+", arg):  # ASCII digits only: int() reads ٣ as 3
        raise GraphError(f"graph {spec!r}: size {arg!r} is not a whole number")
    n = int(arg)
    if n < minimum:
        raise GraphError(f"graph {spec!r}: needs at least {minimum} nodes, got {n}")
    from sdconsensus.domains import DOMAINS

    if n > DOMAINS["graph_nodes"].hi:
        raise GraphError(f"graph {spec!r}: {n:,} nodes is over the limit of "
                         f"{DOMAINS['graph_nodes'].hi:,.0f} agents")
    return n


#: the graph families, as the command line's help and the errors list them
SPEC_HELP = ("paper, ring:N, path:N, star:N, complete:N, grid:RxC, file:PATH, "
             "erdos_renyi:N:P:SEED, geometric:N:R:SEED, barabasi_albert:N:M:SEED, "
             "watts_strogatz:N:K:P:SEED")


def estimated_size(spec: str):
    """``(nodes, expected edges)`` of a spec without building it (for the budgets)."""
    spec = spec.strip()
    fam, _, arg = spec.partition(":")
    if fam == "paper" and not arg:
        return 6, 8
    if fam == "file":
        return 0, 0  # a file's size is what it is: read, then checked
    if fam == "grid":
        m = re.fullmatch(r"([0-9]+)x([0-9]+)", arg)
        if not m:
            return 0, 0
        r, c = int(m.group(1)), int(m.group(2))
        return r * c, 2 * r * c
    parts = arg.split(":")
    if not parts or not re.fullmatch(r"[0-9]+", parts[0]):
        return 0, 0
    n = int(parts[0])
    try:
        nums = [float(x) for x in parts[1:-1]]
    except ValueError:
        return n, 0
    if not all(np.isfinite(nums)):
        return n, 0  # refused by the parser, with its own message
    edges = {"ring": n, "path": n, "star": n, "complete": n * (n - 1) / 2}.get(fam)
    if edges is None and nums:
        x = nums[0]
        edges = {"erdos_renyi": n * (n - 1) / 2 * x, "geometric": n * n * np.pi * x * x / 2,
                 "barabasi_albert": n * x, "watts_strogatz": n * x / 2}.get(fam, 0)
    return n, edges or 0


def check_budget(spec: str, dense: bool):
    """Refuse, in one line, a graph whose construction would exceed the memory budget.

    A dense graph holds a few ``n × n`` matrices (adjacency, W, eigenvectors); a sparse
    one from networkx costs a few hundred bytes per edge.
    """
    from sdconsensus.domains import DENSE_LIMIT, DOMAINS, DomainError, check_memory

    n, edges = estimated_size(spec)
    if n > DOMAINS["graph_nodes"].hi:
        raise GraphError(f"graph {spec!r}: {n:,} nodes is over the limit of "
                         f"{DOMAINS['graph_nodes'].hi:,.0f} agents")
    try:
        if dense:
            check_memory(4 * 8.0 * n * n, f"graph {spec!r} ({n:,} nodes, dense)",
                         f"graphs over {DENSE_LIMIT} nodes are handled sparsely by sweeps")
        check_memory(400.0 * edges + 200.0 * n, f"graph {spec!r} (about {edges:,.0f} edges)",
                     "use a smaller or sparser graph")
        if family(spec) == "erdos_renyi":
            # networkx draws one coin per pair of nodes, at about 2e7 pairs a second
            seconds = n * (n - 1) / 2 / 2e7
            if seconds > BUILD_SECONDS:
                raise DomainError(f"graph {spec!r}: drawing its {n * (n - 1) / 2:.3g} pairs "
                                  f"would take about {seconds:.3g} s, over {BUILD_SECONDS:g} s; "
                                  "geometric, watts_strogatz and barabasi_albert build in "
                                  "time linear in N")
    except DomainError as exc:
        raise GraphError(str(exc)) from None


#: seconds a random graph's construction may take before it is refused
BUILD_SECONDS = 120.0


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

    fam, n, args, seed = _parse_random(spec)
    G = RANDOM_FAMILIES[fam][1](n, args, seed)
    return nx.to_scipy_sparse_array(G, nodelist=range(n), format="csr", dtype=float)


def _parse_random(spec):
    """``(family, N, arguments, seed)`` of a random family's spec, checked."""
    fam, *parts = spec.split(":")
    kinds = RANDOM_FAMILIES[fam][0]
    if len(parts) != len(kinds) + 2:
        names = {"erdos_renyi": "N:P:SEED", "geometric": "N:R:SEED",
                 "barabasi_albert": "N:M:SEED", "watts_strogatz": "N:K:P:SEED"}[fam]
        raise GraphError(f"graph {spec!r}: expected {fam}:{names}")
    n = _count(spec, parts[0], 2)
    args = []
    for kind, text in zip(kinds, parts[1:-1], strict=True):
        try:
            if not re.fullmatch(r"[0-9.eE+-]+", text):  # ASCII only, and no inf or nan
                raise ValueError(text)
            args.append(int(text) if kind == "i" else float(text))
        except ValueError:
            raise GraphError(f"graph {spec!r}: {text!r} is not a "
                             f"{'whole number' if kind == 'i' else 'number'}") from None
    if not re.fullmatch(r"[0-9]+", parts[-1]):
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
    return fam, n, args, seed


def check_spec(spec: str) -> str:
    """Check a spec without building a large graph: syntax, size limit and budget.

    A graph up to :data:`domains.DENSE_LIMIT` nodes is built and validated (connected,
    symmetric); a larger one is parsed and budgeted only, so that validating a
    configuration never waits for a big graph (its job builds and validates it).
    Returns the stripped spec.
    """
    from sdconsensus.domains import DENSE_LIMIT

    spec = _checked_spec(spec)
    check_budget(spec, dense=False)
    n, _ = estimated_size(spec)
    fam, _, arg = spec.partition(":")
    if n <= DENSE_LIMIT:
        sparse_from_spec(spec)
    elif fam in RANDOM_FAMILIES:
        _parse_random(spec)
    elif fam in ("ring", "path", "star", "complete"):
        _count(spec, arg, 2)
    return spec


def _family(spec: str) -> np.ndarray:
    fam, _, arg = spec.partition(":")
    if fam in RANDOM_FAMILIES:
        return _random_graph(spec).toarray()
    if fam == "paper" and not arg:
        return np.array(paper_adjacency())
    if not arg:
        raise GraphError(f"graph {spec!r}: unknown name (expected {SPEC_HELP})")
    if fam == "file":
        return read_adjacency_csv(arg)
    if fam == "grid":
        m = re.fullmatch(r"([0-9]+)x([0-9]+)", arg)
        if not m:
            raise GraphError(f"graph {spec!r}: grid size must be RxC, e.g. grid:3x4")
        r, c = int(m.group(1)), int(m.group(2))
        if r * c < 2 or r < 1 or c < 1:
            raise GraphError(f"graph {spec!r}: a grid needs at least 2 nodes")
        return _grid(r, c)
    minimum = {"ring": 3, "path": 2, "star": 2, "complete": 2}
    if fam not in minimum:
        raise GraphError(f"graph {spec!r}: unknown family {fam!r} (expected {SPEC_HELP})")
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
    import warnings

    from sdconsensus.domains import DomainError, check_memory

    p = pathlib.Path(path)
    if not p.is_file():
        raise GraphError(f"adjacency file {str(path)!r} does not exist")
    size = p.stat().st_size
    try:
        # at least two bytes of text per entry ("0,"), eight in memory, a few copies
        check_memory(4 * 8 * size / 2, f"adjacency file {str(path)!r} ({size:,} bytes)",
                     "a graph that large is better given as a family spec")
    except DomainError as exc:
        raise GraphError(str(exc)) from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an empty file warns, then reads as (0, 1)
            adj = np.loadtxt(p, delimiter=",", ndmin=2)
    except UserWarning:
        raise GraphError(f"adjacency file {str(path)!r} holds no numbers") from None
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

    spec = _checked_spec(spec)
    check_budget(spec, dense=False)
    name = f"graph {spec!r}"
    fam = family(spec)
    if fam in RANDOM_FAMILIES:
        a = _random_graph(spec)
    elif fam in ("ring", "path", "star", "grid"):
        a = _sparse_family(spec)
    else:
        return sparse.csr_matrix(from_spec(spec).adjacency)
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


def _sparse_family(spec):
    """Sparse adjacency of ``ring:N``, ``path:N``, ``star:N`` or ``grid:RxC``."""
    from scipy import sparse

    fam, _, arg = spec.partition(":")
    if fam == "grid":
        m = re.fullmatch(r"([0-9]+)x([0-9]+)", arg)
        if not m:
            raise GraphError(f"graph {spec!r}: grid size must be RxC, e.g. grid:3x4")
        r, c = int(m.group(1)), int(m.group(2))
        if r * c < 2:
            raise GraphError(f"graph {spec!r}: a grid needs at least 2 nodes")
        idx = np.arange(r * c).reshape(r, c)
        i = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
        j = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
        n = r * c
    else:
        n = _count(spec, arg, {"ring": 3, "path": 2, "star": 2}[fam])
        k = np.arange(n)
        if fam == "ring":
            i, j = k, (k + 1) % n
        elif fam == "path":
            i, j = k[:-1], k[1:]
        else:
            i, j = np.zeros(n - 1, int), k[1:]
    a = sparse.coo_matrix((np.ones(i.size), (i, j)), shape=(n, n)).tocsr()
    a = ((a + a.T) > 0).astype(float)
    return sparse.csr_matrix(a)


def _components(a: np.ndarray) -> int:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    return int(connected_components(csr_matrix(a), directed=False)[0])


def _checked_spec(spec) -> str:
    if not isinstance(spec, str) or not spec.strip():
        raise GraphError(f"graph spec must be a non-empty string, got {spec!r}")
    spec = spec.strip()
    if not spec.startswith("file:") and not spec.isascii():
        raise GraphError(f"graph {spec!r}: a graph spec is written in ASCII "
                         f"(expected {SPEC_HELP})")
    return spec


def from_spec(spec: str) -> Graph:
    """Build and validate the graph named by ``spec`` (see module docstring), dense.

    A graph too large for a dense adjacency within the memory budget is refused
    (:func:`check_budget`).
    """
    spec = _checked_spec(spec)
    check_budget(spec, dense=True)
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


def known_extremes(spec: str):
    """``(λ_n, λ_2)`` of ``W = Δ⁻¹A`` in closed form, for the families that have one.

    ring:N: ``cos(2πk/N)``; path:N: ``cos(πk/(N−1))``; star:N: ``{1, 0, −1}``;
    complete:N: ``{1, −1/(N−1)}``.  ``None`` for other specs.  Exact where Lanczos
    struggles: a long ring's λ_2 = cos(2π/N) lies within 2e-8 of 1 at N = 30 000.
    """
    spec = _checked_spec(spec)
    fam, _, arg = spec.partition(":")
    if fam not in ("ring", "path", "star", "complete"):
        return None
    n = _count(spec, arg, {"ring": 3, "path": 2, "star": 2, "complete": 2}[fam])
    if fam == "ring":
        lo, hi = (-1.0 if n % 2 == 0 else -np.cos(np.pi / n)), np.cos(2 * np.pi / n)
    elif fam == "path":
        lo, hi = -1.0, np.cos(np.pi / (n - 1))
    elif fam == "star":
        lo, hi = -1.0, (0.0 if n > 2 else -1.0)
    else:
        lo = hi = -1.0 / (n - 1)
    # widened by the cosine's round-off, so that the enclosure holds the exact values
    return max(-1.0, float(lo) - 1e-15), min(1.0, float(hi) + 1e-15)

