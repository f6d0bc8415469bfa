"""The ``falsify`` command line.

Exit codes (docs/architecture.md): 0 nothing violated, 1 violations or
divergences found, 2 bad usage or bad input.  Bad input never produces a
traceback: the package error roots are turned into one message on standard
error.  Output into a closed pipe (``falsify scenarios --show apartment |
head -1``) ends the command quietly with 141, as a process killed by SIGPIPE
does.

Only the options of the command being run are built, and every command
module imports its heavy dependencies inside ``run``: ``falsify --help`` and
``falsify COMMAND --help`` cost little more than importing NumPy.
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from typing import Sequence

import reference

from .commands import COMMANDS
from .errors import FalsifyError

__all__ = ["main", "build_parser", "EXIT_CODES", "HelpFormatter"]

INPUT_ERRORS: tuple[type[BaseException], ...] = (reference.ModelError, FalsifyError)
EXIT_CODES = "Exit codes: 0 nothing violated, 1 violations or divergences found, 2 bad usage or bad input."
BROKEN_PIPE = 141  # 128 + SIGPIPE


class HelpFormatter(argparse.HelpFormatter):
    """Wraps help at spaces only, so that ids such as ``auction.single-removal``
    or ``--max-time`` are never split across lines."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(self._whitespace_matcher.sub(" ", text).strip(), width,
                             break_on_hyphens=False, break_long_words=False)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return textwrap.fill(self._whitespace_matcher.sub(" ", text).strip(), width, initial_indent=indent,
                             subsequent_indent=indent, break_on_hyphens=False, break_long_words=False)


def _epilog(epilog: str | None) -> str:
    """``epilog`` ending with the exit codes (the generic ones when it names none)."""
    if epilog and "Exit codes:" in epilog:
        return epilog
    return f"{epilog} {EXIT_CODES}" if epilog else EXIT_CODES


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``command``, only that command's options are built."""
    parser = argparse.ArgumentParser(
        prog="falsify", formatter_class=HelpFormatter, epilog=EXIT_CODES,
        description=("Verification and falsification suite for the hierarchical multi-agent controller of "
                     "'Deadlock Resolution in Multi-Agent Systems using Hierarchical Control'."),
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {reference.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP[0].upper() + module.HELP[1:] + ".",
                           formatter_class=HelpFormatter)
        if command is None or command == module.NAME:
            module.add_arguments(p)
            p.epilog = _epilog(p.epilog)
        p.set_defaults(run=module.run)
    return parser


def _command(argv: Sequence[str]) -> str:
    """The command named on the command line ('' when none is)."""
    return next((a for a in argv if not a.startswith("-")), "")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command(argv))
    try:
        args = parser.parse_args(argv)
        try:
            return int(args.run(args))
        except INPUT_ERRORS as exc:
            print(f"falsify {args.command}: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"falsify {args.command}: interrupted", file=sys.stderr)
            return 130
        finally:
            sys.stdout.flush()
    except BrokenPipeError:
        # The reader went away (`| head`): say nothing more, and keep the
        # interpreter from failing again when it flushes at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE


def entry_point() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    entry_point()
