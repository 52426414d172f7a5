"""Extreme numbers, resource limits and silent data loss: one test per finding."""

import copy
import re
import time

import numpy as np
import pytest
import yaml

from sdconsensus import domains, engine, families, graphs
from sdconsensus.analysis import bounds, sweeps
from sdconsensus.config import ConfigError, load_schema, validate_config
from sdconsensus.modes import system_matrices
from sdconsensus.settings import CertificationSettings, SearchSettings

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
SCHEMA = load_schema(ROOT / "workflow/schemas/config.schema.yaml")
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())
LAM2 = 0.6234898018587336


# -- 1. hangs -----------------------------------------------------------------------------
@pytest.mark.parametrize("tol", [1e-17, 1e-300])
def test_a_tolerance_below_float_spacing_ends(tol):
    """The search's tolerance is raised to 64 spacings of its bracket: it ends."""
    calls = []

    def test(alpha):
        calls.append(alpha)
        ok = alpha <= 0.3
        return engine.Test(certificate=ok or None, margin=None, slope=None, failed=False)

    res = engine.max_alpha(test, 1.0, tol)
    assert len(calls) < 80 and res.alpha == pytest.approx(0.3, abs=1e-13)
    with pytest.raises(ValueError, match="tol"):
        engine.max_alpha(test, 1.0, float("nan"))


@pytest.mark.parametrize("method", ["derived", "lifted", "printed"])
def test_families_end_at_a_tolerance_of_1e_300(method):
    A, B = system_matrices(1.0, 2.0, "full")
    start = time.perf_counter()
    res = families.make(method, A, B, 1.0).max_alpha(LAM2, tol=1e-300)
    assert res.alpha is not None and res.n_solves < 60 and time.perf_counter() - start < 10


@pytest.mark.parametrize("kw,match", [
    ({"tau_bar": 1e-300}, "tau_bar"), ({"tau_bar": 1e308}, "tau_bar"),
    ({"tau_bar": float("nan")}, "tau_bar"), ({"cells": 3000}, "cells"),
    ({"cells": 100000000}, "cells"), ({"order": 100}, "order"), ({"h_min": 2.0}, "h_min"),
    ({"margin": 0.0}, "margin"),
])
def test_the_library_refuses_values_outside_their_domains(kw, match):
    A, B = system_matrices(1.0, 2.0, "full")
    args = dict(tau_bar=1.0) | kw
    tau = args.pop("tau_bar")
    with pytest.raises(domains.DomainError, match=match):
        families.make("lifted", A, B, tau, CertificationSettings(**args))


# -- 2. tracebacks on huge entries, gains and grids ---------------------------------------
def test_a_system_that_overflows_over_one_interval_is_refused():
    A = np.full((2, 2), 1e6)
    B = np.array([[0.0, 0.0], [0.6, 1.2]])
    for call in (lambda: families.make("lifted", A, B, 1.0),
                 lambda: bounds.mode_upper_bound(A, B, 1.0)):
        with pytest.raises(domains.DomainError, match="grows like"):
            call()
    # the same matrix over a short enough interval is fine
    assert np.isfinite(bounds.mode_upper_bound(A, B, 1e-5)["upper_bound"])
    with pytest.raises(domains.DomainError, match="entry of A"):
        families.make("derived", np.array([[1e308, 0], [0, 1.0]]), B, 1.0)


def test_bound_grid_and_gain_domains():
    A, B = system_matrices(1.0, 2.0, "full")
    with pytest.raises(domains.DomainError, match="n_grid"):
        bounds.mode_upper_bound(A, B, 1.0, SearchSettings(n_grid=10 ** 9))
    for gain in (1e308, 1e5, 0.0, float("inf")):
        with pytest.raises(domains.DomainError):
            domains.check("gain", gain, "kp")


# -- 3. memory and time budgets for graphs ------------------------------------------------
@pytest.mark.parametrize("spec,match", [
    ("ring:100000000", "over the limit"),
    ("erdos_renyi:100000000:0.0000001:1", "over the limit"),
    ("erdos_renyi:1000000:0.000001:1", "GiB|would take"),
    ("erdos_renyi:100000:0.0001:1", "would take"),
    ("complete:20000", "GiB"),
])
def test_graphs_beyond_the_budgets_are_refused_before_building(spec, match):
    start = time.perf_counter()
    with pytest.raises(graphs.GraphError, match=match):
        graphs.check_spec(spec)
    assert time.perf_counter() - start < 1.0


def test_budget_follows_the_environment(monkeypatch):
    monkeypatch.setenv("SDCONSENSUS_MEMORY_MB", "1")
    with pytest.raises(graphs.GraphError, match="budget of 1 MiB"):
        graphs.from_spec("complete:400")
    monkeypatch.setenv("SDCONSENSUS_MEMORY_MB", "nan")
    with pytest.raises(domains.DomainError, match="SDCONSENSUS_MEMORY_MB"):
        domains.memory_budget_mb()


@pytest.mark.parametrize("spec", ["ring:7", "ring:8", "path:9", "star:6", "complete:7",
                                  "ring:3", "path:2"])
