"""Mutation testing of the verdict-deciding code (docs/testing.md).

Run from the repository root with the project's Python::

    python tools/mutation.py run                      # every mutant, then the swaps
    python tools/mutation.py run --sample 25 --seed 0 # a seeded subset per module
    python tools/mutation.py run --module properties/safety.py
    python tools/mutation.py report                   # scores per module
    python tools/mutation.py survivors --module properties/safety.py

The mutants are mutmut's (configured in ``[tool.mutmut]`` of pyproject.toml:
the modules, the test files, ``-m "not slow"``).  mutmut does not swap
min/max, argmin/argmax, minimum/maximum or any/all; ``swaps`` makes those
mutants itself, one at a time in a copy of the sources, and runs the tests
that mutmut's coverage map assigns to the enclosing function.

Mutants that no test can kill are listed in ``tools/mutation_equivalents.toml``
with the reason; they are matched by module, function and the changed lines,
not by mutmut's numbers (which shift when a function changes).  Hypothesis
runs derandomized and without shrinking (profile ``mutation``), so a run is
repeatable and a killed mutant is not shrunk for minutes.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import io
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import tokenize
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "tools" / "mutation_equivalents.toml"
SWAP_PAIRS = {"min": "max", "max": "min", "argmin": "argmax", "argmax": "argmin", "minimum": "maximum",
              "maximum": "minimum", "any": "all", "all": "any", "nanmin": "nanmax", "nanmax": "nanmin"}
PROFILE = dict(max_examples=25, deadline=None, derandomize=True, database=None)
# mutmut's exit codes (mutmut/stats.py) grouped into the columns of the report
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 36: "timeout", -24: "timeout",
          24: "timeout", 152: "timeout", 255: "timeout", None: "not checked"}


class UsageError(Exception):
    """A bad option or a missing file: one message, exit code 2."""


@dataclass(frozen=True)
class Config:
    modules: tuple[str, ...]  # paths relative to ROOT, e.g. "properties/safety.py"
    tests: tuple[str, ...]
    pytest_args: tuple[str, ...]
    work: Path
    copied: tuple[str, ...]

    @classmethod
    def load(cls) -> "Config":
        mm = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
        return cls(tuple(mm["only_mutate"]), tuple(mm["pytest_add_cli_args_test_selection"]),
                   tuple(mm.get("pytest_add_cli_args", ())), ROOT / mm["mutants_dir"], tuple(mm["source_paths"]))

    def select(self, names: list[str] | None) -> tuple[str, ...]:
        if not names:
            return self.modules
        chosen = []
        for name in names:
            path = name if name.endswith(".py") else name.replace(".", "/") + ".py"
            if path not in self.modules:
                raise UsageError(f"--module {name}: not a configured module (one of: {', '.join(self.modules)})")
            chosen.append(path)
        return tuple(chosen)


def dotted(path: str) -> str:
    return path[:-3].replace("/", ".")


def readable(mangled: str) -> str:
    """mutmut's local name of a function (``x_f``, ``xǁCǁm``) -> ``f`` or ``C.m``."""
    return ".".join(p for p in mangled[1:].split("ǁ") if p) if mangled.startswith("xǁ") else mangled[2:]


def _norm(line: str) -> str:
    return " ".join(line.split())


def changed_lines(before: str, after: str) -> tuple[str, str]:
    """The removed and the added lines of a one-site change, whitespace-normalised, joined by newlines."""
    diff = list(difflib.unified_diff(before.splitlines(), after.splitlines(), n=0, lineterm=""))[2:]
    minus = [_norm(d[1:]) for d in diff if d.startswith("-")]
    plus = [_norm(d[1:]) for d in diff if d.startswith("+")]
    return "\n".join(minus), "\n".join(plus)


def signature(module: str, function: str, before: str, after: str) -> tuple[str, str, str, str]:
    return module, function, before, after


def load_equivalents() -> dict[tuple[str, str, str, str], str]:
    """Signature -> reason, from the equivalents file."""
    if not EQUIVALENTS.exists():
        return {}
    try:
        data = tomllib.loads(EQUIVALENTS.read_text())
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"{EQUIVALENTS.relative_to(ROOT)}: {e}") from None
    out = {}
    for n, group in enumerate(data.get("equivalent", [])):
        if "module" not in group or "reason" not in group or "mutants" not in group:
            raise UsageError(f"{EQUIVALENTS.name}: [[equivalent]] #{n + 1} needs module, reason and mutants")
        for entry in group["mutants"]:
            if len(entry) != 3:
                raise UsageError(f"{EQUIVALENTS.name}: [[equivalent]] #{n + 1}: each mutant is [function, before, after]")
            out[signature(group["module"], entry[0], _norm_block(entry[1]), _norm_block(entry[2]))] = group["reason"]
    return out


