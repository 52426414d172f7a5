"""Helpers shared by several test modules (``tests/`` is on ``sys.path`` through pyproject's
``pythonpath``, so a test module imports them as ``from helpers import ...``).

Fixtures shared by several modules are in ``tests/conftest.py``.
"""

from __future__ import annotations

import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: The standard example of aperiodic sampled-data stability analysis (used e.g. by
#: Fridman, Seuret and Richard 2004; Naghshtabrizi, Hespanha and Teel 2008; Fridman 2010;
#: Seuret 2012, Automatica 48(1):177-182): ẋ = [[0, 1], [0, -0.1]] x + [0, 0.1]ᵀ u,
#: u = -[3.75, 11.5] x(t_k), i.e. A = [[0, 1], [0, -0.1]], B_d = [[0, 0], [-0.375, -1.15]].
BENCH_A = np.array([[0.0, 1.0], [0.0, -0.1]])
BENCH_BD = np.array([[0.0, 0.0], [-0.375, -1.15]])
#: The maximal sampling intervals reported for it (as tabulated in Seuret 2012); constant
#: sampling is stable up to h = 1.729.
PUBLISHED = {"Fridman et al. 2004": 0.869, "Naghshtabrizi et al. 2008": 1.113,
             "Fridman 2010": 1.695, "Seuret 2012": 1.723, "constant sampling": 1.729}


def spy(monkeypatch, owner, name, record=lambda *args, **kw: args):
    """Wrap ``owner.name`` for the test (monkeypatched): each call still goes through,
    and ``record(*args, **kw)`` of it is appended to the returned list."""
    calls, real = [], getattr(owner, name)

    def wrapper(*args, **kw):
        calls.append(record(*args, **kw))
        return real(*args, **kw)

    monkeypatch.setattr(owner, name, wrapper)
    return calls


def run_cli(argv, capfd):
    """``(status, stdout, stderr)`` of ``sdconsensus ARGV``, run in this process.

    What a subprocess would report: the exit status (``main``'s return value, or the code of
    the ``SystemExit`` that ``--help`` and argparse errors raise) and everything written to
    the file descriptors 1 and 2 (``capfd``: C-level writes of the solvers included).  An
    exception ``main`` does not handle propagates and fails the test, as a traceback and
    exit status 1 would.
    """
    from sdconsensus.cli import main

    capfd.readouterr()
    try:
        status = main(list(argv))
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    out, err = capfd.readouterr()
    return status, out, err


def table_paths(d, stem):
    """The CSV, Markdown and LaTeX paths of a table written by a job."""
    return [str(d / f"{stem}.{ext}") for ext in ("csv", "md", "tex")]


def figure_texts(fig):
    """The legend entries, panel titles and title of a figure (what a reader is told)."""
    out = [t.get_text() for t in fig.legends[0].get_texts()] if fig.legends else []
    return out + [ax.get_title() for ax in fig.axes] + [fig._suptitle.get_text()]


def worst_log_ratio(cert, A, Bd, hs, n_theta=256):
    """max over (h, θ) of ln(V(Φ(h)u_θ)/p(θ)) + 2αh for a polar certificate: ≤ 0 means V
    shrinks by e^{−2αh}."""
    from sdconsensus.modes import interval_map

    th = np.linspace(0, np.pi, n_theta, endpoint=False)
    U = np.stack([np.cos(th), np.sin(th)], -1)
    p = cert.p(th)
    worst = -np.inf
    for chunk in np.array_split(hs, max(1, hs.size // 1000)):
        Y = np.einsum("hab,ib->hia", interval_map(A, Bd, chunk), U)
        worst = max(worst, float((np.log(cert.value(Y) / p[None])
                                  + 2 * cert.alpha * chunk[:, None]).max()))
    return worst


def is_pdf(path) -> bool:
    """Whether ``path`` holds a PDF (its magic number)."""
    return pathlib.Path(path).read_bytes()[:5] == b"%PDF-"


def is_png(path) -> bool:
    """Whether ``path`` holds a PNG image (its magic number)."""
    return pathlib.Path(path).read_bytes()[:4] == b"\x89PNG"


def agents_ivp(adj, kp, kd, variant, x0, v0, intervals):
    """The self-sampled protocol's agent equations as written, neighbour by neighbour, by
    solve_ivp: the final positions and velocities after ``intervals``."""
    from scipy.integrate import solve_ivp

    adj = np.asarray(adj, float)
    deg = adj.sum(axis=1)
    nbrs = [np.nonzero(row)[0] for row in adj]
    n = len(x0)
    y = np.concatenate([x0, v0])
    for h in intervals:
        xk, vk = y[:n].copy(), y[n:].copy()
        pos = np.array([sum(xk[j] - xk[i] for j in nbrs[i]) / deg[i] for i in range(n)])
        vel = np.array([sum(vk[j] - vk[i] for j in nbrs[i]) / deg[i] for i in range(n)])

        def f(t, z, pos=pos, vel=vel):
            damp = kd * vel if variant == "self_sampled" else -kd * z[n:]
            return np.concatenate([z[n:], kp * pos + damp])

        y = solve_ivp(f, (0.0, h), y, rtol=1e-11, atol=1e-12).y[:, -1]
    return y[:n], y[n:]


def realigning_schedule(rng, n, tau_bar, h_min, period, extra=3):
    """Per agent, broadcast instants in [0, period) starting at 0, every gap (cyclic) in
    [h_min, τ̄], so that all agents broadcast together at 0 and at ``period``: ``k`` gaps
    (``k`` from the fewest τ̄ allows to ``extra`` more, within what h_min allows)
    ``h_min + (period − k h_min) · Dirichlet``, redrawn until the longest is at most τ̄
    (equal gaps when no draw is)."""
    out = []
    lo = int(np.ceil(period / tau_bar - 1e-12))
    hi = int(np.floor(period / h_min + 1e-12)) if h_min > 0 else lo + extra
    for _ in range(n):
        k = int(rng.integers(lo, min(hi, lo + extra) + 1))
        g = np.full(k, period / k)
        for _ in range(200):
            d = h_min + (period - k * h_min) * rng.dirichlet(np.ones(k))
            if d.max() <= tau_bar:
                g = d
                break
        assert h_min - 1e-12 <= g.min() and g.max() <= tau_bar + 1e-12
        out.append(np.concatenate([[0.0], np.cumsum(g)[:-1]]))
    return out


def event_coordinates(model):
    """The clocked certificate's event coordinates: ``(y, q̂) → (e, r)`` and a right
    inverse: ``e = C y``, ``r = q̂ − (I ⊗ bᵀ) y``."""
    n = model.n
    Bst = np.kron(np.eye(n), model.b[None, :])
    T = np.block([[model.C, np.zeros((2 * n - 1, n))], [-Bst, np.eye(n)]])
    R = np.block([[model.C.T, np.zeros((2 * n, n))], [Bst @ model.C.T, np.eye(n)]])
    return T, R


def all_broadcast(m):
    """The map of every agent broadcasting at once, in ``(y, q̂)`` coordinates."""
    n = m.n
    J = np.eye(3 * n)
    for j in range(n):
        J[2 * n + j] = 0.0
        J[2 * n + j, 2 * j:2 * j + 2] = m.b
    return J
