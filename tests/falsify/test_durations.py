"""``--max-time`` durations."""

import pytest

from falsify.durations import parse_duration
from falsify.errors import UsageError


@pytest.mark.parametrize("text,seconds", [("30s", 30), ("90", 90), ("5m", 300), ("2 min", 120), ("1h30m", 5400),
                                          ("1.5h", 5400), (".5s", 0.5)])
def test_durations(text, seconds) -> None:
    assert parse_duration(text, "--max-time") == seconds


@pytest.mark.parametrize("text", ["", "x", "30x", "-5s", "0", "0s", "1h30", "s"])
def test_bad_durations_name_the_option(text) -> None:
    with pytest.raises(UsageError, match="^--max-time: expected a"):
        parse_duration(text, "--max-time")
