"""Mutants mutmut does not make: min/max, argmin/argmax, minimum/maximum,
nanmin/nanmax and any/all swapped at a call.

Each swap is applied alone to a scratch copy of the sources, and the tests
that mutmut's coverage map (``mutmut-stats.json``) assigns to the enclosing
function are run on it, stopping at the first failure.  Results go to
``swaps.json`` in mutmut's directory, keyed by module, line, column and swap.
"""

from __future__ import annotations

import ast
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import tokenize
from dataclasses import dataclass
from pathlib import Path

from mutation_config import ROOT, Config, Signature, dotted, norm, readable

__all__ = ["Swap", "swaps_of", "run_swaps", "swap_results"]

SWAP_PAIRS = {"min": "max", "max": "min", "argmin": "argmax", "argmax": "argmin", "minimum": "maximum",
              "maximum": "minimum", "any": "all", "all": "any", "nanmin": "nanmax", "nanmax": "nanmin"}


@dataclass(frozen=True)
class Swap:
    """One swapped call: ``old(`` at (line, col) of ``module`` becomes ``new(``."""

    module: str  # path relative to ROOT
    line: int
    col: int
    old: str
    new: str
    function: str  # mutmut's name of the enclosing function, e.g. x_check_agent_safety

    @property
    def key(self) -> str:
        return f"{dotted(self.module)}:{self.line}:{self.col}:{self.old}->{self.new}"

    def apply(self, source: str) -> str:
        lines = source.splitlines(keepends=True)
        text = lines[self.line - 1]
        lines[self.line - 1] = text[:self.col] + self.new + text[self.col + len(self.old):]
        return "".join(lines)

    def signature(self) -> Signature:
        source = (ROOT / self.module).read_text()
        return (dotted(self.module), readable(self.function), norm(source.splitlines()[self.line - 1]),
                norm(self.apply(source).splitlines()[self.line - 1]))


def _functions(tree: ast.Module) -> list[tuple[int, int, str]]:
    """(first line, last line, mutmut's name) of the module's functions and methods."""
    spans = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            spans.append((node.lineno, node.end_lineno, f"x_{node.name}"))
        elif isinstance(node, ast.ClassDef):
            spans += [(m.lineno, m.end_lineno, f"xǁ{node.name}ǁ{m.name}") for m in node.body
                      if isinstance(m, ast.FunctionDef)]
    return spans


def swaps_of(path: str) -> list[Swap]:
    """Every call of a swapped name (``min(``, ``np.argmin(``, ``.any(``) inside a function of ``path``."""
    source = (ROOT / path).read_text()
    spans = _functions(ast.parse(source))
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    out = []
    for tok, nxt in zip(tokens, tokens[1:]):
        if tok.type == tokenize.NAME and tok.string in SWAP_PAIRS and nxt.string == "(":
            line, col = tok.start
            inside = [name for a, b, name in spans if a <= line <= b]
            if inside:
                out.append(Swap(path, line, col, tok.string, SWAP_PAIRS[tok.string], inside[0]))
    return out


def swap_results(cfg: Config) -> dict[str, str]:
    """Swap key -> killed, survived, timeout, no tests or "exit N", from the last runs."""
    path = cfg.work / "swaps.json"
    return json.loads(path.read_text()) if path.exists() else {}


def _test_command(cfg: Config, tests: list[str]) -> list[str]:
    runner = "import sys, mutation_config, pytest; mutation_config.use_mutation_profile(); sys.exit(pytest.main(sys.argv[1:]))"
    return [sys.executable, "-c", runner, "-x", "-q", *cfg.pytest_args, *tests]


def run_swaps(cfg: Config, swaps: list[Swap], timeout_factor: float = 10.0) -> None:
    """Apply each swap in a scratch copy, run its tests, record the outcome in swaps.json."""
    stats_file = cfg.work / "mutmut-stats.json"
    stats = json.loads(stats_file.read_text()) if stats_file.exists() else {}
    tests_by_function = stats.get("tests_by_mangled_function_name", {})
    durations = stats.get("duration_by_test", {})
    results = swap_results(cfg)
    with tempfile.TemporaryDirectory(prefix="swaps-") as tmp:
        scratch = Path(tmp)
        for src in cfg.copied + ("tests", "pyproject.toml"):
            (shutil.copytree if (ROOT / src).is_dir() else shutil.copy)(ROOT / src, scratch / src)
        env = {**os.environ, "PYTHONPATH": os.pathsep.join((str(scratch), str(ROOT / "tools")))}
        for s in swaps:
            tests = sorted(tests_by_function.get(f"{dotted(s.module)}.{s.function}", []))
            if not tests:
                results[s.key] = "no tests"
                continue
            original = (scratch / s.module).read_text()
            (scratch / s.module).write_text(s.apply(original))
            limit = 60.0 + timeout_factor * sum(durations.get(t, 1.0) for t in tests)
            try:
                code = subprocess.run(_test_command(cfg, tests), cwd=scratch, timeout=limit, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
                results[s.key] = {0: "survived", 1: "killed"}.get(code, f"exit {code}")
            except subprocess.TimeoutExpired:
                results[s.key] = "timeout"
            finally:
                (scratch / s.module).write_text(original)
            print(f"{results[s.key]:>9}  {s.key}", flush=True)
            (cfg.work / "swaps.json").write_text(json.dumps(results, indent=1, sort_keys=True))