def _norm_block(text: str) -> str:
    return "\n".join(_norm(t) for t in text.split("\n"))


# ---------------------------------------------------------------- mutmut's mutants

def mutant_diffs(cfg: Config, path: str) -> dict[str, tuple[str, str, str]]:
    """mutmut's mutants of one module -> (function, before, after), read from the mutated copy."""
    mutated = cfg.work / path
    if not mutated.exists():
        return {}
    source = mutated.read_text()
    lines = source.splitlines()
    defs = {node.name: "\n".join(lines[node.lineno - 1:node.end_lineno]) for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.FunctionDef) and "__mutmut_" in node.name}
    out = {}
    for name, text in defs.items():
        base, _, tag = name.rpartition("__mutmut_")
        if tag == "orig" or f"{base}__mutmut_orig" not in defs:
            continue
        # the two copies differ in their names: compare them under the original's
        before, after = changed_lines(defs[f"{base}__mutmut_orig"].replace(f"{base}__mutmut_orig", base, 1),
                                      text.replace(name, base, 1))
        out[f"{dotted(path)}.{name}"] = (readable(base), before, after)
    return out


def mutant_results(cfg: Config, path: str) -> dict[str, int | None]:
    meta = cfg.work / (path + ".meta")
    if not meta.exists():
        return {}
    try:
        return json.loads(meta.read_text())["exit_code_by_key"]
    except (json.JSONDecodeError, KeyError):
        raise UsageError(f"{meta.relative_to(ROOT)}: not a mutmut result file (is a run writing it?)") from None


def mutant_names(cfg: Config, path: str) -> list[str]:
    """All mutmut mutants of a module (from its last generation if the source has not changed since)."""
    meta, src = cfg.work / (path + ".meta"), ROOT / path
    if meta.exists() and meta.stat().st_mtime >= src.stat().st_mtime:
        return sorted(mutant_results(cfg, path))
    from mutmut.mutation.file_mutation import mutate_file_contents  # mutmut >= 3.10, < 4
    return sorted(f"{dotted(path)}.{n}" for n in mutate_file_contents(path, src.read_text()).mutant_names)


def sample(names: list[str], k: int, seed: int, module: str) -> list[str]:
    return sorted(random.Random(f"{seed}:{module}").sample(names, min(k, len(names))))


def run_mutmut(cfg: Config, patterns: list[str], max_children: int) -> None:
    """mutmut in this process, so that it forks its workers with the hypothesis profile registered."""
    from hypothesis import Phase, settings
    settings.register_profile("mutation", phases=[Phase.explicit, Phase.reuse, Phase.generate], **PROFILE)
    os.environ["HYPOTHESIS_PROFILE"] = "mutation"
    from mutmut.__main__ import cli
    try:
        cli.main(["run", "--max-children", str(max_children), *patterns], standalone_mode=False)
    except SystemExit as e:
        if e.code not in (0, None):
            raise


# ---------------------------------------------------------------- swaps

@dataclass(frozen=True)
class Swap:
    module: str  # path
    line: int
    col: int
    old: str
    new: str
    function: str  # mutmut's local name of the enclosing function, e.g. x_check_agent_safety

    @property
    def key(self) -> str:
        return f"{dotted(self.module)}:{self.line}:{self.col}:{self.old}->{self.new}"


def _enclosing(tree: ast.Module) -> list[tuple[int, int, str]]:
    spans = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            spans.append((node.lineno, node.end_lineno, f"x_{node.name}"))
        elif isinstance(node, ast.ClassDef):
            spans += [(m.lineno, m.end_lineno, f"xǁ{node.name}ǁ{m.name}") for m in node.body
                      if isinstance(m, ast.FunctionDef)]
    return spans


