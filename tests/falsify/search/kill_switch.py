"""A plug-in controller that lets a test kill a campaign at a chosen run.

``nominal(scenario)`` is the nominal controller.  When ``KILL_SWITCH_DIR`` is
set, every build first takes a ticket (an exclusively created file, so that
the worker processes of a pool count together); builds from ticket
``KILL_SWITCH_AT`` on block for good, and the last worker to block writes
``paused`` into the FIFO ``KILL_SWITCH_DIR/fifo``.  Since a worker builds its
next controller only after its previous run is checkpointed, the campaign
then holds exactly ``KILL_SWITCH_AT`` finished runs and every worker is in
flight: the test reads the FIFO and kills the process group, with nothing
left to chance.  ``confirm_switch`` puts the same switch in front of the
runs that confirm counterexamples instead (:func:`block_if_due`).
"""

from __future__ import annotations

import itertools
import os
import threading
from pathlib import Path

import reference

__all__ = ["nominal", "block_if_due"]


def _ticket(directory: Path, prefix: str) -> int:
    for n in itertools.count():
        try:
            os.close(os.open(directory / f"{prefix}{n}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            return n
        except FileExistsError:
            continue
    raise AssertionError("unreachable")


def block_if_due() -> None:
    """Take a ticket, and block for good from ticket ``KILL_SWITCH_AT`` on (module docstring)."""
    directory = os.environ.get("KILL_SWITCH_DIR")
    if not directory:
        return
    directory = Path(directory)
    if _ticket(directory, "build-") < int(os.environ["KILL_SWITCH_AT"]):
        return
    if _ticket(directory, "blocked-") + 1 == int(os.environ["KILL_SWITCH_WORKERS"]):
        with open(directory / "fifo", "w") as fifo:
            fifo.write("paused\n")
    threading.Event().wait()  # until killed


def nominal(scenario: reference.Scenario) -> reference.Controller:
    """The nominal controller (after the kill switch, when armed)."""
    block_if_due()
    return reference.make_controller("nominal", scenario)
