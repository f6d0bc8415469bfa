"""The command line as a new user meets it: help texts, a closed pipe, the
scenario listing, and a start-up that imports only what it needs."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from falsify.commands import COMMANDS
from falsify.search.family_catalog import FAMILY_DESCRIPTIONS

FALSIFY = [sys.executable, "-m", "falsify"]
COMMAND_NAMES = [module.NAME for module in COMMANDS]
HEAVY = ("scipy", "pandas", "networkx", "hypothesis", "shapely", "cvxpy", "osqp", "matplotlib", "casadi",
         "reference.qp")  # the last: the QP stack


def _help(argv: list[str], columns: int) -> str:
    env = {**os.environ, "COLUMNS": str(columns)}
    result = subprocess.run([*FALSIFY, *argv, "--help"], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.mark.parametrize("command", ["", *COMMAND_NAMES])
def test_help_never_breaks_an_identifier_and_ends_with_the_exit_codes(command) -> None:
    argv = [command] if command else []
    narrow, wide = _help(argv, 60), _help(argv, 10_000)
    # every word of the narrow layout is a word of the unwrapped one: nothing like "goal-" / "reaching"
    assert set(narrow.split()) <= set(wide.split())
    epilog = " ".join(wide.split()).rsplit("Exit codes:", 1)
    assert len(epilog) == 2 and "." in epilog[1] and epilog[1].rstrip().endswith(".")
    assert epilog[1].count(". ") == 0, "nothing may follow the exit codes"


@pytest.mark.parametrize("argv,code", [(["scenarios", "--show", "apartment"], 141), (["scenarios"], 141),
                                       (["--help"], 0)])  # argparse itself ignores a failed write of the help
def test_output_into_a_closed_pipe_ends_quietly(argv, code) -> None:
    # the reading end is closed before the command writes: its first write fails (`| head -1`, deterministically)
    read, write = os.pipe()
    os.close(read)
    try:
        result = subprocess.run([*FALSIFY, *argv], stdout=write, stderr=subprocess.PIPE, text=True)
    finally:
        os.close(write)
    assert result.stderr == ""
    assert result.returncode == code  # 141: as a process killed by SIGPIPE


def test_scenarios_lists_the_builtins_and_the_search_families() -> None:
    out = subprocess.run([*FALSIFY, "scenarios"], capture_output=True, text=True, check=True).stdout
    for name in ("apartment", "crossing", "narrow"):
        assert any(line.startswith(name + " ") for line in out.splitlines())
    listed = {line.split(None, 1)[0]: line.split(None, 1)[1] for line in out.split("search family", 1)[1].splitlines()[1:]}
    assert listed == FAMILY_DESCRIPTIONS


def test_show_family_with_a_seed_prints_a_drawn_example() -> None:
    def show(*args: str) -> dict:
        result = subprocess.run([*FALSIFY, "scenarios", "--show", "head-on", *args], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
        return json.loads(result.stdout)

    first, again, other = show("--seed", "3"), show("--seed", "3"), show("--seed", "4")
    assert first["schema"] == "scenario/1" and first["name"] == "head-on"
    assert first == again and first != other
    assert len(first["agents"]) in (2, 4)  # one or two swapping pairs


@pytest.mark.parametrize("args,message", [
    (["--show", "maze"], "maze"),
    (["--show", "apartment", "--seed", "1"], "--seed: only a family's example is drawn"),
])
def test_scenarios_bad_usage_exits_2(args, message) -> None:
    result = subprocess.run([*FALSIFY, "scenarios", *args], capture_output=True, text=True)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize("argv", [["--help"], ["scenarios"], *[[c, "--help"] for c in COMMAND_NAMES]])
def test_start_up_imports_no_heavy_dependency(argv) -> None:
    code = ("import sys, runpy; sys.argv = ['falsify', *sys.argv[1:]]\n"
            "try:\n    runpy.run_module('falsify', run_name='__main__')\nexcept SystemExit:\n    pass\n"
            f"print('LOADED', [m for m in {HEAVY!r} if m in sys.modules], file=sys.stderr)")
    result = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True)
    assert "LOADED []" in result.stderr, result.stderr[-500:]


def test_the_family_catalog_matches_the_strategies() -> None:
    from falsify.search.strategies import FAMILIES

    assert tuple(FAMILY_DESCRIPTIONS) == tuple(FAMILIES)
    for name, strategy in FAMILIES.items():
        assert FAMILY_DESCRIPTIONS[name] == strategy.__doc__.strip().splitlines()[0].replace("``", "")
