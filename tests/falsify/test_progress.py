"""Progress: lines with rate and ETA at most every interval off a terminal,
a bar redrawn per update on one, nothing when disabled."""

from __future__ import annotations

import io

from falsify.progress import Progress


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_one_line_per_interval_with_rate_and_eta() -> None:
    stream, clock = io.StringIO(), Clock()
    bar = Progress(100, "search", stream=stream, unit="scenarios", interval=10.0, clock=clock)
    for done, t in ((0, 100.0), (5, 104.0), (10, 110.0), (12, 115.0), (30, 130.0)):
        clock.now = t
        bar.update(done, violating=2)
    bar.close()
    lines = stream.getvalue().splitlines()
    # 104 s: too early; 110 s: first line; 115 s: under 10 s since; 130 s: second line
    assert lines == [
        "search: 10/100 scenarios (10 %), 2 violating; 1.0 scenarios/s, ETA 1 min 30 s",
        "search: 30/100 scenarios (30 %), 2 violating; 1.0 scenarios/s, ETA 1 min 10 s",
    ]


def test_a_resumed_run_counts_its_rate_from_where_it_started() -> None:
    stream, clock = io.StringIO(), Clock()
    bar = Progress(100, "search", stream=stream, unit="scenarios", interval=0.0, clock=clock)
    bar.update(40)  # done by an earlier invocation, at the start
    clock.now = 160.0
    bar.update(46)
    # 6 scenarios in 60 s: 6 per minute, 54 left: 9 minutes
    assert stream.getvalue().splitlines()[-1] == "search: 46/100 scenarios (46 %); 6.0 scenarios/min, ETA 9 min 0 s"


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_cleared() -> None:
    stream, clock = Terminal(), Clock()
    bar = Progress(4, "simulate", stream=stream, unit="steps", clock=clock)
    for done in range(1, 5):
        clock.now += 1.0
        bar.update(done)
    assert stream.getvalue().count("\r") == 4 and "\n" not in stream.getvalue()
    assert "[" + "#" * 24 + "] 4/4 steps (100 %)" in stream.getvalue()
    bar.close()
    assert stream.getvalue().endswith("\r")


def test_disabled_draws_nothing() -> None:
    stream, clock = Terminal(), Clock()
    bar = Progress(4, "x", stream=stream, enabled=False, interval=0.0, clock=clock)
    clock.now += 5
    bar.update(2)
    bar.close()
    assert stream.getvalue() == ""
