"""Mutation testing of the verdict-deciding code (docs/testing.md).

Run from the repository root with the project's Python::

    python tools/mutation.py run                      # every mutant, then the swaps
    python tools/mutation.py run --sample 25 --seed 0 # a seeded subset per module
    python tools/mutation.py run --module properties/safety.py
    python tools/mutation.py report [--markdown]      # scores per module
    python tools/mutation.py survivors --module properties/safety.py

The mutants are mutmut's (``[tool.mutmut]`` of pyproject.toml: the modules,
the test files, ``-m "not slow"``) and the swaps of ``mutation_swaps``.
Mutants no test can kill are listed in ``tools/mutation_equivalents.toml``
with the reason, matched by signature (``mutation_config``).  Hypothesis runs
derandomized and without shrinking, so that a run is repeatable and a killed
mutant is not shrunk for minutes.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import sys
import time
from dataclasses import dataclass, field

from mutation_config import (EQUIVALENTS, ROOT, STATUS, Config, Signature, UsageError, changed_lines, dotted,
                             load_equivalents, readable, use_mutation_profile)
from mutation_swaps import run_swaps, swap_results, swaps_of

__all__ = ["main"]

COLUMNS = ("killed", "timeout", "survived", "equivalent", "no tests", "not checked", "other")


def mutant_diffs(cfg: Config, path: str) -> dict[str, tuple[str, str, str]]:
    """mutmut's mutants of one module -> (function, before, after), read from its mutated copy."""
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
        # the copies differ in their names: compare them under the original's
        original = defs[f"{base}__mutmut_orig"].replace(f"{base}__mutmut_orig", base, 1)
        out[f"{dotted(path)}.{name}"] = (readable(base), *changed_lines(original, text.replace(name, base, 1)))
    return out


def mutant_results(cfg: Config, path: str) -> dict[str, int | None]:
    """mutmut's exit code of each mutant of one module (None: not run yet)."""
    meta = cfg.work / (path + ".meta")
    if not meta.exists():
        return {}
    try:
        return json.loads(meta.read_text())["exit_code_by_key"]
    except (json.JSONDecodeError, KeyError):
        raise UsageError(f"{meta.relative_to(ROOT)}: not a mutmut result file (is a run writing it?)") from None


def mutant_names(cfg: Config, path: str) -> list[str]:
    """All mutmut mutants of a module: those of its last generation if the source has not changed since."""
    meta, src = cfg.work / (path + ".meta"), ROOT / path
    if meta.exists() and meta.stat().st_mtime >= src.stat().st_mtime:
        return sorted(mutant_results(cfg, path))
    from mutmut.mutation.file_mutation import mutate_file_contents  # mutmut >= 3.10, < 4
    return sorted(f"{dotted(path)}.{n}" for n in mutate_file_contents(path, src.read_text()).mutant_names)


def sample(items: list, k: int, seed: int, module: str) -> list:
    """k of ``items``, the same for the same seed and module."""
    return random.Random(f"{seed}:{module}").sample(items, min(k, len(items)))


def run_mutmut(patterns: list[str], max_children: int) -> None:
    """mutmut in this process, so that its forked workers inherit the hypothesis profile."""
    use_mutation_profile()
    from mutmut.__main__ import cli
    try:
        cli.main(["run", "--max-children", str(max_children), *patterns], standalone_mode=False)
    except SystemExit as e:
        if e.code not in (0, None):
            raise


@dataclass
class Row:
    """The mutants of one module by status; survivors are (name, function, before, after)."""

    module: str
    counts: dict[str, int] = field(default_factory=dict)
    survivors: list[tuple[str, str, str, str]] = field(default_factory=list)
    stale_equivalents: list[str] = field(default_factory=list)

    @property
    def score(self) -> float:
        """Killed (timeouts included) in percent of the non-equivalent mutants."""
        c = self.counts
        tested = sum(c.values()) - c.get("equivalent", 0)
        return 100.0 * (c.get("killed", 0) + c.get("timeout", 0)) / tested if tested else 100.0