def test_closed_form_extremes_enclose_the_dense_spectrum(spec):
    eig = graphs.spectrum(graphs.from_spec(spec).adjacency).eigenvalues
    lo, hi = graphs.known_extremes(spec)
    assert lo <= eig[-1] + 1e-15 and eig[1] <= hi + 1e-15
    assert hi - eig[1] < 1e-12 and eig[-1] - lo < 1e-12


def test_a_long_ring_gets_its_modes_without_lanczos():
    n, lams, interval = sweeps.graph_modes("ring:30000")
    assert n == 30000 and interval[1] == pytest.approx(np.cos(2 * np.pi / 30000), abs=1e-14)


# -- 4. polluted output -------------------------------------------------------------------
def test_solver_failures_never_reach_stdout(capfd):
    """Huge gains: Clarabel fails, SCS is tried (bounded) and fails; nothing on stdout."""
    A, B = system_matrices(1.0, 1e4, "full")
    res = families.make("derived", A, B, 1.0).max_alpha(LAM2, tol=1e-4)
    out, _ = capfd.readouterr()
    assert out == ""
    assert res.solver_failures > 0 and res.alpha is None  # a failure is "not certified"


@pytest.mark.parametrize("text,match", [("", "holds no numbers"), ("\n\n", "holds no numbers"),
                                        ("0,1,x\n1,0\n", "not a numeric CSV")])
def test_bad_adjacency_files_are_one_line(tmp_path, text, match, recwarn):
    p = tmp_path / "g.csv"
    p.write_text(text)
    with pytest.raises(graphs.GraphError, match=match) as exc:
        graphs.from_spec(f"file:{p}")
    assert "\n" not in str(exc.value) and not recwarn.list


@pytest.mark.parametrize("spec", ["ring:\u0663", "ring:\uff13", "erdos_renyi:20:nan:1",
                                  "geometric:20:inf:1", "erdos_renyi:20:\u0660.3:1"])
def test_specs_are_ascii_and_finite(spec):
    with pytest.raises(graphs.GraphError):
        graphs.from_spec(spec)


# -- 5. the config's extreme values -------------------------------------------------------
def _config(**top):
    cfg = copy.deepcopy(BASE)
    for k, v in top.items():
        cfg[k] = v
    return cfg


@pytest.mark.parametrize("cfg,key", [
    (_config(tau_bar=[float("inf")]), "tau_bar.0"),
    (_config(tau_bar=[1e308]), "tau_bar.0"),
    (_config(sweeps={"s": {"tau_bar": [float("nan")]}}), "sweeps.s.tau_bar.0"),
    (_config(sweeps={"s": {"tau_bar": [1e308]}}), "sweeps.s.tau_bar.0"),
    (_config(h_min=0.5, tau_bar=[0.4, 1.0]), "tau_bar.0"),
    (_config(sweeps={"s": {"graphs": ["ring:100000000"]}}), "sweeps.s.graphs.0"),
    (_config(figures={"width": float("nan")}), "figures.width"),
    (_config(simulation={"horizon": 1e5, "sampling": {"low": 1e-6}}), "simulation.horizon"),
])
def test_extreme_config_values_name_their_key(cfg, key):
    with pytest.raises(ConfigError, match=re.escape(f"config key '{key}'")) as exc:
        validate_config(cfg, SCHEMA)
    assert "\n" not in str(exc.value)


def test_a_sweep_of_big_graphs_validates_without_building_them():
    cfg = _config(sweeps={"big": {"graphs": ["ring:1000000", "grid:1000x1000"]}})
    start = time.perf_counter()
    validate_config(cfg, SCHEMA)
    assert time.perf_counter() - start < 2.0


# -- 6. chunk names are one-to-one --------------------------------------------------------
def test_close_values_get_their_own_chunks():
    defaults = {"graphs": ["paper"], "kp": [1.0], "kd": [2.0], "tau_bar": [1.0],
                "variants": ["full"], "methods": ["derived"]}
    taus = [0.1, 0.1000001, 1e-6, 1e308, 1.0, 2.0]
    ch = sweeps.chunks("s", sweeps.resolve({"tau_bar": taus}, defaults))
    assert len(ch) == len(taus)
    assert sorted(c["tau_bar"] for c in ch.values()) == sorted(taus)
    assert all(re.fullmatch(r"[A-Za-z0-9_.-]+", name) for name in ch)
    assert "paper__full__derived__tau1__kp1" in ch  # integers keep short names


def test_colliding_output_names_are_refused(tmp_path):
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "g.csv").write_text("0,1\n1,0\n")
    cfg = _config(sweeps={"s": {"graphs": [f"file:{tmp_path}/a/g.csv",
                                           f"file:{tmp_path}/b/g.csv"]}})
    with pytest.raises(ConfigError, match="would share the output name"):
        validate_config(cfg, SCHEMA)


# -- 7. the exact bound at tiny intervals -------------------------------------------------
@pytest.mark.parametrize("tau", [1e-9, 1e-12, 1e-30])
def test_the_bound_keeps_its_digits_at_tiny_intervals(tau):
    A, B = system_matrices(1.0, 2.0, "full")
    # as h -> 0 the sampled-data rate tends to that of the continuous closed loop
    cont = bounds.continuous_rate(A, LAM2 * B)
    b = bounds.constant_sampling_bound(A, LAM2 * B, tau)
    assert b.upper_bound == pytest.approx(cont, rel=1e-6)
