"""MiniSom 2.3.6's own test suite (``class TestMinisom`` at the end of the installed
``minisom.py``) run against somalab's map: the module is built from the installed package's
source with only the name ``MiniSom`` bound to ``somalab.som.MiniSom``; no line of MiniSom's
code is kept in this repository."""

import importlib.metadata
import types

import pytest

import somalab.som

minisom = pytest.importorskip(
    "minisom", reason="SKIPPED LOUDLY: MiniSom is not installed (pip install minisom==2.3.6)")

with open(minisom.__file__, encoding="utf-8") as _f:
    _source = _f.read()
if importlib.metadata.version("minisom") != "2.3.6" or "class TestMinisom" not in _source:
    pytest.skip("SKIPPED LOUDLY: the suite is MiniSom 2.3.6's; pip install minisom==2.3.6",
                allow_module_level=True)

_module = types.ModuleType("minisom_own_suite")
_module.__file__ = minisom.__file__
exec(compile(_source, minisom.__file__, "exec"), _module.__dict__)
# The suite's methods look MiniSom up in their module when they run.
_module.MiniSom = somalab.som.MiniSom
TestMinisom = _module.TestMinisom


def test_the_suite_is_minisom_s_44_tests_run_against_somalab():
    names = [n for n in dir(TestMinisom) if n.startswith("test_")]
    assert len(names) == 44, names
    assert type(_module.MiniSom(3, 3, 1)).__module__ == "somalab.som"
