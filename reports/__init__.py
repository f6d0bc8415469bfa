"""Render stored results: Markdown/HTML reports, plots, JUnit XML, JSON."""

__all__: list[str] = []
