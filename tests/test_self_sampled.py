"""The self-sampled protocol: the agent's own state is sampled too.

On [t_k, t_{k+1}) agent i applies
    v̇_i = k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i + k_d Σ_j (v_j(t_k) − v_i(t_k))/δ_i
(``self_sampled``) or k_p Σ_j (x_j(t_k) − x_i(t_k))/δ_i − k_d v_i
(``self_sampled_position``); each mode obeys ẏ = A y + (λ − 1) B y(t_k).
"""

import json

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from sdconsensus import asynchronous, cli, graphs
from sdconsensus.analysis import bounds
from sdconsensus.analysis import mode_tables as certify
from sdconsensus.families import VALID_METHODS
from sdconsensus.families.intervals import max_alpha_interval
from sdconsensus.modes import (
    SELF_SAMPLED_VARIANTS,
    consensus_mode_map,
    interval_map,
    mode_parameter,
    system_matrices,
)
from sdconsensus.output import tables
from sdconsensus.paper_facts import paper_claim
from sdconsensus.settings import CertificationSettings, SearchSettings
from sdconsensus.simulate import initial_conditions, sampling_intervals, simulate

KP, KD = 1.0, 2.0


def _agents_ivp(adj, kp, kd, variant, x0, v0, intervals):
    """The agent equations as written in the protocol, neighbour by neighbour, by solve_ivp."""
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


def test_matrices_and_mode_parameter():
    A, B = system_matrices(1.5, 2.5, "self_sampled")
    np.testing.assert_array_equal(A, [[0, 1], [0, 0]])
    np.testing.assert_array_equal(B, [[0, 0], [1.5, 2.5]])
    A, B = system_matrices(1.5, 2.5, "self_sampled_position")
    np.testing.assert_array_equal(A, [[0, 1], [0, -2.5]])
    np.testing.assert_array_equal(B, [[0, 0], [1.5, 0]])
    assert mode_parameter("self_sampled", 0.25) == -0.75
    assert mode_parameter("self_sampled_position", 1.0) == 0.0
    assert mode_parameter("full", 0.25) == 0.25
    np.testing.assert_allclose(mode_parameter("self_sampled", np.array([-1.0, 1.0])), [-2, 0])
    with pytest.raises(ValueError, match="variant must be one of"):
        mode_parameter("self", 0.5)


@pytest.mark.parametrize("spec", ["ring:4", "paper"])
@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_modes_follow_the_agent_equations(rng, spec, variant):
    """Every mode z_i = (T⁻¹x)_i evolves by the interval map at factor λ_i − 1."""
    adj = graphs.from_spec(spec).adjacency
    sp = graphs.spectrum(adj)
    n = adj.shape[0]
    x0, v0 = initial_conditions(rng, n)
    h = rng.uniform(0.1, 1.0, 6)
    x, v = _agents_ivp(adj, KP, KD, variant, x0, v0, h)
    Tinv = np.linalg.inv(sp.T)
    A, B = system_matrices(KP, KD, variant)
    for i, lam in enumerate(sp.eigenvalues):
        y = np.array([(Tinv @ x0)[i], (Tinv @ v0)[i]])
        for hk in h:
            y = interval_map(A, (lam - 1.0) * B, hk) @ y
        np.testing.assert_allclose(y, [(Tinv @ x)[i], (Tinv @ v)[i]], atol=1e-8)


@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_network_simulation_matches_the_agent_equations(rng, variant):
    adj = graphs.from_spec("paper").adjacency
    x0, v0 = initial_conditions(rng, 6)
    h = sampling_intervals(rng, 1.0, 6.0)
    sim = simulate(adj, KP, KD, variant, x0, v0, h, dense=4)
    xe, ve = _agents_ivp(adj, KP, KD, variant, x0, v0, h)
    np.testing.assert_allclose(sim.x[-1], xe, atol=1e-8)
    np.testing.assert_allclose(sim.v[-1], ve, atol=1e-8)
    # the paper's protocol on the same run differs: the own state enters differently
    other = simulate(adj, KP, KD, "full" if variant == "self_sampled" else "position",
                     x0, v0, h, dense=1)
    assert np.abs(other.x[-1] - xe).max() > 1e-3
    final = simulate(adj, KP, KD, variant, x0, v0, h, store="final")
    np.testing.assert_allclose(final.x[-1], xe, atol=1e-8)