def swaps_of(path: str) -> list[Swap]:
    """Every call of a SWAP_PAIRS name (``min(``, ``np.argmin(``, ``.any(``) inside a function."""
    source = (ROOT / path).read_text()
    spans = _enclosing(ast.parse(source))
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    out = []
    for tok, nxt in zip(tokens, tokens[1:]):
        if tok.type == tokenize.NAME and tok.string in SWAP_PAIRS and nxt.string == "(":
            line, col = tok.start
            inside = [name for a, b, name in spans if a <= line <= b]
            if inside:
                out.append(Swap(path, line, col, tok.string, SWAP_PAIRS[tok.string], inside[0]))
    return out


def swap_signature(s: Swap) -> tuple[str, str, str, str]:
    line = (ROOT / s.module).read_text().splitlines()[s.line - 1]
    return signature(dotted(s.module), readable(s.function), _norm(line),
                     _norm(line[:s.col] + s.new + line[s.col + len(s.old):]))


def run_swaps(cfg: Config, swaps: list[Swap], timeout_factor: float = 10.0) -> None:
    """Apply each swap in a scratch copy, run its tests, record killed/survived/timeout in swaps.json."""
    stats_file = cfg.work / "mutmut-stats.json"
    stats = json.loads(stats_file.read_text()) if stats_file.exists() else {}
    tests_by_function = stats.get("tests_by_mangled_function_name", {})
    durations = stats.get("duration_by_test", {})
    results_file = cfg.work / "swaps.json"
    results = json.loads(results_file.read_text()) if results_file.exists() else {}
    with tempfile.TemporaryDirectory(prefix="swaps-") as tmp:
        scratch = Path(tmp)
        for src in cfg.copied + ("tests", "pyproject.toml"):
            (shutil.copytree if (ROOT / src).is_dir() else shutil.copy)(ROOT / src, scratch / src)
        for s in swaps:
            tests = sorted(tests_by_function.get(f"{dotted(s.module)}.{s.function}", []))
            if not tests:
                results[s.key] = "no tests"
                continue
            original = (scratch / s.module).read_text()
            lines = original.splitlines(keepends=True)
            text = lines[s.line - 1]
            lines[s.line - 1] = text[:s.col] + s.new + text[s.col + len(s.old):]
            (scratch / s.module).write_text("".join(lines))
            limit = 60.0 + timeout_factor * sum(durations.get(t, 1.0) for t in tests)
            try:
                code = subprocess.run([sys.executable, str(Path(__file__).resolve()), "pytest", "-x", "-q",
                                       *cfg.pytest_args, *tests], cwd=scratch, timeout=limit,
                                      env={**os.environ, "PYTHONPATH": str(scratch)},
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
                results[s.key] = {0: "survived", 1: "killed"}.get(code, f"exit {code}")
            except subprocess.TimeoutExpired:
                results[s.key] = "timeout"
            finally:
                (scratch / s.module).write_text(original)
            print(f"{results[s.key]:>9}  {s.key}", flush=True)
            results_file.write_text(json.dumps(results, indent=1, sort_keys=True))


# ---------------------------------------------------------------- report

@dataclass
class Row:
    module: str
    counts: dict[str, int]
    survivors: list[tuple[str, str, str, str]]  # (name, function, before, after)
    stale_equivalents: list[str]

    @property
    def score(self) -> float:
        c = self.counts
        tested = sum(c.values()) - c.get("equivalent", 0)
        return 100.0 * (c.get("killed", 0) + c.get("timeout", 0)) / tested if tested else 100.0


def classify(cfg: Config, path: str, equivalents: dict, only: set[str] | None = None) -> Row:
    """Counts of mutmut's and the swaps' mutants of one module by status (equivalents separated);
    ``only``: just these mutant names and swap keys (a sampled run)."""
    counts: dict[str, int] = {}
    survivors, stale = [], []
    diffs = mutant_diffs(cfg, path)
    entries = [(name, STATUS.get(code, "other"), diffs.get(name)) for name, code in mutant_results(cfg, path).items()]
    swap_results = json.loads((cfg.work / "swaps.json").read_text()) if (cfg.work / "swaps.json").exists() else {}
    for s in swaps_of(path):
        if s.key in swap_results:
            sig = swap_signature(s)
            entries.append((s.key, swap_results[s.key], sig[1:]))
    for name, status, diff in entries:
        if only is not None and name not in only:
            continue
        sig = signature(dotted(path), *diff) if diff else None
        if sig in equivalents:
            if status == "killed":
                stale.append(name)
            else:
                status = "equivalent"
        counts[status] = counts.get(status, 0) + 1
        if status in ("survived", "no tests") and diff:
            survivors.append((name, *diff))
    return Row(path, counts, survivors, stale)


COLUMNS = ("killed", "timeout", "survived", "equivalent", "no tests", "not checked", "other")


def print_report(rows: list[Row], markdown: bool) -> None:
    head = ("module", "total", *COLUMNS, "score %")
    table = [(r.module, str(sum(r.counts.values())), *(str(r.counts.get(c, 0)) for c in COLUMNS), f"{r.score:.1f}")
             for r in rows]
    if markdown:
        print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
        for t in table:
            print("| " + " | ".join(t) + " |")
    else:
        widths = [max(len(x) for x in col) for col in zip(head, *table)]
        for t in (head, *table):
            print("  ".join(x.rjust(w) if i else x.ljust(w) for i, (x, w) in enumerate(zip(t, widths))))
    for r in rows:
        for name in r.stale_equivalents:
            print(f"note: {name} is listed as equivalent but was killed; remove it from {EQUIVALENTS.name}")


def print_survivors(rows: list[Row]) -> None:
    """The surviving non-equivalent mutants as entries ready for the equivalents file."""
    for r in rows:
        if r.survivors:
            print(f"# {r.module}: {len(r.survivors)} surviving")
        for name, function, before, after in r.survivors:
            print(f"# {name}\n{json.dumps([function, before, after], ensure_ascii=False)},")


# ---------------------------------------------------------------- CLI

def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tools/mutation.py", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    for name, text in (("run", "run mutmut, then the swaps"), ("swaps", "only the min/max, any/all swaps"),
                       ("report", "scores per module"), ("survivors", "surviving mutants not listed as equivalent")):
        c = sub.add_parser(name, help=text)
        c.add_argument("--module", action="append", help="a configured module (path or dotted); repeatable")
        if name in ("run", "swaps"):
            c.add_argument("--sample", type=int, help="this many seeded mutants per module instead of all")
            c.add_argument("--seed", type=int, default=0)
            c.add_argument("--max-children", type=int, default=1, help="parallel mutmut workers (default 1)")
        if name == "report":
            c.add_argument("--markdown", action="store_true")
            c.add_argument("--min-score", type=float, help="exit 1 when a module scores below this (percent)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["pytest"]:  # internal: the test run of one swap, with the mutation profile
        from hypothesis import Phase, settings
        import pytest
        settings.register_profile("mutation", phases=[Phase.explicit, Phase.reuse, Phase.generate], **PROFILE)
        os.environ["HYPOTHESIS_PROFILE"] = "mutation"
        return int(pytest.main(argv[1:]))
    args = _parser().parse_args(argv)
    os.chdir(ROOT)
    try:
        cfg = Config.load()
        modules = cfg.select(args.module)
        if getattr(args, "sample", None) is not None and args.sample < 1:
            raise UsageError(f"--sample {args.sample}: expected a positive number of mutants per module")
        only = None
        if args.command in ("run", "swaps"):
            start = time.monotonic()
            patterns: list[str] = []  # none: every mutant, results of unchanged functions kept
            if args.command == "run":
                if args.sample is None and args.module is None:
                    pass
                elif args.sample is None:
                    patterns = [f"{dotted(m)}.*" for m in modules]
                else:
                    patterns = [n for m in modules for n in sample(mutant_names(cfg, m), args.sample, args.seed, m)]
                run_mutmut(cfg, patterns, args.max_children)
            swaps = [s for m in modules for s in swaps_of(m)]
            if args.sample is not None:
                by_module = {m: [s for s in swaps if s.module == m] for m in modules}
                k = max(1, args.sample // 5)
                swaps = [s for m, ss in by_module.items() for s in random.Random(f"{args.seed}:{m}").sample(ss, min(k, len(ss)))]
            run_swaps(cfg, swaps)
            print(f"wall time {time.monotonic() - start:.0f} s")
            if args.sample is not None:
                only = set(patterns) | {s.key for s in swaps}
            args.command = "report"
            args.markdown, args.min_score = False, None
        rows = [classify(cfg, m, load_equivalents(), only) for m in modules]
        if args.command == "survivors":
            print_survivors(rows)
            return 0
        print_report(rows, args.markdown)
        if args.min_score is not None and any(r.score < args.min_score for r in rows):
            return 1
        return 0
    except UsageError as e:
        print(f"tools/mutation.py: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