def classify(cfg: Config, path: str, equivalents: dict[Signature, str], only: set[str] | None = None) -> Row:
    """mutmut's and the swaps' mutants of one module by status, equivalents apart;
    ``only``: just these mutant names and swap keys (a sampled run)."""
    diffs = mutant_diffs(cfg, path)
    entries = [(name, STATUS.get(code, "other"), diffs.get(name)) for name, code in mutant_results(cfg, path).items()]
    done = swap_results(cfg)
    entries += [(s.key, done[s.key], s.signature()[1:]) for s in swaps_of(path) if s.key in done]
    row = Row(path)
    # one listed signature can match several mutants (the same change on two equal lines): it is stale
    # only when a test kills every one of them
    killed_by_signature: dict[Signature, list[str]] = {}
    alive_signatures: set[Signature] = set()
    for name, status, diff in entries:
        if only is not None and name not in only:
            continue
        signature = (dotted(path), *diff) if diff else None
        if signature in equivalents:
            if status == "killed":
                killed_by_signature.setdefault(signature, []).append(name)
            else:
                alive_signatures.add(signature)
                status = "equivalent"
        row.counts[status] = row.counts.get(status, 0) + 1
        if status in ("survived", "no tests") and diff:
            row.survivors.append((name, *diff))
    row.stale_equivalents = [name for signature, names in killed_by_signature.items()
                             if signature not in alive_signatures for name in names]
    return row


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
    """The surviving non-equivalent mutants, as entries for the equivalents file."""
    for r in rows:
        if r.survivors:
            print(f"# {r.module}: {len(r.survivors)} surviving")
        for name, function, before, after in r.survivors:
            print(f"# {name}\n{json.dumps([function, before, after], ensure_ascii=False)},")


def _run(cfg: Config, args: argparse.Namespace, modules: tuple[str, ...]) -> set[str] | None:
    """mutmut (``run``) and the swaps; the names run when sampling (for the report), else None."""
    start = time.monotonic()
    patterns: list[str] = []  # none: every mutant; mutmut keeps the results of unchanged functions
    if args.command == "run":
        if args.sample is not None:
            patterns = sorted(n for m in modules for n in sample(mutant_names(cfg, m), args.sample, args.seed, m))
        elif args.module:
            patterns = [f"{dotted(m)}.*" for m in modules]
        run_mutmut(patterns, args.max_children)
    swaps = [s for m in modules for s in swaps_of(m)]
    if args.sample is not None:
        k = max(1, args.sample // 5)
        swaps = [s for m in modules for s in sample([w for w in swaps if w.module == m], k, args.seed, m)]
    run_swaps(cfg, swaps)
    print(f"wall time {time.monotonic() - start:.0f} s")
    return None if args.sample is None else set(patterns) | {s.key for s in swaps}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tools/mutation.py", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    for name, text in (("run", "run mutmut, then the swaps"), ("swaps", "only the min/max, any/all swaps"),
                       ("report", "scores per module"), ("survivors", "surviving mutants not listed as equivalent")):
        c = sub.add_parser(name, help=text)
        c.add_argument("--module", action="append", help="a configured module (path or dotted); repeatable")
        if name in ("run", "swaps"):
            c.add_argument("--sample", type=int, help="this many seeded mutants per module (a fifth as many swaps)")
            c.add_argument("--seed", type=int, default=0)
            c.add_argument("--max-children", type=int, default=1, help="parallel mutmut workers (default 1)")
        if name == "report":
            c.add_argument("--markdown", action="store_true")
            c.add_argument("--min-score", type=float, help="exit 1 when a module scores below this (percent)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    os.chdir(ROOT)
    try:
        cfg = Config.load()
        modules = cfg.select(args.module)
        if getattr(args, "sample", None) is not None and args.sample < 1:
            raise UsageError(f"--sample {args.sample}: expected a positive number of mutants per module")
        only = _run(cfg, args, modules) if args.command in ("run", "swaps") else None
        rows = [classify(cfg, m, load_equivalents(), only) for m in modules]
        if args.command == "survivors":
            print_survivors(rows)
            return 0
        print_report(rows, getattr(args, "markdown", False))
        min_score = getattr(args, "min_score", None)
        return 1 if min_score is not None and any(r.score < min_score for r in rows) else 0
    except UsageError as e:
        print(f"tools/mutation.py: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
