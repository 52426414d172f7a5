"""The tests mirror the package: every library module that defines a function or a class has
its test module at the mirrored path, every test module outside ``tests/workflow/`` (the
whole-workflow tests) mirrors a library module, and every test module says what it tests.

``src/sdconsensus/<module>.py`` is tested by ``tests/test_<module>.py``,
``src/sdconsensus/<pkg>/<module>.py`` by ``tests/<pkg>/test_<module>.py``, and a package's
``__init__.py`` (its registry or entry) by ``tests/<pkg>/test_<pkg>.py``.  A module that only
re-exports names or runs another (``cli/__main__.py``) defines nothing of its own to test.
"""

import ast

from helpers import ROOT

SRC = ROOT / "src" / "sdconsensus"
TESTS = ROOT / "tests"


def _defines_something(path):
    tree = ast.parse(path.read_text())
    return any(isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
               for node in tree.body)


def mirrored(path):
    """The test module of the library module ``path``."""
    rel = path.relative_to(SRC)
    if len(rel.parts) == 1:
        return TESTS / f"test_{rel.stem}.py"
    pkg = rel.parts[0]
    stem = pkg if rel.name == "__init__.py" else rel.stem
    return TESTS.joinpath(*rel.parts[:-1], f"test_{stem}.py")


def library_modules():
    return sorted(p for p in SRC.rglob("*.py") if _defines_something(p))


def test_every_library_module_has_its_test_module():
    modules = library_modules()
    assert len(modules) > 50
    missing = [str(mirrored(p).relative_to(ROOT)) for p in modules if not mirrored(p).exists()]
    assert missing == []


def test_every_test_module_mirrors_a_library_module():
    expected = {mirrored(p) for p in library_modules()} | {TESTS / "test_layout.py"}
    found = {p for p in TESTS.rglob("test_*.py") if "workflow" not in p.relative_to(TESTS).parts}
    assert sorted(str(p.relative_to(ROOT)) for p in found - expected) == []


def test_every_test_module_says_what_it_tests():
    silent = [str(p.relative_to(ROOT)) for p in sorted(TESTS.rglob("test_*.py"))
              if not ast.get_docstring(ast.parse(p.read_text()))]
    assert silent == []


def test_the_mirror_rule():
    assert mirrored(SRC / "settings.py") == TESTS / "test_settings.py"
    assert mirrored(SRC / "engine" / "program.py") == TESTS / "engine" / "test_program.py"
    assert mirrored(SRC / "families" / "__init__.py") == TESTS / "families" / "test_families.py"
    # re-exports only: nothing of their own
    assert not _defines_something(SRC / "engine" / "__init__.py")
    assert not _defines_something(SRC / "cli" / "__main__.py")
