"""Configuration and names shared by the mutation tools (``tools/mutation.py``).

A mutant is identified across runs and code changes by its *signature*:
(module, function, the removed lines, the added lines), whitespace-normalised,
lines joined by newlines -- not by mutmut's numbers, which shift when a
function changes.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ROOT", "EQUIVALENTS", "STATUS", "UsageError", "Config", "Signature", "dotted", "readable", "norm",
           "changed_lines", "load_equivalents", "use_mutation_profile"]

ROOT = Path(__file__).resolve().parent.parent
EQUIVALENTS = ROOT / "tools" / "mutation_equivalents.toml"
# mutmut's exit codes (mutmut/stats.py) grouped into the columns of the report
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 36: "timeout", -24: "timeout",
          24: "timeout", 152: "timeout", 255: "timeout", None: "not checked"}

Signature = tuple[str, str, str, str]  # module (dotted), function, before, after


class UsageError(Exception):
    """A bad option or an unreadable file: one message, exit code 2."""


@dataclass(frozen=True)
class Config:
    """``[tool.mutmut]`` of pyproject.toml, as far as the tools read it."""

    modules: tuple[str, ...]  # paths relative to ROOT, e.g. "properties/safety.py"
    pytest_args: tuple[str, ...]
    work: Path  # mutmut's mutants directory
    copied: tuple[str, ...]  # the source trees the tests import

    @classmethod
    def load(cls) -> "Config":
        mm = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
        return cls(tuple(mm["only_mutate"]), tuple(mm.get("pytest_add_cli_args", ())), ROOT / mm["mutants_dir"],
                   tuple(mm["source_paths"]))

    def select(self, names: list[str] | None) -> tuple[str, ...]:
        """The configured modules named (by path or dotted name), all when none is."""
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


def norm(text: str) -> str:
    """Each line with its whitespace runs collapsed."""
    return "\n".join(" ".join(line.split()) for line in text.split("\n"))


def changed_lines(before: str, after: str) -> tuple[str, str]:
    """The removed and the added lines of a change, normalised, joined by newlines."""
    diff = list(difflib.unified_diff(before.splitlines(), after.splitlines(), n=0, lineterm=""))[2:]
    return (norm("\n".join(d[1:] for d in diff if d.startswith("-"))),
            norm("\n".join(d[1:] for d in diff if d.startswith("+"))))


def load_equivalents() -> dict[Signature, str]:
    """Signature -> reason, from the equivalents file."""
    if not EQUIVALENTS.exists():
        return {}
    try:
        data = tomllib.loads(EQUIVALENTS.read_text())
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"{EQUIVALENTS.relative_to(ROOT)}: {e}") from None
    out = {}
    for n, group in enumerate(data.get("equivalent", []), start=1):
        if not {"module", "reason", "mutants"} <= set(group):
            raise UsageError(f"{EQUIVALENTS.name}: [[equivalent]] #{n} needs module, reason and mutants")
        for entry in group["mutants"]:
            if len(entry) != 3:
                raise UsageError(f"{EQUIVALENTS.name}: [[equivalent]] #{n}: each mutant is [function, before, after]")
            out[(group["module"], entry[0], norm(entry[1]), norm(entry[2]))] = group["reason"]
    return out


def use_mutation_profile() -> None:
    """Hypothesis derandomized and without shrinking, for every test run of this process and its children
    (tests/conftest.py loads the profile named in HYPOTHESIS_PROFILE)."""
    from hypothesis import Phase, settings
    settings.register_profile("mutation", max_examples=25, deadline=None, derandomize=True, database=None,
                              phases=[Phase.explicit, Phase.reuse, Phase.generate])
    os.environ["HYPOTHESIS_PROFILE"] = "mutation"
