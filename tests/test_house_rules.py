"""House rules for the non-test code: module and function sizes, and who imports what.

No module of the packages ``reference``, ``properties``, ``reports`` and
``falsify`` exceeds 500 lines, and no function body in them exceeds 80
lines (the docstring not counted).  Only ``reports`` imports matplotlib
(docs/architecture.md, layout), and ``properties``, the independent oracle,
imports nothing of ``reference.qp``; imports are read from the syntax tree
(at any depth, ``importlib.import_module("...")`` with a literal name
included), so that a mention in a string or a comment is not one.  Run as
a script, this file prints the functions over the limit and the imports
that break a rule.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("reference", "properties", "reports", "falsify")
MAX_MODULE_LINES = 500
MAX_BODY_LINES = 80


def _modules() -> list[Path]:
    """Every Python module of the packages, sorted."""
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the body's first statement to its last, the docstring excluded."""
    body = node.body
    first = body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        body = body[1:]
    if not body:
        return 0
    return body[-1].end_lineno - body[0].lineno + 1


def long_functions(limit: int = MAX_BODY_LINES) -> list[tuple[str, str, int]]:
    """The ``(file, function, body lines)`` of every function body over ``limit``."""
    found = []
    for path in _modules():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = _body_lines(node)
                if lines > limit:
                    found.append((path.relative_to(ROOT).as_posix(), node.name, lines))
    return sorted(found, key=lambda row: -row[2])


def long_modules(limit: int = MAX_MODULE_LINES) -> list[tuple[str, int]]:
    """The ``(file, lines)`` of every module over ``limit`` lines."""
    found = []
    for path in _modules():
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > limit:
            found.append((path.relative_to(ROOT).as_posix(), lines))
    return found


def _imported(tree: ast.AST, package: str) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``tree``, a module of ``package``.

    ``from a import b`` counts as ``a`` and as ``a.b`` (``b`` may be a
    module); a relative import is resolved against ``package``.
    """
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, *([base] if base else [])])
            found.append((node.lineno, base))
            found.extend((node.lineno, f"{base}.{alias.name}" if base else alias.name)
                         for alias in node.names if alias.name != "*")
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and not node.args[0].value.startswith(".")):
            found.append((node.lineno, node.args[0].value))
    return found


def _package_of(path: Path) -> str:
    """The dotted package a module file belongs to (``properties`` for ``properties/x.py``)."""
    return ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])


def forbidden_imports() -> list[tuple[str, int, str]]:
    """``(file, line, module)`` of every import that breaks a rule: matplotlib outside
    ``reports``, ``reference.qp`` (or anything under it) from ``properties``."""
    found = []
    for path in _modules():
        rel = path.relative_to(ROOT).as_posix()
        top = rel.split("/")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for line, name in _imported(tree, _package_of(path)):
            if (top != "reports" and _under(name, "matplotlib")) or (top == "properties" and _under(name, "reference.qp")):
                found.append((rel, line, name))
    return sorted(set(found))


def _under(name: str, module: str) -> bool:
    """Whether ``name`` is ``module`` or a module under it."""
    return name == module or name.startswith(module + ".")


def test_no_module_exceeds_500_lines():
    too_long = long_modules()
    assert not too_long, "modules over %d lines: %s" % (
        MAX_MODULE_LINES,
        ", ".join(f"{path}:{lines}" for path, lines in too_long),
    )


def test_no_function_body_exceeds_80_lines():
    too_long = long_functions()
    assert not too_long, "function bodies over %d lines: %s" % (
        MAX_BODY_LINES,
        ", ".join(f"{path}:{name}:{lines}" for path, name, lines in too_long),
    )


def test_only_reports_imports_matplotlib_and_properties_imports_nothing_of_reference_qp():
    broken = forbidden_imports()
    assert not broken, "imports against the house rules: " + ", ".join(
        f"{path}:{line} {name}" for path, line, name in broken)


def test_the_import_rules_see_every_spelling_of_an_import():
    tree = ast.parse("""
import matplotlib.pyplot as plt
from reference import qp
from reference.qp.build import local_problems
from .. import reference
def f():
    importlib.import_module("matplotlib")
    from reference.qp import certificate
text = "import matplotlib; from reference.qp import dense_qp"
""")
    names = {name for _, name in _imported(tree, "properties")}
    assert {"matplotlib.pyplot", "reference.qp", "reference.qp.build", "matplotlib", "reference.qp.certificate"} <= names
    assert not any("dense_qp" in n for n in names)     # the string is no import
    assert all(not _under(n, "reference.qp") for n in ("reference", "reference.qpx", "reference.scenario"))


if __name__ == "__main__":
    for path, lines in long_modules():
        print(f"module {path}:{lines}")
    for path, name, lines in long_functions():
        print(f"{path}:{name}:{lines}")
    for path, line, name in forbidden_imports():
        print(f"{path}:{line}: imports {name}")
    sys.exit(0)
