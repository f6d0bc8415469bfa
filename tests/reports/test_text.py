"""The small text formats of reports.text."""

from __future__ import annotations

from reports.text import duration_text


def test_duration_text() -> None:
    assert [duration_text(s) for s in (0.4, 45, 200, 7500)] == ["0 s", "45 s", "3 min 20 s", "2 h 5 min"]