def test_consensus_mode_closed_forms(rng):
    h = np.array([1e-3, 0.3, 1.0, 2.5])
    mu, beta = consensus_mode_map(KP, KD, "self_sampled", h)
    np.testing.assert_allclose(mu, h, rtol=1e-12)
    np.testing.assert_allclose(beta, 1.0, rtol=1e-12)
    mu, beta = consensus_mode_map(KP, 3.0, "self_sampled_position", h)
    np.testing.assert_allclose(mu, (1 - np.exp(-3.0 * h)) / 3.0, rtol=1e-10)
    np.testing.assert_allclose(beta, np.exp(-3.0 * h), rtol=1e-10)
    # the π-weighted average of the simulation follows it
    adj = graphs.from_spec("paper").adjacency
    pi = graphs.spectrum(adj).pi
    x0, v0 = initial_conditions(rng, 6)
    iv = sampling_intervals(rng, 1.0, 5.0)
    sim = simulate(adj, KP, KD, "self_sampled", x0, v0, iv, dense=1)
    assert sim.v[-1] @ pi == pytest.approx(v0 @ pi, abs=1e-9)
    assert sim.x[-1] @ pi == pytest.approx(x0 @ pi + 5.0 * (v0 @ pi), abs=1e-8)


@pytest.fixture(scope="module")
def paper_rows():
    eig = graphs.spectrum(graphs.from_spec("paper").adjacency).eigenvalues
    out = {}
    for variant in SELF_SAMPLED_VARIANTS:
        bnd = certify.bound_modes_table("paper", eig, [KP], [KD], [1.0], variant,
                                        SearchSettings())
        certs = [r for m in VALID_METHODS
                 for r in certify.certify_modes_table("paper", eig, [KP], [KD], [1.0], variant,
                                                      m)]
        out[variant] = (bnd, certs)
    return out


@pytest.mark.parametrize("variant", SELF_SAMPLED_VARIANTS)
def test_certificates_never_exceed_the_exact_bound(paper_rows, variant):
    bnd, certs = paper_rows[variant]
    by_mode = {r["mode"]: r for r in bnd}
    A, B = system_matrices(KP, KD, variant)
    for r in certs:
        if r["alpha"] is not None:
            # also below the continuous-time limit of constant sampling, when it is lower
            b = by_mode[r["mode"]]
            assert r["alpha"] <= min(b["upper_bound"], b["constant_bound"]) + 1e-6, r
    for b in bnd:
        # the bound is the exact rate of its stored sequence: brute-force spectral radius
        seq = bounds.parse_sequence(b["worst_sequence"])
        M = np.eye(2)
        for h in seq:
            M = interval_map(A, (b["lambda"] - 1.0) * B, h) @ M
        rate = -np.log(np.abs(np.linalg.eigvals(M)).max()) / seq.sum()
        assert rate == pytest.approx(b["upper_bound"], abs=1e-6)
        # no worse than constant sampling at τ̄
        tau = interval_map(A, (b["lambda"] - 1.0) * B, 1.0)
        assert b["upper_bound"] <= -np.log(np.abs(np.linalg.eigvals(tau)).max()) + 1e-9


def test_paper_example_values(paper_rows):
    """λ_2 = 0.6235 mode of the full self-sampled protocol is certified; λ ≤ 0 are not."""
    bnd, certs = paper_rows["self_sampled"]
    lam2 = [r for r in certs if r["mode"] == 0]
    assert all(r["alpha"] is not None and r["alpha"] > 0.19 for r in lam2)
    assert all(r["alpha"] is None for r in certs if r["mode"] > 0)
    # constant sampling at τ̄ destabilises λ_n = −0.901: ρ(Φ(1)) > 1
    assert min(b["upper_bound"] for b in bnd) == pytest.approx(-1.19741, abs=1e-4)
    bnd, certs = paper_rows["self_sampled_position"]
    net = {m: min(r["alpha"] for r in certs if r["method"] == m) for m in VALID_METHODS}
    assert min(b["upper_bound"] for b in bnd) == pytest.approx(0.21041, abs=1e-4)
    assert net["lifted"] == pytest.approx(0.2104, abs=1e-3)
    assert all(0.19 < a <= 0.21041 + 1e-6 for a in net.values())


