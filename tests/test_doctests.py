"""The examples in the docstrings of the public API (``twistkit.__all__``) run as doctests.

One test per public name: its docstring (and those of its methods) must have a summary,
parameters (or attributes, for classes), returns (functions) and at least one example, and
every example must pass.  ``METHODS`` is a module attribute: its docstring (the string after
the assignment, as mkdocstrings reads it) is parsed from the source.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import inspect

import pytest

import twistkit

PUBLIC = [name for name in twistkit.__all__ if name != "__version__"]
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _attribute_docstring(module, name: str) -> str:
    tree = ast.parse(inspect.getsource(module))
    body = tree.body
    for stmt, nxt in zip(body, body[1:], strict=False):
        targets = (stmt.targets if isinstance(stmt, ast.Assign)
                   else [stmt.target] if isinstance(stmt, ast.AnnAssign) else [])
        if any(isinstance(t, ast.Name) and t.id == name for t in targets) and (
                isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            return inspect.cleandoc(nxt.value.value)
    return ""


def _docstring(name: str) -> str:
    obj = getattr(importlib.import_module(twistkit._EXPORTS[name]), name)
    if inspect.isclass(obj) or inspect.isfunction(obj):
        return inspect.getdoc(obj) or ""
    return _attribute_docstring(importlib.import_module(twistkit._EXPORTS[name]), name)


def _doctests(name: str) -> list[doctest.DocTest]:
    obj = getattr(importlib.import_module(twistkit._EXPORTS[name]), name)
    module = importlib.import_module(twistkit._EXPORTS[name])
    globs = dict(vars(module))
    if inspect.isclass(obj) or inspect.isfunction(obj):
        finder = doctest.DocTestFinder(recurse=True, exclude_empty=True)
        return [t for t in finder.find(obj, f"twistkit.{name}", module=module, globs=globs)
                if t.examples]
    parser = doctest.DocTestParser()
    return [parser.get_doctest(_docstring(name), globs, f"twistkit.{name}", module.__file__, 0)]


@pytest.mark.parametrize("name", PUBLIC)
def test_public_docstring_has_the_sections(name):
    doc = _docstring(name)
    assert doc and doc.splitlines()[0].strip(), f"{name}: no summary line"
    sections = {line.strip() for line, under in zip(doc.splitlines(), doc.splitlines()[1:],
                                                     strict=False)
                if under.strip() and set(under.strip()) == {"-"}}
    obj = getattr(importlib.import_module(twistkit._EXPORTS[name]), name)
    assert "Examples" in sections, f"{name}: no Examples section"
    if inspect.isfunction(obj):
        assert {"Parameters", "Returns"} <= sections, f"{name}: sections {sorted(sections)}"
    elif inspect.isclass(obj):
        assert sections & {"Parameters", "Attributes"}, f"{name}: sections {sorted(sections)}"


@pytest.mark.parametrize("name", PUBLIC)
def test_public_examples_pass(name):
    tests = _doctests(name)
    assert sum(len(t.examples) for t in tests) > 0, f"{name}: no example"
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
