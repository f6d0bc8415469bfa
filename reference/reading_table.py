"""The registry of readings (``reference.readings``) as the Markdown table of
``docs/formalization.md``, section Readings (a test keeps the two equal)."""

from __future__ import annotations

import re

from .readings import DEFAULT, FORMER_DEFAULT, LITERAL, READINGS, RUNNER_UP, Alternative, Relative, format_value

__all__ = ["markdown_table"]


def _cell(text: str) -> str:
    """``text`` safe inside a table cell: bare ``|`` escaped."""
    return re.sub(r"(?<!\\)\|", r"\\|", text)


def _settings_text(alt: Alternative) -> str:
    parts = [f"{k}={format_value(v)}" for k, v in alt.options.items()]
    parts += [f"gain {k}=" + ("unset" if v is None else v.label if isinstance(v, Relative) else format_value(v))
              for k, v in alt.gains.items()]
    parts += [f"params.{k}={format_value(v)}" for k, v in alt.params.items()]
    return ", ".join(f"`{p}`" for p in parts)


_COLUMNS = (("literal", LITERAL), ("default", DEFAULT), ("runner-up", RUNNER_UP), ("former-default", FORMER_DEFAULT))
"""The sets shown, one column each (``charitable`` is another name of ``default``)."""


def markdown_table() -> str:
    """The registry as the Markdown table of ``docs/formalization.md`` (section Readings):
    one row per alternative (per numeric reading, one row for its domain)."""
    head = "| reading | level | value | sets | reads | " + " | ".join(n for n, _ in _COLUMNS) + " |"
    lines = [head, "|---|---|---|---|---|" + "---|" * len(_COLUMNS)]
    for r in READINGS:
        units = r.numeric.units if r.numeric else ""
        chosen = [values.get(r.name) for _, values in _COLUMNS]
        name = f"`{r.name}` ({', '.join(r.assumptions)})" + (f", with {r.requires[0]}={r.requires[1]}"
                                                               if r.requires else "")
        if r.numeric is not None:
            n = r.numeric
            shown = lambda v: "scenario" if v is None else format_value(v, units)  # noqa: E731
            lines.append(f"| {name} | {r.level.value} | [{format_value(n.low, units)}, {format_value(n.high, units)}] "
                         f"{units}; grid {', '.join(format_value(v, units) for v in n.grid)} | `{n.target} {n.key}` "
                         f"| {_cell(n.reads.text())} | " + " | ".join(shown(v) for v in chosen) + " |")
            continue
        for a in r.alternatives:
            lines.append(f"| {name} | {r.level.value} | `{a.value}`: {a.means} | {_settings_text(a)} | "
                         f"{_cell(a.reads.text())} | " + " | ".join("yes" if a.value == v else "" for v in chosen) + " |")
    return "\n".join(lines)