def test_interval_certificate_maps_lambda_to_the_shifted_factor():
    A, B = system_matrices(KP, KD, "self_sampled_position")
    res = max_alpha_interval(A, B, 1.0, -0.5, 0.6, certification=CertificationSettings(tol=1e-3),
                             variant="self_sampled_position")
    assert res.alpha is not None and res.pieces[0][0] == -0.5 and res.pieces[-1][1] == 0.6
    fam_lo = certify.system_max_alpha(A, (0.6 - 1.0) * B, 1.0, "derived",
                                      CertificationSettings(tol=1e-3))
    assert res.alpha <= fam_lo.alpha + 1e-3
    bound = bounds.mode_upper_bound(A, (0.6 - 1.0) * B, 1.0, SearchSettings())
    assert res.alpha <= bound["upper_bound"]


def test_cli_accepts_the_new_variants(capsys):
    assert cli.main(["certify", "--graph", "ring:4", "--variant",
                     "self_sampled,self_sampled_position", "--json"]) == 0
    recs = json.loads(capsys.readouterr().out)
    assert [r["variant"] for r in recs] == ["self_sampled", "self_sampled_position"]
    ss, ssp = recs
    # ring:4 has λ = −1: the full self-sampled mode at factor −2 is unstable at τ̄ = 1
    assert ss["alpha"] is None and ss["upper_bound"] < 0
    assert ssp["alpha"] is not None and 0 < ssp["alpha"] <= ssp["upper_bound"] + 1e-6
    assert cli.main(["max-lambda2", "--variant", "self_sampled_position", "--alpha", "0.1",
                     "--json"]) == 0
    lam2 = json.loads(capsys.readouterr().out)["max_lambda2"]
    assert lam2 is not None and 0.5 < lam2 < 1.0
    assert cli.main(["certify", "--variant", "self_sampled_position", "--json",
                     "--lambda-range=-0.5,0.6"]) == 0
    rec = json.loads(capsys.readouterr().out)[0]
    assert rec["modes"][0]["lambda"][0] == -0.5 and rec["modes"][-1]["lambda"][1] == 0.6
    assert rec["alpha"] <= rec["upper_bound"]
    with pytest.raises(SystemExit) as exc:
        cli.main(["bound", "--graph", "ring:4", "--variant", "nope"])
    assert exc.value.code == 2
    assert "self_sampled_position" in capsys.readouterr().err


def test_asynchronous_refuses_the_self_sampled_protocol():
    adj = graphs.from_spec("ring:4").adjacency
    with pytest.raises(ValueError, match="paper's protocol only"):
        asynchronous.async_model(adj, KP, KD, "self_sampled")


def test_protocol_comparison_table():
    certs = pd.DataFrame([
        dict(graph="paper", kp=1.0, kd=2.0, tau_bar=1.0, h_min=0.0, variant=v, method=m,
             alpha=a, binding_lambda=0.62, upper_bound=ub, best_alpha=best, paper_claim=None)
        for v, ub, best, rows in (
            ("position", 0.1745, 0.1745, (("derived", 0.1719), ("lifted", 0.1745))),
            ("self_sampled_position", 0.2104, 0.2104, (("derived", 0.1983), ("lifted", 0.2104))),
            ("self_sampled", -1.1974, None, (("derived", None), ("lifted", None))))
        for m, a in rows])
    df = tables.protocol_comparison(certs).set_index("variant")
    assert list(df.index) == ["position", "self_sampled", "self_sampled_position"]
    assert df.loc["self_sampled_position", "bound_vs_paper"] == pytest.approx(0.2104 / 0.1745)
    assert df.loc["self_sampled_position", "best_method"] == "lifted"
    assert df.loc["self_sampled_position", "own_state"] == "sampled"
    assert df.loc["self_sampled", "protocol"] == "self-sampled (full)"
    assert pd.isna(df.loc["self_sampled", "bound_vs_paper"])  # no full row in this table
    assert paper_claim("paper", 1, 2, 1, "self_sampled") is None
