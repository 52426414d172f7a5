"""The job entry (sdconsensus.stages): one script for every rule, jobs found by rule name,
named items passed as keywords, settings rebuilt by name, failures in one line."""
import inspect
import re
import types

import pytest

from sdconsensus import settings, stages


def _rules(root):
    """``{rule: {"names": {...}, "script": path or None, "params": {...}}}`` from the .smk files."""
    out = {}
    for smk in sorted((root / "workflow" / "rules").glob("*.smk")):
        for block in re.split(r"^rule ", smk.read_text(), flags=re.M)[1:]:
            name = block.split(":", 1)[0].strip()
            names, params, wildcards, section = set(), set(), set(), None
            for line in block.splitlines()[1:]:
                if re.match(r"^\S", line):
                    break
                m = re.match(r"^    (\w+):", line)
                if m:
                    section = m.group(1)
                    continue
                m = re.match(r"^        (\w+)=", line)
                if m and section in ("input", "output", "params", "log"):
                    names.add(m.group(1))
                    if section == "params":
                        params.add(m.group(1))
                if section == "log":
                    # a log has its output's wildcards (Snakemake requires it), and unlike
                    # an output it is never an expand() with names of its own
                    wildcards |= set(re.findall(r"\{(\w+)\}", line))
            script = re.search(r'script:\s*\n\s*"\.\./\.\./scripts/(\w+)\.py"', block)
            out[name] = {"names": names | wildcards, "params": params,
                         "script": script and script.group(1)}
    return out


def test_every_rule_runs_the_one_job_entry(root):
    rules = _rules(root)
    scripted = {r for r, v in rules.items() if v["script"]}
    assert len(scripted) >= 25
    assert {rules[r]["script"] for r in scripted} == {"job"}
    assert sorted(p.name for p in (root / "scripts").glob("*.py")) == ["job.py"]
    # every scripted rule has a job, and every job a rule
    assert scripted == set(stages.STAGE_OF_RULE)


def test_every_job_takes_exactly_its_rules_names(root):
    for rule, info in _rules(root).items():
        if not info["script"]:
            continue
        fn = stages.job_for(rule)
        assert fn.__name__ == rule
        params = inspect.signature(fn).parameters
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params.values()), rule
        assert set(params) == info["names"], (rule, set(params) ^ info["names"])


def test_settings_travel_whole_not_key_by_key(root):
    """No rule retypes a settings key: the certification and search settings arrive as
    objects (``certification=settings("certification")``), never field by field."""
    fields = {"margin", "cells", "order", "backend", "lifted_cells", "polar_order",
              "sequence_length", "sequence_grid", "search_length", "search_starts",
              "search_seed", "soundness_tol", "h_min"}
    for rule, info in _rules(root).items():
        assert not info["params"] & fields, (rule, info["params"] & fields)
    text = "".join(p.read_text() for p in (root / "workflow" / "rules").glob("*.smk"))
    for name in re.findall(r'settings\(\s*"(\w+)"', text):
        assert name in settings.BY_NAME


def test_unknown_rule_is_a_clear_error():
    with pytest.raises(KeyError, match="no job"):
        stages.job_for("no_such_rule")


def _smk(rule, log, **parts):
    """A stand-in for the ``snakemake`` object of one job."""
    ns = types.SimpleNamespace(rule=rule, log=[str(log)])
    for part in ("input", "output", "params", "wildcards", "log"):
        named = dict(parts.get(part, {}))
        setattr(ns, part, _Named(named, [str(log)] if part == "log" else list(named.values())))
    return ns


class _Named(list):
    """A Snakemake ``Namedlist``: positional values and ``items()`` of the named ones."""

    def __init__(self, named, values):
        super().__init__(values)
        self._named = named

    def items(self):
        return self._named.items()


def test_job_arguments_rebuild_settings_by_name(tmp_path):
    cert = settings.CertificationSettings(tol=1e-3, cells=16)
    smk = _smk("certify", tmp_path / "x.log",
               params={"certification": cert.as_params(), "kp": [1.0]},
               wildcards={"graph": "paper"})
    kw = stages.job_arguments(smk)
    assert kw["certification"] == cert and kw["kp"] == [1.0] and kw["graph"] == "paper"


def test_a_name_used_twice_is_an_error(tmp_path):
    smk = _smk("certify", tmp_path / "x.log", params={"graph": 1}, wildcards={"graph": "paper"})
    with pytest.raises(TypeError, match="used twice"):
        stages.job_arguments(smk)


def test_a_failing_job_exits_with_one_line(tmp_path, capsys, monkeypatch):
    def boom(**kw):
        raise ValueError("no such graph")

    monkeypatch.setattr(stages, "job_for", lambda rule: boom)
    with pytest.raises(SystemExit) as exc:
        stages.run_job(_smk("graph", tmp_path / "x.log"))
    assert exc.value.code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"sdconsensus: graph failed: ValueError: no such graph (full reason in "
                   f"{tmp_path / 'x.log'})"]
    assert "Traceback" in (tmp_path / "x.log").read_text()


def test_a_profiled_job_writes_its_statistics(tmp_path, monkeypatch):
    """With ``SDCONSENSUS_PROFILE`` set, the job runs under cProfile and its statistics
    (naming the job function) land in that directory; without it, nothing is written."""
    import pstats

    calls = []

    def job_under_test(**kw):
        calls.append(kw)

    monkeypatch.setattr(stages, "job_for", lambda rule: job_under_test)
    out = tmp_path / "profiles"
    monkeypatch.delenv(stages.PROFILE_ENV, raising=False)
    stages.run_job(_smk("graph", tmp_path / "a.log", params={"n": 3}))
    assert calls == [{"n": 3}] and not out.exists()
    monkeypatch.setenv(stages.PROFILE_ENV, str(out))
    stages.run_job(_smk("graph", tmp_path / "b.log", params={"n": 4}))
    assert calls[-1] == {"n": 4}
    (prof,) = out.glob("graph.*.prof")
    names = {func[2] for func in pstats.Stats(str(prof)).stats}
    assert "job_under_test" in names
