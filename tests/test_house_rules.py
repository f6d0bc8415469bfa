"""House rules for the non-test code: module and function sizes.

No module of the packages ``reference``, ``properties``, ``reports`` and
``falsify`` exceeds 500 lines, and no function body in them exceeds 80
lines (the docstring not counted).  Run as a script, this file prints the
functions over the limit.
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


if __name__ == "__main__":
    for path, lines in long_modules():
        print(f"module {path}:{lines}")
    for path, name, lines in long_functions():
        print(f"{path}:{name}:{lines}")
    sys.exit(0)
